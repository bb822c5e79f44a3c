"""Chaos: faults injected on purpose into a seeded share of a study's episodes (docs/trust.md).

The plan is drawn from the study's master seed and each episode's own seed, so the same
command faults the same episodes at the same steps. Every fault lands mid-episode, once control
step `at_step` of the measured episode is flown:

- worker faults (every backend): the worker kills itself (SIGKILL) or stops itself (SIGSTOP,
  until the runner's episode limit retires it); the runner's paths for a dead or hung worker
  record the episode as failed with its reason;
- fleet faults (backends whose vehicles are processes behind links, `Backend.fleet_faults`):
  one vehicle's drone process is killed (SIGKILL) or stopped (SIGSTOP, continued once the
  attempt is over), or its MAVLink link is cut both ways; the ground station goes on without the
  vehicle, and the worker leaves the episode in failures/ with what the ground station saw.
"""

from __future__ import annotations

import os
import signal
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from trisar_gcs.experiments.seeds import EpisodeJob

WORKER_FAULTS = ("kill", "hang")
FLEET_FAULTS = ("drone-kill", "drone-hang", "link-cut")
MAX_FAULT_STEP = 10  # early enough that every episode reaches it
_CHAOS_STREAM = 0xC4A05  # keeps the chaos draws apart from the episodes' own streams


@dataclass(frozen=True, slots=True)
class Fault:
    """One planned fault: what is struck (the worker, or vehicle `vehicle`), after which step."""

    kind: str  # one of WORKER_FAULTS + FLEET_FAULTS
    at_step: int
    vehicle: int | None = None  # fleet faults: the struck vehicle's index (system id - 1)

    def describe(self) -> str:
        """How the fault reads in a failure entry and the manifest."""
        if self.vehicle is None:
            return f"{self.kind} at step {self.at_step}"
        return f"{self.kind} of vehicle {self.vehicle + 1} at step {self.at_step}"


def chaos_plan(
    master_seed: int,
    share: float,
    jobs: list[EpisodeJob],
    kinds: tuple[str, ...] = WORKER_FAULTS,
    n_vehicles: int = 1,
) -> dict[str, Fault]:
    """The faults of a study with `share` of its episodes faulted, keyed by episode name.

    `kinds` are the faults the backend can take; a fleet fault strikes one of `n_vehicles`.
    """
    plan = {}
    for job in jobs:
        rng = np.random.default_rng((_CHAOS_STREAM, master_seed, job.seed))
        hit, kind, step = rng.random(), rng.integers(len(kinds)), rng.integers(1, MAX_FAULT_STEP)
        vehicle = int(rng.integers(n_vehicles))
        if hit < share:
            name = kinds[int(kind)]
            plan[job.name] = Fault(name, int(step), vehicle if name in FLEET_FAULTS else None)
    return plan


@runtime_checkable
class FleetFaults(Protocol):
    """What a study fleet offers for fleet faults (jsbsim_fleets.JsbsimFleets)."""

    def strike(self, fault: Fault) -> None:
        """Deliver a fleet fault to the running fleet now."""
        ...


class FaultTrigger:
    """A progress callback that delivers the fault once `at_step` is flown; `struck_at` says
    at which step it did (None: the episode ended first, so nothing happened to it)."""

    def __init__(self, fault: Fault, fleets: object = None) -> None:
        if fault.kind in FLEET_FAULTS and not isinstance(fleets, FleetFaults):
            raise ValueError(f"{fault.kind}: this backend takes no fleet faults")
        self.fault = fault
        self._fleets = fleets if isinstance(fleets, FleetFaults) else None
        self.struck_at: int | None = None

    def describe(self) -> str:
        """The fault and when it struck, as a failure reason begins."""
        return f"chaos {self.fault.describe()} struck at step {self.struck_at}"

    def __call__(self, step: int, _reached: int, _total: int) -> None:
        if self.struck_at is not None or step < self.fault.at_step:
            return
        self.struck_at = step
        if self.fault.kind in WORKER_FAULTS:
            sig = signal.SIGKILL if self.fault.kind == "kill" else signal.SIGSTOP
            os.kill(os.getpid(), sig)
        else:
            assert self._fleets is not None
            self._fleets.strike(self.fault)
