"""The scaling table of `benchmarks.episode` as a figure: how fast each layout flies each fleet.

Left, the lockstep real-time factor of the flight alone (the allocation left out) against the
fleet size, one line per layout through the medians, every episode a dot, the issue's targets
as black marks; right, the drones' CPU per vehicle and the ground station's CPU per control
step. Log axes: fleet size and speed each span two decades. matplotlib's object API (no pyplot),
imported only when a plot is written.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from benchmarks._common import median_of
from trisar_gcs.atomic_files import atomic_write

if TYPE_CHECKING:
    from matplotlib.axes import Axes

TARGETS = {5: 50.0, 50: 10.0, 100: 5.0, 200: 2.0}  # vehicles: lockstep real-time factor
LAYOUT_COLOURS = {"one process per vehicle": "tab:blue", "several per process": "tab:orange"}
FIGSIZE_IN = (12.0, 5.0)
DPI = 110


def plot_scaling(scaling: list[dict[str, Any]], host: dict[str, float], path: Path) -> Path:
    """Draw the scaling rows (`lockstep_episodes` results) into a PNG at path; return path."""
    from matplotlib.figure import Figure
    from matplotlib.ticker import FuncFormatter, NullFormatter

    plain = FuncFormatter(lambda value, _: f"{value:g}")  # 50, not 5 x 10^1
    fig = Figure(figsize=FIGSIZE_IN, dpi=DPI, layout="constrained")
    speed, cpu = fig.subplots(1, 2)
    for layout, colour in LAYOUT_COLOURS.items():
        rows = sorted((r for r in scaling if _layout(r) == layout), key=lambda r: r["drones"])
        if rows:
            _draw_speed(speed, rows, layout, colour)
            _draw_cpu(cpu, rows, layout, colour)
    speed.scatter(
        list(TARGETS), list(TARGETS.values()), marker="_", s=400, color="black", label="target"
    )
    speed.set(
        xscale="log",
        yscale="log",
        xlabel="vehicles",
        ylabel="real-time factor of the flight alone",
        title=f"Lockstep (host: bare JSBSim {host['before']:.0f}x before, "
        f"{host['after']:.0f}x after)",
    )
    cpu.set(xscale="log", yscale="log", xlabel="vehicles", title="CPU, medians of the episodes")
    sizes = sorted({r["drones"] for r in scaling} | set(TARGETS))
    for ax in (speed, cpu):
        ax.set_xticks(sizes)
        for axis in (ax.xaxis, ax.yaxis):
            axis.set_major_formatter(plain)
            axis.set_minor_formatter(NullFormatter())
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    return atomic_write(path, lambda f: fig.savefig(f, format="png"))


def _layout(row: dict[str, Any]) -> str:
    return "one process per vehicle" if row["vehicles_per_process"] == 1 else "several per process"


def _draw_speed(ax: Axes, rows: list[dict[str, Any]], layout: str, colour: str) -> None:
    sizes = [r["drones"] for r in rows]
    medians = [median_of(r["episodes"], "flight_rtf") for r in rows]
    for n, row in zip(sizes, rows, strict=True):
        each = [e["flight_rtf"] for e in row["episodes"]]
        ax.scatter([n] * len(each), each, s=10, color=colour, alpha=0.4)
    ax.plot(sizes, medians, "-o", color=colour, label=layout)
    if layout != "one process per vehicle":
        for n, median, row in zip(sizes, medians, rows, strict=True):
            ax.annotate(
                f"K={row['vehicles_per_process']}",
                (n, median),
                textcoords="offset points",
                xytext=(4, 6),
                fontsize=7,
                color=colour,
            )


def _draw_cpu(ax: Axes, rows: list[dict[str, Any]], layout: str, colour: str) -> None:
    sizes = [r["drones"] for r in rows]
    drones = [median_of(r["episodes"], "drone_cpu_pct_per_vehicle") for r in rows]
    gcs = [median_of(r["episodes"], "gcs_cpu_ms_per_step") for r in rows]
    ax.plot(sizes, drones, "-o", color=colour, label=f"drones, % of a core per vehicle ({layout})")
    ax.plot(sizes, gcs, "--s", color=colour, label=f"ground station, ms per step ({layout})")
