"""The public code's repulsion: horizontal peer push min(10, 2 (d_safe/d)^2), and zone escape."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from trisar_gcs.control.config import ControlConfig, ControlInput
from trisar_gcs.control.geometry import BoxArrays
from trisar_gcs.control.params import AvoidanceParams
from trisar_gcs.control.repulsion_code import peer_push, repulsion_code_step, zone_push

BOX = BoxArrays.from_corners([((18.0, 18.0, 0.0), (32.0, 32.0, 15.0))])


def test_peer_push_is_horizontal_unnormalised_and_capped() -> None:
    # 2 m apart, 1.2 m of it vertical: unit away (0.8, 0, 0.6) loses z, gain 2 (2.5/2)^2 = 3.125
    pos = np.array([[0.0, 0.0, 10.0], [1.6, 0.0, 11.2]])
    push = peer_push(pos, 2.5)
    assert push[0] == pytest.approx([-0.8 * 3.125, 0.0, 0.0])
    assert push[1] == pytest.approx(-push[0])
    close = peer_push(np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]]), 2.5)
    assert close[0] == pytest.approx([-10.0, 0.0, 0.0])  # 2 * 625 capped at 10
    assert not peer_push(np.array([[0.0, 0.0, 0.0], [3.0, 0.0, 0.0]]), 2.5).any()


def test_zone_escape_acts_near_and_below_a_box_only() -> None:
    r = np.hypot(7.0, 7.0)
    pos = np.array(
        [
            [25.0 - (r + 2.0), 25.0, 10.0],  # west of the box, within r + d_safe of its centre
            [25.0 - (r + 3.0), 25.0, 10.0],  # beyond r + d_safe
            [25.0, 25.0, 33.0],  # above top + 5
        ]
    )
    push = zone_push(pos, BOX, 2.5)
    d = r + 2.0
    gain = min(15.0, 3.0 * ((r + 2.5) / d) ** 2)
    direction = np.array(
        [2.0 * -1.0, 1.5 * -1.0, 3.0]
    )  # radial west, tangential (anticlockwise) south
    assert push[0] == pytest.approx(gain * direction / np.linalg.norm(direction))
    assert not push[1].any() and not push[2].any()


def test_peer_pushes_add_up_per_drone_and_ignore_height_and_coincident_peers() -> None:
    # d_safe 10: drone 0 is 5 m from drone 1 (3 m across, 4 m up) and 8 m from drone 2.
    # Pair (0, 1): unit away (-0.6, 0, -0.8), z zeroed, gain min(10, 2 * (10 / 5)^2) = 8.
    # Pair (0, 2): unit away (0, -1, 0), gain 2 * (10 / 8)^2 = 3.125. Pair (1, 2) is 8.5 m apart:
    # unit (3, -8, 4) / sqrt(89) from drone 2, gain 2 * 100 / 89. Drones 3 and 4 coincide.
    pos = np.array([[0.0, 0, 0], [3, 0, 4], [0, 8, 0], [50, 50, 0], [50, 50, 0]])
    g12 = 2 * 100 / 89
    u12 = np.array([3.0, -8.0, 0.0]) / np.sqrt(89)
    expected = np.array(
        [
            [-4.8, -3.125, 0.0],
            [4.8 + g12 * u12[0], g12 * u12[1], 0.0],
            [-g12 * u12[0], 3.125 - g12 * u12[1], 0.0],
            [0.0, 0.0, 0.0],
            [0.0, 0.0, 0.0],
        ]
    )
    np.testing.assert_allclose(peer_push(pos, 10.0), expected, atol=1e-12)


def test_zone_escape_worked_out_by_hand() -> None:
    # One box 6 x 8 m, 20 m tall: r = 5 (the half-diagonal, not a side), top 20 m; d_safe 5,
    # so the zone reaches 10 m from the centre and up to 25 m.
    boxes = BoxArrays.from_corners([((-3.0, -4.0, 0.0), (3.0, 4.0, 20.0))])
    pos = np.array(
        [
            [4.0, 5.0, 10.0],  # off a corner: radial (1, 1) / sqrt 2
            [3.5, 0.5, 10.0],  # 0.5 m off a face: radial (1, 0), gain capped at 15
            [1.0, 2.0, 10.0],  # inside: radial from the centre, (1, 2) / sqrt 5
            [10.0, 0.0, 10.0],  # exactly r + d_safe from the centre: outside the zone
            [6.0, 0.0, 25.0],  # exactly top + 5 m: above the zone
        ]
    )

    def push(radial: tuple[float, float], gain: float) -> np.ndarray:
        rx, ry = np.array(radial) / np.hypot(*radial)
        direction = np.array([2 * rx - 1.5 * ry, 2 * ry + 1.5 * rx, 3.0])
        return direction / np.linalg.norm(direction) * gain

    expected = np.array(
        [
            push((1.0, 1.0), 3 * 100 / 41),
            push((1.0, 0.0), 15.0),
            push((1.0, 2.0), 15.0),
            np.zeros(3),
            np.zeros(3),
        ]
    )
    np.testing.assert_allclose(zone_push(pos, boxes, 5.0), expected, atol=1e-12)


@pytest.mark.parametrize("repulsion", [True, False])
def test_the_code_level_adds_both_pushes_and_never_the_paper_s_repulsion(repulsion: bool) -> None:
    # Two holding drones 2 m apart beside the box: the PSO holds them (zero output), so what
    # flies is peer push plus zone escape, whatever the scenario says of the paper's term.
    pos = np.array([[25.0 - 11.0, 25.0, 10.0], [25.0 - 11.0, 27.0, 10.0]])
    config = ControlConfig(
        v_max_m_s=100.0,
        dt_s=0.1,
        avoidance=replace(AvoidanceParams(), repulsion=repulsion),
        boxes=BOX,
    )
    state = ControlInput(pos, np.zeros((2, 3)), np.zeros((2, 3)), np.zeros(2, dtype=bool))
    d_safe = config.avoidance.d_safe_m
    expected = peer_push(pos, d_safe) + zone_push(pos, BOX, d_safe)
    assert np.abs(zone_push(pos, BOX, d_safe)).min() > 0.1
    assert np.abs(peer_push(pos, d_safe)[:, 1]).min() > 0.1
    step = repulsion_code_step(state, config, np.random.default_rng(0))
    np.testing.assert_allclose(step, expected, atol=1e-12)
