"""`trisar run`: fly one episode of a scenario as one ablation variant and write its record.

Writes DIR/episode.json (the record), DIR/trajectories.npz and DIR/trajectory.png, prints a
one-line summary on stdout and progress on stderr. Backends come from the one registry,
`trisar_gcs.backends` (each backend's options appear under its own argument group).
"""

from __future__ import annotations

import argparse
import threading
from pathlib import Path
from typing import TYPE_CHECKING, Any

from trisar_fleet.contract import argtypes
from trisar_gcs.backends import BACKENDS, DEFAULT_BACKEND, launching_backends

if TYPE_CHECKING:
    from trisar_gcs.mission.scenario import Scenario

DEFAULT_SEED = 1
DEFAULT_OUT_ROOT = Path("runs")
COMPILE_NOTICE_S = 1.0  # loading the cached loops takes well under this; a compile, seconds


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register the subcommand and every backend's options."""
    from trisar_gcs.allocation.registry import ALLOCATORS
    from trisar_gcs.control.registry import CONTROLLERS
    from trisar_gcs.episode.variants import DEFAULT_VARIANT, variant_names

    parser = sub.add_parser(
        "run",
        help="fly one episode and write its record",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="example: trisar run --backend kinematic --variant no-ga --avoidance orca --seed 7",
    )
    backends = launching_backends()
    parser.add_argument(
        "--backend",
        choices=sorted(backends),
        default=DEFAULT_BACKEND,
        help="; ".join(f"{b.name}: {b.help}" for b in backends.values()) + " (default %(default)s)",
    )
    parser.add_argument(
        "--scenario",
        type=Path,
        default=None,
        metavar="FILE",
        help="mission file (TOML; default the shipped metropolis)",
    )
    parser.add_argument(
        "--variant",
        choices=variant_names(),
        default=DEFAULT_VARIANT,
        help="the paper's ablation cell (full, no-ga, no-repulsion, floor) or any registered "
        "ALLOCATOR+AVOIDANCE (default %(default)s)",
    )
    parser.add_argument(
        "--allocator",
        choices=sorted(ALLOCATORS),
        default=None,
        help="fly this allocator instead of --variant's; "
        + "; ".join(f"{a.name}: {a.help}" for a in ALLOCATORS.values()),
    )
    parser.add_argument(
        "--avoidance",
        choices=sorted(CONTROLLERS),
        default=None,
        help="fly this avoidance level instead of --variant's; "
        + "; ".join(f"{c.name}: {c.help}" for c in CONTROLLERS.values()),
    )
    parser.add_argument(
        "--seed",
        type=argtypes.seed,
        default=DEFAULT_SEED,
        help="episode seed: jitter, GA and PSO draws (default %(default)s)",
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=None,
        metavar="DIR",
        help=f"output directory (default {DEFAULT_OUT_ROOT}/SCENARIO-VARIANT-sSEED)",
    )
    parser.add_argument("--no-plot", action="store_true", help="skip the PNG (default: draw it)")
    for b in backends.values():
        if b.add_arguments is not None:
            b.add_arguments(parser.add_argument_group(f"{b.name} backend"))
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Load the scenario, open the backend's fleet, fly, write, summarise."""
    from trisar_gcs.cli._episode_progress import episode_progress
    from trisar_gcs.episode.loop import run_episode
    from trisar_gcs.episode.outputs import write_episode
    from trisar_gcs.episode.variants import Variant
    from trisar_gcs.mission.scenario import default_scenario_path, load_scenario

    scenario = load_scenario(args.scenario or default_scenario_path())
    base = Variant.parse(args.variant)
    variant = Variant(args.allocator or base.allocator, args.avoidance or base.avoidance)
    out = args.out or DEFAULT_OUT_ROOT / f"{scenario.name}-{variant.name}-s{args.seed}"
    args.out_dir = out  # backends may write beside the record (tlogs)
    backend = BACKENDS[args.backend]
    quiet = getattr(args, "quiet", False)
    _warm_up(scenario, quiet)
    with (
        backend.open_fleet(args, scenario) as fleet,
        episode_progress(quiet, scenario.thresholds.max_steps) as progress,
    ):
        result = run_episode(
            scenario, variant, args.seed, fleet, backend=backend.name, progress=progress
        )
    path = write_episode(result, out, plot=not args.no_plot)
    print(summary_line(result.record.to_dict(), path))
    return 0


def _warm_up(scenario: Scenario, quiet: bool) -> None:
    """Compile or load the control step's loops before any fleet starts.

    The first run after an install compiles them for some seconds; done inside the episode,
    launched drones would wait for their first tick through it, warning that the clock is
    silent. A line says so when it takes that long (docs/scaling.md#the-control-step-compiled).
    """
    from trisar_gcs.control.step import warm_up
    from trisar_gcs.episode.loop import control_config
    from trisar_gcs.progress import note

    notice = threading.Timer(
        COMPILE_NOTICE_S,
        note,
        ("compiling the control step's loops (the first run after an install; cached after)",),
    )
    if not quiet:
        notice.start()
    try:
        warm_up(control_config(scenario))
    finally:
        notice.cancel()


def summary_line(rec: dict[str, Any], path: Path) -> str:
    """Return the one-line summary of an episode record."""
    v, a = rec["violations"], rec["allocation"]
    state = "completed" if rec["completed"] else "NOT completed"
    return (
        f"{rec['scenario']['name']} {rec['variant']} seed {rec['seed']} ({rec['backend']}): "
        f"{state} in {rec['steps']} steps, path {rec['path_length_m']:.1f} m, "
        f"energy {rec['energy_pct']:.1f} %, violations {v['drone_drone']} drone-drone / "
        f"{v['drone_obstacle']} drone-obstacle, {a['allocator']} cost {a['cost']:.2f} "
        f"({a['generations']} gen, {a['time_ms']:.1f} ms) -> {path}"
    )
