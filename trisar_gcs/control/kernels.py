"""The control step's inner loops, compiled with numba: pair searches, the PSO, the repulsion.

Why compiled: at the paper's fleet sizes a vectorised numpy step is some two hundred small array
calls, each a few microseconds of dispatch whatever its size, and the ground station's control
step lies on the serial path of every lockstep step (docs/scaling.md#where-a-lockstep-step-goes).
Loops over agents, particles and pairs cost what their arithmetic costs.

The loops do the arithmetic of the numpy code they replaced, operation for operation and in the
same order (a squared norm is (x^2 + y^2) + z^2, a clamp v * (v_max / sqrt(max(|v|^2, v_max^2))),
bincount's sums in pair order), and numba contracts nothing into fused multiply-adds without
fastmath, so every recorded seed flies the same floats (tests/unit/gcs/test_control_floats.py).
The random draws stay with the callers, in numpy, in the documented order.

Callers import this module inside their functions: numba costs about 0.4 s to import, and it
loads the standard library's socket (so this module is not a layering-test core). Compiled code
is cached on disk where numba finds a writable place (`_compiled`); `control.step.warm_up`
compiles or loads it before an episode's clock runs.
Pure: numpy and numba only.
"""

from __future__ import annotations

import functools
import logging
import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numba import njit

logger = logging.getLogger(__name__)


@functools.cache
def _warn_uncached() -> None:
    logger.warning(
        "numba finds no writable cache directory (beside %s, NUMBA_CACHE_DIR or the user's "
        "cache): the control loops compile afresh in each process, some seconds each time; "
        "set NUMBA_CACHE_DIR to a writable directory",
        __file__,
    )


def _compiled(function: Callable[..., Any]) -> Any:
    """numba's njit with its machine code cached on disk, or uncached where it cannot be.

    numba caches beside the module, else in NUMBA_CACHE_DIR or the user's cache directory.
    With none of them writable (a read-only install and home, as in some containers) a cached
    njit raises at decoration, which would make the ground station fail on import.
    """
    try:
        return njit(cache=True)(function)
    except RuntimeError:  # "cannot cache function ...: no locator available for file ..."
        _warn_uncached()
        return njit(function)


def frozen(array: np.ndarray) -> np.ndarray:
    """Return `array` as a read-only C-contiguous float64 view (a copy only if it must convert).

    Each argument type is its own compiled signature, and a fleet snapshot's arrays are
    read-only while others are not: one type for both means one compile, done by `warm_up`.
    """
    view = np.ascontiguousarray(array, dtype=float).view()
    view.flags.writeable = False
    return view


@_compiled
def _squared(x: float, y: float, z: float) -> float:
    """|v|^2 as np.vecdot adds it: (x^2 + y^2) + z^2."""
    return (x * x + y * y) + z * z


@_compiled
def _with_room(keys: np.ndarray, count: int) -> np.ndarray:
    """Return `keys`, or a copy twice its size once full, so that keys[count] can be written."""
    if count < keys.size:
        return keys
    return np.concatenate((keys, np.empty(keys.size, dtype=np.int64)))


