"""Optimal reciprocal collision avoidance (ORCA) in 3-D, with axis-aligned box obstacles.

van den Berg, Guy, Lin and Manocha, "Reciprocal n-body collision avoidance" (2011). For every pair
of agents within reach, agent i's permitted velocities are the half-space
(v - (v_i + u / 2)) . n >= 0, where u is the smallest change of the relative velocity that takes
it out of the velocity obstacle truncated at the time horizon tau, and n is the outward normal
there: each agent takes half the responsibility. For a box, inflated by d_safe + margin, the agent
takes all of it: it must stay on its side of the plane through the box's nearest point,
n . v >= -dist / tau_obstacle, which keeps p + v t out of the (convex) box for every t. The new
velocity is the one closest to the preferred velocity within every half-space and the v_max
sphere (an incremental 3-D linear program, as RVO2-3D solves it); when the half-spaces leave no
room, the velocity that least violates the agents' half-spaces while keeping the obstacles' is
taken instead. A preference that runs straight into a building's side is turned upwards (see
`climb_when_walled`), since ORCA alone would stop the agent at the wall. If every agent runs
it and tracks its velocity exactly, no two agents come closer than the sum of their radii (the
guarantee the tests check on constructed encounters).

The half-spaces are built for all pairs at once in numpy; the linear program, incremental by
nature, runs per agent on plain floats (a handful of planes each, cheaper than numpy calls).
Pure core: numpy only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from trisar_gcs.control.config import ControlConfig, ControlInput
from trisar_gcs.control.geometry import BoxArrays, norms
from trisar_gcs.control.step import off_step

# Measured on the JSBSim quadcopter (docs/avoidance.md): it holds ACC_MAX_XY = 5 m/s^2.
DEFAULT_ACCEL_LIMIT_M_S2 = 5.0
DEFAULT_MARGIN_M = 0.5  # per agent, for the velocity-tracking lag of a real vehicle
DEFAULT_MAX_NEIGHBOURS = 10
DEFAULT_VEER_RIGHT_DEG = 10.0  # right-of-way habit: breaks the exactly symmetric deadlocks
DEFAULT_JITTER_M_S = 0.1  # and a little noise on the preference for the many-sided ones
EPS = 1e-9

Plane = tuple[float, float, float, float, float, float]  # point (3), unit normal (3)


@dataclass(frozen=True, slots=True)
class OrcaParams:
    """Radius r = d_safe / 2 + margin per agent; time horizon tau = v_max / accel_limit."""

    accel_limit_m_s2: float = DEFAULT_ACCEL_LIMIT_M_S2
    margin_m: float = DEFAULT_MARGIN_M
    max_neighbours: int = DEFAULT_MAX_NEIGHBOURS
    veer_right_deg: float = DEFAULT_VEER_RIGHT_DEG
    jitter_m_s: float = DEFAULT_JITTER_M_S

    def __post_init__(self) -> None:
        if self.accel_limit_m_s2 <= 0 or self.margin_m < 0 or self.max_neighbours < 0:
            raise ValueError("accel_limit_m_s2 must be > 0, margin_m and max_neighbours >= 0")

    def radius_m(self, d_safe_m: float) -> float:
        """Each agent's radius: two agents at 2 r are d_safe + 2 margin apart."""
        return d_safe_m / 2.0 + self.margin_m

    def time_horizon_s(self, v_max_m_s: float) -> float:
        """Time to brake from v_max at the acceleration limit: the change ORCA asks of a vehicle
        over tau is then one it can fly."""
        return v_max_m_s / self.accel_limit_m_s2


