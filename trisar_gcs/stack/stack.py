"""A running fleet of drone processes and the ground station's side of it, as one resource.

`FleetStack` opens the Zenoh session (router mode listening on a free port, or a client of an
external router), subscribes the fleet view, binds one MAVLink link per vehicle on its
conventional port, starts the drones with the contract's launcher at their ground spawn points,
and waits (bounded) for every heartbeat and liveliness token. It hands out a `MavlinkFleet` per
episode, resets the fleet between episodes through sim/reset (no process restart), sets wind, and
on close stops everything in reverse order, so no process survives it, also on Ctrl-C.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from trisar_fleet.contract.clock import ClockMode
from trisar_fleet.contract.frames import GeodeticOrigin, Vec3
from trisar_fleet.contract.free_ports import free_mavlink_block, free_tcp_endpoint
from trisar_fleet.contract.launcher import FleetLauncher, FleetSpec, spread_cpus
from trisar_fleet.contract.link_impairment import PERFECT_LINK, LinkImpairment
from trisar_fleet.contract.personality import Personality
from trisar_fleet.contract.ports import gcs_port
from trisar_fleet.contract.rates import DEFAULT_PHYSICS_HZ
from trisar_fleet.contract.signing import SigningKeyFile
from trisar_fleet.contract.simcontrol import SimReset, SimWind, VehicleStart
from trisar_fleet.contract.zenoh_config import ZenohMode, ZenohSettings
from trisar_gcs.errors import ConnectTimeout, GcsError
from trisar_gcs.links.bus import Bus, FleetView, SimControl
from trisar_gcs.links.clock import Clock, LockstepClock, RealtimeClock
from trisar_gcs.links.mavlink_link import MavlinkLink
from trisar_gcs.stack.fleet import MavlinkFleet

if TYPE_CHECKING:
    from trisar_gcs.mission.scenario import Scenario

logger = logging.getLogger(__name__)

CONNECT_TIMEOUT_S = 30.0
RESET_TIMEOUT_S = 10.0
DEFAULT_DT_S = 0.1


@dataclass(frozen=True, slots=True)
class StackConfig:
    """What fleet to run and how the ground station reaches it.

    Attributes:
        spawns_enu_m: one ground start per vehicle (local ENU m); vehicle i is system id i + 1.
        zenoh_connect: an external router to join; empty: open a router on a free port.
        mavlink_port_base: GCS port of instance 0; None picks a free block.
        tlog_dir: where the per-vehicle tlogs go (GCS side: vehicle<i>.tlog); None: none.
        mavlink_urls: attach to vehicles already running at these links (vehicle i at URL i)
            instead of launching drones; spawns_enu_m may then be empty (no resets).
        zenoh_listen: serve the router on this endpoint instead of a free port.
        wind_enu_m_s: steady wind of a launched fleet, set before its first episode.
        signing_key: MAVLink 2 signing key of every link (and of launched drones); None: none.
        link_up, link_down, link_seed: launched drones' impaired radio (None: perfect).
        pin_drones: lockstep: pin launched process p to the (p + cpu_offset)-th CPU allowed, in
            turn (launcher.spread_cpus); parallel fleets take different offsets.
        vehicles_per_process: launched vehicles per drone process (K; default 1, one process per
            drone); each vehicle keeps its own MAVLink port, system id and Zenoh keys.
        physics_hz: launched drones' JSBSim rate (contract/rates.py); the record keeps one
            other than the default.
        quiet_streams: from take-off to the end of an episode, ask launched drones to stop the
            MAVLink streams the episode does not read (`stack.streams`); False keeps every
            stream at its rate, for another ground station watching the same links.

    `for_scenario` fills spawns (on the ground below the ring), origin and dt from a scenario.
    """

    fleet: str
    spawns_enu_m: tuple[Vec3, ...]
    origin: GeodeticOrigin
    personality: Personality = Personality.ARDUCOPTER
    clock: ClockMode = ClockMode.LOCKSTEP
    speedup: float = 1.0
    dt_s: float = DEFAULT_DT_S
    zenoh_connect: str | None = None
    mavlink_port_base: int | None = None
    tlog_dir: Path | None = None
    drone_args: tuple[str, ...] = ()
    mavlink_urls: tuple[str, ...] = ()
    zenoh_listen: str | None = None
    wind_enu_m_s: Vec3 = (0.0, 0.0, 0.0)
    pin_drones: bool = True
    cpu_offset: int = 0
    signing_key: SigningKeyFile | None = None
    link_up: LinkImpairment | None = None
    link_down: LinkImpairment | None = None
    link_seed: int = 0
    vehicles_per_process: int = 1
    physics_hz: float = DEFAULT_PHYSICS_HZ
    quiet_streams: bool = True

    @classmethod
    def for_scenario(cls, scenario: Scenario, fleet: str, **settings: Any) -> StackConfig:
        """Return the config of a launched fleet flying this scenario; `settings` add to it."""
        return cls(
            fleet=fleet,
            spawns_enu_m=scenario.ground_spawns_enu_m(),
            origin=scenario.origin,
            dt_s=scenario.thresholds.dt_s,
            **settings,
        )

    @property
    def lockstep(self) -> bool:
        """True when the ground station ticks the fleet's clock."""
        return self.clock is ClockMode.LOCKSTEP


