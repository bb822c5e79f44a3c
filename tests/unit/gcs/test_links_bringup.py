"""The take-off phase's command sequence per flight stack, against a recording fake link."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from trisar_fleet.contract.personality import Personality
from trisar_fleet.contract.telemetry import VehicleTelemetry
from trisar_gcs.errors import CommandRejected
from trisar_gcs.links.mavlink_link import CommandSpec
from trisar_gcs.stack.bringup import Phase, VehicleBringup

START = np.array([4.0, 0.0, 10.0])


class FakeLink:
    """Records commands and params with the plan's time; refuses the first `refuse` as "not now".

    `now_s` is set by `_fly` before each step, so every log entry carries the step it came in.
    """

    def __init__(self, personality: Personality, refuse: int = 0) -> None:
        self.personality = personality
        self.system_id = 1
        self.prearm_ok = True
        self.log: list[tuple[str, Any]] = []
        self.refuse = refuse
        self.now_s = 0.0
        self.times_s: list[float] = []

    def command(self, spec: CommandSpec, timeout_s: float, *, retry_temporary: bool) -> None:
        assert retry_temporary is False  # lockstep: retry after ticking, not in place
        if self.refuse:
            self.refuse -= 1
            raise CommandRejected(spec.name, "TEMPORARILY_REJECTED", "PreArm: settling")
        self.log.append((spec.name, spec.params))
        self.times_s.append(self.now_s)

    def set_param(self, name: str, value: float) -> None:
        self.log.append(("PARAM", (name, value)))
        self.times_s.append(self.now_s)


def _state(z: float, speed: float = 0.0) -> VehicleTelemetry:
    return VehicleTelemetry(
        1,
        0.0,
        (4.0, 0.0, z),
        (0.0, 0.0, speed),
        (0.0, 0.0, 0.0),
        (0.0, 0.0, 0.0),
        100.0,
        "guided",
        True,
        z < 0.1,
    )


def _fly(plan: VehicleBringup, heights: list[float], t0_s: float = 0.0) -> list[Any]:
    """Step the plan at 10 Hz over the given heights; return what it streamed per step."""
    streamed = []
    for k, z in enumerate(heights):
        plan.link.now_s = t0_s + 0.1 * k  # type: ignore[attr-defined]
        streamed.append(plan.act(_state(z), plan.link.now_s))  # type: ignore[attr-defined]
    return streamed


def test_arducopter_guided_arm_takeoff_then_steer() -> None:
    link = FakeLink(Personality.ARDUCOPTER)
    plan = VehicleBringup(link, START)  # type: ignore[arg-type]
    streamed = _fly(plan, [0.0] * 4 + [5.0, 9.6, 10.0, 10.0])
    names = [name for name, _ in link.log]
    assert names == ["SET_MODE GUIDED", "ARM", "TAKEOFF"]
    assert link.log[0][1][1] == 4.0 and link.log[2][1][6] == pytest.approx(10.0)
    assert streamed[:5] == [None] * 5  # nothing streamed while ArduCopter takes off
    assert plan.phase is Phase.AT_START and streamed[-1] == (0.0, 0.0, 0.0)


def test_px4_param_takeoff_then_stream_before_offboard() -> None:
    link = FakeLink(Personality.PX4)
    plan = VehicleBringup(link, START)  # type: ignore[arg-type]
    streamed = _fly(plan, [0.0] * 3 + [10.0] * 20)
    names = [name for name, _ in link.log]
    assert names == ["ARM", "PARAM", "TAKEOFF", "SET_MODE GUIDED"]
    assert link.log[1][1] == ("MIS_TAKEOFF_ALT", pytest.approx(10.0))
    assert math.isnan(link.log[2][1][6])
    assert link.log[3][1][1:3] == (6.0, 0.0)  # OFFBOARD
    # PX4 refuses OFFBOARD without more than a second of setpoints first: count the ones
    # streamed (at 10 Hz, one per step) before the step that sent the mode switch.
    first_stream = next(k for k, v in enumerate(streamed) if v is not None)
    offboard_step = round(link.times_s[3] / 0.1)
    assert streamed[first_stream:offboard_step] == [(0.0, 0.0, 0.0)] * (
        offboard_step - first_stream
    )
    assert (offboard_step - first_stream) * 0.1 > 1.0 + 1e-9, "under a second of setpoints"
    assert plan.phase is Phase.AT_START


def test_temporary_refusal_is_retried_after_half_a_second() -> None:
    link = FakeLink(Personality.ARDUCOPTER, refuse=1)
    plan = VehicleBringup(link, START)  # type: ignore[arg-type]
    _fly(plan, [0.0] * 6)  # ready at 0.0, refused at 0.1, quiet until 0.6
    assert link.log == [] and plan.phase is Phase.SET_GUIDED
    _fly(plan, [0.0], t0_s=0.6)
    assert [name for name, _ in link.log] == ["SET_MODE GUIDED"]


def test_final_refusal_propagates() -> None:
    class Denying(FakeLink):
        def command(self, spec: CommandSpec, timeout_s: float, *, retry_temporary: bool) -> None:
            raise CommandRejected(spec.name, "DENIED", "PreArm: battery low")

    plan = VehicleBringup(Denying(Personality.ARDUCOPTER), START)  # type: ignore[arg-type]
    with pytest.raises(CommandRejected, match="battery low"):
        _fly(plan, [0.0] * 3)
