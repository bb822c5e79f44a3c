"""The paper's GA over priority orders, vectorised over the population with numpy.

Permutation chromosome, round-based decode (decode.py), tournament of 3, PMX with probability
0.85, per-gene swap mutation with probability 0.15, elitism of the best 2, population 40, at most
100 generations, stop after 15 generations without improvement of the best (GaParams). Every draw
comes from the generator passed in, so one seed gives one result. Operators loop over genes (T),
never over individuals.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable

import numpy as np

from trisar_gcs.allocation.base import Allocation, timed_allocation
from trisar_gcs.allocation.decode import fitness_function
from trisar_gcs.allocation.params import GaParams
from trisar_gcs.allocation.problem import AllocationProblem

IMPROVEMENT_REL_TOL = 1e-12


def tournament(fitness: np.ndarray, count: int, size: int, rng: np.random.Generator) -> np.ndarray:
    """Return ``count`` indices, each the fittest (lowest) of ``size`` drawn with replacement."""
    aspirants = _uniform_ints(rng, fitness.shape[0], (count, size))
    winners = fitness[aspirants].argmin(axis=1)
    return aspirants.ravel()[_row_offsets(count, size)[:, 0] + winners]


def _uniform_ints(rng: np.random.Generator, high: int, shape: tuple[int, ...]) -> np.ndarray:
    """Return integers uniform on [0, high) as floor(U * high), cheaper than Generator.integers."""
    return (rng.random(shape) * high).astype(np.intp)


def pmx(
    first: np.ndarray, second: np.ndarray, prob: float, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Partially matched crossover (Goldberg and Lingle 1985) of parent pairs, shapes (M, T).

    Each pair crosses with probability ``prob`` over the segment [c1, c2), cut points drawn as
    DEAP draws them (c1 in [0, T], c2 in [0, T - 1], bumped past c1, sorted). A child keeps the
    other parent's segment and its own parent's genes elsewhere, each collision replaced by
    following the segment's value mapping until it leaves the segment.
    """
    n_pairs = first.shape[0]
    children = _pmx_stacked(
        np.concatenate([first, second]), np.concatenate([second, first]), prob, rng
    )
    return children[:n_pairs], children[n_pairs:]


def _pmx_stacked(
    keep: np.ndarray, give: np.ndarray, prob: float, rng: np.random.Generator
) -> np.ndarray:
    """PMX on stacked pairs: rows k and M + k of ``keep`` are pair k, ``give`` is keep's halves
    swapped; the pair shares its cut points, so both its children come out in one pass."""
    n_pairs, n_genes = keep.shape[0] // 2, keep.shape[1]
    u = rng.random((3, n_pairs))
    c1 = (u[0] * (n_genes + 1)).astype(np.intp)
    c2 = np.where(u[2] < prob, (u[1] * n_genes).astype(np.intp), n_genes)  # T: no crossing
    in_segment = _segment_masks(n_genes)[c1, c2]
    return _pmx_children(keep, give, np.concatenate((in_segment, in_segment)))


@functools.cache
def _segment_masks(n_genes: int) -> np.ndarray:
    """Return masks[c1, c2, g], shape (T + 1, T + 1, T), read-only: is gene g in the segment?

    For raw draws c1 in [0, T] and c2 in [0, T - 1] the segment is DEAP's: c2 bumped past c1
    when c2 >= c1, then [min, max). Row c2 = T is the empty segment of a pair that does not cross.
    """
    c1 = np.arange(n_genes + 1)[:, None]
    c2 = np.arange(n_genes + 1)[None, :]
    bumped = c2 + (c2 >= c1)
    lo, hi = np.minimum(c1, bumped), np.maximum(c1, bumped)
    hi[:, n_genes] = lo[:, n_genes] = 0
    genes = np.arange(n_genes)
    masks = (genes >= lo[..., None]) & (genes < hi[..., None])
    masks.flags.writeable = False
    return masks


@functools.cache
def _row_offsets(n_rows: int, n_genes: int) -> np.ndarray:
    """Return the flat index of each row's first gene, shape (n_rows, 1), read-only."""
    offsets = np.arange(0, n_rows * n_genes, n_genes)[:, None]
    offsets.flags.writeable = False
    return offsets


