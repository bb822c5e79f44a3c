"""FleetView's tick wait fed by scripted Zenoh samples (no session): who completes a tick, what
an older state or a lost token does, and that a plain wait_until still sees every sample."""

from __future__ import annotations

import threading
import time
from types import SimpleNamespace
from typing import Any

import zenoh

from trisar_fleet.contract import keys
from trisar_fleet.contract.telemetry import VehicleTelemetry
from trisar_gcs.links.bus import FleetView

FLEET = "viewtest"
BOUND_S = 5.0  # a wait that should end at once ends long before this; one that should not, at it


class _Session:
    def __init__(self) -> None:
        self.on_state: Any = None
        self.on_alive: Any = None

    def declare_subscriber(self, key: str, callback: Any, **_: Any) -> Any:
        self.on_state = callback
        return SimpleNamespace(undeclare=lambda: None)

    def liveliness(self) -> Any:
        def declare(key: str, callback: Any, **_: Any) -> Any:
            self.on_alive = callback
            return SimpleNamespace(undeclare=lambda: None)

        return SimpleNamespace(declare_subscriber=declare)


def _view() -> tuple[FleetView, _Session]:
    session = _Session()
    return FleetView(SimpleNamespace(session=session), FLEET), session  # type: ignore[arg-type]


def _state(session: _Session, vid: int, tick: int) -> None:
    z = (0.0, 0.0, 0.0)
    payload = VehicleTelemetry(vid, 0.1, z, z, z, z, 90.0, "guided", True, False, tick).encode()
    session.on_state(
        SimpleNamespace(payload=SimpleNamespace(to_bytes=lambda: payload), key_expr="k")
    )


def _lose(session: _Session, vid: int) -> None:
    key = keys.vehicle_alive(FLEET, vid)
    session.on_alive(SimpleNamespace(key_expr=key, kind=zenoh.SampleKind.DELETE))


def _wait_in_thread(view: FleetView, tick: int, ids: list[int]) -> tuple[threading.Thread, list]:
    out: list = []

    def run() -> None:
        t0 = time.monotonic()
        out.append((*view.wait_tick(tick, ids, BOUND_S), time.monotonic() - t0))

    thread = threading.Thread(target=run)
    thread.start()
    time.sleep(0.05)  # the waiter is inside wait_tick before the samples come
    return thread, out


def test_tick_completes_when_the_last_vehicle_answers_it() -> None:
    view, session = _view()
    _state(session, 1, 6)  # already answered before the wait began
    thread, out = _wait_in_thread(view, 6, [1, 2, 3])
    _state(session, 2, 5)  # an older tick does not count
    _state(session, 3, 6)
    time.sleep(0.05)
    assert thread.is_alive(), "completed without vehicle 2's state of tick 6"
    _state(session, 2, 6)
    thread.join(BOUND_S)
    states, lost, waited = out[0]
    assert sorted(states) == [1, 2, 3] and all(s.tick == 6 for s in states.values())
    assert lost == frozenset() and waited < BOUND_S / 2


def test_lost_token_completes_the_tick_and_is_reported() -> None:
    view, session = _view()
    thread, out = _wait_in_thread(view, 2, [1, 2])
    _state(session, 1, 2)
    _lose(session, 2)
    thread.join(BOUND_S)
    states, lost, waited = out[0]
    assert sorted(states) == [1] and lost == frozenset({2}) and waited < BOUND_S / 2


def test_timeout_returns_what_arrived() -> None:
    view, session = _view()
    _state(session, 1, 0)
    states, lost = view.wait_tick(0, [1, 2], 0.05)
    assert sorted(states) == [1] and lost == frozenset()


def test_wait_until_sees_samples_that_complete_no_tick() -> None:
    view, session = _view()
    thread, out = _wait_in_thread(view, 9, [1, 2])  # a tick wait pending meanwhile
    seen = threading.Event()

    def watch() -> None:
        if view.wait_until(lambda latest, _: 3 in latest, BOUND_S):
            seen.set()

    watcher = threading.Thread(target=watch)
    watcher.start()
    time.sleep(0.05)
    _state(session, 3, -1)
    watcher.join(BOUND_S)
    assert seen.is_set() and thread.is_alive()
    _state(session, 1, 9)
    _state(session, 2, 9)
    thread.join(BOUND_S)
    assert sorted(out[0][0]) == [1, 2]
