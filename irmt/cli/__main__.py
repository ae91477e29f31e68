"""``python -m irmt.cli`` (e.g. under ``torchrun -m irmt.cli train ...``)."""

from irmt.cli import main

main()