class FleetStack:
    """Drone processes + Zenoh session + fleet view + links + clock; a context manager."""

    def __init__(
        self, config: StackConfig, *, on_drone_ready: Callable[[], None] | None = None
    ) -> None:
        """`on_drone_ready` is called as each launched drone comes up (start-up progress)."""
        self.config = config
        self._on_drone_ready = on_drone_ready
        self.count = len(config.mavlink_urls or config.spawns_enu_m)
        self.bus: Bus | None = None
        self.view: FleetView | None = None
        self.control: SimControl | None = None
        self.links: list[MavlinkLink] = []
        self.launcher: FleetLauncher | None = None
        self.clock: Clock | None = None
        self.endpoint = config.zenoh_connect or config.zenoh_listen or free_tcp_endpoint()
        self.startup_wall_s = float("nan")
        self.wind_enu_m_s: Vec3 = (0.0, 0.0, 0.0)
        self._episodes = 0

    def start(self) -> FleetStack:
        """Bring everything up; raise a TrisarError (after cleaning up) if something does not."""
        t0 = time.perf_counter()
        try:
            self._start()
        except BaseException:
            self.close()
            raise
        if self.launcher is not None and any(self.config.wind_enu_m_s):
            self.set_wind(self.config.wind_enu_m_s)
            self.reset("wind")  # confirmed by every drone, so the wind holds from tick zero
        self.startup_wall_s = time.perf_counter() - t0
        logger.info(
            "fleet %s: %d drones up in %.1f s (zenoh %s)",
            self.config.fleet,
            self.count,
            self.startup_wall_s,
            self.endpoint,
        )
        return self

    def _start(self) -> None:
        cfg = self.config
        if cfg.zenoh_connect:
            settings = ZenohSettings(mode=ZenohMode.CLIENT, connect=(cfg.zenoh_connect,))
        else:
            settings = ZenohSettings(mode=ZenohMode.ROUTER, listen=(self.endpoint,))
        self.bus = Bus(settings)
        self.view = FleetView(self.bus, cfg.fleet)
        self.control = SimControl(self.bus, cfg.fleet)
        if cfg.tlog_dir is not None:
            cfg.tlog_dir.mkdir(parents=True, exist_ok=True)
        if cfg.mavlink_urls:
            self._open_links(cfg.mavlink_urls)
        else:
            self._launch()
        self._await_fleet()
        if cfg.lockstep:
            self.clock = LockstepClock(self.view, self.control, cfg.dt_s)
        else:
            self.clock = RealtimeClock(self.view, cfg.dt_s, speedup=cfg.speedup)

    def _open_links(self, urls: Sequence[str]) -> None:
        tlogs = self.config.tlog_dir
        for i, url in enumerate(urls):
            tlog = tlogs / f"vehicle{i + 1}.tlog" if tlogs else None
            key = self.config.signing_key
            self.links.append(
                MavlinkLink(
                    url, system_id=i + 1, tlog_path=tlog, signing_key=key.secret if key else None
                )
            )
            self.links[-1].while_waiting = self._keep_links_alive

    def _keep_links_alive(self) -> None:
        """Heartbeat every link (1 Hz each) while one of them blocks on a command."""
        for link in self.links:
            link.keep_alive()

    def _launch(self) -> None:
        cfg = self.config
        base = cfg.mavlink_port_base
        if base is None:
            base = free_mavlink_block(self.count, cfg.personality)
        self._open_links(
            [f"udpin:127.0.0.1:{gcs_port(cfg.personality, i, base)}" for i in range(self.count)]
        )
        spec = FleetSpec(
            count=self.count,
            personality=cfg.personality,
            fleet=cfg.fleet,
            clock=cfg.clock,
            speedup=cfg.speedup,
            mavlink_port_base=base,
            zenoh_connect=(self.endpoint,),
            spawns=cfg.spawns_enu_m,
            origin=cfg.origin,
            cpus=spread_cpus(cfg.cpu_offset) if cfg.lockstep and cfg.pin_drones else (),
            extra_args=cfg.drone_args,
            signing_key=cfg.signing_key.path if cfg.signing_key else None,
            link_up=cfg.link_up,
            link_down=cfg.link_down,
            link_seed=cfg.link_seed,
            vehicles_per_process=cfg.vehicles_per_process,
            physics_hz=cfg.physics_hz,
        )
        ready = self._on_drone_ready
        self.launcher = FleetLauncher(spec, on_ready=None if ready is None else lambda _d: ready())
        self.launcher.start()

    def _await_fleet(self) -> None:
        """Wait for every vehicle's heartbeat and liveliness token (bounded)."""
        deadline = time.monotonic() + CONNECT_TIMEOUT_S
        for link in self.links:
            link.wait_heartbeat(max(0.1, deadline - time.monotonic()))
        assert self.view is not None
        wanted = set(range(1, self.count + 1))
        view = self.view
        if not view.wait_until(lambda *_: wanted <= view.alive_ids(), deadline - time.monotonic()):
            raise ConnectTimeout(
                f"no Zenoh liveliness from vehicles "
                f"{sorted(wanted - view.alive_ids())} within "
                f"{CONNECT_TIMEOUT_S:.0f} s (router {self.endpoint})"
            )

    def episode_fleet(
        self,
        agent_ids: Sequence[str],
        *,
        land_at_finish: bool = True,
        on_phase: Callable[[str], None] | None = None,
    ) -> MavlinkFleet:
        """Return a fresh seam over the running fleet for one episode."""
        if self.view is None or self.clock is None:
            raise GcsError("the fleet stack is not started")
        fleet = MavlinkFleet(
            agent_ids,
            self.links,
            self.view,
            self.clock,
            land_at_finish=land_at_finish,
            on_phase=on_phase,
            quiet=self.config.quiet_streams and self.launcher is not None,
        )
        fleet.startup_wall_s = self.startup_wall_s
        fleet.wind_enu_m_s = self.wind_enu_m_s
        fleet.link_info = self._link_info()
        if self.launcher is not None and self.config.physics_hz != DEFAULT_PHYSICS_HZ:
            fleet.physics_hz = self.config.physics_hz
        return fleet

    def _link_info(self) -> dict[str, object]:
        """What the record keeps about the launched drones' radio; empty for a perfect one."""
        cfg = self.config
        if cfg.link_up is None and cfg.link_down is None:
            return {}
        up, down = cfg.link_up or PERFECT_LINK, cfg.link_down or PERFECT_LINK
        return {"up": up.as_dict(), "down": down.as_dict(), "seed": cfg.link_seed}

    def reset(self, episode: str, spawns_enu_m: Sequence[Vec3] | None = None) -> None:
        """Put every vehicle back on the ground at its spawn, sim time zero, batteries full."""
        if self.control is None or self.view is None or self.clock is None:
            raise GcsError("the fleet stack is not started")
        spawns = tuple(spawns_enu_m or self.config.spawns_enu_m)
        starts = tuple(VehicleStart(i + 1, (p[0], p[1], p[2])) for i, p in enumerate(spawns))
        view = self.view
        ids = view.alive_ids()
        before = view.sample_counts()
        self.control.reset(SimReset(episode, starts))

        def confirmed(latest: dict, _: object) -> bool:  # a fresh sample at sim time zero
            counts = view.sample_counts()
            return all(
                counts.get(i, 0) > before.get(i, 0)
                and latest[i].tick < 0
                and latest[i].sim_time_s < self.config.dt_s
                for i in ids
            )

        if not view.wait_until(confirmed, RESET_TIMEOUT_S):
            raise GcsError(
                f"fleet {self.config.fleet} did not confirm reset {episode!r} "
                f"within {RESET_TIMEOUT_S:.0f} s"
            )
        for link in self.links:  # what they said before the reset is in the socket by now
            link.poll()
            link.forget_vehicle_state()
        self.clock.restart()
        self._episodes += 1

    def set_wind(self, wind_enu_m_s: Vec3) -> None:
        """Publish the fleet's steady wind (ENU m/s); it holds from the next reset on."""
        if self.control is None:
            raise GcsError("the fleet stack is not started")
        self.control.wind(SimWind(wind_enu_m_s))
        self.wind_enu_m_s = wind_enu_m_s

    def close(self) -> None:
        """Stop the drones, close links, view and session; safe to call twice."""
        if self.view is not None:  # first, so the drones' going is not reported as losses
            self.view.close()
            self.view = None
        if self.launcher is not None:
            self.launcher.stop()
            self.launcher = None
        for link in self.links:
            link.close()
        self.links = []
        if self.control is not None:
            self.control.close()
            self.control = None
        if self.bus is not None:
            self.bus.close()
            self.bus = None

    def __enter__(self) -> FleetStack:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()
