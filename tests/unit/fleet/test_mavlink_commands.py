"""Command handlers against a fake vehicle: results, reasons, personality rules, idempotency."""

from __future__ import annotations

import math

import pytest

from trisar_fleet.contract.frames import GeodeticOrigin
from trisar_fleet.contract.personality import FlightMode, Personality, mode_table, px4_custom_mode
from trisar_fleet.mavlink import commands as c
from trisar_fleet.mavlink.offboard import OffboardWatch
from trisar_fleet.mavlink.schedule import TelemetrySchedule
from trisar_fleet.vehicle.types import Accepted, CommandOutcome, Refused, VehicleState

NAN = float("nan")
ORIGIN = GeodeticOrigin(47.0, 8.0, 400.0)


class FakeVehicle:
    """Records calls; arming refused until `ready`."""

    def __init__(self) -> None:
        self.ready = True
        self.calls: list[tuple[str, object]] = []
        self._state = VehicleState(
            0.0,
            (0, 0, 0),
            (0, 0, 0),
            (0, 0, 0),
            (0, 0, 0),
            (0, 0, 0),
            100.0,
            FlightMode.MANUAL,
            False,
            True,
            True,
            (0.0, 0.0, 0.0),
        )

    def state(self) -> VehicleState:
        return self._state

    def _do(self, name: str, arg: object = None, **changes: object) -> CommandOutcome:
        self.calls.append((name, arg))
        self._state = self._state._replace(**changes)
        return Accepted()

    def arm(self, force: bool = False) -> CommandOutcome:
        if not (self.ready or force):
            return Refused("PreArm: not settled", temporary=True)
        return self._do("arm", force, armed=True)

    def disarm(self, force: bool = False) -> CommandOutcome:
        return self._do("disarm", force, armed=False)

    def set_mode(self, mode: FlightMode) -> CommandOutcome:
        return self._do("mode", mode, mode=mode)

    def takeoff(self, alt_m: float) -> CommandOutcome:
        return self._do("takeoff", alt_m, mode=FlightMode.TAKEOFF)

    def land(self) -> CommandOutcome:
        return self._do("land", None, mode=FlightMode.LAND)

    def rtl(self) -> CommandOutcome:
        return self._do("rtl", None, mode=FlightMode.RTL)


def _commander(personality: Personality, watch: OffboardWatch | None = None):
    v = FakeVehicle()
    ctx = c.CommandContext(
        personality,
        mode_table(personality),
        ORIGIN,
        TelemetrySchedule(),
        watch or OffboardWatch(),
        lambda m: m in (148, 242),
        lambda: 7.5,
        lambda: None,
    )
    return c.Commander(v, ctx), v


def _p(*values: float) -> tuple[float, ...]:
    return (*values, *([0.0] * (7 - len(values))))


def test_unknown_command_is_unsupported() -> None:
    cmd, v = _commander(Personality.ARDUCOPTER)
    assert cmd.command(31000, _p(), 0.0).result == c.UNSUPPORTED
    assert v.calls == []


def test_arm_twice_is_accepted_twice_and_force_is_read() -> None:
    cmd, v = _commander(Personality.ARDUCOPTER)
    assert cmd.command(400, _p(1), 0.0).result == c.ACCEPTED
    assert cmd.command(400, _p(1), 0.0).result == c.ACCEPTED
    assert cmd.command(400, _p(0, 21196), 0.0).result == c.ACCEPTED
    assert v.calls[-1] == ("disarm", True)


def test_refusal_keeps_reason_and_temporary_flag() -> None:
    cmd, v = _commander(Personality.ARDUCOPTER)
    v.ready = False
    r = cmd.command(400, _p(1), 0.0)
    assert r.result == c.TEMPORARILY_REJECTED and "PreArm" in r.reason
    assert cmd.command(400, _p(NAN), 0.0).result == c.DENIED


def test_arducopter_takeoff_needs_guided_and_reads_p7_above_home() -> None:
    cmd, v = _commander(Personality.ARDUCOPTER)
    assert cmd.command(22, _p(0, 0, 0, 0, 0, 0, 10.0), 0.0).result == c.DENIED
    assert cmd.command(176, _p(1, 4), 0.0).result == c.ACCEPTED
    assert cmd.command(22, _p(0, 0, 0, 0, 0, 0, 10.0), 0.0).result == c.ACCEPTED
    assert v.calls[-1] == ("takeoff", 10.0)


def test_px4_takeoff_nan_uses_mis_takeoff_alt_and_p7_is_amsl() -> None:
    cmd, v = _commander(Personality.PX4)
    assert cmd.command(22, _p(NAN, NAN, NAN, NAN, NAN, NAN, NAN), 0.0).result == c.ACCEPTED
    assert v.calls[-1] == ("takeoff", 7.5)
    assert cmd.command(22, _p(0, 0, 0, 0, 0, 0, 412.0), 0.0).result == c.ACCEPTED
    assert v.calls[-1] == ("takeoff", pytest.approx(12.0))
    assert cmd.command(22, _p(0, 0, 0, 0, 0, 0, 390.0), 0.0).result == c.DENIED


def test_px4_offboard_needs_the_stream() -> None:
    watch = OffboardWatch()
    cmd, v = _commander(Personality.PX4, watch)
    r = cmd.command(176, _p(1, 6, 0), 0.0)
    assert r.result == c.TEMPORARILY_REJECTED and "Offboard" in r.reason
    for k in range(16):
        watch.setpoint(k * 0.1)
    assert cmd.command(176, _p(1, 6, 0), 1.5).result == c.ACCEPTED
    assert v.state().mode is FlightMode.GUIDED


def test_mode_numbers_per_personality_and_bad_modes() -> None:
    cmd, v = _commander(Personality.PX4)
    assert cmd.set_mode(1, px4_custom_mode(4, 3), 0.0).result == c.ACCEPTED
    assert v.state().mode is FlightMode.HOLD
    assert cmd.set_mode(1, px4_custom_mode(4, 8), 0.0).result == c.DENIED  # FOLLOW_TARGET
    assert cmd.set_mode(0, px4_custom_mode(4, 3), 0.0).result == c.DENIED  # no custom flag
    cmd, v = _commander(Personality.ARDUCOPTER)
    assert cmd.set_mode(1, 6, 0.0).result == c.ACCEPTED and v.state().mode is FlightMode.RTL
    assert cmd.set_mode(1, 17, 0.0).result == c.ACCEPTED and v.state().mode is FlightMode.HOLD
    assert cmd.command(176, _p(1, math.inf), 0.0).result == c.DENIED


def test_interval_and_request_message() -> None:
    cmd, _ = _commander(Personality.ARDUCOPTER)
    assert cmd.command(511, _p(30, 100_000), 0.0).result == c.ACCEPTED
    assert cmd.command(511, _p(0, 100_000), 0.0).result == c.DENIED
    r = cmd.command(512, _p(148), 0.0)
    assert r.result == c.ACCEPTED and r.send_once == (148,)
    assert cmd.command(512, _p(77777), 0.0).result == c.DENIED
    assert cmd.command(520, _p(1), 0.0).send_once == (148,)


def test_capabilities_request_wants_param1_on_arducopter_only() -> None:
    ardu, _ = _commander(Personality.ARDUCOPTER)
    px4, _ = _commander(Personality.PX4)
    refused = ardu.command(520, _p(0), 0.0)
    assert refused.result == c.FAILED and refused.send_once == () and refused.reason
    assert px4.command(520, _p(0), 0.0).send_once == (148,)
