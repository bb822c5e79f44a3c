"""Failsafe triggers: ground-station loss, low and critical battery, geofence breach.

Pure: fed sim time, the vehicle's situation and the parameter table, it returns the failsafes
that fire now, each once per occurrence (latched until its cause clears). What an action does is
the autopilot's job; this module only decides when. The guided setpoint timeout belongs to
GUIDED mode itself and lives in the autopilot.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

from trisar_fleet.vehicle.params import FailsafeAction, ParamTable
from trisar_fleet.vehicle.types import Severity, Vec3


class Fence(Protocol):
    """What the geofence failsafe asks: the mission box, or it with the uploaded zones."""

    def contains(self, pos_enu_m: Vec3) -> bool:
        """Return True where the vehicle may fly."""
        ...


@dataclass(frozen=True, slots=True)
class FailsafeTrigger:
    """One failsafe firing: which, what the parameters say to do, and the text for STATUSTEXT."""

    name: str
    action: FailsafeAction
    severity: Severity
    text: str


class FailsafeMonitor:
    """Latches of every failsafe and the time the ground station was last heard."""

    def __init__(self) -> None:
        self.last_gcs_s: float | None = None
        self._latched: set[str] = set()

    def reset(self) -> None:
        """Forget everything, as after a reboot: no GCS heard yet, nothing latched."""
        self.last_gcs_s = None
        self._latched.clear()

    def gcs_heartbeat(self, sim_time_s: float) -> str | None:
        """Record a GCS heartbeat; return a notice when it ends a GCS-loss failsafe."""
        self.last_gcs_s = sim_time_s
        if "gcs" in self._latched:
            self._latched.discard("gcs")
            return "Failsafe: GCS link regained"
        return None

    def check(
        self,
        sim_time_s: float,
        *,
        pos_enu_m: Vec3,
        battery_pct: float,
        airborne: bool,
        fence: Fence | None,
        params: ParamTable,
    ) -> list[FailsafeTrigger]:
        """Return the failsafes that fire at this instant (call only while armed)."""
        v = params.values
        fired: list[FailsafeTrigger] = []
        gcs_lost = (
            v["FS_GCS_ENABLE"] != 0
            and self.last_gcs_s is not None
            and sim_time_s - self.last_gcs_s > v["FS_GCS_TIMEOUT"]
        )
        breached = (
            v["FENCE_ENABLE"] != 0
            and fence is not None
            and airborne
            and not fence.contains(pos_enu_m)
        )
        low = battery_pct <= v["BATT_LOW_PCT"] or battery_pct <= v["BATT_CRT_PCT"]
        if not (gcs_lost or breached or low or self._latched):
            return fired  # the usual period: nothing fires, no latch to clear
        if self._edge("gcs", gcs_lost):
            fired.append(
                FailsafeTrigger(
                    "gcs",
                    params.action("FS_GCS_ENABLE"),
                    Severity.CRITICAL,
                    f"Failsafe: GCS lost for {sim_time_s - self.last_gcs_s:.1f} s",  # type: ignore[operator]
                )
            )
        if self._edge("batt_crt", battery_pct <= v["BATT_CRT_PCT"]):
            fired.append(
                FailsafeTrigger(
                    "batt_crt",
                    params.action("BATT_FS_CRT_ACT"),
                    Severity.CRITICAL,
                    f"Failsafe: battery critical {battery_pct:.1f}%",
                )
            )
        elif self._edge("batt_low", battery_pct <= v["BATT_LOW_PCT"]):
            fired.append(
                FailsafeTrigger(
                    "batt_low",
                    params.action("BATT_FS_LOW_ACT"),
                    Severity.WARNING,
                    f"Failsafe: battery low {battery_pct:.1f}%",
                )
            )
        if self._edge("fence", breached):
            x, y, z = pos_enu_m
            fired.append(
                FailsafeTrigger(
                    "fence",
                    params.action("FENCE_ACTION"),
                    Severity.CRITICAL,
                    f"Failsafe: geofence breach at ({x:.1f}, {y:.1f}, {z:.1f}) m",
                )
            )
        return fired

    def _edge(self, name: str, condition: bool) -> bool:
        """Return True when condition just became true; unlatch when it is false."""
        if not condition:
            if name not in {"batt_low", "batt_crt"}:  # a battery does not recover
                self._latched.discard(name)
            return False
        if name in self._latched:
            return False
        self._latched.add(name)
        return True
