"""The lockstep clock against a scripted fleet view: tick contents, re-ticks, stalls, losses."""

from __future__ import annotations

from collections.abc import Iterable

import pytest

from trisar_fleet.contract.simcontrol import ClockTick
from trisar_fleet.contract.telemetry import VehicleTelemetry
from trisar_gcs.errors import ClockStalled
from trisar_gcs.links.clock import LockstepClock


def _state(vid: int, tick: int) -> VehicleTelemetry:
    z = (0.0, 0.0, 0.0)
    return VehicleTelemetry(vid, 0.1, z, z, z, z, 100.0, "guided", True, False, tick)


class FakeView:
    """Answers wait_tick from a script: per call, the ids whose state arrives and those lost."""

    def __init__(self, script: list[tuple[set[int], set[int]]]) -> None:
        self.script = script
        self.calls = 0

    def wait_tick(
        self, tick: int, ids: Iterable[int], timeout_s: float
    ) -> tuple[dict[int, VehicleTelemetry], frozenset[int]]:
        answered, lost = self.script[min(self.calls, len(self.script) - 1)]
        self.calls += 1
        return {v: _state(v, tick) for v in ids if v in answered}, frozenset(lost)


class FakeControl:
    def __init__(self) -> None:
        self.ticks: list[ClockTick] = []

    def tick(self, tick: ClockTick) -> None:
        self.ticks.append(tick)


def test_tick_names_the_setpoints_and_time_advances() -> None:
    control = FakeControl()
    clock = LockstepClock(FakeView([({1, 2}, set())]), control, 0.1)  # type: ignore[arg-type]
    out = clock.step({1: 7, 2: 9}, [1, 2])
    second = clock.step({}, [1, 2])
    assert [t.tick for t in control.ticks] == [0, 1]
    assert control.ticks[0] == ClockTick(0, 0.1, {1: 7, 2: 9})
    assert control.ticks[1].t_next_s == pytest.approx(0.2) and second.sim_time_s == 0.2
    assert set(out.states) == {1, 2} and out.lost_ids == frozenset()


def test_silent_vehicle_gets_a_retick_naming_only_its_setpoint() -> None:
    control = FakeControl()
    view = FakeView([({1}, set()), ({1, 2}, set())])
    clock = LockstepClock(view, control, 0.1, stall_timeout_s=5.0)  # type: ignore[arg-type]
    out = clock.step({1: 3, 2: 4}, [1, 2])
    assert [t.setpoint_seqs for t in control.ticks] == [{1: 3, 2: 4}, {2: 4}]
    assert {t.tick for t in control.ticks} == {0}
    assert set(out.states) == {1, 2}


def test_stall_names_the_missing_and_spends_the_tick() -> None:
    control = FakeControl()
    clock = LockstepClock(
        FakeView([({1}, {3})]),
        control,
        0.1,  # type: ignore[arg-type]
        stall_timeout_s=0.05,
    )
    with pytest.raises(ClockStalled) as err:
        clock.step({}, [1, 2, 3])
    assert err.value.tick == 0 and err.value.missing_ids == [2]  # 3 is lost, not missing
    assert clock.tick == 1 and clock.sim_time_s == pytest.approx(0.1)


def test_restart_resets_time_not_the_tick_number() -> None:
    control = FakeControl()
    clock = LockstepClock(FakeView([({1}, set())]), control, 0.1)  # type: ignore[arg-type]
    clock.step({}, [1])
    clock.restart()
    clock.step({}, [1])
    assert [(t.tick, t.t_next_s) for t in control.ticks] == [(0, 0.1), (1, 0.1)]


def test_meanwhile_runs_once_between_the_tick_and_the_wait() -> None:
    control = FakeControl()
    view = FakeView([({1}, set())])
    order: list[str] = []
    clock = LockstepClock(view, control, 0.1)  # type: ignore[arg-type]
    clock.step({1: 2}, [1], lambda: order.append(f"ticks {len(control.ticks)} waits {view.calls}"))
    assert order == ["ticks 1 waits 0"]
