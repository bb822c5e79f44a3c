"""Plan files on disk: pick the format from the content (reading) or the suffix (writing).

`.plan` is QGroundControl's JSON; anything else is the `QGC WPL 110` text of MAVProxy's
`wp save` (`.waypoints`, `.txt`, ...). Writes go through the project's atomic writer, so a
failed download never leaves half a file.
"""

from __future__ import annotations

from pathlib import Path

from trisar_gcs.atomic_files import atomic_write_text
from trisar_gcs.errors import ScenarioError
from trisar_gcs.plans.items import MissionType, Plan
from trisar_gcs.plans.qgc_plan import read_plan, write_plan
from trisar_gcs.plans.wpl import infer_kind, is_wpl, read_wpl, write_wpl

PLAN_SUFFIX = ".plan"


def load_plan(path: Path, kind: MissionType | None = None) -> Plan:
    """Read a .plan or QGC WPL 110 file; a WPL file's items go under `kind` (or its inferred one).

    Raises ScenarioError naming the file, the line and the field of a fault.
    """
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(str(path), "", f"cannot read: {exc}") from None
    if is_wpl(text):
        return read_wpl(text, str(path), kind or infer_kind(text))
    if text.lstrip().startswith("{"):
        return read_plan(text, str(path))
    raise ScenarioError(str(path), "", "neither a QGroundControl .plan (JSON) nor QGC WPL 110", 1)


def is_plan_path(path: Path) -> bool:
    """Tell whether a path names a .plan (JSON) file rather than a WPL text file."""
    return path.suffix.lower() == PLAN_SUFFIX


def save_plan(path: Path, plan: Plan, kind: MissionType, firmware_type: int = 0) -> None:
    """Write a plan: every list to a .plan path, or the `kind` list to a WPL path."""
    text = write_plan(plan, firmware_type) if is_plan_path(path) else write_wpl(plan, kind)
    atomic_write_text(path, text)
