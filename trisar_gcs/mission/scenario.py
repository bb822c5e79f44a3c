"""The scenario: a mission file (TOML) validated into frozen, typed values.

Owns the mission file's schema, its loader (every error names file, field and line), the
ground-target jitter drawn from the episode's generator, and the writer `dump_scenario` whose text
the loader reads back. Coordinates are local ENU metres about ``origin``. The vehicle index i of
``agents[i]`` is its MAVLink instance (system id i + 1). Pure: imports no socket, zenoh, jsbsim or
pymavlink.
"""

from __future__ import annotations

import enum
import hashlib
import json
import math
import re
import tomllib
from dataclasses import dataclass, fields, replace
from pathlib import Path

import numpy as np

from trisar_fleet.contract.energy import EnergyModel
from trisar_fleet.contract.frames import GeodeticOrigin, Vec3
from trisar_gcs.allocation.params import CostParams, GaParams
from trisar_gcs.control.params import AvoidanceParams, PsoParams
from trisar_gcs.errors import ScenarioError
from trisar_gcs.mission._reader import Source, Table

GROUND_Z_M = 0.0  # local ENU z of the ground the origin stands on

URGENCY_MIN = 1.0
URGENCY_MAX = 10.0


class Role(enum.Enum):
    """What an agent does: search agents are allocated targets, relays hold a station."""

    SEARCH = "search"
    RELAY = "relay"


class TargetType(enum.Enum):
    """Where a target sits; the type sets the cost function's factor tau."""

    ROOFTOP = "rooftop"
    GROUND = "ground"


@dataclass(frozen=True, slots=True)
class AgentSpec:
    """One vehicle of the fleet; station_enu_m only for relays."""

    agent_id: str
    role: Role
    spawn_enu_m: Vec3
    station_enu_m: Vec3 | None = None


@dataclass(frozen=True, slots=True)
class TargetSpec:
    """One target; jitter_m is the half-width of U(-j, j) added to x and y (ground only)."""

    target_id: str
    pos_enu_m: Vec3
    target_type: TargetType
    urgency: float
    jitter_m: float


@dataclass(frozen=True, slots=True)
class Box:
    """An axis-aligned box in local ENU metres (an obstacle, or the world bounds)."""

    name: str
    min_enu_m: Vec3
    max_enu_m: Vec3

    def __post_init__(self) -> None:
        if not all(lo < hi for lo, hi in zip(self.min_enu_m, self.max_enu_m, strict=True)):
            raise ValueError(f"min_enu_m = {self.min_enu_m} must be below max_enu_m on every axis")

    def contains(self, p_enu_m: Vec3) -> bool:
        """Return whether a point lies inside the box or on its faces."""
        return all(
            lo <= v <= hi for lo, v, hi in zip(self.min_enu_m, p_enu_m, self.max_enu_m, strict=True)
        )


@dataclass(frozen=True, slots=True)
class Thresholds:
    """Reach radii (m), speed limit (m/s), control period (s) and the step cut-off."""

    reach_3d_m: float
    reach_horizontal_m: float
    v_max_m_s: float
    dt_s: float
    max_steps: int

    def __post_init__(self) -> None:
        for name in ("reach_3d_m", "reach_horizontal_m", "v_max_m_s", "dt_s"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} = {getattr(self, name)} must be > 0")
        if self.max_steps < 1:
            raise ValueError(f"max_steps = {self.max_steps} must be >= 1")


