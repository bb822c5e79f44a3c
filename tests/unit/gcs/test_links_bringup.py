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
    """Records commands and params; refuses the first `refuse` commands as "not now"."""

    def __init__(self, personality: Personality, refuse: int = 0) -> None:
        self.personality = personality
        self.system_id = 1
        self.prearm_ok = True
        self.log: list[tuple[str, Any]] = []
        self.refuse = refuse

    def command(self, spec: CommandSpec, timeout_s: float, *, retry_temporary: bool) -> None:
        assert retry_temporary is False  # lockstep: retry after ticking, not in place
        if self.refuse:
            self.refuse -= 1
            raise CommandRejected(spec.name, "TEMPORARILY_REJECTED", "PreArm: settling")
        self.log.append((spec.name, spec.params))

    def set_param(self, name: str, value: float) -> None:
        self.log.append(("PARAM", (name, value)))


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
    return [plan.act(_state(z), t0_s + 0.1 * k) for k, z in enumerate(heights)]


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
    first_stream = next(k for k, v in enumerate(streamed) if v is not None)
    offboard_step = first_stream + 13  # > 1.2 s of setpoints at 10 Hz before the mode switch
    assert all(v == (0.0, 0.0, 0.0) for v in streamed[first_stream:offboard_step])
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