@_compiled
def close_pairs(pos: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Return (i, j), i < j, lexicographic, of every pair with |p_i - p_j|^2 < radius^2.

    Sorted by x, each agent is measured against those after it until their x differ by radius
    or more: such a pair's squared distance is at least radius^2 in floats too (rounding is
    monotonic), so the sweep finds exactly the pairs an all-pairs test would.
    """
    n = pos.shape[0]
    order = np.argsort(pos[:, 0], kind="mergesort")
    r2 = radius * radius
    keys = np.empty(16, dtype=np.int64)
    count = 0
    for s in range(n):
        a = order[s]
        for t in range(s + 1, n):
            b = order[t]
            if pos[b, 0] - pos[a, 0] >= radius:
                break
            lo, hi = min(a, b), max(a, b)
            d2 = _squared(pos[lo, 0] - pos[hi, 0], pos[lo, 1] - pos[hi, 1], pos[lo, 2] - pos[hi, 2])
            if d2 < r2:
                keys = _with_room(keys, count)
                keys[count] = lo * n + hi
                count += 1
    found = np.sort(keys[:count])
    return found // n, found % n


@_compiled
def box_pairs(
    pos: np.ndarray, lo: np.ndarray, hi: np.ndarray, margin: float
) -> tuple[np.ndarray, np.ndarray]:
    """Return (point, box) of every point inside a box inflated by margin, point by point.

    Inside means lo - margin <= p <= hi + margin on every axis, bounds included.
    """
    n, m = pos.shape[0], lo.shape[0]
    keys = np.empty(16, dtype=np.int64)
    count = 0
    for k in range(n):
        for b in range(m):
            inside = True
            for axis in range(3):
                c = pos[k, axis]
                if not (c >= lo[b, axis] - margin and c <= hi[b, axis] + margin):
                    inside = False
                    break
            if inside:
                keys = _with_room(keys, count)
                keys[count] = k * m + b
                count += 1
    found = keys[:count]
    return found // m, found % m


@_compiled
def _clamp_into(out: np.ndarray, x: float, y: float, z: float, v_max: float) -> None:
    """out = v scaled back to v_max if longer: v * (v_max / sqrt(max(|v|^2, v_max^2)))."""
    f = v_max / math.sqrt(max(_squared(x, y, z), v_max * v_max))
    out[0], out[1], out[2] = x * f, y * f, z * f


@_compiled
def score(
    vel: np.ndarray,
    offset: np.ndarray,
    dt: float,
    cost: np.ndarray,
    peers: np.ndarray,
    peer_rel: np.ndarray,
    walls: np.ndarray,
    wall_centre: np.ndarray,
    wall_half: np.ndarray,
    d_safe: float,
    penalty: float,
) -> None:
    """cost = |v dt + offset| + penalty per neighbour within d_safe of q and per box holding q.

    vel (R, P, 3) are the candidates, offset (R, 3) = p - target, so q - target = v dt + offset;
    cost (R, P) is written in place. A neighbour is within d_safe strictly, a box (inflated by
    d_safe) holds q bounds included. peers[e] is the row of pair e, peer_rel[e] = p_row -
    p_neighbour; walls[e] the row of box pair e, wall_centre[e] its centre - p_row, wall_half[e]
    its half extents + d_safe. With no pair at all no penalty is added, as the numpy code
    skipped it.
    """
    rows, size = cost.shape
    for k in range(rows):
        for p in range(size):
            cost[k, p] = math.sqrt(
                _squared(
                    vel[k, p, 0] * dt + offset[k, 0],
                    vel[k, p, 1] * dt + offset[k, 1],
                    vel[k, p, 2] * dt + offset[k, 2],
                )
            )
    if peers.size + walls.size == 0:
        return
    d2 = d_safe**2
    hits = np.zeros((rows, size))
    for e in range(peers.size):
        k = peers[e]
        for p in range(size):
            d = _squared(
                vel[k, p, 0] * dt + peer_rel[e, 0],
                vel[k, p, 1] * dt + peer_rel[e, 1],
                vel[k, p, 2] * dt + peer_rel[e, 2],
            )
            if d < d2:
                hits[k, p] += 1.0
    for e in range(walls.size):
        k = walls[e]
        for p in range(size):
            inside = True
            for axis in range(3):
                if not (abs(vel[k, p, axis] * dt - wall_centre[e, axis]) <= wall_half[e, axis]):
                    inside = False
                    break
            if inside:
                hits[k, p] += 1.0
    for k in range(rows):
        for p in range(size):
            cost[k, p] = cost[k, p] + penalty * hits[k, p]


@_compiled
def _first_min(values: np.ndarray) -> int:
    """Index of the first smallest value, as argmin picks it."""
    best = 0
    for p in range(1, values.size):
        if values[p] < values[best]:
            best = p
    return best


@_compiled
def pso(
    pos: np.ndarray,
    target: np.ndarray,
    owner: np.ndarray,
    noise: np.ndarray,
    r: np.ndarray,
    box_lo: np.ndarray,
    box_hi: np.ndarray,
    v_max: float,
    dt: float,
    inertia: float,
    c1: float,
    c2: float,
    penalty: float,
    d_safe: float,
    reach: float,
    penalties: bool,
) -> np.ndarray:
    """Return the PSO's best velocity (N, 3) of every owner row; other rows are zero.

    noise (R, P, 3) are the start draws, r (K, 2, R, P, 1) the r1 and r2 of every iteration;
    see pso.py for the algorithm. Penalties look at pairs within `reach` of an owner only.
    """
    n, rows, size, iterations = pos.shape[0], owner.size, noise.shape[1], r.shape[0]
    out = np.zeros((n, 3))
    row_of = np.full(n, -1, dtype=np.intp)
    for k in range(rows):
        row_of[owner[k]] = k
    peers, peer_rel = np.empty(0, dtype=np.intp), np.empty((0, 3))
    walls, wall_centre, wall_half = np.empty(0, dtype=np.intp), np.empty((0, 3)), np.empty((0, 3))
    if penalties:
        i, j = close_pairs(pos, reach)
        peers = np.empty(2 * i.size, dtype=np.intp)
        peer_rel = np.empty((2 * i.size, 3))
        e = 0
        for me, other in ((i, j), (j, i)):
            for q in range(i.size):
                if row_of[me[q]] >= 0:
                    peers[e] = row_of[me[q]]
                    for axis in range(3):
                        peer_rel[e, axis] = pos[me[q], axis] - pos[other[q], axis]
                    e += 1
        peers, peer_rel = peers[:e], peer_rel[:e]
        if box_lo.shape[0]:
            at, box = box_pairs(pos, box_lo, box_hi, reach)
            walls = np.empty(at.size, dtype=np.intp)
            wall_centre, wall_half = np.empty((at.size, 3)), np.empty((at.size, 3))
            e = 0
            for q in range(at.size):
                k = row_of[at[q]]
                if k >= 0:
                    walls[e] = k
                    for axis in range(3):
                        low, high = box_lo[box[q], axis], box_hi[box[q], axis]
                        wall_centre[e, axis] = (low + high) / 2 - pos[at[q], axis]
                        wall_half[e, axis] = (high - low) / 2 + d_safe
                    e += 1
            walls, wall_centre, wall_half = walls[:e], wall_centre[:e], wall_half[:e]
    offset = np.empty((rows, 3))
    vel = np.empty((rows, size, 3))
    for k in range(rows):
        o = owner[k]
        dx, dy, dz = target[o, 0] - pos[o, 0], target[o, 1] - pos[o, 1], target[o, 2] - pos[o, 2]
        dist = math.sqrt(_squared(dx, dy, dz))
        scale, speed = max(dist, 1e-12), min(v_max, dist)
        bx, by, bz = dx / scale * speed, dy / scale * speed, dz / scale * speed
        for axis in range(3):
            offset[k, axis] = pos[o, axis] - target[o, axis]
        for p in range(size):
            _clamp_into(
                vel[k, p], bx + noise[k, p, 0], by + noise[k, p, 1], bz + noise[k, p, 2], v_max
            )
    cost = np.empty((rows, size))
    args = (peers, peer_rel, walls, wall_centre, wall_half, d_safe, penalty)
    score(vel, offset, dt, cost, *args)
    best_v, best_c = vel.copy(), cost.copy()
    g = np.empty(rows, dtype=np.intp)
    for k in range(rows):
        g[k] = _first_min(best_c[k])
    for it in range(iterations):
        for k in range(rows):
            gx, gy, gz = best_v[k, g[k], 0], best_v[k, g[k], 1], best_v[k, g[k], 2]
            for p in range(size):
                # w v + a (pbest - v) + b (gbest - v) = (w - a - b) v + a pbest + b gbest
                a, b = c1 * r[it, 0, k, p, 0], c2 * r[it, 1, k, p, 0]
                keep = inertia - a - b
                v, pb = vel[k, p], best_v[k, p]
                _clamp_into(
                    v,
                    keep * v[0] + a * pb[0] + b * gx,
                    keep * v[1] + a * pb[1] + b * gy,
                    keep * v[2] + a * pb[2] + b * gz,
                    v_max,
                )
        score(vel, offset, dt, cost, *args)
        for k in range(rows):
            for p in range(size):
                if cost[k, p] < best_c[k, p]:
                    best_v[k, p] = vel[k, p]
                best_c[k, p] = min(cost[k, p], best_c[k, p])
            g[k] = _first_min(best_c[k])
    for k in range(rows):
        out[owner[k]] = best_v[k, g[k]]
    return out


@_compiled
def _push_into(out: np.ndarray, x: float, y: float, z: float, d_safe: float, k_rep: float) -> None:
    """out += k_rep * (x, y, z) / d * (d_safe - d) / d_safe, nothing where d = 0 or d >= d_safe."""
    dist = math.sqrt(_squared(x, y, z))
    if dist > 0.0 and dist < d_safe:
        gain = k_rep * (d_safe - dist) / (d_safe * dist)
        out[0] += x * gain
        out[1] += y * gain
        out[2] += z * gain


@_compiled
def _beyond(c: float, low: float, high: float) -> float:
    """How far c lies beyond [low, high] (signed, 0 inside): c - clip(c, low, high)."""
    return c - min(max(c, low), high)


@_compiled
def repulsion(
    pos: np.ndarray, box_lo: np.ndarray, box_hi: np.ndarray, d_safe: float, k_rep: float
) -> np.ndarray:
    """Return the linear repulsion (N, 3) from neighbours and boxes; see repulsion.py.

    Each agent's pushes are summed in pair order as the numpy code's bincounts summed them:
    those of its pairs as the lower index, minus those as the higher, plus those of boxes.
    """
    n = pos.shape[0]
    out = np.zeros((n, 3))
    i, j = close_pairs(pos, d_safe)
    if i.size:
        as_lower, as_higher = np.zeros((n, 3)), np.zeros((n, 3))
        for q in range(i.size):
            a, b = i[q], j[q]
            x, y, z = pos[a, 0] - pos[b, 0], pos[a, 1] - pos[b, 1], pos[a, 2] - pos[b, 2]
            _push_into(as_lower[a], x, y, z, d_safe, k_rep)
            _push_into(as_higher[b], x, y, z, d_safe, k_rep)
        out = (out + as_lower) - as_higher
    if box_lo.shape[0]:
        at, box = box_pairs(pos, box_lo, box_hi, d_safe)
        if at.size:
            from_boxes = np.zeros((n, 3))
            for q in range(at.size):
                k, b = at[q], box[q]
                x = _beyond(pos[k, 0], box_lo[b, 0], box_hi[b, 0])
                y = _beyond(pos[k, 1], box_lo[b, 1], box_hi[b, 1])
                z = _beyond(pos[k, 2], box_lo[b, 2], box_hi[b, 2])
                _push_into(from_boxes[k], x, y, z, d_safe, k_rep)
            out = out + from_boxes
    return out
