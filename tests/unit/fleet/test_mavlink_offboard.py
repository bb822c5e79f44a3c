"""PX4 offboard rules: > 2 Hz for > 1 s before OFFBOARD, loss after COM_OF_LOSS_T."""

from __future__ import annotations

from trisar_fleet.contract.personality import FlightMode
from trisar_fleet.mavlink.offboard import LossAction, OffboardWatch


def _stream(w: OffboardWatch, t0: float, t1: float, hz: float) -> float:
    t = t0
    while t <= t1 + 1e-9:
        w.setpoint(t)
        t += 1.0 / hz
    return t - 1.0 / hz


def test_needs_more_than_one_second_of_stream() -> None:
    w = OffboardWatch()
    assert not w.streaming(0.0)
    last = _stream(w, 0.0, 0.9, 10.0)
    assert not w.streaming(last)
    last = _stream(w, 1.0, 1.2, 10.0)
    assert w.streaming(last)


def test_slow_stream_never_counts() -> None:
    w = OffboardWatch()
    last = _stream(w, 0.0, 5.0, 1.5)
    assert not w.streaming(last)


def test_gap_restarts_the_stream_and_loss_by_timeout() -> None:
    w = OffboardWatch()
    _stream(w, 0.0, 2.0, 10.0)
    assert w.streaming(2.0) and not w.lost(2.5, 1.0)
    assert w.lost(3.1, 1.0) and not w.streaming(3.1)
    w.setpoint(3.2)
    assert not w.streaming(3.2)


def test_loss_actions_map_to_modes() -> None:
    assert LossAction.RETURN.mode is FlightMode.RTL
    assert LossAction.LAND.mode is FlightMode.LAND
    assert LossAction.POSITION.mode is FlightMode.HOLD and LossAction.HOLD.mode is FlightMode.HOLD
