"""Wall time per study episode: a JSBSim fleet reset between episodes vs started per episode.

The study runner keeps one fleet of drone processes per worker and resets it through sim/reset;
the baseline is what a runner without reset must do, start the 5 drone processes (and the ground
side) for every episode. Kinematic episodes (point masses, in-process) are shown for scale. Each
row runs the same seeds through the same episode loop on one core (one worker), metropolis,
variant Full; the first reused-fleet episode pays the start-up and is reported apart.

    python -m benchmarks.ablation [--episodes 5] [--json]
"""

from __future__ import annotations

import time
from typing import Any

from benchmarks._common import emit, parser, print_table, stats_ms
from trisar_fleet.contract.free_ports import free_mavlink_block
from trisar_fleet.contract.personality import Personality
from trisar_gcs.backends import EpisodeFleets
from trisar_gcs.episode.kinematic import KinematicFleets
from trisar_gcs.episode.loop import run_episode
from trisar_gcs.episode.variants import Variant
from trisar_gcs.experiments.jsbsim_fleets import JsbsimFleets
from trisar_gcs.mission.scenario import Scenario, default_scenario_path, load_scenario

STUDY_EPISODES = 120  # 4 variants x 30


def _episodes(scenario: Scenario, fleets: EpisodeFleets, seeds: range) -> list[int]:
    out = []
    for seed in seeds:
        t0 = time.perf_counter_ns()
        with fleets.episode_fleet() as fleet:
            run_episode(scenario, Variant.FULL, seed, fleet, backend="bench")
        out.append(time.perf_counter_ns() - t0)
    return out


def _jsbsim(scenario: Scenario, name: str) -> JsbsimFleets:
    return JsbsimFleets(
        scenario, name, free_mavlink_block(len(scenario.agents), Personality.ARDUCOPTER)
    )


def measure(episodes: int) -> dict[str, Any]:
    """Time every way of running `episodes` episodes; return the rows."""
    scenario = load_scenario(default_scenario_path())
    seeds = range(1, episodes + 1)
    kin = KinematicFleets(scenario)
    _episodes(scenario, kin, range(1))  # warm-up (imports, caches)
    kinematic = _episodes(scenario, kin, seeds)
    reused = _jsbsim(scenario, "benchreuse")
    try:
        first = _episodes(scenario, reused, range(0, 1))
        reset = _episodes(scenario, reused, seeds)
    finally:
        reused.close()
    fresh = []
    for seed in seeds:
        fleets = _jsbsim(scenario, f"benchfresh{seed}")
        try:
            t0 = time.perf_counter_ns()
            _episodes(scenario, fleets, range(seed, seed + 1))
            fresh.append(time.perf_counter_ns() - t0)
        finally:
            t1 = time.perf_counter_ns()
            fleets.close()
            fresh[-1] += time.perf_counter_ns() - t1
    return {
        "episodes": episodes,
        "kinematic": stats_ms(kinematic),
        "jsbsim_first_with_startup": stats_ms(first),
        "jsbsim_reset": stats_ms(reset),
        "jsbsim_fresh_fleet": stats_ms(fresh),
    }


def show(r: dict[str, Any]) -> None:
    """Print the table."""
    rows = []
    for key, label in (
        ("kinematic", "kinematic, in-process"),
        ("jsbsim_reset", "JSBSim, fleet reset per episode (ours)"),
        ("jsbsim_fresh_fleet", "JSBSim, fleet started per episode (baseline)"),
        ("jsbsim_first_with_startup", "JSBSim, first episode incl. start-up"),
    ):
        s = r[key]
        study = "-" if key.endswith("startup") else s["median_ms"] * STUDY_EPISODES / 1e3 / 60
        rows.append((label, s["n"], s["median_ms"] / 1e3, s["p95_ms"] / 1e3, study))
    speedup = r["jsbsim_fresh_fleet"]["median_ms"] / r["jsbsim_reset"]["median_ms"]
    print_table(
        "Wall time per episode (metropolis, Full, one worker)",
        ("way", "n", "median s", "p95 s", "4x30 study, 1 worker (min)"),
        rows,
    )
    print(f"\nreset vs fresh fleet: {speedup:.2f}x faster per episode")


def main() -> None:
    """Entry point."""
    p = parser(__doc__.splitlines()[0])
    p.add_argument("--episodes", type=int, default=5, help="episodes per way (default 5)")
    args = p.parse_args()
    emit(args.json, measure(args.episodes), show)


if __name__ == "__main__":
    main()
