"""`trisar run` on the JSBSim backend: the default mission in lockstep with its record, phases and
tlogs, and Ctrl-C leaving nothing behind. (The other variants fly on one shared fleet in
test_mission_fleet.py, through the same seam.)"""

from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path

import pytest
from pymavlink import mavutil

from tests.integration.mission_helpers import TRISAR, drone_pids, run_trisar
from tests.records import assert_same_episode
from trisar_gcs.episode.record import read_record

pytestmark = [pytest.mark.integration, pytest.mark.timeout(180)]


@pytest.mark.long
def test_trisar_run_flies_the_mission_on_jsbsim_in_lockstep(tmp_path: Path) -> None:
    variant = "full"
    out = tmp_path / variant
    done = run_trisar(
        ["run", "--backend", "jsbsim", "--variant", variant, "--seed", "3", "--out", str(out)]
    )
    assert done.returncode == 0, done.stderr[-2000:]
    rec = read_record(out)
    assert rec["backend"] == "jsbsim" and rec["variant"] == variant
    assert rec["completed"] is True
    assert 0 < rec["steps"] < 1000
    assert rec["allocation"]["allocator"] == (
        "ga" if variant in ("full", "no-repulsion") else "greedy"
    )
    info = rec["backend_info"]
    assert info["clock"] == "lockstep" and info["personality"] == "arducopter"
    assert info["losses"] == []
    assert "physics_hz" not in info  # the default rate; a record keeps any other
    # The take-off phase is recorded apart: every vehicle reached its ring start point.
    assert sorted(info["start_phase"]["at_start_s"]) == ["1", "2", "3", "4", "5"]
    assert rec["start_phase"]["sim_time_s"] == pytest.approx(info["start_phase"]["sim_time_s"])
    # How fast it flew is benchmarks.episode's figure; here only that the record says it right.
    timing = info["timing"]
    assert timing["episode_sim_s"] > 0 and timing["episode_wall_s"] > 0
    assert timing["real_time_factor"] == pytest.approx(
        timing["episode_sim_s"] / timing["episode_wall_s"]
    )
    assert "phase: take-off" in done.stderr and "phase: mission" in done.stderr
    assert (out / "trajectory.png").stat().st_size > 0
    assert "phase: landing" in done.stderr
    log = mavutil.mavlink_connection(str(out / "tlogs" / "vehicle1.tlog"))  # one per vehicle
    kinds = set()
    while (msg := log.recv_match()) is not None:
        kinds.add(msg.get_type())
    log.close()
    assert {"HEARTBEAT", "SET_POSITION_TARGET_LOCAL_NED", "COMMAND_ACK"} <= kinds


def test_a_run_at_another_physics_rate_is_recorded_and_repeats_itself(tmp_path: Path) -> None:
    runs = [tmp_path / "a", tmp_path / "b"]
    for out in runs:
        args = ["run", "--physics-hz", "100", "--seed", "5", "--no-plot", "--no-tlogs"]
        done = run_trisar([*args, "--out", str(out)])
        assert done.returncode == 0, done.stderr[-2000:]
    rec = read_record(runs[0])
    assert rec["completed"] is True
    assert rec["backend_info"]["physics_hz"] == 100.0
    assert_same_episode(*runs)


def test_ctrl_c_stops_every_process(tmp_path: Path) -> None:
    proc = subprocess.Popen(
        [*TRISAR, "run", "--backend", "jsbsim", "--out", str(tmp_path / "x")],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        assert proc.stderr is not None
        deadline = time.monotonic() + 60
        for line in proc.stderr:
            if "phase: mission" in line:
                break
            assert time.monotonic() < deadline, "no mission phase within 60 s"
        assert drone_pids(f"run{proc.pid}"), "the drones should be running now"
        os.kill(proc.pid, signal.SIGINT)
        assert proc.wait(timeout=30) == 130
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        if proc.stderr is not None:
            proc.stderr.close()
    assert drone_pids(f"run{proc.pid}") == []
    assert not (tmp_path / "x" / "episode.json").exists()
