"""The project's JSBSim model files (aircraft/, engine/, systems/), shipped as package data."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parent


def root_dir() -> Path:
    """Return the JSBSim root directory holding aircraft/, engine/ and systems/."""
    return ROOT
