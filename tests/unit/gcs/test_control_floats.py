"""The control step's floats are pinned: a seed's episode flies the same velocities as before.

The study's records are re-run from their seeds, so a change to the controller's arithmetic (a
sum taken in another order, a fused multiply-add) would change every recorded episode, even
where no behaviour test could tell. The digest below is of the velocities that the vectorised
numpy controller (main at f64999f, before the loops were compiled in `control/kernels.py`) gave
for these states; the compiled loops must give the same bytes. A deliberate change to the
arithmetic updates it, and says so in the change log.
"""

from __future__ import annotations

import hashlib
from dataclasses import replace

import numpy as np

from trisar_gcs.control.config import ControlConfig, ControlInput
from trisar_gcs.control.geometry import BoxArrays, box_pairs, close_pairs
from trisar_gcs.control.params import AvoidanceParams, PsoParams
from trisar_gcs.control.registry import CONTROLLERS

DIGEST = "4cf93eed9138a2d96c73b2b456f785b9274f85628370d532fa6f3ffaa92ac769"


def _city(count: int, seed: int) -> BoxArrays:
    """`count` buildings 1-6 m wide and 5-30 m tall in a 115 m square."""
    rng = np.random.default_rng(seed)
    low = np.c_[rng.uniform(-60.0, 55.0, (count, 2)), np.zeros(count)]
    size = np.c_[rng.uniform(1.0, 6.0, (count, 2)), rng.uniform(5.0, 30.0, count)]
    return BoxArrays.from_corners(zip(low, low + size, strict=True))


def _states() -> list[ControlInput]:
    """Open and crowded fleets of 1 to 200 agents, some at their target, some holding."""
    states = []
    for n in (1, 2, 5, 20, 60, 200):
        for seed in range(4):
            rng = np.random.default_rng(1000 * seed + n)
            half = 40.0 if n <= 60 else 20.0
            pos = np.c_[rng.uniform(-half, half, (n, 2)), rng.uniform(0.0, 40.0, n)]
            target = np.c_[rng.uniform(-half, half, (n, 2)), rng.uniform(5.0, 40.0, n)]
            if seed % 2 == 0:  # half of them in a knot about the first
                pos[: n // 2] = pos[0] + rng.normal(0.0, 1.0, (n // 2, 3))
            target[: n // 3] = pos[: n // 3]
            has = rng.random(n) < 0.8
            states.append(ControlInput(pos, rng.normal(0.0, 5.0, (n, 3)), target, has))
    return states


def test_every_controller_flies_the_recorded_floats() -> None:
    base = ControlConfig(15.0, 0.1, PsoParams(), AvoidanceParams(), _city(4, 7))
    configs = [base, replace(base, boxes=_city(160, 8)), replace(base, boxes=_city(0, 9))]
    digest = hashlib.sha256()
    for c, config in enumerate(configs):
        for s, state in enumerate(_states()):
            for name in sorted(CONTROLLERS):
                rng = np.random.default_rng(100 * c + s)
                digest.update(CONTROLLERS[name].step(state, config, rng).tobytes())
            for radius in (2.5, 4.0):
                for found in close_pairs(state.pos_enu_m, radius):
                    digest.update(found.astype(np.int64).tobytes())
                if config.boxes.count:
                    for found in box_pairs(state.pos_enu_m, config.boxes, radius):
                        digest.update(found.astype(np.int64).tobytes())
    assert digest.hexdigest() == DIGEST
