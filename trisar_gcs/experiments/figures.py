"""The study's figures (PNG, matplotlib Agg): the paper's Figures 3 and 4, violations per variant.

- `boxplots.png`: steps, path and energy per variant, boxes with every episode's point and the
  mean marked (a diamond), as the paper's Figure 3;
- `violations.png`: drone-drone violation-steps per variant (every episode) and the share of
  episodes with one (the paper's metric), and apart, the secondary drone-obstacle count;
- `trajectories.png`: top-down paths of a violation-free Full episode beside a No-Repulsion episode
  with a drone-drone violation, the closest approach between two vehicles starred and labelled
  (Figure 4; a drone-drone distance).
Reads the per-episode frame and the episodes' trajectories.npz; writes via temp file + rename.
Figures are bare `Figure` objects (no pyplot, no global backend switch): PNGs render with Agg.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from trisar_gcs.atomic_files import atomic_write
from trisar_gcs.experiments.analysis import CONTINUOUS, DRONE_DRONE, DRONE_OBSTACLE
from trisar_gcs.experiments.design import CELL_BY_KEY, CELLS

DPI = 110
COLOURS = {
    "full": "tab:blue",
    "no-ga": "tab:orange",
    "no-repulsion": "tab:green",
    "floor": "tab:red",
}
BOXPLOTS, VIOLATIONS, TRAJECTORIES = "boxplots.png", "violations.png", "trajectories.png"
TRAJECTORY_FILE = "trajectories.npz"


def _save(fig: Figure, path: Path) -> Path:
    return atomic_write(path, lambda f: fig.savefig(f, dpi=DPI, format="png"))


def _strip(ax: Any, frame: pd.DataFrame, metric: str, rng: np.random.Generator) -> None:
    data = [frame[frame["variant"] == c.key][metric].to_numpy(float) for c in CELLS]
    ax.boxplot(data, showfliers=False, widths=0.55, medianprops={"color": "black"})
    for k, (cell, values) in enumerate(zip(CELLS, data, strict=True), start=1):
        x = k + rng.uniform(-0.16, 0.16, size=values.size)
        ax.scatter(x, values, s=14, alpha=0.65, color=COLOURS[cell.key], zorder=3)
        if values.size:
            ax.scatter(
                [k],
                [values.mean()],
                marker="D",
                s=55,
                color="white",
                edgecolor="black",
                zorder=4,
                label="mean" if k == 1 else None,
            )
    ax.set_xticks(range(1, len(CELLS) + 1), [c.display for c in CELLS])


def boxplots(frame: pd.DataFrame, path: Path) -> Path:
    """Figure 3: steps, path and energy per variant, every episode shown, means as diamonds."""
    fig = Figure(figsize=(14.0, 4.6), layout="constrained")
    rng = np.random.default_rng(0)  # point jitter only; fixed so the figure is reproducible
    for ax, (metric, label) in zip(fig.subplots(1, 3), CONTINUOUS, strict=True):
        _strip(ax, frame, metric, rng)
        ax.set_title(label)
        ax.grid(axis="y", alpha=0.3)
    fig.axes[0].legend(loc="upper right")
    fig.suptitle(
        f"Per-episode efficiency metrics (n = {len(frame)} episodes; boxes: IQR and "
        "median, diamonds: mean, points: every episode)"
    )
    return _save(fig, path)


def violations(frame: pd.DataFrame, path: Path) -> Path:
    """Write violations_figure(frame) to path."""
    return _save(violations_figure(frame), path)


def violations_figure(frame: pd.DataFrame) -> Figure:
    """Drone-drone violation-steps per variant and episodes with one; drone-obstacle apart.

    The first two panels are the paper's metric; the third, the secondary drone-obstacle count,
    has its own axis so it cannot hide the drone-drone one.
    """
    fig = Figure(figsize=(15.0, 4.4), layout="constrained")
    left, middle, right = fig.subplots(1, 3)
    _strip(left, frame, DRONE_DRONE, np.random.default_rng(1))
    left.set_title("Violation-steps per episode (drone-drone, the paper's metric)")
    _strip(right, frame, DRONE_OBSTACLE, np.random.default_rng(2))
    right.set_title("Secondary: drone-obstacle violation-steps per episode")
    for ax in (left, right):
        ax.grid(axis="y", alpha=0.3)
    subs = [frame[frame["variant"] == c.key] for c in CELLS]
    with_one = [int((sub[DRONE_DRONE] > 0).sum()) for sub in subs]
    shares = [
        100.0 * k / len(sub) if len(sub) else 0.0 for k, sub in zip(with_one, subs, strict=True)
    ]
    bars = middle.bar([c.display for c in CELLS], shares, color=[COLOURS[c.key] for c in CELLS])
    for bar, k, sub in zip(bars, with_one, subs, strict=True):
        middle.annotate(
            f"{k}/{len(sub)}",
            (bar.get_x() + bar.get_width() / 2, bar.get_height()),
            ha="center",
            va="bottom",
            fontsize=9,
        )
    middle.set_ylim(0, 115)
    middle.set_ylabel("episodes with ≥ 1 drone-drone violation (%)")
    middle.set_title("Episodes with at least one violation (drone-drone)")
    return fig


@dataclass(frozen=True, slots=True)
class ClosestApproach:
    """The smallest separation between two vehicles over an episode."""

    distance_m: float
    step: int
    vehicles: tuple[int, int]


def closest_approach(pos_enu_m: np.ndarray, alive: np.ndarray | None = None) -> ClosestApproach:
    """Closest pair over all rows of pos_enu_m (S, N, 3); dead vehicles are ignored."""
    diff = pos_enu_m[:, :, None, :] - pos_enu_m[:, None, :, :]
    dist = np.sqrt(np.einsum("snmk,snmk->snm", diff, diff))
    n = pos_enu_m.shape[1]
    dist[:, np.arange(n), np.arange(n)] = np.inf
    if alive is not None:
        both = alive[:, :, None] & alive[:, None, :]
        dist = np.where(both, dist, np.inf)
    s, i, j = np.unravel_index(int(np.argmin(dist)), dist.shape)
    return ClosestApproach(float(dist[s, i, j]), int(s), (int(min(i, j)), int(max(i, j))))


def _pick(frame: pd.DataFrame, variant: str, violation: bool) -> pd.Series | None:
    """The episode of a variant with fewest (or most) drone-drone violation-steps.

    Ties go to fewer drone-obstacle violation-steps, then the lower seed.
    """
    sub = frame[frame["variant"] == variant]
    if sub.empty:
        return None
    keys = [DRONE_DRONE, DRONE_OBSTACLE, "seed"]
    ascending = [not violation, True, True]
    return sub.sort_values(keys, ascending=ascending).iloc[0]


def _draw_paths(ax: Any, data: Any, obstacles: list[tuple[Any, Any]], title: str) -> None:
    pos, ids = data["pos_enu_m"], [str(v) for v in data["vehicle_ids"]]
    for lo, hi in obstacles:
        ax.add_patch(Rectangle((lo[0], lo[1]), hi[0] - lo[0], hi[1] - lo[1], color="0.8", zorder=0))
    tgt = data["target_pos_enu_m"]
    ax.scatter(tgt[:, 0], tgt[:, 1], marker="x", color="black", s=40, label="targets", zorder=2)
    for k, vid in enumerate(ids):
        line = ax.plot(pos[:, k, 0], pos[:, k, 1], lw=1.2, label=vid)[0]
        ax.scatter(pos[0, k, 0], pos[0, k, 1], marker="o", s=30, color=line.get_color())
        ax.scatter(pos[-1, k, 0], pos[-1, k, 1], marker="s", s=30, color=line.get_color())
    ca = closest_approach(pos, data["alive"])
    a, b = ca.vehicles
    pts = pos[ca.step, [a, b], :2]
    ax.scatter(pts[:, 0], pts[:, 1], marker="*", s=220, color="gold", edgecolor="black", zorder=5)
    ax.annotate(
        f"{ids[a]}–{ids[b]}: {ca.distance_m:.3f} m at step {ca.step}",
        tuple(pts.mean(axis=0)),
        xytext=(10, -18),
        textcoords="offset points",
        fontsize=9,
        bbox={"boxstyle": "round", "fc": "white", "alpha": 0.85},
    )
    ax.set_title(title)
    ax.set_aspect("equal")
    ax.set_xlabel("x east (m)")
    ax.set_ylabel("y north (m)")
    ax.grid(alpha=0.3)


def trajectories(
    frame: pd.DataFrame,
    episodes_dir: Path,
    names: dict[tuple[str, int], str],
    obstacles: list[tuple[Any, Any]],
    path: Path,
) -> Path | None:
    """Figure 4: a violation-free Full episode beside a No-Repulsion episode with a violation.

    names maps (variant, seed) to the episode's directory name; None if no episode qualifies.
    """
    picks = [("full", False), ("no-repulsion", True)]
    rows = [_pick(frame, v, viol) for v, viol in picks]
    if any(r is None for r in rows):
        return None
    fig = Figure(figsize=(14.0, 6.6), layout="constrained")
    for ax, row in zip(fig.subplots(1, 2), rows, strict=True):
        assert row is not None
        with np.load(
            episodes_dir / names[(row["variant"], int(row["seed"]))] / TRAJECTORY_FILE
        ) as data:
            title = (
                f"{CELL_BY_KEY[row['variant']].display}, seed {int(row['seed'])}\n"
                f"{int(row[DRONE_DRONE])} drone-drone violation-steps "
                f"(secondary: {int(row[DRONE_OBSTACLE])} drone-obstacle)"
            )
            _draw_paths(ax, data, obstacles, title)
    fig.axes[0].legend(loc="upper left", fontsize=8)
    fig.suptitle("Top-down trajectories (circles: start, squares: end, star: closest approach)")
    return _save(fig, path)
