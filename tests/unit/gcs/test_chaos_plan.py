"""The chaos plan: drawn from the master seed, reproducible, its share honoured, stable under n."""

from __future__ import annotations

import pytest

from trisar_gcs.experiments.chaos import (
    FLEET_FAULTS,
    MAX_FAULT_STEP,
    WORKER_FAULTS,
    Fault,
    FaultTrigger,
    chaos_plan,
)
from trisar_gcs.experiments.seeds import study_jobs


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
