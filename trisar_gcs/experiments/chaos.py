"""Chaos: faults injected on purpose into a seeded share of a study's episodes (docs/trust.md).

The plan is drawn from the study's master seed and each episode's own seed, so the same
command faults the same episodes at the same steps. A faulted worker kills itself (SIGKILL) or
stops itself (SIGSTOP, until the runner's episode limit retires it) at a control step of the
measured episode, so the fault always lands mid-episode; the runner's existing paths for a
dead or hung worker then record the episode as failed with its reason.
"""

from __future__ import annotations

import os
import signal
from dataclasses import dataclass

import numpy as np

from trisar_gcs.episode.loop import Progress
from trisar_gcs.experiments.seeds import EpisodeJob

FAULTS = ("kill", "hang")
MAX_FAULT_STEP = 10  # early enough that every episode reaches it
_CHAOS_STREAM = 0xC4A05  # keeps the chaos draws apart from the episodes' own streams


@dataclass(frozen=True, slots=True)
class Fault:
    """One planned fault: what happens to the worker, and after which control step."""

    kind: str  # one of FAULTS
    at_step: int

    def describe(self) -> str:
        """How the fault reads in a failure entry and the manifest."""
        return f"{self.kind} at step {self.at_step}"


def chaos_plan(master_seed: int, share: float, jobs: list[EpisodeJob]) -> dict[str, Fault]:
    """The faults of a study with `share` of its episodes faulted, keyed by episode name."""
    plan = {}
    for job in jobs:
        rng = np.random.default_rng((_CHAOS_STREAM, master_seed, job.seed))
        hit, kind, step = rng.random(), rng.integers(len(FAULTS)), rng.integers(1, MAX_FAULT_STEP)
        if hit < share:
            plan[job.name] = Fault(FAULTS[int(kind)], int(step))
    return plan


def fault_trigger(fault: Fault) -> Progress:
    """A progress callback that delivers the fault to this process once `at_step` is passed."""
    sig = signal.SIGKILL if fault.kind == "kill" else signal.SIGSTOP

    def progress(step: int, _reached: int, _total: int) -> None:
        if step >= fault.at_step:
            os.kill(os.getpid(), sig)

    return progress
