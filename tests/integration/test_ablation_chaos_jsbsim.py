"""Chaos inside a JSBSim study: a drone killed, a drone hung, a link cut; nothing lost or left.

Cheap on purpose: two drones, four episodes of 30 steps on two workers (the resume on one),
lockstep, and the runner called in-process (no report or figures). SEED's plan at a share of
0.75 faults three of the four episodes, one with each fleet fault, and leaves the first worker's
first episode clean.
"""

from __future__ import annotations

import io
import json
import os
import re
from dataclasses import replace
from pathlib import Path

import pytest

from trisar_gcs.experiments.chaos import FLEET_FAULTS, WORKER_FAULTS, chaos_plan
from trisar_gcs.experiments.runner import StudyConfig, run_study
from trisar_gcs.experiments.seeds import study_jobs
from trisar_gcs.mission.scenario import (
    Role,
    Scenario,
    default_scenario_path,
    dump_scenario,
    load_scenario,
)

pytestmark = [pytest.mark.integration, pytest.mark.timeout(150), pytest.mark.xdist_group("studies")]

SEED, SHARE, AGENTS = 209, 0.75, 2
# What the ground station names as the way it lost the struck vehicle, per fault.
NOTICED = {
    "drone-kill": "liveliness token gone",
    "drone-hang": "no state for lockstep tick",
    "link-cut": "no HEARTBEAT",
}


def _small_scenario(path: Path) -> Scenario:
    """The metropolis cut to its first two search drones, two ground targets and 30 steps."""
    s = load_scenario(default_scenario_path())
    agents = tuple(a for a in s.agents if a.role is Role.SEARCH)[:AGENTS]
    targets = tuple(t for t in s.targets if t.target_type.value == "ground")[:2]
    small = replace(
        s, agents=agents, targets=targets, thresholds=replace(s.thresholds, max_steps=30)
    )
    path.write_text(dump_scenario(small), encoding="utf-8")
    return load_scenario(path)


def _records(out: Path) -> dict[str, bytes]:
    return {p.parent.name: p.read_bytes() for p in (out / "episodes").glob("*/episode.json")}


def _failures(out: Path) -> dict[str, dict]:
    return {p.stem: json.loads(p.read_text()) for p in (out / "failures").glob("*.json")}


def _worker_logs(out: Path) -> str:
    return "".join(p.read_text(errors="replace") for p in (out / "logs").glob("worker-*.log"))


def _study_processes(out: Path) -> list[str]:
    """Processes still running for this study: its workers (by --out) and drones (by fleet)."""
    fleets = set(re.findall(r"\[(abl\w+j\d+)\]", _worker_logs(out)))
    assert fleets, "the worker logs name their fleets"
    left = []
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit() or int(proc.name) == os.getpid():
            continue
        try:
            cmd = (proc / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        if str(out) in cmd or any(f"--fleet={f}" in cmd or f"--fleet {f}" in cmd for f in fleets):
            left.append(f"{proc.name}: {cmd}")
    return left


def test_jsbsim_chaos_loses_no_record_leaves_no_process_and_resume_reruns_the_struck(
    tmp_path: Path,
) -> None:
    scenario = _small_scenario(tmp_path / "small.toml")
    out = tmp_path / "study"
    config = StudyConfig(
        Path(scenario.path), out, 1, 2, "jsbsim", SEED, n_agents=AGENTS, chaos=SHARE
    )
    jobs = study_jobs(SEED, 1)
    plan = chaos_plan(SEED, SHARE, jobs, WORKER_FAULTS + FLEET_FAULTS, AGENTS)
    assert sorted(f.kind for f in plan.values()) == sorted(FLEET_FAULTS)
    assert jobs[0].name not in plan  # the clean episode shares its fleet with a struck one

    chaos = run_study(config, scenario.sha256, io.StringIO())
    manifest = json.loads((out / "study.json").read_text())
    assert manifest["chaos"] == [
        {"share": SHARE, "faults": {n: f.describe() for n, f in sorted(plan.items())}}
    ]  # the plan the run followed is the one the seed draws
    records, failures = _records(out), _failures(out)
    assert set(records) | set(failures) == {j.name for j in jobs}  # a record or a reason each
    assert set(failures) == set(plan) == set(chaos.failed) and not set(records) & set(failures)
    for name, entry in failures.items():
        fault = plan[name]
        assert entry["fault"] == fault.describe()
        agent = scenario.agents[fault.vehicle].agent_id
        assert f"struck at step {fault.at_step}" in entry["reason"], entry
        assert f"the ground station lost {agent}" in entry["reason"], entry
        assert NOTICED[fault.kind] in entry["reason"], entry
    clean = json.loads(records[jobs[0].name])
    assert clean["backend_info"]["losses"] == [] and clean["steps"] == 30
    assert _study_processes(out) == []
    assert "of SIGTERM; killing" not in _worker_logs(out)  # the hung drone was continued first

    # The resume on one worker (one fleet for three short episodes costs less than two).
    resumed = run_study(replace(config, chaos=0.0, jobs=1), scenario.sha256, io.StringIO())
    assert (resumed.skipped, resumed.ran, resumed.failed) == (1, len(plan), [])
    after = _records(out)
    assert set(after) == {j.name for j in jobs} and after[jobs[0].name] == records[jobs[0].name]
    assert _failures(out) == {}
    assert all(json.loads(raw)["backend_info"]["losses"] == [] for raw in after.values())
    assert json.loads((out / "study.json").read_text())["chaos"] == manifest["chaos"]
    assert _study_processes(out) == []
