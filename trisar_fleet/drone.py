"""One drone process: a fixed-rate loop on one thread that owns K vehicles and their MAVLink links.

A `Drone` is one vehicle with its own endpoint (UDP socket, system id, counters, signing, radio)
and its own Zenoh keys; a `DroneProcess` runs K of them (--vehicles-per-process, default 1) on
one Zenoh session, one selector over every socket and one timer, so no client can tell K > 1
from K processes. Per pass: drain the sockets that are readable, take sim-control hand-overs
from the bus, step the vehicles, send what each has due (heartbeat included, so a hung loop falls
silent), publish states. `realtime` advances sim time with the wall clock times --speedup;
`lockstep` advances only on the Zenoh clock (contract/simcontrol.py): on ClockTick k each vehicle
waits (bounded) until it holds the setpoint the tick names or a newer one (header seqs compared
modulo 256, counting only setpoints received since the previous step or reset), advances to
t_next_s and publishes its state stamped tick k; a repeated tick it has already advanced to is
answered at once, without waiting. When ticks stop coming it keeps heartbeating, warns every few
seconds, and gives up after --clock-timeout if set. SIGINT and SIGTERM end the loop through the
same path; readiness is one JSON line per vehicle on stdout.
"""

from __future__ import annotations

import contextlib
import json
import logging
import math
import os
import queue
import selectors
import sys
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from trisar_fleet.contract.clock import ClockMode
from trisar_fleet.contract.drone_options import DEFAULT_LOOP_HZ
from trisar_fleet.contract.errors import TrisarError
from trisar_fleet.contract.frames import DEFAULT_ORIGIN, GeodeticOrigin
from trisar_fleet.contract.link_impairment import PERFECT_LINK, LinkImpairment
from trisar_fleet.contract.linkstats import LinkStats
from trisar_fleet.contract.personality import Personality
from trisar_fleet.contract.rates import DEFAULT_PHYSICS_HZ
from trisar_fleet.contract.simcontrol import ClockTick, SimReset, VehicleStart
from trisar_fleet.contract.telemetry import encode_record
from trisar_fleet.contract.zenoh_config import ZenohSettings
from trisar_fleet.mavlink.codec import seq_at_or_after
from trisar_fleet.mavlink.endpoint import EndpointConfig, MavlinkEndpoint
from trisar_fleet.mavlink.param_file import ParamFile
from trisar_fleet.mavlink.params import ParamTableSource
from trisar_fleet.vehicle.types import Geofence, VehicleState

logger = logging.getLogger(__name__)

STATE_PERIOD_S = 0.1  # realtime: Zenoh state every 0.1 s of sim time
STATS_PERIOD_S = 1.0  # wall
SETPOINT_WAIT_S = 2.0
CLOCK_WARN_PERIOD_S = 5.0
IDLE_SELECT_S = 0.2
# Lockstep, right after a step: the GCS's next setpoint and tick follow within its control time.
# Waiting for the tick alone that long means the setpoint datagram, already in the socket when
# the tick comes, wakes nobody: one wake per step instead of two (a wake costs a cold CPU here).
# The window is 1.5 times the last gap between ticks, within these bounds: a large fleet's ticks
# come every 50-100 ms, and a shorter window woke each process once per setpoint datagram and
# then served every vehicle between ticks, as if the clock were paused. A MAVLink command sent
# meanwhile is answered on the next tick, or when the window runs out.
TICK_ONLY_WAIT_S = 0.005
TICK_ONLY_MAX_S = 0.15
TICK_ONLY_GAP_FACTOR = 1.5
TIME_EPS_S = 1e-9


class ClockStopped(TrisarError):
    """Lockstep ticks stopped coming for longer than the drone was told to wait."""


