"""Position control, AUTO, fences and rally points on the real JSBSim vehicle (no sockets)."""

from __future__ import annotations

import math

import pytest

from tests.integration.vehicle.conftest import fly, take_off
from trisar_fleet.contract.personality import FlightMode
from trisar_fleet.vehicle.auto import MissionState
from trisar_fleet.vehicle.mission import Cmd, MissionItem, MissionResult, MissionType
from trisar_fleet.vehicle.types import Accepted, PositionTarget, Refused, VehicleState
from trisar_fleet.vehicle.vehicle import Vehicle

pytestmark = [pytest.mark.integration, pytest.mark.timeout(120)]
NAN = float("nan")


def item(  # noqa: PLR0917  (an item reads best as its wire order)
    seq: int,
    cmd: int,
    xy: tuple[float, float] | None = None,
    alt: float = 10.0,
    p: tuple[float, float, float, float] = (0.0, 0.0, 0.0, NAN),
    kind: MissionType = MissionType.MISSION,
) -> MissionItem:
    """An item with its position already in local ENU (the endpoint decodes the wire's)."""
    return MissionItem(seq, cmd, 6, p, 0, 0, alt, True, xy, alt, True, kind)


def _xy_dist(state: VehicleState, xy: tuple[float, float]) -> float:
    return math.hypot(state.pos_enu_m[0] - xy[0], state.pos_enu_m[1] - xy[1])


def test_goto_arrives_without_overshoot_and_holds(vehicle: Vehicle) -> None:
    take_off(vehicle)
    assert vehicle.goto((0.0, 50.0, 15.0)) == Accepted()
    states: list[VehicleState] = []
    fly(vehicle, 25.0, each=states.append)
    assert max(s.pos_enu_m[1] for s in states) < 50.5  # the braking curve: no overshoot
    speeds = [math.hypot(*s.vel_enu_m_s[:2]) for s in states]
    assert max(speeds) <= vehicle.params.get("WP_SPEED") + 0.5
    assert math.dist(states[-1].pos_enu_m, (0.0, 50.0, 15.0)) < 0.3
    # A position target is held past GUID_TIMEOUT (only velocity targets time out).
    assert fly(vehicle, 5.0).pos_enu_m == pytest.approx((0.0, 50.0, 15.0), abs=0.3)


def test_position_velocity_and_acceleration_targets(vehicle: Vehicle) -> None:
    take_off(vehicle)
    target = PositionTarget(pos_enu_m=(20.0, 0.0, 10.0), yaw_enu_rad=0.0)
    assert vehicle.set_target(target) == Accepted()
    state = fly(vehicle, 15.0)
    assert math.dist(state.pos_enu_m, (20.0, 0.0, 10.0)) < 0.3
    assert state.attitude_rpy_rad[2] == pytest.approx(math.pi / 2, abs=0.05)  # ENU 0 = east
    accel = PositionTarget(accel_enu_m_s2=(0.0, 1.0, 0.0))
    for _ in range(20):  # 2 s of 1 m/s2 north
        assert vehicle.set_target(accel) == Accepted()
        fly(vehicle, 0.1)
    assert vehicle.state().vel_enu_m_s[1] == pytest.approx(2.0, abs=0.5)
    bad = PositionTarget(pos_enu_m=(NAN, 0.0, 10.0))
    assert isinstance(vehicle.set_target(bad), Refused)


def test_px4_reposition_holds_in_hold_mode(vehicle: Vehicle) -> None:
    take_off(vehicle)
    assert vehicle.hold_at((-30.0, 0.0, 12.0)) == Accepted()
    state = fly(vehicle, 20.0)
    assert state.mode is FlightMode.HOLD
    assert math.dist(state.pos_enu_m, (-30.0, 0.0, 12.0)) < 0.5


def _square_mission(vehicle: Vehicle, first_seq: int = 0) -> list[MissionItem]:
    home = [item(0, Cmd.NAV_WAYPOINT, None, 0.0)] if first_seq else []
    body = [
        (Cmd.NAV_TAKEOFF, None, 10.0, (0.0, 0.0, 0.0, NAN)),
        (Cmd.NAV_WAYPOINT, (40.0, 0.0), 10.0, (0.0, 0.0, 0.0, NAN)),
        (Cmd.DO_CHANGE_SPEED, None, 0.0, (1.0, 5.0, -1.0, 0.0)),
        (Cmd.NAV_WAYPOINT, (40.0, 40.0), 10.0, (3.0, 0.0, 0.0, NAN)),  # hold 3 s
        (Cmd.DO_JUMP, None, 0.0, (first_seq + 1, 1.0, 0.0, 0.0)),  # once back to waypoint 1
        (Cmd.NAV_LOITER_TIME, (0.0, 40.0), 12.0, (2.0, 0.0, 0.0, NAN)),
    ]
    items = home + [
        item(len(home) + k, cmd, xy, alt, p) for k, (cmd, xy, alt, p) in enumerate(body)
    ]
    assert vehicle.store_mission(MissionType.MISSION, items) is None
    return items


