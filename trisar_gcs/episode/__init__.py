"""One episode: the fleet seam, the loop, the variants, the blackboard, metrics and the record.

`run_episode` is the only episode loop; every backend (the kinematic point-mass fleet here, the
MAVLink/Zenoh fleet of JSBSim drone processes) implements `Fleet`. Pure: no sockets here.
"""

from __future__ import annotations

from trisar_gcs.episode.blackboard import Blackboard, Reached
from trisar_gcs.episode.fleet import Fleet, FleetSnapshot
from trisar_gcs.episode.kinematic import KinematicFleet
from trisar_gcs.episode.loop import control_config, run_episode
from trisar_gcs.episode.metrics import EpisodeMetrics, MetricsAccumulator, Violations
from trisar_gcs.episode.outputs import write_episode
from trisar_gcs.episode.record import EpisodeRecord, read_record, strip_wall_time, write_record
from trisar_gcs.episode.result import EpisodeResult
from trisar_gcs.episode.variants import Variant

__all__ = [
    "Blackboard",
    "EpisodeMetrics",
    "EpisodeRecord",
    "EpisodeResult",
    "Fleet",
    "FleetSnapshot",
    "KinematicFleet",
    "MetricsAccumulator",
    "Reached",
    "Variant",
    "Violations",
    "control_config",
    "read_record",
    "run_episode",
    "strip_wall_time",
    "write_episode",
    "write_record",
]
