"""The 2 x 2 factorial design: which variant is which allocator and repulsion level.

Variant keys are the CLI spellings of the episode's Variant enum (full, no-ga, no-repulsion,
floor); allocator is "ga" | "greedy", repulsion "on" | "off", the factor levels stats.py models.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class Cell:
    """One variant of the study: its key, display name and factor levels."""

    key: str
    display: str
    allocator: str
    repulsion: str


CELLS: tuple[Cell, ...] = (
    Cell("full", "Full", "ga", "on"),
    Cell("no-ga", "No-GA", "greedy", "on"),
    Cell("no-repulsion", "No-Repulsion", "ga", "off"),
    Cell("floor", "Floor", "greedy", "off"),
)
CELL_BY_KEY: dict[str, Cell] = {c.key: c for c in CELLS}


def cell_of(allocator: str, repulsion: str) -> Cell:
    """Return the variant with these factor levels."""
    for cell in CELLS:
        if cell.allocator == allocator and cell.repulsion == repulsion:
            return cell
    raise ValueError(f"no variant with allocator {allocator!r} and repulsion {repulsion!r}")
