"""Write one episode's outputs: DIR/trajectories.npz, DIR/trajectory.png and DIR/episode.json.

The plot is drawn here (matplotlib, imported only when a plot is wanted), so the episode loop
stays free of drawing code and the plot free of the loop.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from trisar_gcs.episode.record import PLOT_NAME, TRAJECTORIES_NAME, write_record, write_trajectories
from trisar_gcs.episode.result import EpisodeResult


def write_episode(result: EpisodeResult, out_dir: Path, *, plot: bool = True) -> Path:
    """Write DIR/trajectories.npz, DIR/trajectory.png (if plot) and DIR/episode.json last.

    The record is written last so an episode.json always has its trajectories beside it.
    """
    write_trajectories(out_dir, result.trajectories)
    files = {"trajectories": TRAJECTORIES_NAME}
    if plot:
        from trisar_gcs.episode.plot import plot_episode  # matplotlib, only when drawn

        plot_episode(result, out_dir / PLOT_NAME)
        files["plot"] = PLOT_NAME
    return write_record(replace(result.record, files=files), out_dir)
