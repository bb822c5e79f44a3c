"""The ground side of the Zenoh fleet bus: the only ground-side importer of zenoh.

A `Bus` owns one session (router mode to serve a machine's fleet, client mode to join a router)
built from the contract's ZenohSettings. `FleetView` subscribes `trisar/<fleet>/vehicle/*/state`
and the drones' liveliness tokens and keeps the latest state of every vehicle, handing waiters
what they wait for through one condition variable (Zenoh callbacks only decode and store). A
lockstep tick's waiter is woken once, when the last vehicle it waits for has answered (the
callbacks strike vehicles off its pending set), not once per sample: with a hundred vehicles a
wake and a full check per sample would cost more than the step itself.
`SimControl` publishes the lockstep clock, resets and wind under `trisar/<fleet>/sim/`.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

import zenoh

from trisar_fleet.contract import keys
from trisar_fleet.contract.closing import Closing
from trisar_fleet.contract.errors import ContractError
from trisar_fleet.contract.simcontrol import ClockTick, SimReset, SimWind
from trisar_fleet.contract.telemetry import VehicleTelemetry
from trisar_fleet.contract.zenoh_config import ZenohSettings
from trisar_gcs.errors import GcsError

logger = logging.getLogger(__name__)


def zenoh_config(settings: ZenohSettings) -> zenoh.Config:
    """Turn the contract's settings into a zenoh.Config."""
    config = zenoh.Config()
    for key, value in settings.json5_items():
        config.insert_json5(key, value)
    return config


class Bus(Closing):
    """One Zenoh session; context manager. `publish`/`subscribe` are thin, typed helpers."""

    def __init__(self, settings: ZenohSettings) -> None:
        self.settings = settings
        try:
            self.session = zenoh.open(zenoh_config(settings))
        except zenoh.ZError as exc:
            where = ", ".join((*settings.listen, *settings.connect)) or "no endpoint"
            raise GcsError(
                f"cannot open a zenoh {settings.mode.value} session ({where}): {exc}"
            ) from exc
        logger.info(
            "zenoh %s session open (listen %s, connect %s)",
            settings.mode.value,
            list(settings.listen),
            list(settings.connect),
        )

    def publisher(self, key: str) -> zenoh.Publisher:
        """Declare a reliable, blocking, express publisher (lockstep cannot afford drops)."""
        return self.session.declare_publisher(
            key, congestion_control=zenoh.CongestionControl.BLOCK, express=True
        )

    def close(self) -> None:
        """Close the session (undeclares everything on it)."""
        if not self.session.is_closed():
            self.session.close()


@dataclass(slots=True)
class _FleetSlots:
    """The mutable state behind FleetView's lock."""

    latest: dict[int, VehicleTelemetry] = field(default_factory=dict)
    alive: set[int] = field(default_factory=set)
    lost_at_s: dict[int, float] = field(default_factory=dict)
    samples: dict[int, int] = field(default_factory=dict)
    bad_samples: int = 0
    watchers: int = 0  # wait_until callers, woken on every sample
    awaited_tick: int = 0
    pending: set[int] = field(default_factory=set)  # who has not answered awaited_tick yet


