"""Chaos: the plan (drawn from the master seed, reproducible, its share honoured, stable under
n), its trigger, and what the worker makes of a struck episode."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from pathlib import Path

import pytest

from trisar_gcs.episode.fleet import Fleet
from trisar_gcs.episode.kinematic import KinematicFleet
from trisar_gcs.experiments.chaos import (
    FLEET_FAULTS,
    MAX_FAULT_STEP,
    WORKER_FAULTS,
    Fault,
    FaultTrigger,
    chaos_plan,
)
from trisar_gcs.experiments.seeds import study_jobs
from trisar_gcs.experiments.worker import run_job
from trisar_gcs.mission.scenario import Scenario, default_scenario_path, load_scenario


def test_plan_is_reproducible_and_extends_with_the_study() -> None:
    small, large = study_jobs(7, 5), study_jobs(7, 50)
    plan = chaos_plan(7, 0.3, large)
    assert plan == chaos_plan(7, 0.3, large)
    assert chaos_plan(7, 0.3, small) == {
        n: f for n, f in plan.items() if n in {j.name for j in small}
    }
    assert plan != chaos_plan(8, 0.3, study_jobs(8, 50))


def test_share_bounds_and_fault_fields() -> None:
    jobs = study_jobs(11, 100)
    assert chaos_plan(11, 0.0, jobs) == {}
    assert set(chaos_plan(11, 1.0, jobs)) == {j.name for j in jobs}
    plan = chaos_plan(11, 0.2, jobs)
    assert 40 <= len(plan) <= 120  # 400 episodes at 20 %: 80 expected
    assert {f.kind for f in plan.values()} == set(WORKER_FAULTS)
    assert all(1 <= f.at_step < MAX_FAULT_STEP for f in plan.values())
    assert all(f.vehicle is None for f in plan.values())  # the worker, not a vehicle


def test_fleet_faults_strike_every_vehicle_and_leave_the_worker_faults_where_they_were() -> None:
    jobs = study_jobs(11, 100)
    kinds = WORKER_FAULTS + FLEET_FAULTS
    plan = chaos_plan(11, 0.2, jobs, kinds, n_vehicles=5)
    assert plan == chaos_plan(11, 0.2, jobs, kinds, n_vehicles=5)
    assert set(plan) == set(chaos_plan(11, 0.2, jobs))  # the same episodes are hit
    assert {f.kind for f in plan.values()} == set(kinds)
    fleet = [f for f in plan.values() if f.kind in FLEET_FAULTS]
    assert {f.vehicle for f in fleet} == set(range(5))
    assert all(f.vehicle is None for f in plan.values() if f.kind in WORKER_FAULTS)
    some = fleet[0]
    assert some.describe() == f"{some.kind} of vehicle {some.vehicle + 1} at step {some.at_step}"


class _Fleets:
    """Stands in for a study fleet: records what it was struck with."""

    def __init__(self) -> None:
        self.struck: list[Fault] = []

    def strike(self, fault: Fault) -> None:
        self.struck.append(fault)


def test_trigger_strikes_the_fleet_once_when_its_step_is_flown() -> None:
    fault, fleets = Fault("link-cut", 3, vehicle=1), _Fleets()
    trigger = FaultTrigger(fault, fleets)
    for step in (1, 2):
        trigger(step, 0, 2)
    assert (fleets.struck, trigger.struck_at) == ([], None)  # an episode ending here is whole
    for step in (3, 4, 5):
        trigger(step, 1, 2)
    assert (fleets.struck, trigger.struck_at) == ([fault], 3)
    assert trigger.describe() == "chaos link-cut of vehicle 2 at step 3 struck at step 3"


def test_a_fleet_fault_needs_a_fleet_that_takes_it() -> None:
    with pytest.raises(ValueError, match="drone-kill: this backend takes no fleet faults"):
        FaultTrigger(Fault("drone-kill", 2, vehicle=0), object())


class _StrikableFleets(_Fleets):
    """Healthy kinematic fleets that take chaos strikes (and notice nothing of them)."""

    def __init__(self, scenario: Scenario) -> None:
        super().__init__()
        self.scenario, self.discarded = scenario, 0

    @contextlib.contextmanager
    def episode_fleet(self) -> Iterator[Fleet]:
        with KinematicFleet.for_scenario(self.scenario) as fleet:
            yield fleet

    def discard(self) -> None:
        self.discarded += 1

    def close(self) -> None:
        """Nothing to release."""


def _job(fault: Fault) -> dict:
    job = study_jobs(3, 1)[0]
    kind = {"kind": fault.kind, "at_step": fault.at_step, "vehicle": fault.vehicle}
    return {"variant": job.variant, "index": 0, "seed": job.seed, "name": job.name, "fault": kind}


def test_a_struck_episode_is_failed_with_its_reason_not_kept_and_not_retried(
    tmp_path: Path,
) -> None:
    scenario = load_scenario(default_scenario_path())
    (tmp_path / "episodes").mkdir()
    fleets = _StrikableFleets(scenario)
    job = _job(Fault("drone-kill", 3, vehicle=0))
    answer = run_job(job, scenario, fleets, "kinematic", tmp_path)
    assert (answer["ok"], answer["attempts"], fleets.discarded) == (False, 1, 1)
    assert len(fleets.struck) == 1  # once: a retry would strike again
    assert answer["error"] == (
        "chaos drone-kill of vehicle 1 at step 3 struck at step 3; "
        "the ground station did not notice UAV_1"
    )
    assert list((tmp_path / "episodes").iterdir()) == []  # no record, no temp dir


def test_a_fault_the_episode_ends_before_never_strikes_and_the_episode_is_kept(
    tmp_path: Path,
) -> None:
    scenario = load_scenario(default_scenario_path())
    (tmp_path / "episodes").mkdir()
    fleets = _StrikableFleets(scenario)
    job = _job(Fault("link-cut", scenario.thresholds.max_steps + 1, vehicle=1))
    answer = run_job(job, scenario, fleets, "kinematic", tmp_path)
    assert (answer["ok"], fleets.struck, fleets.discarded) == (True, [], 0)
    assert (tmp_path / "episodes" / job["name"] / "episode.json").is_file()