@dataclass(frozen=True, slots=True)
class Scenario:
    """A validated mission: fleet, targets, world and every algorithm parameter."""

    name: str
    description: str
    path: str
    sha256: str
    origin: GeodeticOrigin
    agents: tuple[AgentSpec, ...]
    targets: tuple[TargetSpec, ...]
    obstacles: tuple[Box, ...]
    bounds: Box
    thresholds: Thresholds
    avoidance: AvoidanceParams
    pso: PsoParams
    ga: GaParams
    cost: CostParams
    energy: EnergyModel

    def jittered_targets(self, rng: np.random.Generator) -> tuple[TargetSpec, ...]:
        """Return the targets with ground targets moved by U(-j, j) on x and y.

        Draws two numbers per ground target in mission-file order (x then y), so one seed gives
        one set of positions; rooftop targets never move and draw nothing.
        """
        ground = [t for t in self.targets if t.target_type is TargetType.GROUND]
        unit = rng.uniform(-1.0, 1.0, size=(len(ground), 2))
        moved = {}
        for t, (ux, uy) in zip(ground, unit, strict=True):
            x, y, z = t.pos_enu_m
            moved[t.target_id] = replace(
                t, pos_enu_m=(x + float(ux) * t.jitter_m, y + float(uy) * t.jitter_m, z)
            )
        return tuple(moved.get(t.target_id, t) for t in self.targets)

    def search_agents(self) -> tuple[AgentSpec, ...]:
        """Return the agents that are allocated targets, in fleet order."""
        return tuple(a for a in self.agents if a.role is Role.SEARCH)

    def ground_spawns_enu_m(self) -> tuple[Vec3, ...]:
        """Return each agent's spawn brought down to the ground (z = 0), in fleet order.

        Where a fleet of real (simulated) drones starts: on the ground below the spawn ring,
        from which the episode's start phase takes them up.
        """
        return tuple((a.spawn_enu_m[0], a.spawn_enu_m[1], GROUND_Z_M) for a in self.agents)

    def relay_agents(self) -> tuple[AgentSpec, ...]:
        """Return the agents that hold relay stations, in fleet order."""
        return tuple(a for a in self.agents if a.role is Role.RELAY)

    def agent_index(self, agent_id: str) -> int:
        """Return the vehicle index (MAVLink instance; system id = index + 1) of an agent."""
        for i, a in enumerate(self.agents):
            if a.agent_id == agent_id:
                return i
        raise KeyError(agent_id)


