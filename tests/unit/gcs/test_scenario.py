"""The shipped metropolis: every number of the spec, jitter, and the dump/load round trip."""

from __future__ import annotations

import hashlib
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from trisar_gcs.allocation.params import CostParams, GaParams
from trisar_gcs.control.params import AvoidanceParams, PsoParams
from trisar_gcs.mission.scenario import (
    Role,
    Scenario,
    TargetType,
    default_scenario_path,
    dump_scenario,
    load_scenario,
)


@pytest.fixture(scope="module")
def metropolis() -> Scenario:
    return load_scenario(default_scenario_path())


def test_default_path_is_the_shipped_metropolis() -> None:
    path = default_scenario_path()
    assert path.name == "metropolis.toml"
    assert path.is_file()


def test_fleet_and_spawn_ring(metropolis: Scenario) -> None:
    assert [a.agent_id for a in metropolis.agents] == [f"UAV_{i}" for i in range(1, 6)]
    assert [a.agent_id for a in metropolis.search_agents()] == ["UAV_1", "UAV_2", "UAV_3"]
    assert [a.agent_id for a in metropolis.relay_agents()] == ["UAV_4", "UAV_5"]
    for i, agent in enumerate(metropolis.agents):
        angle = 2 * math.pi * i / 5
        assert agent.spawn_enu_m == pytest.approx(
            (4.0 * math.cos(angle), 4.0 * math.sin(angle), 10.0 + 0.5 * i)
        )
        assert metropolis.agent_index(agent.agent_id) == i
    assert metropolis.agents[3].station_enu_m == (-30.0, 18.0, 19.0)
    assert metropolis.agents[4].station_enu_m == (30.0, -18.0, 19.0)
    assert all(a.station_enu_m is None for a in metropolis.search_agents())
    assert all(a.role is Role.RELAY for a in metropolis.relay_agents())


def test_targets_as_the_spec_lists_them(metropolis: Scenario) -> None:
    positions = [t.pos_enu_m for t in metropolis.targets]
    assert positions == [
        (25.0, 25.0, 33.0),
        (-25.0, 25.0, 33.0),
        (25.0, -25.0, 33.0),
        (-25.0, -25.0, 33.0),
        (0.0, 35.0, 3.0),
        (35.0, 0.0, 3.0),
        (-35.0, 0.0, 3.0),
        (0.0, -35.0, 3.0),
    ]
    assert [t.urgency for t in metropolis.targets] == [9, 6, 8, 7, 10, 5, 8, 6]
    assert [t.target_type for t in metropolis.targets] == [TargetType.ROOFTOP] * 4 + [
        TargetType.GROUND
    ] * 4
    assert [t.jitter_m for t in metropolis.targets] == [0.0] * 4 + [2.0] * 4


def test_world_thresholds_and_parameters(metropolis: Scenario) -> None:
    assert len(metropolis.obstacles) == 4
    for box, (cx, cy) in zip(
        metropolis.obstacles, [(25, 25), (-25, 25), (25, -25), (-25, -25)], strict=True
    ):
        lo, hi = np.array(box.min_enu_m), np.array(box.max_enu_m)
        assert tuple(hi - lo) == (14.0, 14.0, 15.0)
        assert tuple((lo + hi)[:2] / 2) == (cx, cy)
        assert lo[2] == 0.0
    assert metropolis.bounds.min_enu_m == (-250.0, -250.0, 0.0)
    assert metropolis.bounds.max_enu_m == (250.0, 250.0, 120.0)
    th = metropolis.thresholds
    assert (th.reach_3d_m, th.reach_horizontal_m, th.v_max_m_s, th.dt_s, th.max_steps) == (
        5.0,
        4.0,
        15.0,
        0.1,
        1000,
    )
    assert metropolis.avoidance == AvoidanceParams(d_safe_m=2.5, k_rep_m_s=3.0)
    assert metropolis.pso == PsoParams()
    assert metropolis.ga == GaParams()
    assert metropolis.cost == CostParams()
    assert (
        metropolis.energy.p_hover_pct_s,
        metropolis.energy.c_drag,
        metropolis.energy.c_mass,
    ) == (0.28, 7e-5, 0.05)
    assert -90 < metropolis.origin.lat_deg < 90


def test_sha256_is_of_the_file_bytes(metropolis: Scenario) -> None:
    expected = hashlib.sha256(default_scenario_path().read_bytes()).hexdigest()
    assert metropolis.sha256 == expected
    assert metropolis.path == str(default_scenario_path())


def test_jitter_moves_only_ground_targets_within_bounds(metropolis: Scenario) -> None:
    moved = metropolis.jittered_targets(np.random.default_rng(7))
    for before, after in zip(metropolis.targets, moved, strict=True):
        dx, dy, dz = np.subtract(after.pos_enu_m, before.pos_enu_m)
        assert dz == 0.0
        if before.target_type is TargetType.ROOFTOP:
            assert (dx, dy) == (0.0, 0.0)
        else:
            assert abs(dx) <= 2.0 and abs(dy) <= 2.0
            assert (dx, dy) != (0.0, 0.0)
        assert replace(after, pos_enu_m=before.pos_enu_m) == before


def test_jitter_is_seeded(metropolis: Scenario) -> None:
    a = metropolis.jittered_targets(np.random.default_rng(3))
    b = metropolis.jittered_targets(np.random.default_rng(3))
    c = metropolis.jittered_targets(np.random.default_rng(4))
    assert a == b
    assert a != c


def test_jitter_covers_its_range(metropolis: Scenario) -> None:
    rng = np.random.default_rng(0)
    offsets = np.array(
        [[t.pos_enu_m[0] for t in metropolis.jittered_targets(rng)][4] for _ in range(400)]
    )
    assert offsets.min() < -1.8 and offsets.max() > 1.8


def test_dump_round_trips(metropolis: Scenario, tmp_path: Path) -> None:
    path = tmp_path / "copy.toml"
    path.write_text(dump_scenario(metropolis), encoding="utf-8")
    again = load_scenario(path)
    assert again.sha256 == hashlib.sha256(path.read_bytes()).hexdigest()
    assert replace(again, path=metropolis.path, sha256=metropolis.sha256) == metropolis


def test_dump_round_trips_awkward_values(metropolis: Scenario, tmp_path: Path) -> None:
    odd = replace(
        metropolis,
        name='odd "name" \\ é',
        description="line\nbreak",
        thresholds=replace(metropolis.thresholds, dt_s=1e-3, v_max_m_s=1 / 3),
    )
    path = tmp_path / "odd.toml"
    path.write_text(dump_scenario(odd), encoding="utf-8")
    assert replace(load_scenario(path), path=odd.path, sha256=odd.sha256) == odd
