"""The trajectory plot of one episode: top-down paths over the obstacles and targets, and altitude.

matplotlib's object API (no pyplot, no display); imported only when a plot is written.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from trisar_gcs.atomic_files import atomic_write

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from trisar_gcs.episode.result import EpisodeResult

FIGSIZE_IN = (13.0, 6.0)
DPI = 110
MARGIN_M = 8.0
LEGEND_ROWS = 8  # more agents than this: two legend columns
LABELLED_BOXES = 6  # more obstacles than this: no name labels (they would clutter)


def plot_episode(result: EpisodeResult, path: Path) -> Path:
    """Draw the episode into a PNG at path (written via a temp name, then renamed)."""
    from matplotlib.figure import Figure  # no pyplot: no global state, Agg canvas for PNG

    fig = Figure(figsize=FIGSIZE_IN, dpi=DPI, layout="constrained")
    top, alt = fig.subplots(1, 2, width_ratios=(1.15, 1.0))
    _draw_obstacles(top, result)
    _draw_paths(top, alt, result)
    _draw_targets(top, result)
    tr = result.trajectories
    extent = np.abs(
        np.concatenate([tr["pos_enu_m"][..., :2].reshape(-1, 2), tr["target_pos_enu_m"][:, :2]])
    )
    lim = float(extent.max()) + MARGIN_M
    top.set(
        xlim=(-lim, lim),
        ylim=(-lim, lim),
        aspect="equal",
        xlabel="x east (m)",
        ylabel="y north (m)",
    )
    top.set_title(
        "top-down: o start, s end (hollow = lost), ^ relay station, * target (gold = reached)",
        fontsize=9,
    )
    top.grid(alpha=0.3)
    alt.legend(loc="best", fontsize=8, ncol=1 if len(result.scenario.agents) <= LEGEND_ROWS else 2)
    alt.set(xlabel="time since start (s)", ylabel="altitude z (m)", title="altitude")
    alt.grid(alpha=0.3)
    rec = result.record
    v = rec.violations
    fig.suptitle(
        f"{rec.scenario.name}  variant {rec.variant}  seed {rec.seed}  backend {rec.backend}\n"
        f"{'completed' if rec.completed else 'NOT completed'} in {rec.steps} steps, "
        f"path {rec.path_length_m:.1f} m, energy {rec.energy_pct:.1f} %, "
        f"violations {v['drone_drone']} drone-drone / {v['drone_obstacle']} drone-obstacle"
    )
    return atomic_write(path, lambda f: fig.savefig(f, format="png"))


def _draw_obstacles(top: Axes, result: EpisodeResult) -> None:
    from matplotlib.patches import Rectangle

    label = len(result.scenario.obstacles) <= LABELLED_BOXES
    for box in result.scenario.obstacles:
        (x0, y0, _), (x1, y1, z1) = box.min_enu_m, box.max_enu_m
        top.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, color="0.75", zorder=0))
        if not label:
            continue
        top.text(
            (x0 + x1) / 2,
            y0 + 0.8,
            f"{box.name}, {z1:.0f} m",
            ha="center",
            va="bottom",
            fontsize=7,
            color="0.3",
        )


def _draw_paths(top: Axes, alt: Axes, result: EpisodeResult) -> None:
    from matplotlib import colormaps

    colours = colormaps["tab10" if len(result.scenario.agents) <= 10 else "tab20"]
    tr = result.trajectories
    pos, t_s, alive = tr["pos_enu_m"], tr["t_s"], tr["alive"]
    for i, agent in enumerate(result.scenario.agents):
        c = colours(i % colours.N)
        flown = int(np.flatnonzero(alive[:, i])[-1]) + 1 if alive[:, i].any() else 1
        p, t = pos[:flown, i, :], t_s[:flown]  # a lost vehicle's trace ends where it was lost
        label = f"{agent.agent_id} ({agent.role.value})"
        top.plot(p[:, 0], p[:, 1], color=c, lw=1.4, label=label)
        if agent.station_enu_m is not None:
            top.plot(*agent.station_enu_m[:2], "^", color=c, ms=9, mfc="none", mew=1.5)
        top.plot(*p[0, :2], "o", color=c, ms=6)
        top.plot(*p[-1, :2], "s", color=c, ms=6, mfc=c if alive[-1, i] else "white")
        if not alive[-1, i]:
            alt.plot(t[-1] - t_s[0], p[-1, 2], "x", color=c, ms=9, mew=2)
        alt.plot(t - t_s[0], p[:, 2], color=c, lw=1.4, label=label)


def _draw_targets(top: Axes, result: EpisodeResult) -> None:
    tr = result.trajectories
    for tid, tpos in zip(tr["target_ids"], tr["target_pos_enu_m"], strict=True):
        reached = result.record.targets[str(tid)].reached_step is not None
        top.plot(tpos[0], tpos[1], "*", ms=13, color="gold" if reached else "red", mec="k")
        top.annotate(
            f"{tid} z {tpos[2]:.0f} m",
            tpos[:2],
            textcoords="offset points",
            xytext=(7, 4),
            fontsize=8,
            weight="bold",
        )
