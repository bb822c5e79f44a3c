"""The public code's repulsion: horizontal peer push min(10, 2 (d_safe/d)^2), and zone escape."""

from __future__ import annotations

import numpy as np
import pytest

from trisar_gcs.control.geometry import BoxArrays
from trisar_gcs.control.repulsion_code import peer_push, zone_push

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
