"""Kinematic episodes through the one loop: every variant completes, seeds reproduce, losses."""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from trisar_gcs.episode.fleet import FleetSnapshot
from trisar_gcs.episode.kinematic import KinematicFleet
from trisar_gcs.episode.loop import run_episode
from trisar_gcs.episode.outputs import write_episode
from trisar_gcs.episode.record import TRAJECTORY_KEYS
from trisar_gcs.episode.result import EpisodeResult
from trisar_gcs.episode.variants import PAPER_VARIANTS, Variant
from trisar_gcs.mission.scenario import (
    Scenario,
    TargetSpec,
    TargetType,
    default_scenario_path,
    load_scenario,
)

REQUIRED = {
    "seed",
    "variant",
    "scenario",
    "completed",
    "steps",
    "path_length_m",
    "energy_pct",
    "violations",
    "allocation",
    "vehicles",
    "timing",
}


@pytest.fixture(scope="module")
def metropolis() -> Scenario:
    return load_scenario(default_scenario_path())


def _fly(s: Scenario, variant: Variant, seed: int, **fleet_kw: object) -> EpisodeResult:
    with KinematicFleet.for_scenario(s, **fleet_kw) as fleet:  # type: ignore[arg-type]
        return run_episode(s, variant, seed, fleet)


@pytest.mark.parametrize("variant", PAPER_VARIANTS.values(), ids=list(PAPER_VARIANTS))
def test_every_variant_completes_on_the_metropolis(metropolis: Scenario, variant: Variant) -> None:
    rec = _fly(metropolis, variant, 11).record
    assert rec.completed and 0 < rec.steps < metropolis.thresholds.max_steps
    assert set(rec.targets) == {t.target_id for t in metropolis.targets}
    assert all(t.reached_step is not None for t in rec.targets.values())
    assert rec.allocation.allocator == variant.allocator
    assert sorted(sum(rec.allocation.assignment.values(), ())) == sorted(rec.targets)
    assert rec.path_length_m == pytest.approx(sum(v.path_length_m for v in rec.vehicles.values()))
    assert rec.energy_pct == pytest.approx(
        sum(100.0 - v.final_battery_pct for v in rec.vehicles.values())
    )
    assert rec.start_phase.sim_time_s == 0.0 and rec.start_phase.energy_pct == 0.0
    assert rec.sim_time_s == pytest.approx(rec.steps * metropolis.thresholds.dt_s)


def test_the_same_seed_gives_the_same_record_and_trajectories(metropolis: Scenario) -> None:
    a, b = (_fly(metropolis, Variant.FULL, 5) for _ in range(2))
    assert a.record.deterministic_dict() == b.record.deterministic_dict()
    for key in TRAJECTORY_KEYS:
        np.testing.assert_array_equal(a.trajectories[key], b.trajectories[key])
    other = _fly(metropolis, Variant.FULL, 6)
    assert other.record.deterministic_dict() != a.record.deterministic_dict()
    assert "timing" not in a.record.deterministic_dict()
    assert "time_ms" not in a.record.deterministic_dict()["allocation"]


def test_avoidance_off_variants_fly_without_repulsion_or_penalties(metropolis: Scenario) -> None:
    # Same allocator, same seed, so the same allocation and draws: the flights part only where
    # avoidance acts (seed 6: two searchers pass within d_safe without it, never with it).
    assert Variant.FULL.avoidance == "repulsion" and Variant.NO_REPULSION.avoidance == "off"
    on = _fly(metropolis, Variant.FULL, 6)
    off = _fly(metropolis, Variant.NO_REPULSION, 6)
    assert on.record.allocation.assignment == off.record.allocation.assignment
    assert on.record.violations["drone_drone"] < off.record.violations["drone_drone"]


