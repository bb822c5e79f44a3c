"""The one episode loop: spawn, allocate, control at the scenario's rate, mark reached, record.

Written against `fleet.Fleet` only, so the kinematic fleet and the MAVLink/Zenoh fleet of JSBSim
drones run the same code. All randomness (ground-target jitter, allocation, PSO) comes from one
`np.random.Generator` made from the seed, in that order, so a seed fixes the episode. The inner
per-step work is one call of the variant's controller (control/registry.py), one fleet step and
a few array operations; the allocator and the controller are looked up by the variant's names,
so the loop knows neither.
"""

from __future__ import annotations

import functools
import logging
import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from trisar_gcs.allocation.base import Allocation, Allocator
from trisar_gcs.allocation.registry import make_allocator
from trisar_gcs.control.config import ControlConfig, ControlInput
from trisar_gcs.control.geometry import BoxArrays
from trisar_gcs.control.registry import controller
from trisar_gcs.control.step import warm_up
from trisar_gcs.episode.blackboard import Blackboard
from trisar_gcs.episode.fleet import Fleet, FleetSnapshot
from trisar_gcs.episode.metrics import EpisodeMetrics, MetricsAccumulator
from trisar_gcs.episode.record import (
    AllocationRecord,
    EpisodeRecord,
    ReallocationRecord,
    ScenarioRef,
    StartPhaseRecord,
    TargetRecord,
    TimingRecord,
    VehicleRecord,
)
from trisar_gcs.episode.result import EpisodeResult
from trisar_gcs.episode.variants import Variant
from trisar_gcs.mission.problem import allocation_problem
from trisar_gcs.mission.scenario import Role, Scenario

logger = logging.getLogger(__name__)

NS_PER_MS = 1e6
WARM_UP_NOTICE_S = 2.0  # a cache load takes well under this; a compile (after an install) more
# progress(step, targets reached, targets in total), called after every control step.
Progress = Callable[[int, int, int], None]


def control_config(scenario: Scenario) -> ControlConfig:
    """Return the controller settings of a scenario (avoidance as the scenario writes it)."""
    boxes = BoxArrays.from_corners((b.min_enu_m, b.max_enu_m) for b in scenario.obstacles)
    return ControlConfig(
        v_max_m_s=scenario.thresholds.v_max_m_s,
        dt_s=scenario.thresholds.dt_s,
        pso=scenario.pso,
        avoidance=scenario.avoidance,
        boxes=boxes,
    )


def _allocation_record(a: Allocation) -> AllocationRecord:
    return AllocationRecord(a.allocator, dict(a.assignment), a.cost, a.generations, a.time_ms)


