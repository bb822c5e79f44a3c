"""Pure cores of position control and missions: approach, plan checks, fences, the AUTO cursor."""

from __future__ import annotations

import math

import pytest

from trisar_fleet.vehicle.auto import MissionCursor, MissionState, SpeedOverride
from trisar_fleet.vehicle.fence import CombinedFence, FenceZone, point_in_polygon, zones_of
from trisar_fleet.vehicle.mission import (
    Cmd,
    MissionItem,
    MissionResult,
    MissionStore,
    MissionType,
    check_plan,
)
from trisar_fleet.vehicle.position import (
    ApproachLimits,
    PositionController,
    cross_track_m,
    horizontal_approach,
    vertical_approach,
)
from trisar_fleet.vehicle.types import Geofence

NAN = float("nan")
LIMITS = ApproachLimits(10.0, 2.5, 1.5, 2.5, 1.0, 1.5)


def item(seq, cmd, xy=(1.0, 2.0), p=(0.0, 0.0, 0.0, NAN), kind=MissionType.MISSION, *, z=10.0):
    return MissionItem(seq, cmd, 6, p, 0, 0, z, True, xy, z, True, kind)


# ---- position control ---------------------------------------------------------------------


def test_approach_is_capped_and_brakes_on_the_sqrt_curve() -> None:
    far = horizontal_approach((0, 0, 0), (0, 500, 0), LIMITS, None)
    assert far == pytest.approx((0.0, 10.0))
    near = math.hypot(*horizontal_approach((0, 0, 0), (0, 5, 0), LIMITS, None))
    assert near == pytest.approx(math.sqrt(2 * 2.5 * (5 - 0.5 * 2.5)))
    assert vertical_approach(0.0, 100.0, LIMITS) == pytest.approx(2.5)
    assert vertical_approach(100.0, 0.0, LIMITS) == pytest.approx(-1.5)


def test_track_keeping_pulls_back_onto_the_leg() -> None:
    vx, vy = horizontal_approach((3.0, 50.0, 0.0), (0.0, 100.0, 0.0), LIMITS, (0.0, 0.0, 0.0))
    assert vx == pytest.approx(-3.0) and vy == pytest.approx(10.0)
    assert cross_track_m((3.0, 50.0, 0.0), (0.0, 0.0, 0.0), (0.0, 100.0, 0.0)) == 3.0


def test_command_is_slewed_at_the_approach_acceleration() -> None:
    ctrl = PositionController()
    ctrl.reset((0.0, 0.0, 0.0))
    cmd = ctrl.velocity(0.02, (0, 0, 10), (0, 500, 10), LIMITS)
    assert cmd[1] == pytest.approx(2.5 * 0.02)
    assert ctrl.accel_ff_enu_m_s2[1] == pytest.approx(2.5)


# ---- plans ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("bad", "result"),
    [
        (item(1, 183), MissionResult.UNSUPPORTED),
        (item(1, Cmd.NAV_WAYPOINT, xy=None), MissionResult.INVALID_PARAM5_X),
        (item(1, Cmd.NAV_WAYPOINT, z=NAN), MissionResult.INVALID_PARAM7),
        (item(1, Cmd.NAV_WAYPOINT, p=(-1.0, 0, 0, 0)), MissionResult.INVALID_PARAM1),
        (item(1, Cmd.NAV_WAYPOINT, p=(0, math.inf, 0, 0)), MissionResult.INVALID_PARAM2),
        (item(1, Cmd.DO_JUMP, None, (1, 1, 0, 0)), MissionResult.INVALID_PARAM1),
        (item(1, Cmd.DO_JUMP, None, (0, -3, 0, 0)), MissionResult.INVALID_PARAM2),
        (item(1, Cmd.DO_CHANGE_SPEED, None, (1, 99, 0, 0)), MissionResult.INVALID_PARAM2),
        (item(1, Cmd.NAV_LOITER_TIME, p=(NAN, 0, 0, 0)), MissionResult.INVALID_PARAM1),
        (item(2, Cmd.NAV_WAYPOINT), MissionResult.INVALID_SEQUENCE),
        (item(1, Cmd.NAV_RALLY_POINT), MissionResult.UNSUPPORTED),
    ],
)
def test_a_refused_plan_changes_nothing(bad: MissionItem, result: MissionResult) -> None:
    store = MissionStore()
    good = [item(0, Cmd.NAV_TAKEOFF), item(1, Cmd.NAV_WAYPOINT)]
    assert store.replace(MissionType.MISSION, good) is None
    version = store.version
    refusal = store.replace(MissionType.MISSION, [good[0], bad])
    assert refusal is not None and refusal.result is result
    assert store.items(MissionType.MISSION) == tuple(good) and store.version == version