@dataclass(frozen=True, slots=True)
class DroneConfig:
    """Everything one vehicle of a drone process is started with (the CLI's options).

    The process-wide fields (clock, speedup, fleet, Zenoh, loop rate, timeouts, parent, cpu) are
    the same for every vehicle of a process; DroneProcess reads them from its first vehicle's.
    """

    instance: int
    personality: Personality = Personality.ARDUCOPTER
    fleet: str = "default"
    clock: ClockMode = ClockMode.REALTIME
    speedup: float = 1.0
    mavlink_host: str = "127.0.0.1"
    mavlink_port_base: int | None = None
    mavlink_out: tuple[str, int] | None = None  # a shared ground-station address, besides
    zenoh_connect: tuple[str, ...] = ()
    spawn_enu_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    yaw_enu_rad: float = 0.0
    origin: GeodeticOrigin = DEFAULT_ORIGIN
    tlog: Path | None = None
    loop_hz: float = DEFAULT_LOOP_HZ
    physics_hz: float = DEFAULT_PHYSICS_HZ  # JSBSim steps per second (contract/rates.py)
    clock_timeout_s: float = 0.0  # 0: wait for the clock forever (warning periodically)
    parent_pid: int | None = None  # stop when this process is no longer our parent
    geofence: Geofence | None = None
    cpu: int | None = None  # pin to this CPU (pin_process) before any thread starts
    signing_key: bytes | None = None  # MAVLink 2 signing secret (32 bytes); None: unsigned
    link_up: LinkImpairment = PERFECT_LINK  # the radio, ground to vehicle (docs/trust.md)
    link_down: LinkImpairment = PERFECT_LINK  # and vehicle to ground
    link_seed: int = 0
    serial: tuple[str, int] | None = None  # (device, baud): MAVLink over a serial line
    param_file: Path | None = None  # parameters kept here across reboots and restarts
    wipe_params: bool = False  # start from the defaults, discarding param_file's values

    def __post_init__(self) -> None:
        if self.cpu is not None and self.cpu not in os.sched_getaffinity(0):
            allowed = ", ".join(map(str, sorted(os.sched_getaffinity(0))))
            raise ValueError(f"cpu = {self.cpu} is not one this process may run on ({allowed})")
        if not (math.isfinite(self.speedup) and self.speedup > 0):
            raise ValueError(f"speedup = {self.speedup} must be > 0")
        if not (math.isfinite(self.loop_hz) and 1.0 <= self.loop_hz <= 1000.0):
            raise ValueError(f"loop_hz = {self.loop_hz} must be in [1, 1000]")
        if self.clock is ClockMode.LOCKSTEP and not self.zenoh_connect:
            raise ValueError("lockstep needs --zenoh-connect: the clock comes over Zenoh")
        if self.wipe_params and self.param_file is None:
            raise ValueError("--wipe needs --param-file: there is nothing else to wipe")


def tick_only_window(gap_s: float) -> float:
    """Return how long to wait for the next tick alone after a step (TICK_ONLY_WAIT_S)."""
    return min(TICK_ONLY_MAX_S, max(TICK_ONLY_WAIT_S, TICK_ONLY_GAP_FACTOR * gap_s))


def pin_process(cpu: int | None) -> None:
    """Pin the calling thread to one CPU; threads started afterwards (Zenoh's) inherit it."""
    if cpu is not None:
        os.sched_setaffinity(0, {cpu})


def batch_schedule_other_threads() -> None:
    """Put every thread of this process but the caller under SCHED_BATCH.

    Zenoh's threads wake on every state put; under the normal policy each wake-up preempted
    the vehicle loop on its CPU, two context switches per state. Batch threads get the same
    share of the CPU but do not preempt: they send once the loop blocks, a process's states in
    fewer batches (docs/scaling.md#zenoh). Linux only; elsewhere a no-op.
    """
    setscheduler = getattr(os, "sched_setscheduler", None)
    if setscheduler is None or not os.path.isdir("/proc/self/task"):
        return
    me = threading.get_native_id()
    for tid in map(int, os.listdir("/proc/self/task")):
        if tid != me:
            with contextlib.suppress(OSError):  # a thread that has just ended
                setscheduler(tid, os.SCHED_BATCH, os.sched_param(0))


def default_vehicle_factory(config: DroneConfig) -> Any:
    """Build the JSBSim vehicle at the spawn point (imported here: it loads JSBSim)."""
    from trisar_fleet.vehicle.vehicle import Vehicle

    return Vehicle(
        start_enu_m=config.spawn_enu_m,
        yaw_enu_rad=config.yaw_enu_rad,
        geofence=config.geofence,
        physics_hz=config.physics_hz,
    )


def state_record(vehicle_id: int, state: VehicleState, tick: int = -1) -> bytes:
    """Return the fleet-bus record of a vehicle state (a VehicleTelemetry's encoding)."""
    return encode_record(  # positional, in field order: keywords cost a dict per state
        vehicle_id,
        state.sim_time_s,
        state.pos_enu_m,
        state.vel_enu_m_s,
        state.accel_enu_m_s2,
        state.attitude_rpy_rad,
        state.battery_pct,
        state.mode._value_,  # the member's value; `.value` is a Python-level property
        state.armed,
        state.landed,
        tick,
    )