def default_scenario_path() -> Path:
    """Return the shipped paper metropolis, ``mission_files/metropolis.toml``."""
    from mission_files import scenario_path

    return scenario_path()


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a mission file.

    Raises:
        ScenarioError: the file is unreadable, not TOML, or has an unknown key, a wrong type, an
            out-of-range value or a missing field; the message names file, field and line.
    """
    path_text = str(path)
    try:
        raw = Path(path).read_bytes()
        text = raw.decode("utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(path_text, "", f"cannot read the mission file: {exc}") from None
    try:
        document = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        m = re.search(r"line (\d+)", str(exc))
        line = int(m.group(1)) if m else None
        raise ScenarioError(path_text, "", f"not valid TOML: {exc}", line) from None
    source = Source(path_text, text)
    return _build(Table(source, document), path_text, hashlib.sha256(raw).hexdigest())


def _build(root: Table, path: str, sha256: str) -> Scenario:
    name = root.string("name")
    description = root.string("description")
    origin = root.table("origin").dataclass(GeodeticOrigin)
    bounds = _box(root.table("bounds"), "bounds")
    agents = _agents(root)
    targets = _targets(root)
    obstacles = (
        tuple(_box(t, None) for t in root.tables("obstacles")) if root.has("obstacles") else ()
    )
    scenario = Scenario(
        name=name,
        description=description,
        path=path,
        sha256=sha256,
        origin=origin,
        agents=agents,
        targets=targets,
        obstacles=obstacles,
        bounds=bounds,
        thresholds=root.table("thresholds").dataclass(Thresholds),
        avoidance=root.table("avoidance").dataclass(AvoidanceParams),
        pso=root.table("pso").dataclass(PsoParams),
        ga=root.table("ga").dataclass(GaParams),
        cost=root.table("cost").dataclass(CostParams),
        energy=root.table("energy").dataclass(EnergyModel),
    )
    root.finish()
    _check_inside_bounds(root, scenario)
    _check_clear_of_obstacles(root, scenario)
    return scenario


def _box(t: Table, name: str | None) -> Box:
    return t.dataclass(Box, **({"name": name} if name is not None else {}))


def _agents(root: Table) -> tuple[AgentSpec, ...]:
    tables = root.tables("agents")
    ring = _ring(root.table("spawn_ring")) if root.has("spawn_ring") else None
    agents: list[AgentSpec] = []
    for i, t in enumerate(tables):
        agent_id = t.string("id")
        if any(a.agent_id == agent_id for a in agents):
            raise t.error("id", f"{agent_id!r} is used by an earlier agent")
        role = t.choice("role", Role)
        if ring is not None and t.has("spawn_enu_m"):
            raise t.error("spawn_enu_m", "is given although [spawn_ring] places every agent")
        if ring is None and not t.has("spawn_enu_m"):
            raise t.error("spawn_enu_m", "is missing (no [spawn_ring] to place the agent)")
        spawn = _ring_position(ring, i, len(tables)) if ring else _vec3(t, "spawn_enu_m")
        station = None
        if role is Role.RELAY:
            station = _vec3(t, "station_enu_m")
        elif t.has("station_enu_m"):
            raise t.error("station_enu_m", "is only for relay agents")
        t.finish()
        agents.append(AgentSpec(agent_id, role, spawn, station))
    if not any(a.role is Role.SEARCH for a in agents):
        raise root.error("agents", "has no search agent")
    return tuple(agents)


def _ring(t: Table) -> tuple[float, float, float, float, float]:
    cx, cy = t.vector("centre_enu_m", 2)
    radius = t.number("radius_m", 0.0)
    base = t.number("alt_base_m")
    step = t.number("alt_step_m")
    t.finish()
    return cx, cy, radius, base, step


def _ring_position(ring: tuple[float, float, float, float, float], i: int, n: int) -> Vec3:
    """Agent i of n: angle 2*pi*i/n on the ring, altitude base + step * i."""
    cx, cy, radius, base, step = ring
    angle = 2.0 * math.pi * i / n
    return (cx + radius * math.cos(angle), cy + radius * math.sin(angle), base + step * i)


def _vec3(t: Table, key: str) -> Vec3:
    x, y, z = t.vector(key, 3)
    return (x, y, z)


def _targets(root: Table) -> tuple[TargetSpec, ...]:
    targets: list[TargetSpec] = []
    for t in root.tables("targets"):
        target_id = t.string("id")
        if any(s.target_id == target_id for s in targets):
            raise t.error("id", f"{target_id!r} is used by an earlier target")
        target_type = t.choice("type", TargetType)
        pos = _vec3(t, "pos_enu_m")
        urgency = t.number("urgency", URGENCY_MIN, URGENCY_MAX)
        jitter = t.number("jitter_m", 0.0)
        if target_type is TargetType.ROOFTOP and jitter != 0.0:
            raise t.error("jitter_m", f"{jitter:g} must be 0 for a rooftop target")
        t.finish()
        targets.append(TargetSpec(target_id, pos, target_type, urgency, jitter))
    return tuple(targets)


def _check_inside_bounds(root: Table, s: Scenario) -> None:
    """Every spawn, station and target (with its full jitter) must lie inside the geofence."""
    source = root.source
    for i, a in enumerate(s.agents):
        for key, p in (("spawn_enu_m", a.spawn_enu_m), ("station_enu_m", a.station_enu_m)):
            if p is not None and not s.bounds.contains(p):
                field = (
                    f"agents[{i}].{key}"
                    if key == "station_enu_m" or not root.has("spawn_ring")
                    else "spawn_ring"
                )
                raise source.error(field, f"{p} is outside the bounds")
    for i, t in enumerate(s.targets):
        x, y, z = t.pos_enu_m
        j = t.jitter_m
        corners = ((x - j, y - j, z), (x + j, y + j, z))
        if not all(s.bounds.contains(c) for c in corners):
            raise source.error(
                f"targets[{i}].pos_enu_m", f"{t.pos_enu_m} (+- jitter) is outside the bounds"
            )


def _inflated_box_holding(s: Scenario, lo: Vec3, hi: Vec3) -> tuple[Box, Box] | None:
    """Return (obstacle, its d_safe-inflated box) of the first obstacle meeting [lo, hi], if any."""
    m = s.avoidance.d_safe_m
    for b in s.obstacles:
        grown = Box(
            b.name,
            (b.min_enu_m[0] - m, b.min_enu_m[1] - m, b.min_enu_m[2] - m),
            (b.max_enu_m[0] + m, b.max_enu_m[1] + m, b.max_enu_m[2] + m),
        )
        if all(
            g0 <= p1 and p0 <= g1
            for p0, p1, g0, g1 in zip(lo, hi, grown.min_enu_m, grown.max_enu_m, strict=True)
        ):
            return b, grown
    return None


def obstacle_conflict(s: Scenario, *, spawn_ring: bool = False) -> tuple[str, str] | None:
    """Return (field, message) for the first spawn, station or target in an inflated obstacle.

    Each obstacle is inflated by d_safe on every side; a ground target counts with its full
    jitter square. A point there counts drone-obstacle violation-steps for as long as a vehicle
    flies to it or holds at it, which measures the mission file rather than the controller.
    ``spawn_ring`` names the ring as the field of a spawn (the loader's file had one).
    """
    items: list[tuple[str, str, Vec3, float]] = []
    for i, a in enumerate(s.agents):
        spawn_field = "spawn_ring" if spawn_ring else f"agents[{i}].spawn_enu_m"
        items.append((spawn_field, f"the spawn of {a.agent_id}", a.spawn_enu_m, 0.0))
        if a.station_enu_m is not None:
            station_field = f"agents[{i}].station_enu_m"
            items.append((station_field, f"the station of {a.agent_id}", a.station_enu_m, 0.0))
    for i, t in enumerate(s.targets):
        what = f"target {t.target_id} (+- jitter)"
        items.append((f"targets[{i}].pos_enu_m", what, t.pos_enu_m, t.jitter_m))
    for field, what, (x, y, z), j in items:
        hit = _inflated_box_holding(s, (x - j, y - j, z), (x + j, y + j, z))
        if hit is not None:
            b, g = hit
            extent = ", ".join(
                f"{axis} [{lo:g}, {hi:g}]"
                for axis, lo, hi in zip("xyz", g.min_enu_m, g.max_enu_m, strict=True)
            )
            return field, (
                f"{what} at {(x, y, z)} is inside obstacle {b.name!r} inflated by d_safe_m = "
                f"{s.avoidance.d_safe_m:g} m ({extent}); move it out of that box"
            )
    return None


def _check_clear_of_obstacles(root: Table, s: Scenario) -> None:
    conflict = obstacle_conflict(s, spawn_ring=root.has("spawn_ring"))
    if conflict is not None:
        raise root.source.error(*conflict)


def dump_scenario(s: Scenario) -> str:
    """Return TOML text that load_scenario reads back into an equal scenario.

    Spawn positions are written per agent (no ring), floats with repr so they round-trip exactly;
    path and sha256 belong to the file written, not to the text.
    """
    out = [f"name = {_toml(s.name)}", f"description = {_toml(s.description)}", ""]
    out += _section("[origin]", s.origin)
    for a in s.agents:
        out += [
            "[[agents]]",
            f"id = {_toml(a.agent_id)}",
            f"role = {_toml(a.role.value)}",
            f"spawn_enu_m = {_toml(a.spawn_enu_m)}",
        ]
        if a.station_enu_m is not None:
            out.append(f"station_enu_m = {_toml(a.station_enu_m)}")
        out.append("")
    for t in s.targets:
        out += [
            "[[targets]]",
            f"id = {_toml(t.target_id)}",
            f"type = {_toml(t.target_type.value)}",
            f"pos_enu_m = {_toml(t.pos_enu_m)}",
            f"urgency = {_toml(t.urgency)}",
            f"jitter_m = {_toml(t.jitter_m)}",
            "",
        ]
    for b in s.obstacles:
        out += _section("[[obstacles]]", b)
    out += _section("[bounds]", s.bounds, skip=("name",))
    for header, value in (
        ("[thresholds]", s.thresholds),
        ("[avoidance]", s.avoidance),
        ("[pso]", s.pso),
        ("[ga]", s.ga),
        ("[cost]", s.cost),
        ("[energy]", s.energy),
    ):
        out += _section(header, value)
    return "\n".join(out)


def _section(header: str, value: object, skip: tuple[str, ...] = ()) -> list[str]:
    lines = [header]
    lines += [
        f"{f.name} = {_toml(getattr(value, f.name))}"
        for f in fields(value)  # type: ignore[arg-type]
        if f.name not in skip
    ]
    return [*lines, ""]


def _toml(value: object) -> str:
    """Format one value as TOML (strings via JSON escapes, floats via repr)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, tuple | list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    raise TypeError(f"cannot write {value!r} as TOML")


__all__ = [
    "AgentSpec",
    "Box",
    "Role",
    "Scenario",
    "ScenarioError",
    "TargetSpec",
    "TargetType",
    "Thresholds",
    "default_scenario_path",
    "dump_scenario",
    "load_scenario",
    "obstacle_conflict",
]
