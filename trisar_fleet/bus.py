"""A drone process's Zenoh side: per vehicle, publish state and link stats and hold a liveliness
token; once per process, hear sim control.

The only vehicle-side importer of `zenoh`. Sessions come from contract ZenohSettings (explicit tcp
endpoints, multicast scouting off). Zenoh callbacks run on Zenoh's threads and do nothing but
decode and hand over: clock ticks and resets into queues, wind into a latest-value slot, then a
byte on a wake-up socket so the drone loop's select() returns at once.
"""

from __future__ import annotations

import contextlib
import logging
import queue
import socket
import threading
from collections.abc import Sequence
from typing import Any

import zenoh

from trisar_fleet.contract import keys
from trisar_fleet.contract.closing import Closing
from trisar_fleet.contract.errors import ContractError, TrisarError
from trisar_fleet.contract.linkstats import LinkStats
from trisar_fleet.contract.simcontrol import ClockTick, SimReset, SimWind
from trisar_fleet.contract.zenoh_config import ZenohSettings

logger = logging.getLogger(__name__)


class BusError(TrisarError):
    """The Zenoh session could not be opened (no router at the endpoint, port taken, ...)."""


def open_session(settings: ZenohSettings) -> zenoh.Session:
    """Open a Zenoh session from contract settings; raise BusError naming the endpoints."""
    config = zenoh.Config()
    for key, value in settings.json5_items():
        config.insert_json5(key, value)
    try:
        return zenoh.open(config)
    except zenoh.ZError as exc:
        where = ", ".join(settings.connect or settings.listen) or "no endpoint"
        raise BusError(f"zenoh {settings.mode.value} session on {where} failed: {exc}") from exc


class Wakeup:
    """A socket pair: other threads `poke()`, the loop selects on `fileno()` and `clear()`s."""

    def __init__(self) -> None:
        self._rx, self._tx = socket.socketpair()
        self._rx.setblocking(False)
        self._tx.setblocking(False)

    def fileno(self) -> int:
        """Return the readable end's descriptor."""
        return self._rx.fileno()

    def poke(self) -> None:
        """Wake the loop (a full buffer already means it will wake)."""
        with contextlib.suppress(OSError):
            self._tx.send(b"\x00")

    def clear(self) -> None:
        """Drain the pokes."""
        try:
            while self._rx.recv(4096):
                pass
        except (BlockingIOError, OSError):
            pass

    def close(self) -> None:
        """Close both ends."""
        self._rx.close()
        self._tx.close()


class DroneBus(Closing):
    """The Zenoh presence of a process's vehicles, on one session: each vehicle keeps its own
    keys (declared publishers and token), so a consumer cannot tell how vehicles share
    processes. A context manager; close() undeclares everything and closes the session."""

    def __init__(self, settings: ZenohSettings, fleet: str, vehicle_ids: Sequence[int]) -> None:
        self.vehicle_ids = tuple(vehicle_ids)
        self.ticks: queue.Queue[ClockTick] = queue.Queue()
        self.resets: queue.Queue[SimReset] = queue.Queue()
        self.wakeup = Wakeup()
        self._wind_lock = threading.Lock()
        self._wind: SimWind | None = None
        self.bad_payloads = 0
        self._session = open_session(settings)
        # Not express: a put then only queues (about 2 us against 36 us for an express one, which
        # writes to the socket itself), and a process's burst of states leaves in one batch as
        # soon as Zenoh's tx thread wakes (docs/scaling.md#zenoh).
        self._state_pubs = {
            i: self._session.declare_publisher(keys.vehicle_state(fleet, i))
            for i in self.vehicle_ids
        }
        self._stats_pubs = {
            i: self._session.declare_publisher(keys.vehicle_stats(fleet, i))
            for i in self.vehicle_ids
        }
        liveliness = self._session.liveliness()
        self._tokens = [
            liveliness.declare_token(keys.vehicle_alive(fleet, i)) for i in self.vehicle_ids
        ]
        self._subs = [
            self._session.declare_subscriber(keys.sim_clock(fleet), self._on_clock),
            self._session.declare_subscriber(keys.sim_reset(fleet), self._on_reset),
            self._session.declare_subscriber(keys.sim_wind(fleet), self._on_wind),
        ]

    def publish_state(self, vehicle_id: int, record: bytes) -> None:
        """Publish one state record (contract/telemetry.py: encode_record) on its vehicle's key."""
        self._state_pubs[vehicle_id].put(record)

    def publish_stats(self, stats: LinkStats) -> None:
        """Publish a vehicle's link counters on its key."""
        self._stats_pubs[stats.vehicle_id].put(stats.encode())

    def take_wind(self) -> SimWind | None:
        """Return the wind set since the last call, if any."""
        with self._wind_lock:
            wind, self._wind = self._wind, None
        return wind

    def _decode(self, sample: Any, kind: type[Any]) -> Any:
        try:
            return kind.decode(sample.payload.to_bytes())
        except ContractError as exc:
            self.bad_payloads += 1
            ids = self.vehicle_ids
            logger.warning("vehicles %s: dropped a bad %s: %s", ids, kind.__name__, exc)
            return None

    def _on_clock(self, sample: Any) -> None:
        tick = self._decode(sample, ClockTick)
        if tick is not None:
            self.ticks.put(tick)
            self.wakeup.poke()

    def _on_reset(self, sample: Any) -> None:
        reset = self._decode(sample, SimReset)
        if reset is not None:
            self.resets.put(reset)
            self.wakeup.poke()

    def _on_wind(self, sample: Any) -> None:
        wind = self._decode(sample, SimWind)
        if wind is not None:
            with self._wind_lock:
                self._wind = wind
            self.wakeup.poke()

    def close(self) -> None:
        """Undeclare everything and close the session."""
        for sub in self._subs:
            sub.undeclare()
        for token in self._tokens:
            token.undeclare()
        for pub in (*self._state_pubs.values(), *self._stats_pubs.values()):
            pub.undeclare()
        self._session.close()
        self.wakeup.close()