class Drone:
    """One vehicle of a drone process: its Vehicle, MAVLink endpoint and lockstep bookkeeping."""

    def __init__(
        self,
        config: DroneConfig,
        vehicle_factory: Callable[[DroneConfig], Any] = default_vehicle_factory,
    ) -> None:
        self.config = config
        self.vehicle = vehicle_factory(config)
        self.sysid = config.instance + 1
        params = [ParamTableSource(self.vehicle.params)] if hasattr(self.vehicle, "params") else []
        try:
            self.endpoint = MavlinkEndpoint(
                self.vehicle,
                EndpointConfig(
                    instance=config.instance,
                    personality=config.personality,
                    origin=config.origin,
                    host=config.mavlink_host,
                    port_base=config.mavlink_port_base,
                    shared_gcs=config.mavlink_out,
                    tlog_path=config.tlog,
                    signing_key=config.signing_key,
                    uplink=config.link_up,
                    downlink=config.link_down,
                    impairment_seed=config.link_seed,
                    serial=config.serial,
                ),
                params=params,
                clock=self._radio_clock(),
                pause_clock=time.monotonic if config.clock is ClockMode.LOCKSTEP else None,
            )
        except BaseException:
            self._close_vehicle()
            raise
        self.param_file: ParamFile | None = None
        if config.param_file is not None:
            try:
                self.param_file = ParamFile(
                    config.param_file, self.endpoint.params, self.sysid, config.wipe_params
                )
            except BaseException:
                self.endpoint.close()
                self._close_vehicle()
                raise
            self.endpoint.on_param_set = self.param_file.save
        self.bus: Any = None  # the process's DroneBus, shared by its vehicles
        self._next_state_s = 0.0
        self._next_stats_wall_s = 0.0
        self._setpoints_at_step = 0  # endpoint.setpoints_received when the last step ended
        self.missed_setpoints = 0
        self.anchor = (time.monotonic(), 0.0)  # realtime: (wall, sim) time advances from

    def _radio_clock(self) -> Callable[[], float]:
        """The impaired radio's clock: sim time in lockstep (reproducible), else the wall's."""
        if self.config.clock is ClockMode.LOCKSTEP:
            return lambda: float(self.vehicle.sim_time_s)
        return time.monotonic

    def reset(self, start: VehicleStart, episode: str) -> None:
        """Put the vehicle back at its start at sim time zero, as a fresh one."""
        self.vehicle.reset(start.pos_enu_m, start.yaw_rad, start.battery_pct)
        self.endpoint.restart_streams(self.vehicle.sim_time_s)
        self._next_state_s = 0.0
        self._setpoints_at_step = self.endpoint.setpoints_received
        self.anchor = (time.monotonic(), self.vehicle.sim_time_s)
        logger.info("sysid %d: reset for episode %s at %s", self.sysid, episode, start.pos_enu_m)

    def emit(self, state: VehicleState, tick: int) -> None:
        """Send due MAVLink, vehicle events as STATUSTEXT, then the Zenoh state / stats.

        MAVLink goes first: in lockstep the GCS reads the links once it has the states, so
        everything the vehicle says over MAVLink for a step must be out before its state.
        """
        now = time.monotonic()
        self.endpoint.service(state, now)
        for event in getattr(self.vehicle, "events", ()):  # the Vehicle drains on read
            self.endpoint.statustext(int(event.severity), event.text)
        if self.bus is None:
            return
        if tick >= 0 or state.sim_time_s + 1e-9 >= self._next_state_s:
            self.bus.publish_state(self.sysid, state_record(self.sysid, state, tick))
            self._next_state_s = state.sim_time_s + STATE_PERIOD_S
        self.publish_stats(state.sim_time_s, now)

    def publish_stats(self, sim_time_s: float, now: float) -> None:
        """Publish the link counters, about once a wall second."""
        if self.bus is not None and now >= self._next_stats_wall_s:
            self._next_stats_wall_s = now + STATS_PERIOD_S
            self.bus.publish_stats(self.stats(sim_time_s))

    def stats(self, sim_time_s: float) -> LinkStats:
        """Return the link counters (and lockstep's missed setpoints) as published."""
        counters = self.endpoint.counters.as_dict()
        counters["missed_setpoints"] = self.missed_setpoints
        if self.endpoint.radio is not None:
            counters |= self.endpoint.radio.counters()
        return LinkStats(self.sysid, sim_time_s, counters)

    def ready_line(self) -> str:
        """Return the JSON line announcing readiness to the launcher."""
        return json.dumps(
            {
                "ready": True,
                "sysid": self.sysid,
                "personality": self.config.personality.value,
                "mavlink_to": list(self.endpoint.config.gcs_address),
                "mavlink_from_port": self.endpoint.local_port,
                "clock": self.config.clock.value,
                "fleet": self.config.fleet,
            }
        )

    def repeated(self, tick: ClockTick) -> bool:
        """Return True for a tick already advanced to: a re-publication, answered at once.

        The GCS repeats a tick for silent vehicles; its setpoint was waited for the first time.
        """
        return tick.t_next_s <= self.vehicle.sim_time_s + TIME_EPS_S

    def advance(self, tick: ClockTick) -> VehicleState:
        """Step to the tick's time (unless repeated); return the state to emit for it."""
        if not self.repeated(tick):
            self.vehicle.advance_to(tick.t_next_s)
            self._setpoints_at_step = self.endpoint.setpoints_received  # next step's count
        return self.vehicle.state()

    def holds_setpoint(self, seq: int) -> bool:
        """Return True when the vehicle holds setpoint `seq` (header seq) or a newer one.

        Only setpoints received since the previous step (or reset) count: those are the ones the
        GCS sent for this step, a handful of messages apart, so the modulo-256 order is sound;
        an older one could lie any number of wraps back.
        """
        held = self.endpoint.last_setpoint_seq
        fresh = self.endpoint.setpoints_received > self._setpoints_at_step
        return fresh and held is not None and seq_at_or_after(held, seq)

    def missed(self, tick: int, seq: int) -> None:
        """Count and log a setpoint the tick named that did not come in time."""
        self.missed_setpoints += 1
        logger.warning(
            "sysid %d: tick %d names setpoint seq %d, not received within %.1f s "
            "(last %s); advancing without it",
            self.sysid,
            tick,
            seq,
            SETPOINT_WAIT_S,
            self.endpoint.last_setpoint_seq,
        )

    def close(self) -> None:
        """Release the link and the vehicle; log the final counters."""
        logger.info("sysid %d: link counters %s", self.sysid, self.endpoint.counters.as_dict())
        self.endpoint.close()
        self._close_vehicle()

    def _close_vehicle(self) -> None:
        close = getattr(self.vehicle, "close", None)
        if close is not None:
            close()


