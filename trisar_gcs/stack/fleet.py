"""The episode loop's fleet seam (`trisar_gcs.episode.fleet.Fleet`) over MAVLink and Zenoh.

Vehicle i of the scenario is MAVLink system id i + 1 with its own `MavlinkLink`; its states come
from the Zenoh fleet view, time from a `Clock` (lockstep: the GCS ticks; realtime: 10 Hz wall).
Per step: `send_setpoints` sends each live vehicle its velocity over MAVLink and keeps the header
seq; `step` sends the GCS heartbeat once per second of fleet time, advances the clock naming those
seqs, and reads the states. A vehicle is lost when its liveliness token goes, when it misses a
lockstep tick for the clock's bound, or when its heartbeats stop for HEARTBEAT_LOST_S: it turns
False in `alive` for good and the episode loop re-allocates its targets.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from trisar_fleet.contract.clock import ClockMode
from trisar_fleet.contract.telemetry import VehicleTelemetry
from trisar_gcs.episode.fleet import FleetSnapshot
from trisar_gcs.errors import ClockStalled, CommandRejected, GcsError, LinkError
from trisar_gcs.links.bus import FleetView
from trisar_gcs.links.clock import Clock, StepStates
from trisar_gcs.links.mavlink_link import MavlinkLink, land_command, poll_links
from trisar_gcs.stack.bringup import Phase, VehicleBringup
from trisar_gcs.stack.streams import quiet_streams, restore_streams

logger = logging.getLogger(__name__)

HEARTBEAT_LOST_S = 3.0
GCS_HEARTBEAT_PERIOD_S = 1.0
DEFAULT_MAX_START_S = 120.0
DEFAULT_MAX_LAND_S = 60.0
FIRST_STATE_TIMEOUT_S = 10.0
MISSION_LINK_POLL_STEPS = 5  # telemetry is for liveness there; 0.5 s of fleet time is plenty
MISSION_LINK_POLL_MAX_S = 0.5  # ... and at least every 0.5 s of wall time, when steps are slow


def _both(
    first: Callable[[], None] | None, then: Callable[[], None] | None
) -> Callable[[], None] | None:
    """Return one call that runs first and then `then` (either may be None)."""
    if first is None or then is None:
        return first or then

    def both() -> None:
        first()
        then()

    return both


@dataclass(frozen=True, slots=True)
class VehicleLoss:
    """When (fleet sim time) and why a vehicle was declared lost."""

    system_id: int
    sim_time_s: float
    wall_s: float
    reason: str


@dataclass(frozen=True, slots=True)
class StartPhaseReport:
    """How the take-off phase went: fleet time to the start, and each vehicle's arrival."""

    sim_time_s: float
    steps: int
    wall_s: float
    at_start_s: dict[int, float]