class _Episode:
    """State of one running episode; `run_episode` is the public entry."""

    def __init__(self, scenario: Scenario, variant: Variant, seed: int, fleet: Fleet) -> None:
        self.scenario, self.variant, self.seed, self.fleet = scenario, variant, seed, fleet
        self.ids = tuple(a.agent_id for a in scenario.agents)
        if tuple(fleet.vehicle_ids) != self.ids:
            raise ValueError(f"fleet vehicles {fleet.vehicle_ids} != scenario agents {self.ids}")
        self.rng = np.random.default_rng(seed)
        self.targets = scenario.jittered_targets(self.rng)
        self.allocator: Allocator = make_allocator(variant.allocator, scenario.ga)
        self.controller = controller(variant.avoidance)
        self.config = control_config(scenario)
        started = time.perf_counter()
        warm_up(self.config)  # the compiled loops load now, not in the first step
        if (took_s := time.perf_counter() - started) > WARM_UP_NOTICE_S:
            logger.info("compiled the control step's loops in %.1f s (cached from now on)", took_s)
        self.board = Blackboard(self.targets, self.ids)
        self.search = np.array([a.role is Role.SEARCH for a in scenario.agents])
        self.station = np.array([a.station_enu_m or (0.0, 0.0, 0.0) for a in scenario.agents])
        self.has_station = np.array([a.station_enu_m is not None for a in scenario.agents])
        self.reallocations: list[ReallocationRecord] = []
        self.lost_at: dict[str, int] = {}
        self.realloc_ms = 0.0

    def allocate(self, snap: FleetSnapshot, task_ids: tuple[str, ...]) -> Allocation | None:
        """Allocate these targets among the live search agents; None if none is left."""
        rows = np.flatnonzero(self.search & snap.alive)
        if rows.size == 0:
            return None
        wanted = set(task_ids)
        problem = allocation_problem(
            self.scenario,
            targets=[t for t in self.targets if t.target_id in wanted],
            agent_pos_enu_m=snap.pos_enu_m[rows],
            battery_pct=np.clip(snap.battery_pct[rows], 0.0, 100.0),
            agent_ids=[self.ids[i] for i in rows],
        )
        allocation = self.allocator.allocate(problem, self.rng)
        self.board.assign(allocation.assignment)
        return allocation

    def setpoint_targets(self) -> tuple[np.ndarray, np.ndarray]:
        """Return (target (N, 3), has_target (N,)): queue heads of searchers, relay stations."""
        target, has = self.board.heads(self.ids)
        target = np.where(self.has_station[:, None], self.station, target)
        return target, has | self.has_station

    def command(self, snap: FleetSnapshot) -> np.ndarray:
        """Return the velocity (N, 3) of every vehicle; lost ones get zero and count for no one."""
        target, has = self.setpoint_targets()
        step = self.controller.step
        if snap.alive.all():
            state = ControlInput(snap.pos_enu_m, snap.vel_enu_m_s, target, has)
            return step(state, self.config, self.rng)
        vel = np.zeros((snap.count, 3))
        live = snap.alive
        state = ControlInput(snap.pos_enu_m[live], snap.vel_enu_m_s[live], target[live], has[live])
        vel[live] = step(state, self.config, self.rng)
        return vel

    def handle_losses(self, before: np.ndarray, snap: FleetSnapshot, step: int) -> None:
        """Record newly lost vehicles and re-allocate a lost searcher's unreached targets."""
        for i in np.flatnonzero(before & ~snap.alive):
            vid = self.ids[i]
            self.lost_at[vid] = step
            tasks = self.board.take_queue(vid)
            if not tasks:
                continue
            t0 = time.perf_counter_ns()
            allocation = self.allocate(snap, tasks)
            self.realloc_ms += (time.perf_counter_ns() - t0) / NS_PER_MS
            logger.warning(
                "seed %d: %s lost at step %d, re-allocated %s", self.seed, vid, step, tasks
            )
            self.reallocations.append(
                ReallocationRecord(
                    step,
                    snap.sim_time_s,
                    vid,
                    tasks,
                    _allocation_record(allocation) if allocation else None,
                )
            )

    def fly(
        self, snap: FleetSnapshot, metrics: MetricsAccumulator, progress: Progress | None
    ) -> tuple[FleetSnapshot, list[FleetSnapshot], list[int], list[int]]:
        """Run the measured control steps; return the last snapshot, all snapshots and the
        per-step wall times (ns) of the controller and of the fleet step."""
        th, fleet = self.scenario.thresholds, self.fleet
        history = [snap]
        control_ns: list[int] = []
        step_ns: list[int] = []
        total = len(self.targets)
        k = 0
        while not self.board.all_reached and k < th.max_steps and not self.stranded(snap):
            c0 = time.perf_counter_ns()
            vel = self.command(snap)
            c1 = time.perf_counter_ns()
            fleet.send_setpoints(vel)
            alive_before = snap.alive
            # The last step's metrics need nothing of this one: folded while the vehicles compute
            snap = fleet.step(functools.partial(metrics.update, history[-1]) if k else None)
            step_ns.append(time.perf_counter_ns() - c1)
            control_ns.append(c1 - c0)
            history.append(snap)
            k += 1
            self.board.mark_reached(
                snap.pos_enu_m, snap.alive, k, th.reach_3d_m, th.reach_horizontal_m
            )
            if not np.array_equal(alive_before, snap.alive):
                self.handle_losses(alive_before, snap, k)
            if progress is not None:
                progress(k, self.board.reached_count, total)
        if k:
            metrics.update(snap)
        return snap, history, control_ns, step_ns

    def stranded(self, snap: FleetSnapshot) -> bool:
        """True when targets remain but no live search agent could reach them."""
        return not self.board.all_reached and not (self.search & snap.alive).any()