@pytest.mark.parametrize("px4", [False, True])
def test_auto_flies_waypoints_jump_speed_and_ends_per_personality(vehicle, px4: bool) -> None:
    first = 0 if px4 else 1
    vehicle.configure_missions(first, end_in_hold=px4)
    items = _square_mission(vehicle, first)
    vehicle.advance_to(vehicle.params.get("ARM_SETTLE_S"))
    assert vehicle.set_mode(FlightMode.GUIDED) == Accepted()
    assert vehicle.arm() == Accepted()
    assert vehicle.start_mission() == Accepted()
    reached: list[tuple[int, VehicleState]] = []
    speeds: list[float] = []

    def watch(state: VehicleState) -> None:
        reached.extend((seq, state) for seq in vehicle.mission_reached())
        if state.pos_enu_m[1] > 5.0 and state.pos_enu_m[0] > 39.0:  # the leg north at 5 m/s
            speeds.append(math.hypot(*state.vel_enu_m_s[:2]))

    fly(vehicle, 90.0, each=watch)
    seqs = [s for s, _ in reached]
    wp1, jump, loiter = first + 1, first + 4, first + 5
    assert seqs == [first, wp1, wp1 + 1, wp1 + 2, jump, wp1, wp1 + 1, wp1 + 2, jump, loiter]
    for seq, state in reached:
        if items[seq].command == Cmd.NAV_WAYPOINT:
            assert _xy_dist(state, items[seq].xy_enu_m) <= vehicle.params.get("WP_RADIUS")
    assert max(speeds) < 5.6  # DO_CHANGE_SPEED took effect
    state = vehicle.state()
    assert state.mode is (FlightMode.HOLD if px4 else FlightMode.AUTO)
    assert vehicle.nav_status().mission_state == MissionState.COMPLETE
    assert math.dist(state.pos_enu_m, (0.0, 40.0, 12.0)) < 1.0  # holds at the last item
    denied = vehicle.mission_change_denied(MissionType.MISSION)
    assert denied is None or not px4  # PX4 left AUTO; ArduCopter still flies it in AUTO


def test_auto_land_and_rtl_items_land_and_disarm(vehicle: Vehicle) -> None:
    items = [
        item(0, Cmd.NAV_WAYPOINT, (0.0, 20.0), 8.0),
        item(1, Cmd.NAV_LAND, (10.0, 20.0), 0.0),
        item(2, Cmd.NAV_TAKEOFF, None, 6.0),
        item(3, Cmd.NAV_RETURN_TO_LAUNCH, None, 0.0),
    ]
    assert vehicle.store_mission(MissionType.MISSION, items) is None
    vehicle.advance_to(vehicle.params.get("ARM_SETTLE_S"))
    assert vehicle.arm() == Accepted()
    assert vehicle.set_mode(FlightMode.AUTO) == Accepted()  # from the ground: takes off itself
    landed_at: list[tuple[float, float]] = []

    def watch(state: VehicleState) -> None:
        if 1 in vehicle.mission_reached():
            landed_at.append(state.pos_enu_m[:2])

    state = fly(vehicle, 40.0, each=watch)
    assert landed_at and math.hypot(landed_at[0][0] - 10.0, landed_at[0][1] - 20.0) < 1.0
    # NAV_LAND disarms only at the mission's end: the take-off item lifts it again.
    state = fly(vehicle, 60.0)
    assert state.landed and not state.armed
    assert _xy_dist(state, (0.0, 0.0)) < 1.0


def test_refused_plan_leaves_the_mission_and_an_upload_in_flight_is_denied(vehicle) -> None:
    items = _square_mission(vehicle)
    bad = [*items[:2], item(2, Cmd.DO_JUMP, None, 0.0, (42.0, 1.0, 0.0, 0.0))]
    refusal = vehicle.store_mission(MissionType.MISSION, bad)
    assert refusal is not None and refusal.result is MissionResult.INVALID_PARAM1
    assert vehicle.mission_items(MissionType.MISSION) == tuple(items)
    take_off(vehicle)
    assert vehicle.set_mode(FlightMode.AUTO) == Accepted()
    fly(vehicle, 2.0)
    refusal = vehicle.store_mission(MissionType.MISSION, items[:2])
    assert refusal is not None and refusal.result is MissionResult.DENIED
    assert vehicle.clear_mission(MissionType.MISSION) is not None
    assert vehicle.mission_items(MissionType.MISSION) == tuple(items)
    vehicle.reset((0.0, 0.0, 0.0))  # a sim reset forgets every stored item
    assert vehicle.mission_items(MissionType.MISSION) == ()


def test_uploaded_fences_drive_the_fence_action(vehicle: Vehicle) -> None:
    kind = MissionType.FENCE
    fence = [
        item(0, Cmd.NAV_FENCE_CIRCLE_INCLUSION, (0.0, 0.0), 0.0, (60.0, 0, 0, 0), kind),
        item(1, Cmd.NAV_FENCE_CIRCLE_EXCLUSION, (0.0, 30.0), 0.0, (5.0, 0, 0, 0), kind),
    ]
    assert vehicle.store_mission(MissionType.FENCE, fence) is None
    take_off(vehicle)
    assert vehicle.goto((0.0, 40.0, 10.0)) == Accepted()  # straight through the exclusion
    breach: list[VehicleState] = []
    fly(vehicle, 20.0, each=lambda s: breach.append(s) if s.mode is FlightMode.RTL else None)
    assert breach, "the exclusion circle was flown through"
    assert 24.0 < breach[0].pos_enu_m[1] < 27.0


def test_rtl_goes_to_the_nearest_rally_point(vehicle: Vehicle) -> None:
    rally = [
        item(0, Cmd.NAV_RALLY_POINT, (60.0, 60.0), 15.0, kind=MissionType.RALLY),
        item(1, Cmd.NAV_RALLY_POINT, (-80.0, 0.0), 15.0, kind=MissionType.RALLY),
    ]
    assert vehicle.store_mission(MissionType.RALLY, rally) is None
    take_off(vehicle)
    assert vehicle.goto((45.0, 45.0, 10.0)) == Accepted()
    fly(vehicle, 15.0)
    assert vehicle.rtl() == Accepted()
    state = fly(vehicle, 60.0)
    assert state.landed and _xy_dist(state, (60.0, 60.0)) < 1.0
