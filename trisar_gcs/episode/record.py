"""The record of one episode: a frozen value written atomically as DIR/episode.json.

Layout of DIR: ``episode.json`` (this record), ``trajectories.npz`` (see `TRAJECTORY_KEYS`),
``trajectory.png`` (top-down paths and altitude). Wall-clock figures live only in the `timing`
section and in `time_ms` of allocations (the issue's required field); `deterministic_dict`
drops exactly those, so two runs of one seed compare equal. Pure: json/os/numpy only.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from trisar_gcs.atomic_files import atomic_write, atomic_write_text

RECORD_SCHEMA = 1
RECORD_NAME = "episode.json"
TRAJECTORIES_NAME = "trajectories.npz"
PLOT_NAME = "trajectory.png"
WALL_TIME_KEYS = ("timing", "time_ms")
# Arrays in trajectories.npz: vehicle_ids (N,), t_s (S+1,), pos_enu_m (S+1, N, 3),
# vel_enu_m_s (S+1, N, 3), battery_pct (S+1, N), alive (S+1, N), target_ids (T,),
# target_pos_enu_m (T, 3); row 0 is the start of the measured episode.
TRAJECTORY_KEYS = (
    "vehicle_ids",
    "t_s",
    "pos_enu_m",
    "vel_enu_m_s",
    "battery_pct",
    "alive",
    "target_ids",
    "target_pos_enu_m",
)


@dataclass(frozen=True, slots=True)
class ScenarioRef:
    """Which mission file the episode flew."""

    name: str
    path: str
    sha256: str


@dataclass(frozen=True, slots=True)
class AllocationRecord:
    """One allocator run: agent id -> ordered task ids, total cost, generations, wall time."""

    allocator: str
    assignment: dict[str, tuple[str, ...]]
    cost: float
    generations: int
    time_ms: float


@dataclass(frozen=True, slots=True)
class ReallocationRecord:
    """A lost vehicle's unreached targets handed to the remaining search agents."""

    step: int
    sim_time_s: float
    lost_vehicle: str
    task_ids: tuple[str, ...]
    allocation: AllocationRecord | None  # None when no search agent was left


@dataclass(frozen=True, slots=True)
class VehicleRecord:
    """One vehicle's figures; lost_at_step is None for a vehicle that stayed alive."""

    path_length_m: float
    energy_pct: float
    final_battery_pct: float
    lost_at_step: int | None = None


@dataclass(frozen=True, slots=True)
class TargetRecord:
    """Where a target was this episode (after jitter) and when and by whom it was reached."""

    pos_enu_m: tuple[float, float, float]
    reached_step: int | None
    reached_by: str | None


@dataclass(frozen=True, slots=True)
class StartPhaseRecord:
    """The bring-to-start phase, kept out of the measured figures."""

    sim_time_s: float
    energy_pct: float


@dataclass(frozen=True, slots=True)
class TimingRecord:
    """Wall-clock figures (excluded from determinism comparisons)."""

    wall_s: float
    allocation_ms: float
    control_ms_median: float
    control_ms_p95: float
    step_ms_median: float


@dataclass(frozen=True, slots=True)
class EpisodeRecord:
    """Everything one episode produced; `to_dict` is the JSON written to episode.json."""

    seed: int
    variant: str
    backend: str
    scenario: ScenarioRef
    completed: bool
    steps: int
    sim_time_s: float
    path_length_m: float
    energy_pct: float
    violations: dict[str, int]
    had_violation: bool
    allocation: AllocationRecord
    reallocations: tuple[ReallocationRecord, ...]
    vehicles: dict[str, VehicleRecord]
    targets: dict[str, TargetRecord]
    start_phase: StartPhaseRecord
    timing: TimingRecord
    files: dict[str, str] = field(default_factory=dict)
    schema: int = RECORD_SCHEMA
    # What the backend reports about itself (MAVLink: clock, personality, take-off phase,
    # losses); its wall-clock figures sit under a nested "timing" key, so they are stripped too.
    backend_info: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """Return the record as plain JSON-able data (tuples become lists when dumped)."""
        return asdict(self)

    def deterministic_dict(self) -> dict[str, Any]:
        """Return `to_dict` without any wall-clock field, for comparing runs of one seed."""
        return strip_wall_time(self.to_dict())


def strip_wall_time(data: Any) -> Any:
    """Drop every key in WALL_TIME_KEYS at any depth of a record's dict."""
    if isinstance(data, dict):
        return {k: strip_wall_time(v) for k, v in data.items() if k not in WALL_TIME_KEYS}
    if isinstance(data, list | tuple):
        return [strip_wall_time(v) for v in data]
    return data


def write_record(record: EpisodeRecord, out_dir: Path) -> Path:
    """Write DIR/episode.json atomically and return its path."""
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / RECORD_NAME
    text = json.dumps(record.to_dict(), indent=2, sort_keys=False) + "\n"
    return atomic_write_text(path, text)


def read_record(out_dir: Path) -> dict[str, Any]:
    """Read DIR/episode.json, as write_record wrote it, back as a dict (studies, resumes)."""
    data: dict[str, Any] = json.loads((out_dir / RECORD_NAME).read_text(encoding="utf-8"))
    return data


def write_trajectories(out_dir: Path, arrays: dict[str, np.ndarray]) -> Path:
    """Write DIR/trajectories.npz atomically; `arrays` must hold exactly TRAJECTORY_KEYS."""
    if set(arrays) != set(TRAJECTORY_KEYS):
        raise ValueError(f"trajectory arrays {sorted(arrays)} != {sorted(TRAJECTORY_KEYS)}")
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / TRAJECTORIES_NAME
    return atomic_write(path, lambda f: np.savez_compressed(f, **arrays))
