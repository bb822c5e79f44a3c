"""One study worker: a long-lived process that runs the episodes the runner hands it.

Protocol (stdin/stdout, one JSON object per line): the runner writes a job
`{"variant", "index", "seed", "name"}` (plus `"fault"` in a chaos run, chaos.py); the worker runs
it and answers `{"name", "ok", "wall_s", "error"}`. An empty stdin (EOF) ends the worker, which
then closes its fleet. Each episode is written into DIR/episodes/.tmp-NAME-PID/ and renamed to
DIR/episodes/NAME when complete, so a killed worker leaves no half record where the runner looks.
The worker dies with the runner (PR_SET_PDEATHSIG on Linux). Logs go to stderr; stdout carries
only answers.

Backends come from the one registry (`trisar_gcs.backends`): `kinematic` builds a fresh
point-mass fleet per episode (costs nothing); `jsbsim` keeps one fleet of drone processes for
the worker's life and resets it between episodes.
"""

from __future__ import annotations

import argparse
import contextlib
import ctypes
import json
import logging
import os
import shutil
import signal
import sys
import time
from pathlib import Path
from typing import Any

from trisar_gcs.backends import BACKENDS, EpisodeFleets, StudySlot, study_backends
from trisar_gcs.control.step import warm_up
from trisar_gcs.episode.loop import control_config, run_episode
from trisar_gcs.episode.outputs import write_episode
from trisar_gcs.episode.variants import Variant
from trisar_gcs.experiments.chaos import Fault, FaultTrigger
from trisar_gcs.mission.scenario import Scenario, load_scenario

logger = logging.getLogger(__name__)

EPISODES_DIR = "episodes"
TMP_PREFIX = ".tmp-"
ATTEMPTS = 2  # an episode that fails or loses a vehicle is run again once, on a fresh fleet
_PR_SET_PDEATHSIG = 1


class EpisodeUnusable(Exception):
    """An episode ran but lost a vehicle to the infrastructure; the study does not keep it."""


class FaultStruck(Exception):
    """A chaos fault struck the episode; the study does not keep it (docs/trust.md#chaos)."""


def die_with_parent(parent_pid: int) -> None:
    """Ask Linux to SIGKILL this process when its parent dies; exit if it already has."""
    with contextlib.suppress(OSError, AttributeError):
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
    if os.getppid() != parent_pid:
        sys.exit(1)


def _attempt(
    job: dict[str, Any],
    scenario: Scenario,
    fleets: EpisodeFleets,
    backend: str,
    tmp: Path,
    *,
    trigger: FaultTrigger | None,
) -> None:
    """Run the episode into tmp; raise EpisodeUnusable if a vehicle was lost on the way, or
    FaultStruck if a chaos fault struck it."""
    shutil.rmtree(tmp, ignore_errors=True)
    with fleets.episode_fleet() as fleet:
        result = run_episode(
            scenario,
            Variant.parse(job["variant"]),
            int(job["seed"]),
            fleet,
            backend=backend,
            progress=trigger,
        )
    record = result.record
    if trigger is not None and trigger.struck_at is not None:
        raise FaultStruck(_what_the_gcs_saw(trigger, record.vehicles, record.backend_info))
    lost = [v for v, rec in record.vehicles.items() if rec.lost_at_step is not None]
    if lost:  # the study's vehicles never fail on purpose: a loss is a stalled or dead process
        raise EpisodeUnusable(f"vehicles {lost} lost mid-episode")
    write_episode(result, tmp, plot=False)


def _what_the_gcs_saw(
    trigger: FaultTrigger, vehicles: dict[str, Any], backend_info: dict[str, Any]
) -> str:
    """The failure reason of a struck episode: the fault, and whether and how the ground
    station noticed the vehicle it struck."""
    fault = trigger.fault
    head = trigger.describe()
    if fault.vehicle is None:
        return head
    agent = list(vehicles)[fault.vehicle]
    sysid = fault.vehicle + 1
    losses = [x for x in backend_info.get("losses", []) if x.get("system_id") == sysid]
    if not losses:
        return f"{head}; the ground station did not notice {agent}"
    loss = losses[0]
    step = vehicles[agent].lost_at_step
    when = f"at step {step}" if step is not None else "after the measured episode"
    return (
        f"{head}; the ground station lost {agent} {when} "
        f"({loss['reason']}, sim {loss['sim_time_s']:.1f} s) and flew the episode to its end"
    )