def test_home_slot_is_stored_unchecked_and_capacity_is_no_space() -> None:
    assert check_plan(MissionType.MISSION, [item(0, 183, xy=None)], first_checked=1) is None
    many = [item(k, Cmd.NAV_RALLY_POINT, kind=MissionType.RALLY) for k in range(51)]
    refusal = check_plan(MissionType.RALLY, many)
    assert refusal is not None and refusal.result is MissionResult.NO_SPACE


# ---- fences --------------------------------------------------------------------------------


def _fence(seq, cmd, xy, p1):
    return item(seq, cmd, xy, (p1, 0, 0, 0), MissionType.FENCE, z=0.0)


def test_polygons_circles_inclusion_and_exclusion() -> None:
    square = [(-10.0, -10.0), (10.0, -10.0), (10.0, 10.0), (-10.0, 10.0)]
    assert point_in_polygon(0.0, 0.0, tuple(square)) and not point_in_polygon(11, 0, tuple(square))
    inc = Cmd.NAV_FENCE_POLYGON_VERTEX_INCLUSION
    items = [_fence(k, inc, xy, 4) for k, xy in enumerate(square)]
    items.append(_fence(4, Cmd.NAV_FENCE_CIRCLE_EXCLUSION, (5.0, 5.0), 2.0))
    assert check_plan(MissionType.FENCE, items) is None
    zones = zones_of(tuple(items))
    assert [z.inclusion for z in zones] == [True, False]
    fence = CombinedFence(Geofence((-100, -100, -10), (100, 100, 50)), zones)
    assert fence.contains((0.0, 0.0, 5.0))
    assert not fence.contains((5.5, 5.0, 5.0))  # inside the exclusion circle
    assert not fence.contains((12.0, 0.0, 5.0))  # outside the inclusion polygon
    assert not fence.contains((0.0, 0.0, 60.0))  # above the box's ceiling
    short = items[:3]  # a 4-vertex polygon of 3 items
    refusal = check_plan(MissionType.FENCE, short)
    assert refusal is not None and refusal.result is MissionResult.INVALID_PARAM1
    assert FenceZone(True, centre=(0, 0), radius_m=5).inside(3.0, 4.0)


# ---- the AUTO cursor -----------------------------------------------------------------------


def test_cursor_applies_do_items_jumps_and_reports_reached() -> None:
    items = (
        item(0, Cmd.NAV_WAYPOINT),
        item(1, Cmd.DO_CHANGE_SPEED, None, (1, 4.0, -1, 0)),
        item(2, Cmd.NAV_WAYPOINT),
        item(3, Cmd.DO_JUMP, None, (0, 2, 0, 0)),
    )
    cur = MissionCursor()
    cur.load(items)
    assert cur.state is MissionState.NOT_STARTED
    flown = []
    for _ in range(10):
        nav = cur.resolve()
        if nav is None:
            break
        flown.append(nav.seq)
        cur.complete()
    assert flown == [0, 2, 0, 2, 0, 2]  # once, then the jump repeated twice
    assert cur.state is MissionState.COMPLETE and cur.speed.xy_m_s == 4.0
    assert cur.drain_reached() == [0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3]
    assert not cur.set_current(9) and cur.set_current(2) and cur.state is MissionState.PAUSED


def test_speed_override_kinds_and_defaults() -> None:
    s = SpeedOverride()
    s.apply(2, 1.0)
    s.apply(3, 0.8)
    s.apply(1, 7.0)
    s.apply(1, -1.0)  # no change
    assert (s.xy_m_s, s.up_m_s, s.dn_m_s) == (7.0, 1.0, 0.8)
    s.apply(1, -2.0)  # back to the parameter
    assert s.xy_m_s is None
