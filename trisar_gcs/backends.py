"""Every fleet backend, by name: what `trisar run`, `trisar gcs`, `trisar ablation` and the study
worker fly their episodes on.

A backend hands the episode loop fleets that implement `episode.fleet.Fleet` (the seam, with its
call order and `record_info`), in up to two ways:

- `open_fleet(args, scenario)`: a context manager yielding one fleet for one episode, from the
  parsed options of `trisar run` (or `trisar gcs`); `add_arguments(group)` registers the
  backend's own options under its own argument group.
- `study_fleets(scenario, slot)`: an `EpisodeFleets` for one study worker, handing out a fleet per
  episode (a fresh one, or one long-lived fleet reset between episodes); `slot` says which fleet
  name, MAVLink port block, log directory and CPUs the worker may use.

To add one: implement `Fleet` (and `record_info`, whatever the record should keep about the
backend; wall figures under "timing"), write the two openers in the backend's own module (heavy
imports inside them, so `--help` stays instant), and add one `Backend(...)` line to `BACKENDS`
below. `trisar run --backend`, `trisar ablation --backend` and the study worker take their
choices from here; a backend that attaches to vehicles already running (`attaches`) is the one
`trisar gcs` flies. Imports nothing heavy at module level.
"""

from __future__ import annotations

import argparse
import contextlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Protocol

if TYPE_CHECKING:
    from trisar_gcs.episode.fleet import Fleet
    from trisar_gcs.mission.scenario import Scenario


class EpisodeFleets(Protocol):
    """Hands out a fleet ready for the next episode; owns whatever outlives one episode."""

    def episode_fleet(self) -> contextlib.AbstractContextManager[Fleet]:
        """Return a context manager yielding a fleet in its pre-episode state."""
        ...

    def discard(self) -> None:
        """Drop the current fleet (it misbehaved); the next episode gets a fresh one."""
        ...

    def close(self) -> None:
        """Release every resource (drone processes, sessions)."""
        ...


@dataclass(frozen=True, slots=True)
class StudySlot:
    """What one study worker may use: its own fleet name, port block, log dir and CPU offset."""

    fleet_name: str
    port_base: int
    log_dir: Path
    cpu_offset: int = 0


OpenFleet = Callable[[argparse.Namespace, "Scenario"], contextlib.AbstractContextManager["Fleet"]]
StudyFleets = Callable[["Scenario", StudySlot], EpisodeFleets]


@dataclass(frozen=True, slots=True)
class Backend:
    """A registered backend (see the module docstring)."""

    name: str
    help: str
    open_fleet: OpenFleet
    study_fleets: StudyFleets | None = None
    add_arguments: Callable[[argparse._ArgumentGroup], None] | None = None
    attaches: bool = False  # flies vehicles already running (trisar gcs), launches none
    ready_timeout_s: float = 60.0  # a study worker's start-up, at most
    episode_timeout_s: float = 120.0  # one study episode, at most
    fleet_faults: bool = False  # its study fleets take chaos faults (experiments/chaos.py)


def _kinematic_fleet(
    args: argparse.Namespace, scenario: Scenario
) -> contextlib.AbstractContextManager[Fleet]:
    from trisar_gcs.episode.kinematic import KinematicFleet

    return KinematicFleet.for_scenario(scenario)


def _kinematic_study(scenario: Scenario, slot: StudySlot) -> EpisodeFleets:
    from trisar_gcs.episode.kinematic import KinematicFleets

    return KinematicFleets(scenario)


def _jsbsim_fleet(
    args: argparse.Namespace, scenario: Scenario
) -> contextlib.AbstractContextManager[Fleet]:
    from trisar_gcs.cli._jsbsim_backend import open_fleet

    return open_fleet(args, scenario)


def _jsbsim_arguments(group: argparse._ArgumentGroup) -> None:
    from trisar_gcs.cli._jsbsim_backend import add_arguments

    add_arguments(group)


def _jsbsim_study(scenario: Scenario, slot: StudySlot) -> EpisodeFleets:
    from trisar_gcs.experiments.jsbsim_fleets import JsbsimFleets

    return JsbsimFleets(
        scenario, slot.fleet_name, slot.port_base, slot.log_dir, cpu_offset=slot.cpu_offset
    )


def _mavlink_fleet(
    args: argparse.Namespace, scenario: Scenario
) -> contextlib.AbstractContextManager[Fleet]:
    from trisar_gcs.cli._mavlink_backend import open_fleet

    return open_fleet(args, scenario)


BACKENDS: dict[str, Backend] = {
    b.name: b
    for b in (
        Backend(
            "kinematic",
            "point masses, p += v dt (the paper's setup)",
            _kinematic_fleet,
            _kinematic_study,
        ),
        Backend(
            "jsbsim",
            "JSBSim drone processes over MAVLink + Zenoh",
            _jsbsim_fleet,
            _jsbsim_study,
            _jsbsim_arguments,
            ready_timeout_s=180.0,
            episode_timeout_s=900.0,
            fleet_faults=True,
        ),
        Backend(
            "mavlink",
            "vehicles already running, reached by their MAVLink URLs and the Zenoh bus",
            _mavlink_fleet,
            attaches=True,
        ),
    )
}
DEFAULT_BACKEND = "jsbsim"  # the real stack: five drone processes, lockstep


def launching_backends() -> dict[str, Backend]:
    """The backends that bring their own vehicles (`trisar run --backend`)."""
    return {n: b for n, b in BACKENDS.items() if not b.attaches}


def study_backends() -> dict[str, Backend]:
    """The backends a study can run on (`trisar ablation --backend`, the study worker)."""
    return {n: b for n, b in BACKENDS.items() if b.study_fleets is not None}


def backend(name: str) -> Backend:
    """Return the backend called `name`.

    Raises:
        ValueError: for an unknown name, listing the known ones.
    """
    try:
        return BACKENDS[name]
    except KeyError:
        raise ValueError(f"backend {name!r} is not one of {', '.join(sorted(BACKENDS))}") from None