class MavlinkFleet:
    """Implements `episode.fleet.Fleet` for vehicles behind MAVLink links and a Zenoh view."""

    def __init__(
        self,
        agent_ids: Sequence[str],
        links: Sequence[MavlinkLink],
        view: FleetView,
        clock: Clock,
        *,
        land_at_finish: bool = True,
        max_start_s: float = DEFAULT_MAX_START_S,
        max_land_s: float = DEFAULT_MAX_LAND_S,
        on_phase: Callable[[str], None] | None = None,
        quiet: bool = False,
    ) -> None:
        """`quiet`: the vehicles publish their states over Zenoh, so from take-off to the end of
        the episode they are asked to stop the MAVLink streams it does not read (streams.py)."""
        if len(agent_ids) != len(links):
            raise ValueError(f"{len(agent_ids)} agents but {len(links)} links")
        for i, link in enumerate(links):
            if link.system_id != i + 1:
                raise ValueError(f"link {i} talks to system id {link.system_id}, not {i + 1}")
        self._ids = tuple(agent_ids)
        self._links = tuple(links)
        self._view = view
        self._clock = clock
        self._land = land_at_finish
        self._quiet = quiet
        self._quieted = False
        self._max_start_s = max_start_s
        self._max_land_s = max_land_s
        n = len(links)
        self._sysids = tuple(range(1, n + 1))
        self._pos = np.zeros((n, 3))
        self._vel = np.zeros((n, 3))
        self._acc = np.zeros((n, 3))
        self._battery = np.full(n, 100.0)
        self._alive = np.ones(n, dtype=bool)
        self._landed = np.ones(n, dtype=bool)
        self._seqs: dict[int, int] = {}
        self._steps = 0
        self._links_checked_s = time.monotonic()
        self._heard = False
        self._last_gcs_heartbeat_s = -GCS_HEARTBEAT_PERIOD_S
        self.losses: list[VehicleLoss] = []
        self.start_report: StartPhaseReport | None = None
        self._on_phase = on_phase
        self.startup_wall_s = float("nan")  # set by whoever started the processes
        self.wind_enu_m_s: tuple[float, float, float] = (0.0, 0.0, 0.0)  # as the stack set it
        self.link_info: dict[str, Any] = {}  # the launched drones' impaired radio, if any
        self.physics_hz: float | None = None  # the launched drones' JSBSim rate, if not 200 Hz
        self._episode_t0: tuple[float, float] | None = None  # (sim s, wall s) after take-off
        self._episode_span: tuple[float, float] | None = None  # (sim s, wall s) of the episode

    @property
    def vehicle_ids(self) -> tuple[str, ...]:
        """Agent ids in vehicle order (index i is system id i + 1)."""
        return self._ids

    @property
    def alive_system_ids(self) -> tuple[int, ...]:
        """System ids of the vehicles not lost."""
        return tuple(s for s, ok in zip(self._sysids, self._alive, strict=True) if ok)

    def _live_links(self) -> list[MavlinkLink]:
        return [link for link, ok in zip(self._links, self._alive, strict=True) if ok]

    def _snap(self) -> FleetSnapshot:
        return FleetSnapshot(
            self._clock.sim_time_s,
            self._pos.copy(),
            self._vel.copy(),
            self._acc.copy(),
            self._battery.copy(),
            self._alive.copy(),
        )

    def snapshot(self) -> FleetSnapshot:
        """Current states; before any was heard, one step (lockstep) or a wait fetches them."""
        if not self._heard:
            if self._clock.lockstep:
                self._advance()
            else:
                ids = self._sysids
                if not self._view.wait_until(
                    lambda latest, _: all(i in latest for i in ids), FIRST_STATE_TIMEOUT_S
                ):
                    missing = [i for i in ids if i not in self._view.latest()]
                    raise LinkError(f"no Zenoh state from vehicles {missing} in time")
                self._take(self._view.latest())
            self._heard = True
        return self._snap()

    def send_setpoints(self, vel_enu_m_s: np.ndarray) -> None:
        """Send each live vehicle its velocity (row i, ENU m/s) for the coming step."""
        time_ms = int(self._clock.sim_time_s * 1000.0)
        # Python floats and bools in one go each: indexing the arrays per vehicle costs more
        rows = zip(self._links, self._alive.tolist(), vel_enu_m_s.tolist(), strict=True)
        for sysid, (link, alive, (ve, vn, vu)) in enumerate(rows, start=1):
            if alive:
                self._seqs[sysid] = link.send_velocity((ve, vn, vu), time_ms)

    def step(self, meanwhile: Callable[[], None] | None = None) -> FleetSnapshot:
        """Advance one control step naming the setpoints sent; return the states at its end.

        `meanwhile` runs while the vehicles compute (lockstep) or before the wait (realtime).
        """
        self._advance(meanwhile)
        return self._snap()

    def _advance(self, meanwhile: Callable[[], None] | None = None) -> None:
        now = self._clock.sim_time_s
        if now - self._last_gcs_heartbeat_s >= GCS_HEARTBEAT_PERIOD_S:
            self._last_gcs_heartbeat_s = now
            for i, link in enumerate(self._links):
                if self._alive[i]:
                    link.send_heartbeat()
        # In the mission the links are read for liveness only, so that can overlap the vehicles'
        # step; in the take-off phase decisions read them and must see this step's messages.
        overlap = self._episode_t0 is not None
        try:
            result = self._clock.step(
                self._seqs,
                self.alive_system_ids,
                _both(self._check_links if overlap else None, meanwhile),
            )
        except ClockStalled as exc:
            for sysid in exc.missing_ids:
                self._lose(sysid, f"no state for lockstep tick {exc.tick}")
            result = StepStates(self._clock.sim_time_s, self._view.latest(), frozenset())
        self._seqs.clear()
        for sysid in result.lost_ids:
            self._lose(sysid, "liveliness token gone")
        self._take(result.states)
        if not overlap:
            self._check_links()

    def _take(self, states: Mapping[int, VehicleTelemetry]) -> None:
        for i, sysid in enumerate(self._sysids):
            state = states.get(sysid)
            if state is None or not self._alive[i]:
                continue
            self._pos[i] = state.pos_enu_m
            self._vel[i] = state.vel_enu_m_s
            self._acc[i] = state.accel_enu_m_s2
            self._battery[i] = state.battery_pct
            self._landed[i] = state.landed

    def _check_links(self) -> None:
        """Drain the links and check heartbeats; in the mission only every few steps, reading
        them for liveness alone (HEARTBEATs decoded, the rest only logged)."""
        self._steps += 1
        mission = self._episode_t0 is not None
        now = time.monotonic()
        slow = now - self._links_checked_s >= MISSION_LINK_POLL_MAX_S  # e.g. ticks a lost
        if mission and self._steps % MISSION_LINK_POLL_STEPS and not slow:  # link slows
            return
        self._links_checked_s = now
        poll_links(self._links, liveness_only=mission)
        for i, link in enumerate(self._links):
            if self._alive[i] and now - link.last_heartbeat_s > HEARTBEAT_LOST_S:
                self._lose(i + 1, f"no HEARTBEAT for {HEARTBEAT_LOST_S:.0f} s")

    def _lose(self, sysid: int, reason: str) -> None:
        i = sysid - 1
        if not self._alive[i]:
            return
        self._alive[i] = False
        loss = VehicleLoss(sysid, self._clock.sim_time_s, time.monotonic(), reason)
        self.losses.append(loss)
        logger.warning(
            "vehicle %d (%s) lost at %.1f s: %s", sysid, self._ids[i], loss.sim_time_s, reason
        )

    def _phase(self, name: str) -> None:
        logger.info("fleet phase: %s at %.1f s", name, self._clock.sim_time_s)
        if self._on_phase is not None:
            self._on_phase(name)

    def bring_to_start(self, start_enu_m: np.ndarray) -> FleetSnapshot:
        """Arm every vehicle, take it off and steer it to its start row; raise if one cannot."""
        self._phase("take-off")
        wall0 = time.perf_counter()
        if self._quiet and not self._quieted:
            quiet_streams(self._live_links())
            self._quieted = True
        self.snapshot()
        t0 = self._clock.sim_time_s
        plans = [
            VehicleBringup(link, np.asarray(start_enu_m[i], dtype=float))
            for i, link in enumerate(self._links)
        ]
        at_start: dict[int, float] = {}
        steps = 0
        states = self._view.latest()
        while not all(p.phase is Phase.AT_START for p in plans):
            if self._clock.sim_time_s - t0 > self._max_start_s:
                late = {
                    p.link.system_id: p.phase.value for p in plans if p.phase is not Phase.AT_START
                }
                raise GcsError(
                    f"vehicles not at their start after {self._max_start_s:.0f} s: {late}"
                )
            if not self._alive.all():
                raise LinkError(f"vehicles lost during take-off: {self.losses}")
            now = self._clock.sim_time_s
            for plan in plans:
                vel = plan.act(states[plan.link.system_id], now)
                if vel is not None:
                    self._seqs[plan.link.system_id] = plan.link.send_velocity(vel, int(now * 1e3))
                if plan.phase is Phase.AT_START:
                    at_start.setdefault(plan.link.system_id, now)
            self._advance()
            steps += 1
            states = self._view.latest()
        self.start_report = StartPhaseReport(
            self._clock.sim_time_s - t0, steps, time.perf_counter() - wall0, at_start
        )
        logger.info(
            "fleet at the start after %.1f s of sim time (%d steps)",
            self.start_report.sim_time_s,
            steps,
        )
        self._phase("mission")
        self._episode_t0 = (self._clock.sim_time_s, time.perf_counter())
        return self._snap()

    def finish(self) -> None:
        """Land every live vehicle and step until all are down (bounded); refusals are logged."""
        if self._episode_t0 is not None and self._episode_span is None:
            sim0, wall0 = self._episode_t0
            self._episode_span = (self._clock.sim_time_s - sim0, time.perf_counter() - wall0)
        if self._quieted:
            restore_streams(self._live_links())
            self._quieted = False
        if not self._land:
            return
        self._phase("landing")
        for i, link in enumerate(self._links):
            if not self._alive[i]:
                continue
            try:
                link.command(land_command(), timeout_s=3.0)
            except (CommandRejected, LinkError) as exc:
                logger.warning("vehicle %d: landing not accepted: %s", i + 1, exc)
        t0 = self._clock.sim_time_s
        while not self._landed[self._alive].all():
            if self._clock.sim_time_s - t0 > self._max_land_s:
                logger.warning("vehicles still airborne after %.0f s of landing", self._max_land_s)
                return
            self._advance()

    def record_info(self) -> dict[str, Any]:
        """What the episode record carries about this backend; wall figures sit under "timing".

        The record's determinism check drops every "timing" key, so everything else here must
        follow from the seed (sim times and steps only).
        """
        start = self.start_report
        sim_s, wall_s = self._episode_span or (float("nan"), float("nan"))
        return {
            "clock": str(ClockMode.LOCKSTEP if self._clock.lockstep else ClockMode.REALTIME),
            "personality": self._links[0].personality.value,
            "wind_enu_m_s": list(self.wind_enu_m_s),
            **({"link": self.link_info} if self.link_info else {}),
            **({"physics_hz": self.physics_hz} if self.physics_hz is not None else {}),
            "start_phase": None
            if start is None
            else {
                "steps": start.steps,
                "sim_time_s": start.sim_time_s,
                "at_start_s": {str(k): v for k, v in start.at_start_s.items()},
            },
            "losses": [
                {k: v for k, v in asdict(loss).items() if k != "wall_s"} for loss in self.losses
            ],
            "timing": {
                "startup_wall_s": self.startup_wall_s,
                "start_phase_wall_s": None if start is None else start.wall_s,
                "episode_wall_s": wall_s,
                "episode_sim_s": sim_s,
                "real_time_factor": sim_s / wall_s if wall_s > 0 else float("nan"),
                "loss_wall_s": [loss.wall_s for loss in self.losses],
            },
        }
