"""``python -m retarget.cli`` (e.g. under ``torchrun -m retarget.cli train ...``)."""

from retarget.cli import main

main()
