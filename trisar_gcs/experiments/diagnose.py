"""Why violations happen: every close encounter of an episode, with the avoidance terms before it.

Reads an episode's trajectories (both backends record the same arrays) and rebuilds, per control
step, what the paper's avoidance saw: the separation and closing speed of the pair, the repulsion
each agent got (the paper's equation from the recorded positions, as the controller computes it),
whether the pair was within the PSO penalty's reach (d_safe + v_max dt), and whether the step the
agent actually flew would have been penalised against the neighbour's position *now* (what the
PSO scores) or against where the neighbour went (what the metric counts). An encounter is a
maximal run of consecutive steps in which a pair is closer than d_safe; obstacle encounters are
runs inside a d_safe-inflated box. Pure except `main`, which reads a study's episode folders.

Run: ``python -m trisar_gcs.experiments.diagnose STUDY_DIR [--window 10] [--json]``.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from trisar_gcs.control.geometry import BoxArrays, inside_boxes, nearest_box_points, norms
from trisar_gcs.control.params import AvoidanceParams
from trisar_gcs.control.repulsion import repulsion_velocities
from trisar_gcs.episode.record import RECORD_NAME, TRAJECTORIES_NAME, read_record
from trisar_gcs.mission.scenario import Scenario, load_scenario

DEFAULT_WINDOW_STEPS = 10


@dataclass(frozen=True, slots=True)
class PairStep:
    """The avoidance terms of one pair (i, j) at one step k (flying from k to k + 1)."""

    step: int
    separation_m: float
    closing_speed_m_s: float  # -d|p_i - p_j|/dt from the recorded velocities; > 0 approaching
    repulsion_m_s: tuple[float, float]  # |r_i|, |r_j|: the paper's term from positions at k
    in_penalty_reach: bool  # d < d_safe + v_max dt: the PSO could penalise this pair at all
    penalised_vs_now: tuple[bool, bool]  # |p_i(k+1) - p_j(k)| < d_safe: what the PSO scores
    penalised_vs_next: tuple[bool, bool]  # |p_i(k+1) - p_j(k+1)| < d_safe: what is counted


@dataclass(frozen=True, slots=True)
class PairEncounter:
    """A run of consecutive steps in which two vehicles are closer than d_safe."""

    vehicles: tuple[str, str]
    first_step: int
    last_step: int
    closest_m: float
    closest_step: int
    relative_speed_m_s: float  # |v_i - v_j| at the closest step
    before: tuple[PairStep, ...]  # the window of steps up to and including the first step


@dataclass(frozen=True, slots=True)
class ObstacleEncounter:
    """A run of consecutive steps in which one vehicle is inside an obstacle's inflated box."""

    vehicle: str
    obstacle: str
    first_step: int
    last_step: int
    deepest_m: float  # largest depth inside the inflated box (d_safe - distance to the box)
    closest_to_box_m: float  # smallest distance to the (uninflated) box
    speed_m_s: float  # mean speed over the run
    repulsion_m_s: float  # mean |r| from this box over the run (the paper's term)


@dataclass(frozen=True, slots=True)
class EpisodeDiagnosis:
    """Every encounter of one episode."""

    name: str
    variant: str
    seed: int
    pairs: tuple[PairEncounter, ...]
    obstacles: tuple[ObstacleEncounter, ...]


@dataclass(frozen=True, slots=True)
class Flight:
    """Recorded trajectories: ids (N,), pos_enu_m and vel_enu_m_s (S, N, 3), alive (S, N)."""

    ids: tuple[str, ...]
    pos_enu_m: np.ndarray
    vel_enu_m_s: np.ndarray
    alive: np.ndarray

    @classmethod
    def read(cls, episode_dir: Path) -> Flight:
        """Read an episode folder's trajectories.npz."""
        with np.load(episode_dir / TRAJECTORIES_NAME) as t:
            ids = tuple(str(v) for v in t["vehicle_ids"])
            return cls(ids, t["pos_enu_m"], t["vel_enu_m_s"], t["alive"])


