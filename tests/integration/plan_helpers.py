"""Shared by the goto and mission tests: the sample plans' origin, distances, bounded waits."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from pathlib import Path

from trisar_fleet.contract.frames import GeodeticOrigin, enu_to_geodetic, geodetic_to_enu

MISSION_FILES = Path(__file__).resolve().parents[2] / "mission_files"
#: The metropolis origin the sample plans (square.plan, square*.waypoints) are drawn about.
METROPOLIS_ORIGIN = GeodeticOrigin(47.397742, 8.545594, 488.0)
ORIGIN = METROPOLIS_ORIGIN


def latlon(east_m: float, north_m: float) -> tuple[float, float]:
    """Return (lat_deg, lon_deg) of a point east/north of the metropolis origin."""
    lat, lon, _ = enu_to_geodetic((east_m, north_m, 0.0), ORIGIN)
    return lat, lon


def horizontal_m(lat_a: float, lon_a: float, lat_b: float, lon_b: float) -> float:
    """Return the horizontal distance between two points, in metres."""
    east, north, _ = geodetic_to_enu(lat_b, lon_b, 0.0, GeodeticOrigin(lat_a, lon_a, 0.0))
    return math.hypot(east, north)


def until(what: str, check: Callable[[], bool], timeout_s: float, step_s: float = 0.05) -> None:
    """Poll check() until it holds; raise TimeoutError naming what after timeout_s."""
    deadline = time.monotonic() + timeout_s
    while not check():
        if time.monotonic() > deadline:
            raise TimeoutError(f"{what} not within {timeout_s} s")
        time.sleep(step_s)
