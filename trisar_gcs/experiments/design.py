"""The study designs: the paper's 2 x 2 and the extended allocator x avoidance grid.

Cell keys are the episode Variant's spellings: the paper's four keep their names (full, no-ga,
no-repulsion, floor), every other cell is ALLOCATOR+AVOIDANCE. In the paper's cells allocator is
"ga" | "greedy" and repulsion "on" | "off", the factor levels stats.py models. The extended design
is allocator {greedy, ga, ga-tour, auction, cbba} x avoidance {off, repulsion, orca}; its first
four cells are the paper's, in the same order, so their episodes get the same seeds in both.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class Cell:
    """One variant of the study: its key, display name and factor levels."""

    key: str
    display: str
    allocator: str
    repulsion: str  # "on" | "off": the paper's factor (on = the repulsion level)
    avoidance: str  # the registered avoidance level flown


CELLS: tuple[Cell, ...] = (
    Cell("full", "Full", "ga", "on", "repulsion"),
    Cell("no-ga", "No-GA", "greedy", "on", "repulsion"),
    Cell("no-repulsion", "No-Repulsion", "ga", "off", "off"),
    Cell("floor", "Floor", "greedy", "off", "off"),
)
EXTENDED_ALLOCATORS = ("greedy", "ga", "ga-tour", "auction", "cbba")
EXTENDED_AVOIDANCE = ("off", "repulsion", "orca")


def _extended_cells() -> tuple[Cell, ...]:
    paper = {(c.allocator, c.avoidance): c for c in CELLS}
    others = tuple(
        Cell(f"{a}+{v}", f"{a}+{v}", a, "on" if v == "repulsion" else "off", v)
        for a in EXTENDED_ALLOCATORS
        for v in EXTENDED_AVOIDANCE
        if (a, v) not in paper
    )
    return CELLS + others


EXTENDED_CELLS: tuple[Cell, ...] = _extended_cells()
DESIGNS: dict[str, tuple[Cell, ...]] = {"paper": CELLS, "extended": EXTENDED_CELLS}
DEFAULT_DESIGN = "paper"
CELL_BY_KEY: dict[str, Cell] = {c.key: c for c in EXTENDED_CELLS}


def cell_of(allocator: str, repulsion: str) -> Cell:
    """Return the variant with these factor levels."""
    for cell in CELLS:
        if cell.allocator == allocator and cell.repulsion == repulsion:
            return cell
    raise ValueError(f"no variant with allocator {allocator!r} and repulsion {repulsion!r}")
