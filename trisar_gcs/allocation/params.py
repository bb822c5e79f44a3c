"""Parameters of the cost function and the GA, with the paper's values as named defaults."""

from __future__ import annotations

from dataclasses import dataclass

DEFAULT_ROOFTOP_FACTOR = 1.25
DEFAULT_GROUND_FACTOR = 1.0
DEFAULT_UNASSIGNED_PENALTY = 500.0

DEFAULT_POPULATION = 40
DEFAULT_MAX_GENERATIONS = 100
DEFAULT_STALL_GENERATIONS = 15
DEFAULT_TOURNAMENT = 3
DEFAULT_CROSSOVER_PROB = 0.85
DEFAULT_MUTATION_PROB = 0.15
DEFAULT_ELITES = 2


@dataclass(frozen=True, slots=True)
class CostParams:
    """c(a, t) = d / v_max * (1 + (100 - b) / 50) * max(0.1, 11 - u) / 10 * tau(type)."""

    rooftop_factor: float = DEFAULT_ROOFTOP_FACTOR
    ground_factor: float = DEFAULT_GROUND_FACTOR
    unassigned_penalty: float = DEFAULT_UNASSIGNED_PENALTY

    def __post_init__(self) -> None:
        if self.rooftop_factor <= 0 or self.ground_factor <= 0:
            raise ValueError("type factors must be > 0")
        if self.unassigned_penalty < 0:
            raise ValueError(f"unassigned_penalty = {self.unassigned_penalty} must be >= 0")


@dataclass(frozen=True, slots=True)
class GaParams:
    """The GA's operators and budget (tournament 3, PMX 0.85, swap 0.15, elitism 2, 40 x 100)."""

    population: int = DEFAULT_POPULATION
    max_generations: int = DEFAULT_MAX_GENERATIONS
    stall_generations: int = DEFAULT_STALL_GENERATIONS
    tournament: int = DEFAULT_TOURNAMENT
    crossover_prob: float = DEFAULT_CROSSOVER_PROB
    mutation_prob: float = DEFAULT_MUTATION_PROB
    elites: int = DEFAULT_ELITES

    def __post_init__(self) -> None:
        if self.population < 2:
            raise ValueError(f"population = {self.population} must be >= 2")
        if not 0 <= self.elites < self.population:
            raise ValueError(f"elites = {self.elites} must be in [0, population)")
        if not 1 <= self.tournament <= self.population:
            raise ValueError(f"tournament = {self.tournament} must be in [1, population]")
        if self.max_generations < 0 or self.stall_generations < 1:
            raise ValueError("max_generations must be >= 0 and stall_generations >= 1")
        for name in ("crossover_prob", "mutation_prob"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"{name} = {getattr(self, name)} must be in [0, 1]")