def open_bus(config: DroneConfig, vehicle_ids: Sequence[int]) -> Any:
    """Open the process's Zenoh presence for these vehicles (None without --zenoh-connect)."""
    if not config.zenoh_connect:
        return None
    from trisar_fleet.bus import DroneBus

    return DroneBus(ZenohSettings(connect=config.zenoh_connect), config.fleet, vehicle_ids)


class DroneProcess:
    """The process's one loop over its vehicles; `run(stop)` returns when stop is set.

    `configs` holds one DroneConfig per vehicle (instances i .. i + K - 1); the process-wide
    settings come from the first. A bad input to one vehicle is that vehicle's endpoint's
    business (counted and dropped there), so it never disturbs its process-mates.
    """

    def __init__(
        self,
        configs: Sequence[DroneConfig],
        vehicle_factory: Callable[[DroneConfig], Any] = default_vehicle_factory,
        bus_factory: Callable[[DroneConfig, Sequence[int]], Any] = open_bus,
    ) -> None:
        if not configs:
            raise ValueError("a drone process runs at least one vehicle")
        self.config = configs[0]
        self.drones: list[Drone] = []
        self.bus: Any = None
        self._links = selectors.DefaultSelector()  # every vehicle's socket
        self._selector = selectors.DefaultSelector()  # those and the bus's wake-up
        self._bus_only = selectors.DefaultSelector()  # the bus's wake-up alone
        try:
            for config in configs:
                self.drones.append(Drone(config, vehicle_factory))
            self.bus = bus_factory(self.config, [d.sysid for d in self.drones])
        except BaseException:
            self.close()
            raise
        self._by_sysid = {d.sysid: d for d in self.drones}
        for d in self.drones:
            self._links.register(d.endpoint, selectors.EVENT_READ, d)
            self._selector.register(d.endpoint, selectors.EVENT_READ, d)
        if self.bus is not None:
            self._selector.register(self.bus.wakeup, selectors.EVENT_READ, None)
            self._bus_only.register(self.bus.wakeup, selectors.EVENT_READ, None)
            for d in self.drones:
                d.bus = self.bus
        self._radios = [d for d in self.drones if d.endpoint.radio is not None]
        self._last_tick: int | None = None
        self._next_parent_check_s = 0.0

    @property
    def sysids(self) -> str:
        """Return the system ids this process runs, for log lines ("3" or "3-22")."""
        first, last = self.drones[0].sysid, self.drones[-1].sysid
        return str(first) if first == last else f"{first}-{last}"

    # ---- shared pieces -----------------------------------------------------------------------

    def _wait(self, timeout_s: float, mavlink: bool = True) -> bool:
        """Wait for a datagram (unless not `mavlink`) or a bus hand-over, at most timeout_s;
        drain the vehicles whose sockets are readable (and those behind an impaired radio,
        whose delayed deliveries are due by the clock, not by a datagram). Return True when
        a socket was readable."""
        # Not `mavlink`: a datagram waiting must not end the wait (select is level-triggered).
        events = (self._selector if mavlink else self._bus_only).select(max(0.0, timeout_s))
        readable = [key.data for key, _ in events if key.data is not None]
        if self.bus is not None:
            self.bus.wakeup.clear()
        if not mavlink:  # what came meanwhile is read now, unwaited (heartbeats, commands)
            readable = [key.data for key, _ in self._links.select(0.0)]
        for d in readable:
            d.endpoint.drain()
        for d in self._radios:
            if d not in readable:
                d.endpoint.drain()
        return bool(readable)

    def _sim_control(self) -> list[Drone]:
        """Apply waiting resets and wind; return the vehicles a reset moved back in time."""
        if self.bus is None:
            return []
        wind = self.bus.take_wind()
        if wind is not None:
            for d in self.drones:
                d.vehicle.set_wind(wind.wind_enu_m_s)
            logger.info("sysid %s: wind %s m/s ENU", self.sysids, wind.wind_enu_m_s)
        reset: list[Drone] = []
        while True:
            try:
                msg: SimReset = self.bus.resets.get_nowait()
            except queue.Empty:
                return reset
            for start in msg.starts:
                d = self._by_sysid.get(start.vehicle_id)
                if d is not None:
                    d.reset(start, msg.episode)
                    reset.append(d)

    def _orphaned(self) -> bool:
        """Return True (once a second at most) when the launching process has died."""
        now = time.monotonic()
        if self.config.parent_pid is None or now < self._next_parent_check_s:
            return False
        self._next_parent_check_s = now + 1.0
        if os.getppid() == self.config.parent_pid:
            return False
        logger.warning(
            "sysid %s: launcher pid %d is gone; stopping", self.sysids, self.config.parent_pid
        )
        return True

    # ---- loops -------------------------------------------------------------------------------

    def run(self, stop: threading.Event, announce: Callable[[str], None] | None = None) -> None:
        """Fly until stop is set; `announce` gets each vehicle's readiness line after its first
        heartbeat."""
        for d in self.drones:
            d.emit(d.vehicle.state(), -1)
        if announce is not None:
            for d in self.drones:
                announce(d.ready_line())
        if self.config.clock is ClockMode.LOCKSTEP:
            self._run_lockstep(stop)
        else:
            self._run_realtime(stop)

    def _run_realtime(self, stop: threading.Event) -> None:
        """One timer for the process: every period, each vehicle advances to its wall time."""
        period = 1.0 / self.config.loop_hz
        speedup = self.config.speedup
        t0 = time.monotonic()
        for d in self.drones:
            d.anchor = (t0, d.vehicle.sim_time_s)
        next_wall = t0 + period
        while not stop.is_set() and not self._orphaned():
            self._wait(next_wall - time.monotonic())
            self._sim_control()
            now = time.monotonic()
            if now < next_wall:
                continue
            for d in self.drones:  # a state every 5th period: vehicle by vehicle, warm caches
                wall0, sim0 = d.anchor
                d.vehicle.advance_to(sim0 + (now - wall0) * speedup)
                d.emit(d.vehicle.state(), -1)
            next_wall += period
            if next_wall < now:
                next_wall = now + period

    def _run_lockstep(self, stop: threading.Event) -> None:
        last_tick_wall = time.monotonic()
        next_warn = last_tick_wall + CLOCK_WARN_PERIOD_S
        tick_only_until = 0.0
        floor_period = 1.0 / self.config.loop_hz
        next_floor = 0.0
        unserved = False  # something was read since the vehicles last sent what they owe
        while not stop.is_set() and not self._orphaned():
            pending = not (self.bus.ticks.empty() and self.bus.resets.empty())
            tick_only_s = tick_only_until - time.monotonic()
            if pending:
                read = self._wait(0.0)
            elif tick_only_s > 0.0:
                read = self._wait(tick_only_s, mavlink=False)
            else:
                floor_s = next_floor - time.monotonic()
                read = self._wait(max(0.0, floor_s) if unserved else IDLE_SELECT_S)
            unserved = unserved or read
            for d in self._sim_control():
                d.emit(d.vehicle.state(), -1)
            try:
                tick = self.bus.ticks.get_nowait()
            except queue.Empty:
                # Between ticks the wall-clock duties (heartbeat floor, reboot, a command's
                # mode change in the heartbeat, stats) run at most at the loop rate, as in
                # realtime: not on every datagram, which in lockstep is mostly each step's
                # setpoint, read just before its tick (whose step serves every vehicle).
                now = time.monotonic()
                if now >= next_floor:
                    next_floor, unserved = now + floor_period, False
                    for d in self.drones:
                        d.endpoint.service(d.vehicle.state(), now)
                        d.publish_stats(d.vehicle.sim_time_s, now)
                if now >= next_warn:
                    self._clock_quiet(now - last_tick_wall)
                    next_warn = now + CLOCK_WARN_PERIOD_S
                continue
            self._step(tick)
            now = time.monotonic()
            gap_s, last_tick_wall = now - last_tick_wall, now
            next_floor, unserved = last_tick_wall + floor_period, False
            next_warn = last_tick_wall + CLOCK_WARN_PERIOD_S
            tick_only_until = last_tick_wall + tick_only_window(gap_s)

    def _clock_quiet(self, quiet_s: float) -> None:
        where = "no tick yet" if self._last_tick is None else f"last tick {self._last_tick}"
        if self.config.clock_timeout_s > 0 and quiet_s >= self.config.clock_timeout_s:
            raise ClockStopped(
                f"sysid {self.sysids}: lockstep clock silent for {quiet_s:.1f} s ({where}), "
                f"more than --clock-timeout {self.config.clock_timeout_s:g} s"
            )
        logger.warning("sysid %s: lockstep clock silent %.1f s (%s)", self.sysids, quiet_s, where)

    def _step(self, tick: ClockTick) -> None:
        """Wait (bounded) for the setpoints the tick names, then advance every vehicle."""
        wants = {
            d: seq
            for d in self.drones
            if (seq := tick.setpoint_seqs.get(d.sysid)) is not None and not d.repeated(tick)
        }
        if wants:
            self._await_setpoints(tick.tick, wants)
        self._emit_all([d.advance(tick) for d in self.drones], tick.tick)
        self._last_tick = tick.tick

    def _emit_all(self, states: list[VehicleState], tick: int) -> None:
        """Send every vehicle's MAVLink and state once all have stepped.

        Stepping all first puts the process's states to Zenoh in one burst, which its tx thread
        sends in one batch: interleaved with the physics, each put woke it (a put cost 26-29 us
        of the loop's CPU at 200 vehicles, 20 per process; in a burst 10-11 us).
        """
        for d, state in zip(self.drones, states, strict=True):
            d.emit(state, tick)

    def _await_setpoints(self, tick: int, wants: dict[Drone, int]) -> None:
        deadline = time.monotonic() + SETPOINT_WAIT_S
        waiting = [d for d, seq in wants.items() if not d.holds_setpoint(seq)]
        while waiting:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                for d in waiting:
                    d.missed(tick, wants[d])
                return
            for key, _ in self._links.select(remaining):  # not the bus: a repeated tick waits
                key.data.endpoint.drain()
            for d in self._radios:
                d.endpoint.drain()
            waiting = [d for d in waiting if not d.holds_setpoint(wants[d])]

    def close(self) -> None:
        """Release every vehicle's link and vehicle, then the bus."""
        for selector in (self._links, self._selector, self._bus_only):
            selector.close()
        for d in self.drones:
            d.close()
        if self.bus is not None:
            self.bus.close()


def write_line(line: str) -> None:
    """Write one line to stdout and flush it (the launcher reads readiness here)."""
    sys.stdout.write(line + "\n")
    sys.stdout.flush()
