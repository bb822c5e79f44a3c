"""A variant of the study is data: which allocator and which controller (avoidance level) fly.

The paper's 2 x 2 ablation keeps its names:

| variant       | allocator | avoidance |
| full          | ga        | repulsion |
| no-ga         | greedy    | repulsion |
| no-repulsion  | ga        | off       |
| floor         | greedy    | off       |

`off` switches both parts (the repulsion term and the PSO's neighbour/obstacle penalties), as
the paper's results did; `repulsion` keeps the scenario's AvoidanceParams as written, so a
mission file can switch one part alone to ask the finer question. Any other pair of registered
names is spelled ALLOCATOR+AVOIDANCE (`greedy+orca`), so a new allocator or controller flies
without a new variant.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from trisar_gcs.allocation.registry import ALLOCATORS
from trisar_gcs.control.registry import CONTROLLERS

SEPARATOR = "+"


@dataclass(frozen=True, slots=True)
class Variant:
    """An allocator name and a controller name, both registered (checked on construction)."""

    allocator: str
    avoidance: str
    # The paper's four (set below the class): Variant.FULL, NO_GA, NO_REPULSION, FLOOR.
    FULL: ClassVar[Variant]
    NO_GA: ClassVar[Variant]
    NO_REPULSION: ClassVar[Variant]
    FLOOR: ClassVar[Variant]

    def __post_init__(self) -> None:
        if self.allocator not in ALLOCATORS:
            raise ValueError(
                f"allocator {self.allocator!r} is not one of {', '.join(sorted(ALLOCATORS))}"
            )
        if self.avoidance not in CONTROLLERS:
            raise ValueError(
                f"avoidance {self.avoidance!r} is not one of {', '.join(sorted(CONTROLLERS))}"
            )

    @property
    def name(self) -> str:
        """The CLI and record spelling: the paper's name, else ALLOCATOR+AVOIDANCE."""
        for name, v in PAPER_VARIANTS.items():
            if v == self:
                return name
        return f"{self.allocator}{SEPARATOR}{self.avoidance}"

    @classmethod
    def parse(cls, text: str) -> Variant:
        """Return the variant spelled `text`: a paper name or ALLOCATOR+AVOIDANCE.

        Raises:
            ValueError: for an unknown name or an unregistered part.
        """
        if text in PAPER_VARIANTS:
            return PAPER_VARIANTS[text]
        allocator, sep, avoidance = text.partition(SEPARATOR)
        if not sep:
            raise ValueError(
                f"variant {text!r} is not one of {', '.join(PAPER_VARIANTS)} "
                f"nor ALLOCATOR{SEPARATOR}AVOIDANCE"
            )
        return cls(allocator, avoidance)


Variant.FULL = Variant("ga", "repulsion")
Variant.NO_GA = Variant("greedy", "repulsion")
Variant.NO_REPULSION = Variant("ga", "off")
Variant.FLOOR = Variant("greedy", "off")
DEFAULT_VARIANT = "full"
# The paper's four, in its table's order; keys are the CLI and record spellings.
PAPER_VARIANTS: dict[str, Variant] = {
    "full": Variant.FULL,
    "no-ga": Variant.NO_GA,
    "no-repulsion": Variant.NO_REPULSION,
    "floor": Variant.FLOOR,
}


def variant_names() -> list[str]:
    """Every spelling a run accepts: the paper's four, then each other registered pair."""
    others = [
        f"{a}{SEPARATOR}{c}"
        for a in ALLOCATORS
        for c in CONTROLLERS
        if Variant(a, c) not in PAPER_VARIANTS.values()
    ]
    return [*PAPER_VARIANTS, *others]
