"""The blackboard: reach thresholds (3-D or horizontal), queue removal, a lost queue handed on."""

from __future__ import annotations

import numpy as np
import pytest

from trisar_gcs.episode.blackboard import Blackboard
from trisar_gcs.mission.scenario import TargetSpec, TargetType

TARGETS = (
    TargetSpec("T1", (0.0, 0.0, 30.0), TargetType.ROOFTOP, 9.0, 0.0),
    TargetSpec("T2", (50.0, 0.0, 3.0), TargetType.GROUND, 5.0, 2.0),
    TargetSpec("T3", (-50.0, 0.0, 3.0), TargetType.GROUND, 5.0, 2.0),
)


def _board() -> Blackboard:
    board = Blackboard(TARGETS, ("A", "B"))
    board.assign({"A": ("T1", "T2"), "B": ("T3",)})
    return board


def _reach(
    board: Blackboard, a: tuple[float, ...], b: tuple[float, ...], step: int = 1
) -> tuple[str, ...]:
    return board.mark_reached(np.array([a, b]), np.array([True, True]), step, 5.0, 4.0)


def test_reached_within_5_m_3d_or_4_m_horizontal_and_removed_from_the_queue() -> None:
    board = _board()
    assert _reach(board, (4.1, 3.0, 30.0), (100.0, 100.0, 0.0)) == ()  # 5.08 m, both ways
    assert _reach(board, (3.0, 0.0, 26.0), (100.0, 100.0, 0.0)) == ("T1",)  # 3-D 5.0 m
    assert board.queue("A") == ("T2",)
    assert _reach(board, (46.1, 0.0, 60.0), (100.0, 100.0, 0.0), 2) == ("T2",)  # horizontal 3.9 m
    assert board.reached["T2"].step == 2 and board.reached["T2"].agent_id == "A"
    heads, has = board.heads(("A", "B"))
    assert not has[0] and has[1]
    np.testing.assert_array_equal(heads[1], [-50.0, 0.0, 3.0])


@pytest.mark.parametrize(
    ("agent", "reached"),
    [
        ((4.5, 0.0, 32.0), True),  # 4.5 m horizontally (over 4), 4.92 m 3-D: the 3-D rule alone
        ((4.5, 0.0, 32.3), False),  # 4.5 m horizontally, 5.05 m 3-D: neither rule
        ((0.0, 3.0, 26.0), True),  # exactly 5.0 m 3-D (3-4-5), 3 m horizontally
        ((0.0, 3.9, 70.0), True),  # 3.9 m horizontally, 40 m below: the horizontal rule alone
        ((0.0, 4.0, 36.0), True),  # exactly 4.0 m horizontally, 7.2 m 3-D
        ((0.0, 4.1, 33.5), False),  # 4.1 m horizontally, 5.39 m 3-D: neither rule
    ],
)
def test_each_reach_rule_holds_on_its_own(agent: tuple[float, ...], reached: bool) -> None:
    assert _reach(_board(), agent, (100.0, 100.0, 0.0)) == (("T1",) if reached else ())


def test_any_live_agent_reaches_and_is_credited_and_lost_agents_do_not() -> None:
    board = _board()
    pos = np.array([[-50.0, 1.0, 3.0], [-50.0, 0.5, 3.0]])
    assert board.mark_reached(pos, np.array([True, False]), 4, 5.0, 4.0) == ("T3",)
    assert board.reached["T3"].agent_id == "A" and board.queue("B") == ()
    assert board.reached_count == 1 and not board.all_reached


def test_take_queue_hands_back_unreached_tasks_for_re_allocation() -> None:
    board = _board()
    _reach(board, (0.0, 0.0, 30.0), (100.0, 100.0, 0.0))
    assert board.take_queue("A") == ("T2",)
    assert board.queue("A") == ()
    board.assign({"B": ("T2", "T1")})  # T1 already reached: not queued again
    assert board.queue("B") == ("T3", "T2")
    with pytest.raises(KeyError):
        board.assign({"B": ("T9",)})


def test_heads_follow_every_queue_change_and_are_fresh_arrays() -> None:
    board = _board()
    heads, has = board.heads(("A", "B"))
    heads[0], has[1] = 99.0, False  # the caller's to change
    heads, has = board.heads(("A", "B"))
    np.testing.assert_array_equal(heads, [[0.0, 0.0, 30.0], [-50.0, 0.0, 3.0]])
    assert has.tolist() == [True, True]
    _reach(board, (0.0, 0.0, 30.0), (100.0, 100.0, 0.0))
    np.testing.assert_array_equal(board.heads(("A", "B"))[0][0], [50.0, 0.0, 3.0])
    assert board.heads(("B", "A"))[1].tolist() == [True, True]
    board.take_queue("A")
    assert board.heads(("A", "B"))[1].tolist() == [False, True]
    board.assign({"A": ("T2",)})
    assert board.heads(("A", "B"))[1].tolist() == [True, True]


def test_a_crowd_credits_the_nearest_live_agent_as_a_full_distance_table_does() -> None:
    rng = np.random.default_rng(3)
    targets = [
        TargetSpec(f"T{k}", tuple(rng.uniform(0.0, 60.0, 3)), TargetType.GROUND, 5.0, 0.0)
        for k in range(80)
    ]
    agents = tuple(f"A{k}" for k in range(50))
    pos = rng.uniform(0.0, 60.0, (50, 3))
    pos[7] = pos[8] = targets[0].pos_enu_m  # two agents on one target: the first is credited
    alive = rng.random(50) > 0.2
    alive[7] = alive[8] = True
    board = Blackboard(targets, agents)
    newly = board.mark_reached(pos, alive, 1, 5.0, 4.0)
    tgt = np.array([t.pos_enu_m for t in targets])
    d2_h = ((tgt[:, None, :2] - pos[None, :, :2]) ** 2).sum(-1)
    d2 = d2_h + (tgt[:, None, 2] - pos[None, :, 2]) ** 2
    hit = ((d2 <= 25.0) | (d2_h <= 16.0)) & alive
    want = {
        f"T{t}": f"A{np.argmin(np.where(hit[t], d2[t], np.inf))}"
        for t in np.flatnonzero(hit.any(1))
    }
    assert len(want) > 5 and newly == tuple(want)
    assert {t: board.reached[t].agent_id for t in newly} == want
    assert board.reached["T0"].agent_id == "A7"
