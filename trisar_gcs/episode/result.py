"""What one episode leaves behind in memory: its record, its trajectories and its scenario.

Shared by the loop that makes it and the writers that store it (outputs.py, plot.py), so neither
imports the other. Pure.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from trisar_gcs.episode.record import EpisodeRecord
from trisar_gcs.mission.scenario import Scenario


@dataclass(frozen=True, slots=True)
class EpisodeResult:
    """The record and trajectories (arrays as in record.TRAJECTORY_KEYS) of one episode."""

    record: EpisodeRecord
    trajectories: dict[str, np.ndarray]
    scenario: Scenario