def _runs(flags: np.ndarray) -> list[tuple[int, int]]:
    """Return (first, last) of every run of True in a 1-D bool array."""
    padded = np.concatenate([[False], flags, [False]]).astype(np.int8)
    edges = np.flatnonzero(np.diff(padded))
    return [(int(a), int(b) - 1) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def _pair_step(
    k: int, pair: tuple[int, int], f: Flight, push: np.ndarray, *, reach: float, d: float
) -> PairStep:
    i, j = pair
    pos, vel = f.pos_enu_m, f.vel_enu_m_s
    rel = pos[k, i] - pos[k, j]
    dist = float(norms(rel))
    closing = -float(np.dot(rel, vel[k, i] - vel[k, j])) / max(dist, 1e-9)
    nxt = min(k + 1, pos.shape[0] - 1)
    return PairStep(
        step=k,
        separation_m=dist,
        closing_speed_m_s=closing,
        repulsion_m_s=(float(norms(push[k, i])), float(norms(push[k, j]))),
        in_penalty_reach=dist < reach,
        penalised_vs_now=(
            bool(norms(pos[nxt, i] - pos[k, j]) < d),
            bool(norms(pos[nxt, j] - pos[k, i]) < d),
        ),
        penalised_vs_next=(bool(norms(pos[nxt, i] - pos[nxt, j]) < d),) * 2,
    )


def pair_encounters(
    f: Flight,
    boxes: BoxArrays,
    avoidance: AvoidanceParams,
    *,
    penalty_reach_m: float,
    window: int = DEFAULT_WINDOW_STEPS,
) -> tuple[PairEncounter, ...]:
    """Return every drone-drone encounter of a flight, with `window` steps before each."""
    d = avoidance.d_safe_m
    pos = f.pos_enu_m
    diff = pos[:, :, None, :] - pos[:, None, :, :]
    dist = np.sqrt(np.vecdot(diff, diff))
    push = np.stack([repulsion_velocities(p, boxes, avoidance) for p in pos])
    out = []
    n = len(f.ids)
    for i in range(n):
        for j in range(i + 1, n):
            close = (dist[:, i, j] < d) & f.alive[:, i] & f.alive[:, j]
            for first, last in _runs(close):
                k = first + int(np.argmin(dist[first : last + 1, i, j]))
                steps = range(max(0, first - window), first + 1)
                out.append(
                    PairEncounter(
                        vehicles=(f.ids[i], f.ids[j]),
                        first_step=first,
                        last_step=last,
                        closest_m=float(dist[k, i, j]),
                        closest_step=k,
                        relative_speed_m_s=float(norms(f.vel_enu_m_s[k, i] - f.vel_enu_m_s[k, j])),
                        before=tuple(
                            _pair_step(s, (i, j), f, push, reach=penalty_reach_m, d=d)
                            for s in steps
                        ),
                    )
                )
    return tuple(sorted(out, key=lambda e: e.first_step))


def obstacle_encounters(
    f: Flight, names: tuple[str, ...], boxes: BoxArrays, avoidance: AvoidanceParams
) -> tuple[ObstacleEncounter, ...]:
    """Return every run of a vehicle inside a d_safe-inflated box."""
    d = avoidance.d_safe_m
    inside = inside_boxes(f.pos_enu_m, boxes, d) & f.alive[..., None]  # (S, N, M)
    out = []
    for i, m in zip(*np.nonzero(inside.any(axis=0)), strict=True):
        for first, last in _runs(inside[:, i, m]):
            p = f.pos_enu_m[first : last + 1, i]
            gap = norms(p - nearest_box_points(p, boxes)[:, m])
            speed = norms(f.vel_enu_m_s[first : last + 1, i])
            push = np.where(gap < d, avoidance.k_rep_m_s * (d - gap) / d, 0.0)
            out.append(
                ObstacleEncounter(
                    f.ids[i],
                    names[m],
                    first,
                    last,
                    float(d - gap.min()),
                    float(gap.min()),
                    float(speed.mean()),
                    float(push.mean()),
                )
            )
    return tuple(sorted(out, key=lambda e: e.first_step))


def diagnose_episode(
    episode_dir: Path, scenario: Scenario, window: int = DEFAULT_WINDOW_STEPS
) -> EpisodeDiagnosis:
    """Diagnose one episode folder (episode.json + trajectories.npz) flown on scenario."""
    record = read_record(episode_dir)
    flight = Flight.read(episode_dir)
    boxes = BoxArrays.from_corners((b.min_enu_m, b.max_enu_m) for b in scenario.obstacles)
    avoidance = scenario.avoidance
    reach = avoidance.d_safe_m + scenario.thresholds.v_max_m_s * scenario.thresholds.dt_s
    names = tuple(b.name for b in scenario.obstacles)
    return EpisodeDiagnosis(
        episode_dir.name,
        str(record["variant"]),
        int(record["seed"]),
        pair_encounters(flight, boxes, avoidance, penalty_reach_m=reach, window=window),
        obstacle_encounters(flight, names, boxes, avoidance),
    )


def encounter_line(e: PairEncounter) -> str:
    """One line per encounter: pair, steps, closest approach, speeds, what avoidance saw."""
    prior = e.before[:-1]
    entry = prior[-1] if prior else e.before[-1]  # the last step outside d_safe
    penalised = sum(any(s.penalised_vs_now) for s in prior)
    rep = max(max(s.repulsion_m_s) for s in e.before)
    return (
        f"{e.vehicles[0]}-{e.vehicles[1]} steps {e.first_step}-{e.last_step}: closest "
        f"{e.closest_m:.2f} m at {e.closest_step}, |v_i - v_j| {e.relative_speed_m_s:.1f} m/s; "
        f"one step before: gap {entry.separation_m:.2f} m, closing {entry.closing_speed_m_s:.1f} "
        f"m/s; in PSO penalty reach {sum(s.in_penalty_reach for s in prior)} of {len(prior)} "
        f"steps before, flown step penalised vs neighbour-now {penalised}x, vs neighbour-next "
        f"{sum(s.penalised_vs_next[0] for s in prior)}x; max repulsion {rep:.2f} m/s"
    )


def obstacle_line(o: ObstacleEncounter) -> str:
    """One line per obstacle encounter."""
    return (
        f"{o.vehicle} in {o.obstacle} (inflated) steps {o.first_step}-{o.last_step}: "
        f"{o.closest_to_box_m:.2f} m from the box, {o.speed_m_s:.1f} m/s, "
        f"mean repulsion {o.repulsion_m_s:.2f} m/s"
    )


def render_diagnosis(diagnoses: list[EpisodeDiagnosis]) -> str:
    """Return the text report: totals, then every episode with an encounter, line by line."""
    pairs = [e for d in diagnoses for e in d.pairs]
    lines = [
        f"{len(diagnoses)} episodes; {sum(bool(d.pairs) for d in diagnoses)} with a drone-drone "
        f"encounter ({len(pairs)} encounters), {sum(bool(d.obstacles) for d in diagnoses)} with "
        "an obstacle encounter",
    ]
    if pairs:
        jump = [e for e in pairs if len(e.before) > 1 and e.before[-2].separation_m >= 2.5]
        lines.append(
            f"closest approach median {np.median([e.closest_m for e in pairs]):.2f} m, "
            f"|v_i - v_j| median {np.median([e.relative_speed_m_s for e in pairs]):.1f} m/s; "
            f"{len(jump)} of {len(pairs)} entered d_safe from outside it within one step"
        )
    for d in diagnoses:
        if d.pairs or d.obstacles:
            lines.append(f"{d.name} ({d.variant}, seed {d.seed}):")
            lines += ["  " + encounter_line(e) for e in d.pairs]
            lines += ["  " + obstacle_line(o) for o in d.obstacles]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    """Write the report (or --json, one object per episode) of every episode of a study."""
    parser = argparse.ArgumentParser(prog="python -m trisar_gcs.experiments.diagnose")
    parser.add_argument("study", type=Path, help="study folder (with study.json and episodes/)")
    parser.add_argument("--window", type=int, default=DEFAULT_WINDOW_STEPS, help="steps before")
    parser.add_argument("--scenario", type=Path, default=None, help="default: study.json's")
    parser.add_argument("--json", action="store_true", help="one JSON object per episode")
    args = parser.parse_args(argv)
    manifest = json.loads((args.study / "study.json").read_text(encoding="utf-8"))
    scenario = load_scenario(args.scenario or manifest["scenario"])
    diagnoses = [
        diagnose_episode(ep, scenario, args.window)
        for ep in sorted((args.study / "episodes").iterdir())
        if not ep.name.startswith(".") and (ep / RECORD_NAME).is_file()
    ]
    if args.json:
        sys.stdout.write("".join(json.dumps(asdict(d)) + "\n" for d in diagnoses))
    else:
        sys.stdout.write(render_diagnosis(diagnoses))
    return 0


if __name__ == "__main__":
    sys.exit(main())