def agent_planes(
    pos_enu_m: np.ndarray,
    vel_enu_m_s: np.ndarray,
    radius_m: float,
    *,
    tau_s: float,
    dt_s: float,
    max_neighbours: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return ORCA half-spaces of every agent against its nearest neighbours.

    Returns (owner (E,), point (E, 3), normal (E, 3)); the permitted side of plane e for agent
    owner[e] is (v - point) . normal >= 0. Ordered by owner, then by distance.
    """
    n = pos_enu_m.shape[0]
    if n < 2 or max_neighbours == 0:
        return np.empty(0, dtype=np.intp), np.empty((0, 3)), np.empty((0, 3))
    rel_all = pos_enu_m[None, :, :] - pos_enu_m[:, None, :]  # (N, N, 3): p_j - p_i
    dist2 = np.vecdot(rel_all, rel_all)
    np.fill_diagonal(dist2, np.inf)
    k = min(max_neighbours, n - 1)
    nearest = np.argsort(dist2, axis=1, kind="stable")[:, :k]
    i = np.repeat(np.arange(n), k)
    j = nearest.ravel()
    rel_pos = pos_enu_m[j] - pos_enu_m[i]
    rel_vel = vel_enu_m_s[i] - vel_enu_m_s[j]
    d2 = np.vecdot(rel_pos, rel_pos)
    big_r = 2.0 * radius_m
    u, normal = _orca_u(rel_pos, rel_vel, d2, big_r, (tau_s, dt_s))
    return i, vel_enu_m_s[i] + 0.5 * u, normal


def _unit(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    length = norms(v)
    return v / np.maximum(length, EPS)[:, None], length


def _perpendicular(rel_pos: np.ndarray) -> np.ndarray:
    """A unit vector perpendicular to rel_pos, odd in rel_pos (so n_ji = -n_ij for a pair)."""
    side = np.cross(rel_pos, np.array([0.0, 0.0, 1.0]))
    flat = norms(side) < EPS * np.maximum(norms(rel_pos), 1.0)
    side[flat] = np.cross(rel_pos[flat], np.array([1.0, 0.0, 0.0]))
    return _unit(side)[0]


def _orca_u(
    rel_pos: np.ndarray,
    rel_vel: np.ndarray,
    d2: np.ndarray,
    big_r: float,
    times_s: tuple[float, float],
) -> tuple[np.ndarray, np.ndarray]:
    """Return u (smallest change of v_i - v_j out of the truncated VO) and its normal, (E, 3)."""
    tau, dt = times_s  # time horizon, control period
    r2 = big_r * big_r
    colliding = d2 <= r2
    # Not colliding: w from the cut-off sphere's centre rel_pos / tau.
    w = rel_vel - rel_pos / tau
    w_len2 = np.vecdot(w, w)
    dot = np.vecdot(w, rel_pos)
    on_sphere = (dot < 0.0) & (dot * dot > r2 * w_len2)
    unit_w, w_len = _unit(w)
    u_sphere = (big_r / tau - w_len)[:, None] * unit_w
    # Cone side: in the plane of the axis and rel_vel, the cone's edge leaves the axis at
    # sin(theta) = big_r / |rel_pos|; its outward normal is n = cos(theta) e - sin(theta) axis
    # (e: rel_vel's unit part across the axis) and rel_vel . n the signed distance to it. Angles,
    # not RVO2's quadratic in t, whose b^2 - ac cancels near head-on and tilts the normal.
    axis, dist = _unit(rel_pos)
    across = rel_vel - np.vecdot(rel_vel, axis)[:, None] * axis
    unit_e, e_len = _unit(across)
    head_on = e_len < EPS * np.maximum(norms(rel_vel), 1.0)  # any side will do; pick one oddly
    unit_e[head_on] = _perpendicular(rel_pos[head_on])
    sin_t = big_r / np.maximum(dist, big_r)
    unit_ww = np.sqrt(1.0 - sin_t * sin_t)[:, None] * unit_e - sin_t[:, None] * axis
    u_cone = -np.vecdot(rel_vel, unit_ww)[:, None] * unit_ww
    # Already closer than big_r: leave the sphere within one step.
    wc = rel_vel - rel_pos / dt
    unit_wc, wc_len = _unit(wc)
    u_coll = (big_r / dt - wc_len)[:, None] * unit_wc
    u = np.where(colliding[:, None], u_coll, np.where(on_sphere[:, None], u_sphere, u_cone))
    normal = np.where(colliding[:, None], unit_wc, np.where(on_sphere[:, None], unit_w, unit_ww))
    return u, normal


def obstacle_planes(
    pos_enu_m: np.ndarray,
    boxes: BoxArrays,
    inflate_m: float,
    *,
    tau_s: float,
    dt_s: float,
    reach_m: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return each agent's half-spaces against the boxes (inflated by inflate_m) within reach_m.

    Outside a box: n . v >= -dist / tau through the nearest point (point = -n dist / tau).
    Inside: leave along the axis of least depth within a step, n . v >= depth / dt.
    """
    if boxes.count == 0:
        return np.empty(0, dtype=np.intp), np.empty((0, 3)), np.empty((0, 3))
    lo, hi = boxes.min_enu_m - inflate_m, boxes.max_enu_m + inflate_m
    p = pos_enu_m[:, None, :]
    nearest = np.clip(p, lo, hi)  # (N, M, 3)
    away = p - nearest
    dist = norms(away)
    agent, box = np.nonzero(dist < reach_m)
    away, dist = away[agent, box], dist[agent, box]
    outside = dist > EPS
    normal = away / np.maximum(dist, EPS)[:, None]
    speed = -dist / tau_s
    if not outside.all():
        q = pos_enu_m[agent[~outside]]
        depth_lo = q - lo[box[~outside]]
        depth_hi = hi[box[~outside]] - q
        depths = np.concatenate([depth_lo, depth_hi], axis=1)  # -x, -y, -z, +x, +y, +z exits
        exit_axis = depths.argmin(axis=1)
        exit_normal = np.zeros((q.shape[0], 3))
        rows = np.arange(q.shape[0])
        exit_normal[rows, exit_axis % 3] = np.where(exit_axis < 3, -1.0, 1.0)
        normal[~outside] = exit_normal
        speed[~outside] = depths[rows, exit_axis] / dt_s
    return agent, normal * speed[:, None], normal


def orca_velocities(
    pos_enu_m: np.ndarray,
    vel_enu_m_s: np.ndarray,
    pref_enu_m_s: np.ndarray,
    *,
    boxes: BoxArrays,
    d_safe_m: float,
    v_max_m_s: float,
    dt_s: float,
    params: OrcaParams,
    rng: np.random.Generator,
) -> np.ndarray:
    """Return the ORCA velocity (N, 3) of every agent, closest to its preferred one.

    The preference is first turned right by veer_right_deg and given N(0, jitter^2) noise per
    axis from rng (see `veer_right`); without both, exactly symmetric encounters deadlock.

    Args:
        pos_enu_m, vel_enu_m_s: (N, 3) current positions and velocities of every live agent.
        pref_enu_m_s: (N, 3) preferred velocities (the PSO's output, or straight to the goal).
        boxes: obstacles; kept out of by d_safe + margin.
        d_safe_m, v_max_m_s, dt_s: the scenario's separation, speed limit and control period.
        params: acceleration limit (sets tau), margin and neighbour count.
        rng: the episode's generator (the preference's jitter).
    """
    radius = params.radius_m(d_safe_m)
    tau = params.time_horizon_s(v_max_m_s)
    owner, point, normal = agent_planes(
        pos_enu_m, vel_enu_m_s, radius, tau_s=tau, dt_s=dt_s, max_neighbours=params.max_neighbours
    )
    reach = v_max_m_s * tau + d_safe_m
    b_owner, b_point, b_normal = obstacle_planes(
        pos_enu_m, boxes, d_safe_m + params.margin_m, tau_s=tau, dt_s=dt_s, reach_m=reach
    )
    agent_rows = _rows_by_owner(owner, np.hstack([point, normal]), pos_enu_m.shape[0])
    box_rows = _rows_by_owner(b_owner, np.hstack([b_point, b_normal]), pos_enu_m.shape[0])
    pref_m_s = veer_right(pref_enu_m_s, math.radians(params.veer_right_deg))
    pref_m_s = climb_when_walled(pref_m_s, b_owner, b_point * tau, b_normal, v_max_m_s * dt_s)
    if params.jitter_m_s > 0:
        pref_m_s += rng.normal(0.0, params.jitter_m_s, pref_m_s.shape)
    pref = pref_m_s.tolist()
    out = np.empty_like(pref_enu_m_s, dtype=float)
    for k in range(pos_enu_m.shape[0]):
        out[k] = solve_velocity(box_rows[k], agent_rows[k], tuple(pref[k]), v_max_m_s)
    return out


WALL_HEADING_COS = -0.7  # a preference within 45 degrees of straight into a side face is walled
SIDE_FACE_MAX_NZ = 0.5


def climb_when_walled(
    pref_enu_m_s: np.ndarray,
    owner: np.ndarray,
    offset_m: np.ndarray,
    normal: np.ndarray,
    near_m: float,
) -> np.ndarray:
    """Turn the part of a preference that runs into a building's side upwards.

    ORCA, like any local method, stops an agent whose goal lies behind a wall it heads straight
    into: the velocity closest to the preference on the wall's plane is nearly zero. Buildings
    stand on the ground and the sky is open, so an agent within near_m of a side face (its
    plane's offset_m = -n dist, the obstacle plane's point times tau) whose preference points
    into it (cosine below WALL_HEADING_COS) gets the blocked component as a climb instead, and
    ORCA then slides it up and over.
    """
    if owner.size == 0:
        return pref_enu_m_s
    out = pref_enu_m_s.copy()
    into = np.vecdot(pref_enu_m_s[owner], normal)  # < 0: towards the box
    speed = norms(pref_enu_m_s[owner])
    close = -np.vecdot(offset_m, normal) < near_m
    side = np.abs(normal[:, 2]) < SIDE_FACE_MAX_NZ
    walled = side & close & (into < WALL_HEADING_COS * np.maximum(speed, EPS))
    climb = np.full(out.shape[0], -np.inf)  # no floor where no wall
    np.maximum.at(climb, owner[walled], -into[walled])
    out[:, 2] = np.maximum(out[:, 2], climb)
    return out


def veer_right(vel_enu_m_s: np.ndarray, angle_rad: float) -> np.ndarray:
    """Turn every velocity's horizontal part clockwise (seen from above) by angle_rad.

    Two agents preferring exactly opposite velocities meet ORCA planes normal to their line and
    stop face to face (a symmetric deadlock, as in RVO2's own examples, which jitter the
    preference at random); turning everyone's preference to the right, as the rules of the air
    have aircraft meeting head-on do, makes them pass left side to left side instead.
    """
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    out = vel_enu_m_s.astype(float, copy=True)
    out[:, 0] = c * vel_enu_m_s[:, 0] + s * vel_enu_m_s[:, 1]
    out[:, 1] = -s * vel_enu_m_s[:, 0] + c * vel_enu_m_s[:, 1]
    return out


def _rows_by_owner(owner: np.ndarray, rows: np.ndarray, n: int) -> list[list[Plane]]:
    out: list[list[Plane]] = [[] for _ in range(n)]
    for k, row in zip(owner.tolist(), rows.tolist(), strict=True):
        out[k].append(tuple(row))  # type: ignore[arg-type]
    return out


# The linear program on plain floats. A plane is (px, py, pz, nx, ny, nz); permitted side
# (v - p) . n >= 0. V3 is a 3-tuple.
V3 = tuple[float, float, float]


def _dot(a: V3, b: V3) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross(a: V3, b: V3) -> V3:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _add(a: V3, b: V3, s: float = 1.0) -> V3:
    return (a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2])


