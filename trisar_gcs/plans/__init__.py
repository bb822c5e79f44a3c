"""Flight plans: mission, fence and rally items, read from and written to plan files.

QGroundControl `.plan` (JSON) and `QGC WPL 110` text (MAVProxy's `wp save`). Pure: no sockets,
no pymavlink; `trisar_gcs.links.mission_transfer` carries plans to and from a vehicle. Users' guide:
docs/missions.md.
"""

from trisar_gcs.plans.files import is_plan_path, load_plan, save_plan
from trisar_gcs.plans.items import HomePosition, MissionType, Plan, PlanItem
from trisar_gcs.plans.qgc_plan import read_plan, write_plan
from trisar_gcs.plans.wpl import read_wpl, write_wpl

__all__ = [
    "HomePosition",
    "MissionType",
    "Plan",
    "PlanItem",
    "is_plan_path",
    "load_plan",
    "read_plan",
    "read_wpl",
    "save_plan",
    "write_plan",
    "write_wpl",
]
