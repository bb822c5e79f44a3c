"""Generated scenarios beyond the paper's scale: N agents, M targets, ring | clustered | asymmetric.

Pure: takes a base scenario (every algorithm parameter, origin, thresholds come from it, the
metropolis by default) and a seeded generator, and returns a Scenario that dump_scenario writes and
load_scenario reads back. Each rooftop target stands on an office block (the metropolis' 14 x 14 x
15 m, target 18 m above its roof); ground targets get the base's ground jitter.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, replace

import numpy as np

from trisar_fleet.contract.frames import Vec3
from trisar_gcs.mission.scenario import (
    AgentSpec,
    Box,
    Role,
    Scenario,
    TargetSpec,
    TargetType,
    obstacle_conflict,
)

BUILDING_HALF_WIDTH_M = 7.0
BUILDING_HEIGHT_M = 15.0
ROOFTOP_TARGET_Z_M = 33.0
GROUND_TARGET_Z_M = 3.0
GROUND_JITTER_M = 2.0
TARGET_SPACING_M = 20.0  # minimum horizontal distance between two targets (buildings apart)
SPAWN_SPACING_M = 5.0  # distance between neighbouring spawns, twice d_safe
SPAWN_CLEARANCE_M = 15.0  # no target or building closer than this to the spawn ring
RELAY_ALT_M = 19.0  # the metropolis' decision: 1.5 m above a building's d_safe-inflated roof
BOUNDS_MARGIN_M = 50.0
MIN_TARGET_RADIUS_M = 35.0
MAX_DRAWS = 10_000


class Layout(enum.Enum):
    """How targets are placed around the spawn."""

    RING = "ring"
    CLUSTERED = "clustered"
    ASYMMETRIC = "asymmetric"


@dataclass(frozen=True, slots=True)
class GenerateSpec:
    """What to generate: agent and target counts, relays among the agents, the layout."""

    agents: int
    targets: int
    layout: Layout = Layout.RING
    relays: int | None = None  # default: 2 per 5 agents, as the metropolis

    def relay_count(self) -> int:
        """Relays among the agents; at least one agent always searches."""
        relays = 2 * (self.agents // 5) if self.relays is None else self.relays
        if not 0 <= relays < self.agents:
            raise ValueError(f"relays = {relays} must be in [0, agents = {self.agents})")
        return relays

    def __post_init__(self) -> None:
        if self.agents < 1 or self.targets < 1:
            raise ValueError(f"agents = {self.agents} and targets = {self.targets} must be >= 1")


def spawn_radius_m(n_agents: int) -> float:
    """Radius whose neighbour chord is SPAWN_SPACING_M (+ rounding margin), at least 4 m."""
    if n_agents < 2:
        return 4.0
    return max(4.0, SPAWN_SPACING_M / (2.0 * math.sin(math.pi / n_agents)) + 0.02)


def target_radius_m(n_agents: int, n_targets: int) -> float:
    """Radius of the target ring: clear of the spawn and TARGET_SPACING_M apart around it."""
    return max(
        MIN_TARGET_RADIUS_M,
        spawn_radius_m(n_agents) + SPAWN_CLEARANCE_M + 10.0,
        n_targets * TARGET_SPACING_M / (2.0 * math.pi),
    )


def _ring_xy(n: int, radius: float, phase: float = 0.0) -> np.ndarray:
    angles = phase + 2.0 * math.pi * np.arange(n) / n
    return radius * np.column_stack([np.cos(angles), np.sin(angles)])


def _clustered_xy(spec: GenerateSpec, rng: np.random.Generator) -> np.ndarray:
    clusters = max(2, spec.targets // 4)
    r0 = target_radius_m(spec.agents, clusters * 3)
    centres = _ring_xy(clusters, r0 * 1.5, phase=float(rng.uniform(0, 2 * math.pi)))
    out = []
    for k in range(spec.targets):
        c = centres[k % clusters]
        slot = k // clusters
        if slot == 0:
            out.append(c)
        else:
            angle = 2.0 * math.pi * (slot - 1) / 6 + float(rng.uniform(-0.2, 0.2))
            ring = 1 + (slot - 1) // 6
            out.append(c + ring * TARGET_SPACING_M * np.array([math.cos(angle), math.sin(angle)]))
    return np.asarray(out)


def _asymmetric_xy(spec: GenerateSpec, rng: np.random.Generator) -> np.ndarray:
    r_min = target_radius_m(spec.agents, 1)
    r_max = r_min + 2.5 * TARGET_SPACING_M * math.sqrt(spec.targets)
    out: list[np.ndarray] = []
    for _ in range(MAX_DRAWS):
        if len(out) == spec.targets:
            break
        angle = float(rng.uniform(-math.pi / 3, math.pi / 3))  # the east sector only
        radius = float(rng.uniform(r_min, r_max))
        p = radius * np.array([math.cos(angle), math.sin(angle)])
        if all(np.hypot(*(p - q)) >= TARGET_SPACING_M for q in out):
            out.append(p)
    if len(out) < spec.targets:
        raise ValueError(f"could not place {spec.targets} targets {TARGET_SPACING_M} m apart")
    return np.asarray(out)


def _targets_and_buildings(
    xy: np.ndarray, rng: np.random.Generator, layout: Layout
) -> tuple[tuple[TargetSpec, ...], tuple[Box, ...]]:
    targets, buildings = [], []
    for k, (x_raw, y_raw) in enumerate(xy):
        centre_of_cluster = layout is Layout.CLUSTERED and k < max(2, len(xy) // 4)
        rooftop = centre_of_cluster if layout is Layout.CLUSTERED else bool(k % 2 == 0)
        urgency = float(rng.integers(1, 11))
        x, y = round(float(x_raw), 3), round(float(y_raw), 3)
        if rooftop:
            h = BUILDING_HALF_WIDTH_M
            buildings.append(
                Box(f"office_{k + 1}", (x - h, y - h, 0.0), (x + h, y + h, BUILDING_HEIGHT_M))
            )
            targets.append(
                TargetSpec(
                    f"T{k + 1}", (x, y, ROOFTOP_TARGET_Z_M), TargetType.ROOFTOP, urgency, 0.0
                )
            )
        else:
            targets.append(
                TargetSpec(
                    f"T{k + 1}",
                    (x, y, GROUND_TARGET_Z_M),
                    TargetType.GROUND,
                    urgency,
                    GROUND_JITTER_M,
                )
            )
    return tuple(targets), tuple(buildings)


def _agents(spec: GenerateSpec, station_radius_m: float) -> tuple[AgentSpec, ...]:
    n, relays = spec.agents, spec.relay_count()
    spawn = _ring_xy(n, spawn_radius_m(n))
    stations = _ring_xy(relays, station_radius_m, phase=math.pi / 4) if relays else []
    out = []
    for i in range(n):
        p: Vec3 = (round(float(spawn[i, 0]), 3), round(float(spawn[i, 1]), 3), 10.0 + 0.5 * i)
        j = i - (n - relays)
        if j >= 0:
            st = stations[j]
            out.append(
                AgentSpec(
                    f"UAV_{i + 1}",
                    Role.RELAY,
                    p,
                    (round(float(st[0]), 3), round(float(st[1]), 3), RELAY_ALT_M),
                )
            )
        else:
            out.append(AgentSpec(f"UAV_{i + 1}", Role.SEARCH, p, None))
    return tuple(out)


def generate_scenario(
    base: Scenario, spec: GenerateSpec, rng: np.random.Generator, name: str | None = None
) -> Scenario:
    """Return a scenario of spec's size and layout with every other figure taken from base.

    Raises:
        ValueError: the layout put a spawn, station or target inside a d_safe-inflated building.
    """
    if spec.layout is Layout.RING:
        xy = _ring_xy(
            spec.targets,
            target_radius_m(spec.agents, spec.targets),
            phase=float(rng.uniform(0, 2 * math.pi)),
        )
    elif spec.layout is Layout.CLUSTERED:
        xy = _clustered_xy(spec, rng)
    else:
        xy = _asymmetric_xy(spec, rng)
    targets, buildings = _targets_and_buildings(xy, rng, spec.layout)
    reach = float(np.max(np.hypot(xy[:, 0], xy[:, 1])))
    agents = _agents(spec, station_radius_m=spawn_radius_m(spec.agents) + SPAWN_CLEARANCE_M)
    half = max(base.bounds.max_enu_m[0], reach + BOUNDS_MARGIN_M)
    bounds = Box(
        base.bounds.name,
        (-half, -half, base.bounds.min_enu_m[2]),
        (half, half, base.bounds.max_enu_m[2]),
    )
    label = name or f"generated-{spec.layout.value}-{spec.agents}a-{spec.targets}t"
    scenario = replace(
        base,
        name=label,
        path="",
        sha256="",
        description=f"{spec.agents} agents ({spec.relay_count()} relays), "
        f"{spec.targets} targets, {spec.layout.value} layout, generated",
        agents=agents,
        targets=targets,
        obstacles=buildings,
        bounds=bounds,
    )
    conflict = obstacle_conflict(scenario)
    if conflict is not None:  # never write a mission whose points sit in an inflated box
        raise ValueError(f"{conflict[0]}: {conflict[1]}")
    return scenario