def _scale(a: V3, s: float) -> V3:
    return (a[0] * s, a[1] * s, a[2] * s)


def _violation(plane: Plane, v: V3) -> float:
    """How far v lies on the forbidden side of plane (> 0: violated)."""
    return (
        (plane[0] - v[0]) * plane[3] + (plane[1] - v[1]) * plane[4] + (plane[2] - v[2]) * plane[5]
    )


def _lp1(
    planes: list[Plane],
    k: int,
    line: tuple[V3, V3],
    r: float,
    goal: tuple[V3, bool],
) -> V3 | None:
    """Best point on the line (point, unit direction) within the sphere and planes[:k].

    goal is (opt, direction): the point nearest opt, or (direction) farthest along opt.
    Returns None if the line has no such point.
    """
    line_p, line_d = line
    opt, direction = goal
    dot = _dot(line_p, line_d)
    disc = dot * dot + r * r - _dot(line_p, line_p)
    if disc < 0.0:
        return None
    root = math.sqrt(disc)
    t_left, t_right = -dot - root, -dot + root
    for pl in planes[:k]:
        n = pl[3:]
        num = _dot(_add(pl[:3], line_p, -1.0), n)  # type: ignore[arg-type]
        den = _dot(line_d, n)  # type: ignore[arg-type]
        if den * den <= EPS:
            if num > 0.0:
                return None
            continue
        t = num / den
        if den >= 0.0:
            t_left = max(t_left, t)
        else:
            t_right = min(t_right, t)
        if t_left > t_right:
            return None
    if direction:
        t = t_right if _dot(opt, line_d) > 0.0 else t_left
    else:
        t = min(max(_dot(line_d, _add(opt, line_p, -1.0)), t_left), t_right)
    return _add(line_p, line_d, t)


