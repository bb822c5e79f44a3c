"""The `trisar ablation` command line the study tests run, on the kinematic backend."""

from __future__ import annotations

import sys
from pathlib import Path


def kinematic_ablation(out: Path, episodes: int, seed: int, *extra: str) -> list[str]:
    """Return the argv of a kinematic study of `episodes` per variant into `out`, plus extra."""
    return [
        sys.executable,
        "-m",
        "trisar_gcs.cli.main",
        "ablation",
        "--episodes",
        str(episodes),
        "--backend",
        "kinematic",
        "--seed",
        str(seed),
        "--out",
        str(out),
        *extra,
    ]
