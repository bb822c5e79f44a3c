"""Per-episode seeds derived from one master seed, so a study is re-run from a single number.

Episode k of variant v gets the first 63 bits of SeedSequence(master, spawn_key=(v, k)): independent
streams per (variant, episode), as the paper drew them (seeds not matched between variants), stable
when n grows (episode k's seed does not depend on n), and recorded in every episode's record.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from trisar_gcs.experiments.design import CELLS, Cell

DEFAULT_MASTER_SEED = 20240601


@dataclass(frozen=True, slots=True)
class EpisodeJob:
    """One episode to run: variant key, index within the variant, and its derived seed."""

    variant: str
    index: int
    seed: int

    @property
    def name(self) -> str:
        """Directory name of the episode's record under DIR/episodes/."""
        return f"{self.variant}-{self.index:03d}-s{self.seed}"


def episode_seed(master_seed: int, variant_index: int, episode_index: int) -> int:
    """Return the seed (0 <= seed < 2**63) of one episode."""
    if master_seed < 0 or variant_index < 0 or episode_index < 0:
        raise ValueError("master seed and indices must be >= 0")
    seq = np.random.SeedSequence(master_seed, spawn_key=(variant_index, episode_index))
    return int(seq.generate_state(1, dtype=np.uint64)[0] >> np.uint64(1))


def study_jobs(
    master_seed: int, episodes: int, cells: tuple[Cell, ...] = CELLS
) -> list[EpisodeJob]:
    """Every episode of a design's cells, interleaved by cell so a partial run stays balanced.

    A cell's seeds follow from its position in `cells`: the extended design starts with the
    paper's four, so they fly the same episodes in both designs.
    """
    if episodes < 1:
        raise ValueError(f"episodes = {episodes} must be >= 1")
    return [
        EpisodeJob(cell.key, k, episode_seed(master_seed, v, k))
        for k in range(episodes)
        for v, cell in enumerate(cells)
    ]