def _lp2(planes: list[Plane], k: int, r: float, opt: V3, direction: bool) -> V3 | None:
    """Best point on plane k within the sphere and planes[:k]; None if there is none."""
    pk = planes[k]
    n: V3 = pk[3:]  # type: ignore[assignment]
    p: V3 = pk[:3]  # type: ignore[assignment]
    dist = _dot(p, n)
    if dist * dist > r * r:
        return None
    rad2 = r * r - dist * dist
    centre = _scale(n, dist)
    if direction:
        along = _add(opt, n, -_dot(opt, n))
        len2 = _dot(along, along)
        result = centre if len2 <= EPS else _add(centre, along, math.sqrt(rad2 / len2))
    else:
        proj = _add(opt, n, _dot(_add(p, opt, -1.0), n))
        if _dot(proj, proj) > r * r:
            off = _add(proj, centre, -1.0)
            result = _add(centre, off, math.sqrt(rad2 / max(_dot(off, off), EPS)))
        else:
            result = proj
    for i in range(k):
        if _violation(planes[i], result) > 0.0:
            ni: V3 = planes[i][3:]  # type: ignore[assignment]
            cross = _cross(ni, n)
            c2 = _dot(cross, cross)
            if c2 <= EPS:
                return None
            line_d = _scale(cross, 1.0 / math.sqrt(c2))
            line_n = _cross(line_d, n)
            s = _dot(_add(planes[i][:3], p, -1.0), ni) / _dot(line_n, ni)  # type: ignore[arg-type]
            found = _lp1(planes, i, (_add(p, line_n, s), line_d), r, (opt, direction))
            if found is None:
                return None
            result = found
    return result