class FleetView:
    """Latest state and liveness of every vehicle of a fleet, fed by Zenoh callbacks."""

    def __init__(self, bus: Bus, fleet: str) -> None:
        self.fleet = keys.check_fleet_name(fleet)
        self._cond = threading.Condition()
        self._slots = _FleetSlots()
        session = bus.session
        self._sub = session.declare_subscriber(keys.vehicle_states(fleet), self._on_state)
        self._alive_sub = session.liveliness().declare_subscriber(
            keys.vehicles_alive(fleet), self._on_alive, history=True
        )

    def _on_state(self, sample: zenoh.Sample) -> None:
        try:
            state = VehicleTelemetry.decode(sample.payload.to_bytes())
        except ContractError as exc:
            with self._cond:
                self._slots.bad_samples += 1
            logger.debug(
                "fleet %s: bad state sample on %s dropped: %s", self.fleet, sample.key_expr, exc
            )
            return
        vid = state.vehicle_id
        with self._cond:
            slots = self._slots
            slots.latest[vid] = state
            slots.samples[vid] = slots.samples.get(vid, 0) + 1
            if slots.pending and state.tick >= slots.awaited_tick and vid in slots.pending:
                slots.pending.discard(vid)
                if not slots.pending:
                    self._cond.notify_all()
                    return
            if slots.watchers:
                self._cond.notify_all()

    def _on_alive(self, sample: zenoh.Sample) -> None:
        try:
            vehicle_id = keys.vehicle_id_of(str(sample.key_expr))
        except ContractError:
            return
        with self._cond:
            if sample.kind == zenoh.SampleKind.PUT:
                self._slots.alive.add(vehicle_id)
                self._slots.lost_at_s.pop(vehicle_id, None)
                logger.info("fleet %s: vehicle %d is alive", self.fleet, vehicle_id)
            else:
                self._slots.alive.discard(vehicle_id)
                self._slots.lost_at_s[vehicle_id] = time.monotonic()
                self._slots.pending.discard(vehicle_id)
                logger.warning("fleet %s: vehicle %d lost its liveliness", self.fleet, vehicle_id)
            self._cond.notify_all()

    def sample_counts(self) -> dict[int, int]:
        """Return how many state samples each vehicle has published so far."""
        with self._cond:
            return dict(self._slots.samples)

    def latest(self) -> dict[int, VehicleTelemetry]:
        """Return a copy of the latest state of every vehicle heard."""
        with self._cond:
            return dict(self._slots.latest)

    def alive_ids(self) -> frozenset[int]:
        """Return the vehicles whose liveliness token is held now."""
        with self._cond:
            return frozenset(self._slots.alive)

    def lost_ids(self) -> frozenset[int]:
        """Return the vehicles whose token went away (and has not come back)."""
        with self._cond:
            return frozenset(self._slots.lost_at_s)

    @property
    def bad_samples(self) -> int:
        """How many undecodable state samples were dropped."""
        return self._slots.bad_samples

    def wait_until(
        self, ready: Callable[[dict[int, VehicleTelemetry], frozenset[int]], bool], timeout_s: float
    ) -> bool:
        """Block until ready(latest, lost ids) holds, at most timeout_s; return whether it did.

        `ready` runs under the view's lock with the live dicts: it must only read, and quickly.
        """
        deadline = time.monotonic() + timeout_s
        with self._cond:
            self._slots.watchers += 1
            try:
                while not ready(self._slots.latest, frozenset(self._slots.lost_at_s)):
                    remaining = deadline - time.monotonic()
                    if remaining <= 0.0:
                        return False
                    self._cond.wait(remaining)
                return True
            finally:
                self._slots.watchers -= 1

    def wait_tick(
        self, tick: int, ids: Iterable[int], timeout_s: float
    ) -> tuple[dict[int, VehicleTelemetry], frozenset[int]]:
        """Wait for every vehicle of ids to publish its state of `tick`, or to lose its token.

        Return (states by id, ids lost meanwhile); on timeout return what arrived, the caller
        decides (the lockstep clock raises ClockStalled).
        """
        wanted = tuple(ids)
        deadline = time.monotonic() + timeout_s
        with self._cond:
            slots = self._slots
            latest, lost = slots.latest, slots.lost_at_s
            slots.awaited_tick = tick
            slots.pending = {
                v
                for v in wanted
                if v not in lost and ((s := latest.get(v)) is None or s.tick < tick)
            }
            while slots.pending and (remaining := deadline - time.monotonic()) > 0.0:
                self._cond.wait(remaining)
            slots.pending = set()
            states = {v: s for v in wanted if (s := latest.get(v)) is not None and s.tick >= tick}
            return states, frozenset(lost).intersection(wanted)

    def close(self) -> None:
        """Undeclare the subscribers."""
        self._sub.undeclare()
        self._alive_sub.undeclare()


class SimControl:
    """Publishers of trisar/<fleet>/sim/: clock ticks, resets, wind."""

    def __init__(self, bus: Bus, fleet: str) -> None:
        self._clock = bus.publisher(keys.sim_clock(fleet))
        self._reset = bus.publisher(keys.sim_reset(fleet))
        self._wind = bus.publisher(keys.sim_wind(fleet))

    def tick(self, tick: ClockTick) -> None:
        """Publish one lockstep tick."""
        self._clock.put(tick.encode())

    def reset(self, reset: SimReset) -> None:
        """Publish an episode reset."""
        self._reset.put(reset.encode())

    def wind(self, wind: SimWind) -> None:
        """Publish the fleet's wind."""
        self._wind.put(wind.encode())

    def close(self) -> None:
        """Undeclare the publishers."""
        for pub in (self._clock, self._reset, self._wind):
            pub.undeclare()


class StatePublisher:
    """Publish VehicleTelemetry for vehicles that have no Zenoh of their own (the bridge)."""

    def __init__(self, bus: Bus, fleet: str, vehicle_id: int) -> None:
        self._pub = bus.publisher(keys.vehicle_state(fleet, vehicle_id))
        self._token = bus.session.liveliness().declare_token(keys.vehicle_alive(fleet, vehicle_id))

    def publish(self, state: VehicleTelemetry) -> None:
        """Put one state sample."""
        self._pub.put(state.encode())

    def close(self) -> None:
        """Drop the liveliness token and the publisher."""
        self._token.undeclare()
        self._pub.undeclare()
