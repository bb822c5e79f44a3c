"""failures/NAME.json: the reason an episode of a study has no record, so none is lost silently.

The runner writes an entry when a worker answers a failure, dies or hangs mid-episode, and
removes it once the episode's record is in place; a resume re-runs exactly the planned episodes
without a record (every entry, plus any the killed run never reached).
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

from trisar_gcs.atomic_files import atomic_write_text

FAILURES_DIR = "failures"


def failure_path(out_dir: Path, name: str) -> Path:
    """Where the failure entry of episode `name` lives."""
    return out_dir / FAILURES_DIR / f"{name}.json"


def record_failure(out_dir: Path, name: str, reason: str, fault: str | None = None) -> None:
    """Write (or replace) the failure entry of one episode."""
    entry = {
        "name": name,
        "reason": reason,
        "fault": fault,
        "utc": time.strftime("%FT%TZ", time.gmtime()),
    }
    path = failure_path(out_dir, name)
    path.parent.mkdir(exist_ok=True)
    atomic_write_text(path, json.dumps(entry, indent=2) + "\n")


def clear_failure(out_dir: Path, name: str) -> None:
    """Drop the entry of an episode whose record is now in place."""
    failure_path(out_dir, name).unlink(missing_ok=True)


def read_failures(out_dir: Path) -> dict[str, dict[str, Any]]:
    """Every failure entry of the study, keyed by episode name."""
    folder = out_dir / FAILURES_DIR
    if not folder.is_dir():
        return {}
    return {
        p.stem: json.loads(p.read_text(encoding="utf-8")) for p in sorted(folder.glob("*.json"))
    }
