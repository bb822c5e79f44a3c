"""The scaling benchmark's figure (benchmarks.scaling_plot) is drawn from its table's rows."""

import struct
from pathlib import Path

import pytest

from benchmarks.scaling_plot import DPI, FIGSIZE_IN, plot_scaling


def _row(vehicles: int, per_process: int, rtf: float) -> dict:
    episode = {"drone_cpu_pct_per_vehicle": 100.0 / vehicles, "gcs_cpu_ms_per_step": vehicles / 9}
    return {
        "drones": vehicles,
        "vehicles_per_process": per_process,
        "episodes": [{**episode, "flight_rtf": rtf * f} for f in (0.9, 1.0, 1.1)],
    }


def test_scaling_rows_of_both_layouts_become_a_png(tmp_path: Path) -> None:
    rows = [_row(5, 1, 36.0), _row(5, 3, 45.0), _row(50, 1, 2.8), _row(50, 13, 8.6)]
    path = plot_scaling(rows, {"before": 900.0, "after": 880.0}, tmp_path / "figs" / "scaling.png")
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = struct.unpack(">II", data[16:24])  # the IHDR chunk comes first
    assert (width, height) == (round(FIGSIZE_IN[0] * DPI), round(FIGSIZE_IN[1] * DPI))
    assert list(tmp_path.joinpath("figs").iterdir()) == [path]  # no temporary file left


def test_a_row_without_its_flight_figure_is_an_error_and_writes_nothing(tmp_path: Path) -> None:
    broken = _row(5, 1, 36.0)
    del broken["episodes"][1]["flight_rtf"]
    with pytest.raises(KeyError, match="flight_rtf"):
        plot_scaling([broken], {"before": 900.0, "after": 880.0}, tmp_path / "scaling.png")
    assert list(tmp_path.iterdir()) == []
