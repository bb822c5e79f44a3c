"""The study's figures: PNGs written from fixed data, and the closest approach they mark."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from trisar_gcs.experiments import figures
from trisar_gcs.experiments.analysis import DRONE_DRONE, DRONE_OBSTACLE
from trisar_gcs.experiments.design import CELLS
from trisar_gcs.experiments.summary import SummaryRow, study_frame

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _frame():  # type: ignore[no-untyped-def]
    rows = []
    for v, cell in enumerate(CELLS):
        for k in range(5):
            off = cell.repulsion == "off"
            # Drone-drone only without repulsion; large drone-obstacle counts everywhere, more
            # in episodes without drone-drone ones, so a combined count would pick differently.
            dd = (k % 3) if off else 0
            rows.append(
                SummaryRow(
                    cell.key,
                    cell.allocator,
                    cell.avoidance,
                    100 * v + k,
                    True,
                    150 + 3 * k + v,
                    330.0 + k,
                    70.0 + k,
                    dd,
                    200 - 40 * dd + 7 * k,
                    3.0,
                    15,
                )
            )
    return study_frame(rows)


def _is_png(path: Path) -> bool:
    return path.read_bytes()[:8] == PNG_MAGIC and path.stat().st_size > 10_000


def test_boxplots_and_violations_are_pngs(tmp_path: Path) -> None:
    frame = _frame()
    assert _is_png(figures.boxplots(frame, tmp_path / "b.png"))
    assert _is_png(figures.violations(frame, tmp_path / "v.png"))
    assert not list(tmp_path.glob(".*"))  # no temp file left


def test_violation_panels_show_drone_drone_and_obstacles_apart() -> None:
    frame = _frame()
    left, middle, right = figures.violations_figure(frame).axes
    assert "drone-drone" in left.get_title() and right.get_title().startswith("Secondary")
    # Every episode's point: drone-drone values on the left, drone-obstacle ones on the right.
    left_y = np.sort(np.concatenate([c.get_offsets()[:, 1] for c in left.collections[::2]]))
    right_y = np.sort(np.concatenate([c.get_offsets()[:, 1] for c in right.collections[::2]]))
    assert np.array_equal(left_y, np.sort(frame[DRONE_DRONE].to_numpy(float)))
    assert np.array_equal(right_y, np.sort(frame[DRONE_OBSTACLE].to_numpy(float)))
    # Episodes with a drone-drone violation: k = 1, 2, 4 of 5 without repulsion, none with it.
    heights = [bar.get_height() for bar in middle.patches]
    assert heights == pytest.approx([0.0, 0.0, 60.0, 60.0])
    assert [t.get_text() for t in middle.texts] == ["0/5", "0/5", "3/5", "3/5"]


def test_closest_approach_by_hand() -> None:
    # Three vehicles over three rows; vehicles 0 and 2 come within 0.6 m at row 1.
    pos = np.array(
        [
            [[0, 0, 10], [10, 0, 10], [3, 0, 10]],
            [[0, 0, 10], [10, 0, 10], [0.6, 0, 10]],
            [[0, 0, 10], [10, 0, 10], [5, 0, 10]],
        ],
        dtype=float,
    )
    ca = figures.closest_approach(pos)
    assert ca.vehicles == (0, 2) and ca.step == 1 and ca.distance_m == pytest.approx(0.6)
    alive = np.array([[True, True, True], [True, True, False], [True, True, True]])
    later = figures.closest_approach(pos, alive)
    assert later.vehicles == (0, 2) and later.step == 0 and later.distance_m == pytest.approx(3.0)


def _write_trajectory(path: Path, close_pass: bool) -> None:
    t = np.arange(30)
    pos = np.zeros((30, 3, 3))
    pos[:, 0, 0] = t
    pos[:, 1, 0] = 29 - t
    pos[:, 1, 1] = 0.9 if close_pass else 8.0
    pos[:, 2, 1] = -20 + t
    path.mkdir(parents=True)
    np.savez_compressed(
        path / figures.TRAJECTORY_FILE,
        vehicle_ids=np.array(["A", "B", "C"]),
        t_s=0.1 * t,
        pos_enu_m=pos,
        vel_enu_m_s=np.zeros_like(pos),
        battery_pct=np.full((30, 3), 90.0),
        alive=np.ones((30, 3), bool),
        target_ids=np.array(["T1"]),
        target_pos_enu_m=np.array([[5.0, 5.0, 3.0]]),
    )


def test_trajectories_figure_picks_clean_full_and_violating_no_repulsion(tmp_path: Path) -> None:
    frame = _frame()
    names = {}
    for _, row in frame.iterrows():
        name = f"{row['variant']}-{row['seed']}"
        names[(row["variant"], int(row["seed"]))] = name
        _write_trajectory(tmp_path / "episodes" / name, close_pass=row[DRONE_DRONE] > 0)
    out = figures.trajectories(
        frame,
        tmp_path / "episodes",
        names,
        [((10.0, 10.0, 0.0), (14.0, 14.0, 15.0))],
        tmp_path / "t.png",
    )
    assert out is not None and _is_png(out)
    worst = figures._pick(frame, "no-repulsion", True)
    assert (worst[DRONE_DRONE], worst[DRONE_OBSTACLE], worst["seed"]) == (2, 134, 202)
    clean = figures._pick(frame, "full", False)  # all drone-drone free: fewest obstacle steps
    assert (clean[DRONE_DRONE], clean[DRONE_OBSTACLE], clean["seed"]) == (0, 200, 0)
    assert (
        figures.trajectories(
            frame[frame["variant"] != "full"],
            tmp_path / "episodes",
            names,
            [],
            tmp_path / "none.png",
        )
        is None
    )
