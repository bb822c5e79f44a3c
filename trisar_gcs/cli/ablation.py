"""`trisar ablation`: the paper's 2 x 2 study, re-runnable from one master seed, resumable.

Runs Full, No-GA, No-Repulsion and Floor for n episodes each on J parallel fleets, then writes
summary.csv, report.md (with the paper's table beside ours) and the figures into DIR. Re-running
the same command skips the episodes already recorded; a killed run loses no finished episode.
"""

from __future__ import annotations

import argparse
import re
import shlex
import sys
from pathlib import Path

from trisar_fleet.contract import argtypes
from trisar_gcs.backends import DEFAULT_BACKEND, study_backends

_SCHEDULER = re.compile(r"(tcp|tls)://(\[[0-9a-fA-F:.]+\]|[^\s:/\[\]]+):\d{1,5}")


def scheduler_address(text: str) -> str:
    """A Dask scheduler's address, tcp://HOST:PORT (or tls://), checked before anything runs."""
    if not _SCHEDULER.fullmatch(text):
        raise argparse.ArgumentTypeError(f"{text!r} is not a scheduler address tcp://HOST:PORT")
    return text


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register the subcommand."""
    parser = sub.add_parser(
        "ablation",
        help="run the 2 x 2 ablation study and write its report",
        description=__doc__,
        epilog="example: trisar ablation --episodes 30 --jobs 2 --out study/",
    )
    parser.add_argument(
        "--episodes",
        type=argtypes.positive_int,
        default=30,
        help="episodes per variant (default %(default)s)",
    )
    parser.add_argument(
        "--design",
        choices=("paper", "extended"),
        default="paper",
        help="paper: the 2 x 2 (ga, greedy) x (repulsion, off); extended: allocator {greedy, ga, "
        "ga-tour, auction, cbba} x avoidance {off, repulsion, orca}, plus extended.md "
        "(default %(default)s)",
    )
    parser.add_argument(
        "--jobs",
        type=argtypes.positive_int,
        default=None,
        help="parallel fleets (default: the number of CPUs)",
    )
    parser.add_argument(
        "--backend",
        choices=sorted(study_backends()),
        default=DEFAULT_BACKEND,
        help="; ".join(f"{b.name}: {b.help}" for b in study_backends().values())
        + " (default %(default)s)",
    )
    parser.add_argument(
        "--scenario", type=Path, default=None, help="mission file (default: the paper's metropolis)"
    )
    parser.add_argument(
        "--seed",
        type=argtypes.seed,
        default=None,
        help="master seed every episode's seed derives from (default 20240601)",
    )
    parser.add_argument(
        "--out", type=Path, default=Path("ablation"), help="output directory (default %(default)s)"
    )
    parser.add_argument(
        "--dask-scheduler",
        metavar="tcp://HOST:PORT",
        type=scheduler_address,
        default=None,
        help="run the episodes on this running Dask cluster, one fleet per Dask worker "
        "(needs the dask extra; docs/dask.md); --jobs is then unused",
    )
    parser.add_argument(
        "--chaos",
        metavar="SHARE",
        type=argtypes.float_in(0.0, 1.0, name="share"),
        default=0.0,
        help="fault this share of the episodes on purpose (mid-episode their worker is killed or "
        "hangs, or on jsbsim one drone is killed or hangs or its link is cut; drawn from --seed, "
        "listed in study.json); each is left in failures/ with its reason and a re-run without "
        "--chaos runs exactly those (docs/trust.md)",
    )
    parser.add_argument(
        "--episode-timeout",
        metavar="S",
        type=argtypes.positive_float,
        default=None,
        help="retire a worker whose episode takes longer as hung (default: the backend's, "
        "120 s kinematic, 900 s jsbsim)",
    )
    parser.add_argument(
        "--report-only",
        action="store_true",
        help="write summary, report and figures from the records in DIR; run none",
    )
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Run or resume the study, then write its outputs; 1 if any episode failed."""
    import json
    import os
    import time

    from trisar_gcs.experiments.outputs import write_outputs
    from trisar_gcs.experiments.report import ReportMeta
    from trisar_gcs.experiments.runner import MANIFEST, StudyConfig, run_study
    from trisar_gcs.experiments.seeds import DEFAULT_MASTER_SEED
    from trisar_gcs.mission.scenario import default_scenario_path, load_scenario

    t0 = time.monotonic()
    scenario_path = (args.scenario or default_scenario_path()).resolve()
    scenario = load_scenario(scenario_path)
    if args.episodes < 1 or (args.jobs is not None and args.jobs < 1):
        print("trisar ablation: --episodes and --jobs must be >= 1", file=sys.stderr)
        return 2
    if args.chaos > 0 and args.dask_scheduler:
        print(
            "trisar ablation: --chaos runs on local workers only, not --dask-scheduler",
            file=sys.stderr,
        )
        return 2
    seed = DEFAULT_MASTER_SEED if args.seed is None else args.seed
    backend = args.backend
    manifest = args.out / MANIFEST
    if args.report_only and manifest.is_file():  # describe the study that is there
        recorded = json.loads(manifest.read_text(encoding="utf-8"))
        seed, backend = int(recorded["master_seed"]), str(recorded["backend"])
        args.design = str(recorded.get("design", "paper"))
    config = StudyConfig(
        scenario_path,
        args.out.resolve(),
        args.episodes,
        args.jobs or os.cpu_count() or 1,
        backend,
        seed,
        n_agents=len(scenario.agents),
        design=args.design,
        dask_scheduler=args.dask_scheduler,
        chaos=args.chaos,
        episode_timeout_s=args.episode_timeout,
    )
    failed: list[str] = []
    if not args.report_only:
        outcome = run_study(config, scenario.sha256)
        failed = outcome.failed
        print(
            f"episodes: {outcome.planned} planned, {outcome.skipped} already recorded, "
            f"{outcome.ran} run, {len(failed)} failed, {outcome.wall_s:.1f} s"
        )
    meta = ReportMeta(
        backend,
        str(scenario_path),
        scenario.sha256,
        seed,
        args.episodes,
        command=shlex.join(
            [
                "trisar",
                "ablation",
                "--episodes",
                str(args.episodes),
                "--design",
                args.design,
                "--backend",
                backend,
                "--seed",
                str(seed),
                "--scenario",
                str(scenario_path),
            ]
        ),
        wall_time_s=None if args.report_only else time.monotonic() - t0,
        design=args.design,
    )
    for path in write_outputs(config.out_dir, scenario, meta):
        print(f"wrote {path}")
    if failed:
        print(
            f"trisar ablation: {len(failed)} episodes failed: {', '.join(failed[:5])}"
            " (re-run the same command to retry them)",
            file=sys.stderr,
        )
        return 1
    return 0
