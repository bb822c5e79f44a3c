"""Every controller (avoidance level) the episode loop can fly, by name.

A controller turns the live agents' state into velocity commands, once per control step::

    step(state: ControlInput, config: ControlConfig, rng: np.random.Generator) -> (N, 3) ENU m/s

`state` holds each live agent's position, measured velocity, target and has_target;
`config` the speed limit, period, PSO and avoidance parameters and the obstacle boxes; `rng`
is the episode's generator (draw from nothing else, so a seed fixes the episode). A command
must be finite and no faster than `config.v_max_m_s`; an agent without a target may still be
moved (pushed clear of a neighbour, say). The loop passes only live agents, so every row is a
neighbour of every other.

To add one: write a pure module in `trisar_gcs/control/` (numpy, no sockets, no clock; add it
to GCS_CORES in tests/unit/gcs/test_layering.py) with a function of the signature above, and
add one `Controller(name, help, step)` line to `CONTROLLERS` below. The name becomes a choice
of `--avoidance` and a variant's avoidance (`trisar run --variant ga+NAME`), and the contract
test (tests/unit/gcs/test_registries.py) checks it with every other: shapes, speed limit,
determinism by seed.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from trisar_gcs.control.config import ControlConfig, ControlInput
from trisar_gcs.control.orca import orca_step
from trisar_gcs.control.repulsion_code import repulsion_code_step
from trisar_gcs.control.step import off_step, repulsion_step

ControlStep = Callable[[ControlInput, ControlConfig, np.random.Generator], np.ndarray]


@dataclass(frozen=True, slots=True)
class Controller:
    """A registered controller: its name (CLI and record spelling), one-line help, step."""

    name: str
    help: str
    step: ControlStep


CONTROLLERS: dict[str, Controller] = {
    c.name: c
    for c in (
        Controller("off", "PSO towards the target, no penalties, no repulsion", off_step),
        Controller(
            "repulsion",
            "the paper's: PSO with collision penalties plus linear repulsion",
            repulsion_step,
        ),
        Controller(
            "repulsion-code",
            "the paper's public code: PSO with penalties plus its horizontal peer push and zone "
            "escape",
            repulsion_code_step,
        ),
        Controller(
            "orca",
            "PSO towards the target as preference, 3-D ORCA against agents and boxes",
            orca_step,
        ),
    )
}


def controller(name: str) -> Controller:
    """Return the controller called `name`.

    Raises:
        ValueError: for an unknown name, listing the known ones.
    """
    try:
        return CONTROLLERS[name]
    except KeyError:
        raise ValueError(
            f"controller {name!r} is not one of {', '.join(sorted(CONTROLLERS))}"
        ) from None
