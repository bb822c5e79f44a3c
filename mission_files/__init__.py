"""Scenario mission files (TOML), shipped as package data; the paper's metropolis first."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parent
DEFAULT_SCENARIO = "metropolis.toml"


def scenario_path(name: str = DEFAULT_SCENARIO) -> Path:
    """Return the path of a shipped mission file by name."""
    return ROOT / name