def run_episode(
    scenario: Scenario,
    variant: Variant,
    seed: int,
    fleet: Fleet,
    *,
    backend: str = "kinematic",
    progress: Progress | None = None,
) -> EpisodeResult:
    """Fly one episode on `fleet` and return its record and trajectories.

    The fleet is brought to the spawn ring first (start phase, recorded apart); the measured
    episode runs until every target is reached, no search agent is left, or the cut-off. The
    caller owns the fleet (opens and closes it) and writes the result
    (`episode.outputs.write_episode`).
    """
    ep = _Episode(scenario, variant, seed, fleet)  # loads the compiled control loops: not timed
    wall0 = time.perf_counter_ns()
    before = fleet.snapshot()
    spawn = np.array([a.spawn_enu_m for a in scenario.agents], dtype=float)
    snap = fleet.bring_to_start(spawn)
    start = StartPhaseRecord(
        snap.sim_time_s - before.sim_time_s, float((before.battery_pct - snap.battery_pct).sum())
    )
    t0 = time.perf_counter_ns()
    allocation = ep.allocate(snap, tuple(t.target_id for t in ep.targets))
    alloc_ms = (time.perf_counter_ns() - t0) / NS_PER_MS
    if allocation is None:
        raise ValueError(f"scenario {scenario.name} has no live search agent to allocate to")
    metrics = MetricsAccumulator(ep.ids, snap, ep.config.boxes, ep.config.avoidance.d_safe_m)
    th = scenario.thresholds
    ep.board.mark_reached(snap.pos_enu_m, snap.alive, 0, th.reach_3d_m, th.reach_horizontal_m)
    snap, history, control_ns, step_ns = ep.fly(snap, metrics, progress)
    fleet.finish()
    backend_info = fleet.record_info()
    result = metrics.result()
    timing = _timing(wall0, alloc_ms + ep.realloc_ms, control_ns, step_ns)
    record = _record(
        ep,
        backend=backend,
        backend_info=backend_info,
        m=result,
        allocation=allocation,
        start=start,
        last=snap,
        timing=timing,
    )
    logger.info(
        "seed %d %s: %s in %d steps",
        seed,
        variant.name,
        "completed" if record.completed else "not completed",
        record.steps,
    )
    return EpisodeResult(record, _trajectories(ep, history), scenario)


def _timing(wall0: int, alloc_ms: float, control_ns: list[int], step_ns: list[int]) -> TimingRecord:
    def pct(ns: list[int], q: float) -> float:
        return float(np.percentile(ns, q)) / NS_PER_MS if ns else math.nan

    return TimingRecord(
        wall_s=(time.perf_counter_ns() - wall0) / 1e9,
        allocation_ms=alloc_ms,
        control_ms_median=pct(control_ns, 50),
        control_ms_p95=pct(control_ns, 95),
        step_ms_median=pct(step_ns, 50),
    )


def _record(
    ep: _Episode,
    *,
    backend: str,
    backend_info: dict[str, Any],
    m: EpisodeMetrics,
    allocation: Allocation,
    start: StartPhaseRecord,
    last: FleetSnapshot,
    timing: TimingRecord,
) -> EpisodeRecord:
    s = ep.scenario
    targets = {
        t.target_id: TargetRecord(
            t.pos_enu_m,
            ep.board.reached[t.target_id].step if t.target_id in ep.board.reached else None,
            ep.board.reached[t.target_id].agent_id if t.target_id in ep.board.reached else None,
        )
        for t in ep.targets
    }
    vehicles = {
        vid: VehicleRecord(v.path_length_m, v.energy_pct, v.final_battery_pct, ep.lost_at.get(vid))
        for vid, v in m.vehicles.items()
    }
    return EpisodeRecord(
        seed=ep.seed,
        variant=ep.variant.name,
        backend=backend,
        scenario=ScenarioRef(s.name, s.path, s.sha256),
        completed=ep.board.all_reached,
        steps=m.steps,
        sim_time_s=last.sim_time_s,
        path_length_m=m.path_length_m,
        energy_pct=m.energy_pct,
        violations={
            "drone_drone": m.violations.drone_drone,
            "drone_obstacle": m.violations.drone_obstacle,
        },
        had_violation=m.had_violation,
        allocation=_allocation_record(allocation),
        reallocations=tuple(ep.reallocations),
        vehicles=vehicles,
        targets=targets,
        start_phase=start,
        timing=timing,
        backend_info=backend_info,
    )


def _trajectories(ep: _Episode, history: list[FleetSnapshot]) -> dict[str, np.ndarray]:
    return {
        "vehicle_ids": np.array(ep.ids),
        "t_s": np.array([h.sim_time_s for h in history]),
        "pos_enu_m": np.stack([h.pos_enu_m for h in history]),
        "vel_enu_m_s": np.stack([h.vel_enu_m_s for h in history]),
        "battery_pct": np.stack([h.battery_pct for h in history]),
        "alive": np.stack([h.alive for h in history]),
        "target_ids": np.array([t.target_id for t in ep.targets]),
        "target_pos_enu_m": np.array([t.pos_enu_m for t in ep.targets], dtype=float),
    }