def test_a_lost_searcher_s_targets_are_re_allocated_and_the_mission_completes(
    metropolis: Scenario,
) -> None:
    rec = _fly(metropolis, Variant.FULL, 2, failures={"UAV_1": 10}).record
    assert rec.vehicles["UAV_1"].lost_at_step == 10
    (realloc,) = rec.reallocations
    assert realloc.lost_vehicle == "UAV_1" and realloc.step == 10 and realloc.task_ids
    assert realloc.sim_time_s == pytest.approx(1.0)
    assert realloc.allocation is not None and "UAV_1" not in realloc.allocation.assignment
    assert sorted(sum(realloc.allocation.assignment.values(), ())) == sorted(realloc.task_ids)
    assert rec.completed
    assert all(
        rec.targets[t].reached_by in ("UAV_2", "UAV_3", "UAV_4", "UAV_5") for t in realloc.task_ids
    )


def test_when_no_searcher_is_left_the_episode_ends_not_completed(metropolis: Scenario) -> None:
    lost = {"UAV_1": 3, "UAV_2": 3, "UAV_3": 4}
    rec = _fly(metropolis, Variant.NO_GA, 1, failures=lost).record
    assert not rec.completed and rec.steps == 4
    assert rec.reallocations[-1].allocation is None


def test_the_cut_off_ends_an_episode_not_completed(metropolis: Scenario) -> None:
    short = replace(metropolis, thresholds=replace(metropolis.thresholds, max_steps=15))
    rec = _fly(short, Variant.FLOOR, 1).record
    assert not rec.completed and rec.steps == 15


def test_a_fleet_of_other_vehicles_is_refused(metropolis: Scenario) -> None:
    fleet = KinematicFleet(["X"], np.zeros((1, 3)), 0.1, metropolis.energy)
    with pytest.raises(ValueError, match="scenario agents"):
        run_episode(metropolis, Variant.FULL, 1, fleet)


def test_written_episode_has_record_trajectories_and_plot(
    metropolis: Scenario, tmp_path: Path
) -> None:
    result = _fly(metropolis, Variant.NO_REPULSION, 4)
    path = write_episode(result, tmp_path)
    data = json.loads(path.read_text())
    assert set(data) >= REQUIRED
    assert set(data["violations"]) == {"drone_drone", "drone_obstacle"}
    assert set(data["allocation"]) >= {"allocator", "assignment", "cost", "time_ms", "generations"}
    assert set(data["vehicles"]["UAV_1"]) >= {"path_length_m", "energy_pct", "final_battery_pct"}
    assert data["scenario"]["sha256"] == metropolis.sha256 and data["variant"] == "no-repulsion"
    npz = np.load(tmp_path / data["files"]["trajectories"])
    assert set(npz.files) == set(TRAJECTORY_KEYS)
    assert npz["pos_enu_m"].shape == (data["steps"] + 1, 5, 3)
    png = tmp_path / data["files"]["plot"]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "episode.json",
        "trajectories.npz",
        "trajectory.png",
    ]


def test_variants_map_to_the_paper_s_two_by_two() -> None:
    table = {name: (v.allocator, v.avoidance) for name, v in PAPER_VARIANTS.items()}
    assert table == {
        "full": ("ga", "repulsion"),
        "no-ga": ("greedy", "repulsion"),
        "no-repulsion": ("ga", "off"),
        "floor": ("greedy", "off"),
    }
    assert all(Variant.parse(name).name == name for name in PAPER_VARIANTS)


def test_any_registered_pair_is_a_variant_and_an_unknown_one_is_refused() -> None:
    assert Variant.parse("greedy+repulsion") == Variant.NO_GA
    assert Variant.parse("ga+off").name == "no-repulsion"
    for bad in ("ga+warp", "aco+off", "fast"):
        with pytest.raises(ValueError, match="is not one of"):
            Variant.parse(bad)


