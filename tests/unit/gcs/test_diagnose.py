"""The violation diagnosis finds each encounter and what the avoidance terms saw before it."""

from __future__ import annotations

import numpy as np
import pytest

from trisar_gcs.control.geometry import BoxArrays
from trisar_gcs.control.params import AvoidanceParams
from trisar_gcs.experiments.diagnose import Flight, obstacle_encounters, pair_encounters


def _head_on(speed: float = 10.0, gap: float = 7.0, steps: int = 6) -> Flight:
    """Two vehicles flying at each other along x at `speed` each, `gap` apart at step 0."""
    t = np.arange(steps + 1) * 0.1
    a = np.stack([-gap / 2 + speed * t, np.zeros_like(t), np.full_like(t, 10.0)], axis=1)
    b = a * np.array([-1.0, 1.0, 1.0])
    pos = np.stack([a, b], axis=1)
    vel = np.broadcast_to(np.array([[speed, 0, 0], [-speed, 0, 0]], float), pos.shape).copy()
    return Flight(("A", "B"), pos, vel, np.ones((steps + 1, 2), bool))


def test_a_head_on_pass_is_one_encounter_entered_within_one_step() -> None:
    avoid = AvoidanceParams()
    (e,) = pair_encounters(
        _head_on(), BoxArrays.from_corners([]), avoid, penalty_reach_m=4.0, window=3
    )
    # gaps 7, 5, 3, 1, -1 (crossed: 1), 3, 5: inside d_safe at steps 3 and 4
    assert e.vehicles == ("A", "B") and (e.first_step, e.last_step) == (3, 4)
    assert e.closest_m == pytest.approx(1.0) and e.relative_speed_m_s == pytest.approx(20.0)
    before = e.before[-2]  # step 2: 3 m apart, closing at 20 m/s
    assert before.separation_m == pytest.approx(3.0)
    assert before.closing_speed_m_s == pytest.approx(20.0)
    assert before.in_penalty_reach and before.repulsion_m_s == (0.0, 0.0)
    # The PSO scores A's next position (-0.5) against B's position now (1.5): 2 m, penalised;
    # against where B goes (0.5) it is 1 m.
    assert before.penalised_vs_now == (True, True) and before.penalised_vs_next == (True, True)
    assert e.before[-1].repulsion_m_s[0] == pytest.approx(3.0 * 1.5 / 2.5)


def test_an_obstacle_run_reports_its_depth() -> None:
    f = _head_on()
    boxes = BoxArrays.from_corners([((-10.0, 1.0, 0.0), (10.0, 5.0, 9.0))])  # 1 m beside, below
    (o,) = (
        e for e in obstacle_encounters(f, ("wall",), boxes, AvoidanceParams()) if e.vehicle == "A"
    )
    assert (o.first_step, o.last_step) == (0, 6)
    assert o.closest_to_box_m == pytest.approx(np.sqrt(2.0))
    assert o.deepest_m == pytest.approx(2.5 - np.sqrt(2.0))
