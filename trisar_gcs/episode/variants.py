"""The paper's 2 x 2 ablation: which allocator and whether collision avoidance is on.

| variant       | allocator | avoidance |
| FULL          | ga        | on        |
| NO_GA         | greedy    | on        |
| NO_REPULSION  | ga        | off       |
| FLOOR         | greedy    | off       |

"Off" switches both parts (the repulsion term and the PSO's neighbour/obstacle penalties), as
the paper's results did; "on" keeps the scenario's AvoidanceParams as written, so a mission file
can switch one part alone to ask the finer question.
"""

from __future__ import annotations

import enum
from dataclasses import replace

from trisar_gcs.control.params import AvoidanceParams


class Variant(enum.Enum):
    """One cell of the ablation; the value is the CLI and record spelling."""

    FULL = "full"
    NO_GA = "no-ga"
    NO_REPULSION = "no-repulsion"
    FLOOR = "floor"

    @property
    def allocator_name(self) -> str:
        """The allocator this variant uses ("ga" or "greedy")."""
        return "ga" if self in (Variant.FULL, Variant.NO_REPULSION) else "greedy"

    @property
    def avoidance_on(self) -> bool:
        """True when this variant flies with collision avoidance."""
        return self in (Variant.FULL, Variant.NO_GA)

    def avoidance(self, scenario_avoidance: AvoidanceParams) -> AvoidanceParams:
        """Return the avoidance this variant flies with, from the scenario's."""
        if self.avoidance_on:
            return scenario_avoidance
        return replace(scenario_avoidance, repulsion=False, pso_penalties=False)