def run_job(
    job: dict[str, Any], scenario: Scenario, fleets: EpisodeFleets, backend: str, out_dir: Path
) -> dict[str, Any]:
    """Run one episode into a temp dir, then rename it into place; answer the runner.

    A failed or unusable attempt discards the fleet and tries again on a fresh one, once; an
    attempt a chaos fault struck is not tried again (the fault would strike again).
    """
    name = str(job["name"])
    tmp = out_dir / EPISODES_DIR / f"{TMP_PREFIX}{name}-{os.getpid()}"
    t0 = time.monotonic()
    error = ""
    attempt = 0
    while attempt < ATTEMPTS:
        attempt += 1
        trigger = FaultTrigger(Fault(**job["fault"]), fleets) if job.get("fault") else None
        try:
            _attempt(job, scenario, fleets, backend, tmp, trigger=trigger)
            os.rename(tmp, out_dir / EPISODES_DIR / name)
            error = ""
            break
        except Exception as exc:  # report any episode failure to the runner, keep serving
            struck = trigger is not None and trigger.struck_at is not None
            if isinstance(exc, FaultStruck):  # the planned outcome of a chaos fault
                logger.warning("episode %s: %s", name, exc)
                error = str(exc)
            else:
                logger.exception("episode %s, attempt %d failed", name, attempt)
                error = repr(exc)
                if struck and trigger is not None:
                    error = f"{trigger.describe()}; the episode then failed: {error}"
            shutil.rmtree(tmp, ignore_errors=True)
            fleets.discard()
            if struck:  # a chaos fault would strike again
                break
    return {
        "name": name,
        "ok": not error,
        "wall_s": time.monotonic() - t0,
        "error": error,
        "attempts": attempt,
    }


def _answer(message: dict[str, Any]) -> None:
    sys.stdout.write(json.dumps(message) + "\n")
    sys.stdout.flush()


def serve(args: argparse.Namespace) -> int:
    """Answer jobs from stdin until EOF."""
    scenario = load_scenario(args.scenario)
    study_fleets = BACKENDS[args.backend].study_fleets
    assert study_fleets is not None  # the parser offers study backends only
    slot = StudySlot(args.fleet, args.port_base, args.out / "logs", args.cpu_offset)
    fleets = study_fleets(scenario, slot)
    try:
        warm_up(control_config(scenario))  # ready means no episode waits for a compile
        _answer({"ready": True})
        for line in sys.stdin:
            if line.strip():
                _answer(run_job(json.loads(line), scenario, fleets, args.backend, args.out))
    finally:
        fleets.close()
    return 0


def _terminate(signum: int, _frame: object) -> None:
    raise SystemExit(128 + signum)


def main(argv: list[str] | None = None) -> int:
    """Entry point of `python -m trisar_gcs.experiments.worker`."""
    parser = argparse.ArgumentParser(prog="trisar-study-worker")
    parser.add_argument("--backend", choices=sorted(study_backends()), required=True)
    parser.add_argument("--scenario", type=Path, required=True)
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--fleet", required=True)
    parser.add_argument("--port-base", type=int, required=True)
    parser.add_argument("--parent-pid", type=int, required=True)
    parser.add_argument(
        "--cpu-offset",
        type=int,
        default=0,
        help="pin this worker's drones from this CPU on (workers differ)",
    )
    parser.add_argument("--log-level", default="WARNING")
    args = parser.parse_args(argv)
    die_with_parent(args.parent_pid)
    signal.signal(signal.SIGTERM, _terminate)
    logging.basicConfig(
        level=args.log_level,
        stream=sys.stderr,
        format=f"%(asctime)s %(levelname)s [{args.fleet}] %(name)s: %(message)s",
    )
    return serve(args)


if __name__ == "__main__":
    sys.exit(main())
