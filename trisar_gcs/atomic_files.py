"""Files written whole or not at all: a temporary file beside the target, fsync, os.replace.

A reader, a crash or a SIGKILL mid-write finds the old file or the new one, never half of one.
Episode records, trajectories and plots, and the study's CSV, report, manifest and figures all
go through here.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import BinaryIO


def atomic_write(path: Path, write: Callable[[BinaryIO], object]) -> Path:
    """Let `write` fill a temporary file next to path, then put it in place; return path."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def atomic_write_text(path: Path, text: str) -> Path:
    """Write UTF-8 text to path atomically (no newline translation); return path."""
    return atomic_write(path, lambda f: f.write(text.encode("utf-8")))