def _lp3(planes: list[Plane], r: float, opt: V3, direction: bool) -> tuple[V3, int]:
    """Closest point to opt (or farthest along it) within the sphere and every plane.

    Returns (result, index of the first plane that could not be met, or len(planes)).
    """
    if direction:
        result = _scale(opt, r)
    elif _dot(opt, opt) > r * r:
        result = _scale(opt, r / math.sqrt(_dot(opt, opt)))
    else:
        result = opt
    for k in range(len(planes)):
        if _violation(planes[k], result) > 0.0:
            found = _lp2(planes, k, r, opt, direction)
            if found is None:
                return result, k
            result = found
    return result, len(planes)


def _lp4(planes: list[Plane], hard: int, begin: int, r: float, result: V3) -> V3:
    """Least-violating velocity: minimise the largest violation of planes[hard:], meeting
    planes[:hard] (the obstacles'), from plane `begin` on (RVO2's fallback, in 3-D)."""
    distance = 0.0
    for i in range(max(begin, hard), len(planes)):
        pi = planes[i]
        if _violation(pi, result) <= distance:
            continue
        ni: V3 = pi[3:]  # type: ignore[assignment]
        projected = list(planes[:hard])
        for j in range(hard, i):
            pj = planes[j]
            nj: V3 = pj[3:]  # type: ignore[assignment]
            cross = _cross(nj, ni)
            if _dot(cross, cross) <= EPS:
                if _dot(ni, nj) > 0.0:
                    continue
                point = _scale(_add(pi[:3], pj[:3]), 0.5)  # type: ignore[arg-type]
            else:
                line_n = _cross(cross, ni)
                s = _dot(_add(pj[:3], pi[:3], -1.0), nj) / _dot(line_n, nj)  # type: ignore[arg-type]
                point = _add(pi[:3], line_n, s)  # type: ignore[arg-type]
            nn = _add(nj, ni, -1.0)
            length = math.sqrt(_dot(nn, nn))
            projected.append((*point, *_scale(nn, 1.0 / length)))
        found, failed = _lp3(projected, r, ni, True)
        if failed == len(projected):
            result = found
        distance = _violation(pi, result)
    return result


def solve_velocity(hard: list[Plane], soft: list[Plane], pref: V3, v_max: float) -> V3:
    """Return the velocity closest to pref within |v| <= v_max, the hard planes (obstacles)
    and the soft planes (agents); if no velocity meets them all, the least-violating one."""
    planes = hard + soft
    result, failed = _lp3(planes, v_max, pref, False)
    if failed < len(planes):
        if failed < len(hard):  # the obstacles alone leave no room: best effort on them
            result, _ = _lp3(hard, v_max, pref, False)
            return _lp4(planes, len(hard), len(hard), v_max, result)
        result = _lp4(planes, len(hard), failed, v_max, result)
    return result


def orca_step(state: ControlInput, config: ControlConfig, rng: np.random.Generator) -> np.ndarray:
    """The `orca` level: the PSO towards the target (no penalties, no repulsion) is each agent's
    preferred velocity; ORCA keeps agents and boxes apart around it, within v_max."""
    pref = off_step(state, config, rng)
    return orca_velocities(
        state.pos_enu_m,
        state.vel_enu_m_s,
        pref,
        boxes=config.boxes,
        d_safe_m=config.avoidance.d_safe_m,
        v_max_m_s=config.v_max_m_s,
        dt_s=config.dt_s,
        params=OrcaParams(),
        rng=rng,
    )
