"""Writing outputs whole or not at all (temp file in the same folder, then ``os.replace``).

Thin names over :mod:`predictor.atomic`, kept for the viz modules and their callers.
"""

from __future__ import annotations

import os
from pathlib import Path

from predictor.atomic import atomic_write_text, file_mode

__all__ = ["file_mode", "write_text_atomic"]


def write_text_atomic(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` to ``path`` whole or not at all (temp file in the folder + replace), UTF-8."""
    return atomic_write_text(path, text)
