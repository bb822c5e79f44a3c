"""Reboot answers per personality (ArduPilot's order of checks) and the power-cycle clock."""

from __future__ import annotations

import pytest

from trisar_fleet.contract.personality import FlightMode, Personality
from trisar_fleet.mavlink.commands import ACCEPTED, DENIED, FAILED, UNSUPPORTED
from trisar_fleet.mavlink.reboot import REBOOT_FORCE_MAGIC, Phase, RebootCycle, reboot_reply
from trisar_fleet.vehicle.types import VehicleState

AC, PX4 = Personality.ARDUCOPTER, Personality.PX4


def _p(p1: float, p6: float = 0.0) -> tuple[float, ...]:
    return (p1, 0.0, 0.0, 0.0, 0.0, p6, 0.0)


@pytest.mark.parametrize(
    ("personality", "params", "armed", "result"),
    [
        (AC, _p(1), False, ACCEPTED),
        (AC, _p(3), False, ACCEPTED),  # into the bootloader: SITL boots through it
        (AC, _p(2), False, UNSUPPORTED),  # shutdown
        (AC, _p(0), False, UNSUPPORTED),
        (AC, _p(float("nan")), False, UNSUPPORTED),
        (AC, _p(1), True, FAILED),
        (AC, _p(2), True, FAILED),  # the armed check comes first, as in ArduPilot
        (AC, _p(1, REBOOT_FORCE_MAGIC), True, ACCEPTED),
        (AC, _p(1, REBOOT_FORCE_MAGIC + 1), True, FAILED),
        (PX4, _p(1), False, ACCEPTED),
        (PX4, _p(0), True, ACCEPTED),  # PX4: 0 does nothing
        (PX4, _p(1), True, DENIED),
        (PX4, _p(1, REBOOT_FORCE_MAGIC), True, DENIED),  # PX4 has no force
        (PX4, _p(2), False, UNSUPPORTED),
    ],
)
def test_reboot_reply(personality: Personality, params, armed: bool, result: int) -> None:
    reply = reboot_reply(personality, params, armed)
    assert reply.result == result
    assert bool(reply.reason) == (result != ACCEPTED)


def test_cycle_is_silent_for_its_sim_time_then_boots() -> None:
    cycle = RebootCycle(silent_s=3.0)
    assert cycle.step(10.0, 100.0) is Phase.RUNNING and not cycle.silent
    cycle.request()
    assert cycle.step(10.0, 100.0) is Phase.POWER_OFF and cycle.silent
    assert cycle.step(12.9, 100.1) is Phase.SILENT
    assert cycle.step(13.0, 100.2) is Phase.BOOTED and not cycle.silent
    assert cycle.step(13.1, 100.3) is Phase.RUNNING and cycle.reboots == 1


def test_cycle_ends_by_wall_time_when_sim_time_stands_still() -> None:
    cycle = RebootCycle(silent_s=3.0)
    cycle.request()
    cycle.step(5.0, 0.0)
    assert cycle.step(5.0, 2.9) is Phase.SILENT
    assert cycle.step(5.0, 3.0) is Phase.BOOTED


def test_a_slow_clock_that_still_runs_ends_the_silence_by_sim_time_only() -> None:
    cycle = RebootCycle(silent_s=3.0)
    cycle.request()
    cycle.step(5.0, 0.0)
    for k in range(1, 30):  # 0.1 s of sim per wall second: ten times slower than real time
        assert cycle.step(5.0 + 0.1 * k, float(k)) is Phase.SILENT
    assert cycle.step(8.0, 30.0) is Phase.BOOTED


def test_boot_clock_counts_from_the_power_cycle_and_a_reset_forgets_it() -> None:
    state = VehicleState(
        sim_time_s=14.5,
        pos_enu_m=(0.0, 0.0, 0.0),
        vel_enu_m_s=(0.0, 0.0, 0.0),
        accel_enu_m_s2=(0.0, 0.0, 0.0),
        attitude_rpy_rad=(0.0, 0.0, 0.0),
        body_rates_rad_s=(0.0, 0.0, 0.0),
        battery_pct=100.0,
        mode=FlightMode.MANUAL,
        armed=False,
        landed=True,
        ready_to_arm=False,
        home_enu_m=(0.0, 0.0, 0.0),
    )
    cycle = RebootCycle()
    assert cycle.since_boot(state) is state
    cycle.request()
    cycle.step(10.0, 0.0)
    assert cycle.since_boot(state).sim_time_s == pytest.approx(4.5)
    cycle.reset()
    assert cycle.since_boot(state).sim_time_s == 14.5 and not cycle.silent