def _pmx_children(keep: np.ndarray, give: np.ndarray, in_segment: np.ndarray) -> np.ndarray:
    """Child = ``give`` on the segment, ``keep`` elsewhere with collisions mapped away.

    mapping[v] = keep[k] for each segment value v = give[k], identity elsewhere (one scatter:
    give is a permutation, so each value is set once). It is held as flat absolute indices
    (row offset + value), so composing it with itself is one gather; ceil(log2 T) compositions
    follow every chain to its end (chains are shorter than T).
    """
    n_rows, n_genes = keep.shape
    offsets = _row_offsets(n_rows, n_genes)
    mapping = np.empty(n_rows * n_genes, dtype=keep.dtype)
    mapping[offsets + give] = offsets + np.where(in_segment, keep, give)
    for _ in range(max(1, math.ceil(math.log2(n_genes)))):
        mapping = mapping[mapping]
    return np.where(in_segment, give, mapping[offsets + keep] - offsets)


def swap_mutation(population: np.ndarray, prob: float, rng: np.random.Generator) -> None:
    """Mutate in place: gene i (in order) swaps with a uniformly drawn other gene w.p. ``prob``.

    The same sequential swaps as DEAP's mutShuffleIndexes; the few hits (about P * T * prob) are
    applied on a flat Python list, which beats a numpy pass per gene at these sizes.
    """
    n_pop, n_genes = population.shape
    if n_genes < 2:
        return
    hit = np.flatnonzero(rng.random(n_pop * n_genes) < prob)  # flat, row-major: gene order
    partners = _uniform_ints(rng, n_genes - 1, hit.shape)
    genes = hit % n_genes
    partners += (partners >= genes) + (hit - genes)
    flat = population.ravel().tolist()
    for i, j in zip(hit.tolist(), partners.tolist(), strict=True):
        flat[i], flat[j] = flat[j], flat[i]
    population[...] = np.fromiter(flat, dtype=population.dtype, count=len(flat)).reshape(
        n_pop, n_genes
    )


def evolve(
    costs: np.ndarray,
    params: GaParams,
    unassigned_penalty: float,
    rng: np.random.Generator,
    evaluate: Callable[[np.ndarray], np.ndarray] | None = None,
) -> tuple[np.ndarray, int]:
    """Return the best order found over ``costs`` (A, T) and the generations run.

    ``evaluate`` maps orders (P, T) to fitness (P,), lower better; default the paper's, the
    decoded orders' summed c(a, t) (ga-tour passes the tour cost).
    """
    n_tasks = costs.shape[1]
    if n_tasks < 2:
        return np.arange(n_tasks), 0
    n_pop = params.population
    population = np.argsort(rng.random((n_pop, n_tasks)), axis=1)
    if evaluate is None:
        evaluate = fitness_function(costs, unassigned_penalty)
    fitness = evaluate(population)
    best = float(fitness.min())
    n_children = n_pop - params.elites
    n_pairs = (n_children + 1) // 2
    generations = stale = 0
    while generations < params.max_generations and stale < params.stall_generations:
        elites = fitness.argsort(kind="stable")[: params.elites]
        parents = tournament(fitness, 2 * n_pairs, params.tournament, rng)
        partners = parents.reshape(2, n_pairs)[::-1].ravel()
        children = _pmx_stacked(
            population[parents], population[partners], params.crossover_prob, rng
        )[:n_children]
        swap_mutation(children, params.mutation_prob, rng)
        population = np.concatenate([population[elites], children])
        fitness = np.concatenate([fitness[elites], evaluate(children)])
        generations += 1
        new_best = float(fitness.min())
        if best - new_best > IMPROVEMENT_REL_TOL * max(1.0, abs(best)):
            best, stale = new_best, 0
        else:
            stale += 1
    return population[int(fitness.argmin())], generations


class GaAllocator:
    """The paper's GA behind the Allocator interface."""

    name = "ga"

    def __init__(self, params: GaParams | None = None) -> None:
        self.params = params if params is not None else GaParams()

    def allocate(self, problem: AllocationProblem, rng: np.random.Generator) -> Allocation:
        """Return the GA's best allocation, its generations and wall time."""
        penalty = problem.cost.unassigned_penalty
        return timed_allocation(
            self.name, problem, rng, lambda costs, r: evolve(costs, self.params, penalty, r)
        )