class ScriptedFleet:
    """A fleet whose vehicles go where a script says, step by step; setpoints are ignored.

    Vehicles without a script, and scripted ones past their script's end, hold their place.
    """

    def __init__(self, s: Scenario, scripts: dict[int, list[tuple[float, float, float]]]) -> None:
        self.vehicle_ids = tuple(a.agent_id for a in s.agents)
        self._dt_s = s.thresholds.dt_s
        self._scripts = scripts
        self._k, self._t_s = 0, 0.0
        self._pos = np.array([a.spawn_enu_m for a in s.agents], dtype=float)

    def snapshot(self) -> FleetSnapshot:
        n = len(self.vehicle_ids)
        zeros = np.zeros((n, 3))
        return FleetSnapshot(
            self._t_s, self._pos.copy(), zeros, zeros.copy(), np.full(n, 100.0), np.ones(n, bool)
        )

    def bring_to_start(self, start_enu_m: np.ndarray) -> FleetSnapshot:
        self._pos = np.array(start_enu_m, dtype=float)
        return self.snapshot()

    def send_setpoints(self, vel_enu_m_s: np.ndarray) -> None:
        pass

    def step(self, meanwhile: Callable[[], None] | None = None) -> FleetSnapshot:
        if meanwhile is not None:
            meanwhile()
        self._k += 1
        self._t_s += self._dt_s
        for i, script in self._scripts.items():
            self._pos[i] = script[min(self._k, len(script)) - 1]
        return self.snapshot()

    def finish(self) -> None:
        pass

    def record_info(self) -> dict[str, object]:
        return {}


def test_each_reach_rule_reaches_on_its_own_in_flight(metropolis: Scenario) -> None:
    """In flight, a target counts as reached at 5.0 m in 3-D or 4.0 m horizontally, not wider.

    UAV_1 closes on T from 5.05 m 3-D (4.5 m horizontally: not yet) to 4.92 m (the 3-D rule);
    UAV_2 passes 30 m under U at 4.1 m (not yet), then 3.9 m horizontally (the horizontal rule).
    """
    t, u = np.array([30.0, 0.0, 12.0]), np.array([-30.0, 0.0, 12.0])
    rooftop = TargetType.ROOFTOP  # no jitter: the positions are exact
    scenario = replace(
        metropolis,
        targets=(
            TargetSpec("T", tuple(t), rooftop, 5.0, 0.0),
            TargetSpec("U", tuple(u), rooftop, 5.0, 0.0),
        ),
    )
    scripts = {
        0: [tuple(t + d) for d in ((-4.5, 0.0, -2.3), (-4.5, 0.0, -2.0))],
        1: [tuple(u + d) for d in ((4.1, 0.0, -30.0), (3.9, 0.0, -30.0))],
    }
    fleet = ScriptedFleet(scenario, scripts)
    rec = run_episode(scenario, Variant.FULL, 1, fleet).record
    assert rec.completed
    assert (rec.targets["T"].reached_step, rec.targets["T"].reached_by) == (2, "UAV_1")
    assert (rec.targets["U"].reached_step, rec.targets["U"].reached_by) == (2, "UAV_2")


def test_reach_rules_apply_apart_at_the_start(metropolis: Scenario) -> None:
    """Either rule alone reaches a target: 5.0 m in 3-D, or 4.0 m horizontally at any height.

    Targets placed about UAV_1's spawn (4, 0, 10): A 4.5 m away horizontally and 2.0 m up
    (4.92 m 3-D, reached by the 3-D rule only), B 4.5 m and 2.3 m (5.05 m: neither rule, nor
    for any other agent), C 3.9 m horizontally and 30 m up (the horizontal rule only).
    """
    rooftop = TargetType.ROOFTOP  # no jitter: the positions are exact
    targets = (
        TargetSpec("A", (6.25, 3.897114317029974, 12.0), rooftop, 5.0, 0.0),
        TargetSpec("B", (6.25, -3.897114317029974, 12.3), rooftop, 5.0, 0.0),
        TargetSpec("C", (7.9, 0.0, 40.0), rooftop, 5.0, 0.0),
    )
    rec = _fly(replace(metropolis, targets=targets), Variant.FULL, 1).record
    assert rec.targets["A"].reached_step == 0 and rec.targets["A"].reached_by == "UAV_1"
    assert rec.targets["C"].reached_step == 0 and rec.targets["C"].reached_by == "UAV_1"
    assert rec.targets["B"].reached_step is not None and rec.targets["B"].reached_step > 0
