"""Telemetry schedule: due by sim time, intervals and streams change it, no catch-up bursts."""

from __future__ import annotations

from trisar_fleet.mavlink import schedule as ids
from trisar_fleet.mavlink.schedule import TelemetrySchedule


def _count(s: TelemetrySchedule, msg_id: int, until_s: float, dt_s: float = 0.01) -> int:
    n, t = 0, 0.0
    while t < until_s - 1e-9:
        n += s.due(t).count(msg_id)
        t += dt_s
    return n


def test_default_rates_by_sim_time() -> None:
    s = TelemetrySchedule()
    assert _count(s, ids.HEARTBEAT, 10.0) == 10
    s = TelemetrySchedule()
    assert _count(s, ids.GLOBAL_POSITION_INT, 10.0) == 50


def test_set_interval_off_default_and_rate() -> None:
    s = TelemetrySchedule()
    assert s.set_interval_us(ids.ATTITUDE, -1, 0.0).accepted
    assert _count(s, ids.ATTITUDE, 2.0) == 0
    assert s.set_interval_us(ids.ATTITUDE, 50_000, 0.0).accepted
    assert 39 <= _count(s, ids.ATTITUDE, 2.0) <= 41
    assert s.set_interval_us(ids.ATTITUDE, 0, 0.0).accepted
    assert s.interval_s(ids.ATTITUDE) == 1.0 / ids.DEFAULT_RATES_HZ[ids.ATTITUDE]


def test_refusals_heartbeat_unknown_nan() -> None:
    s = TelemetrySchedule()
    assert not s.set_interval_us(ids.HEARTBEAT, 100_000, 0.0).accepted
    assert not s.set_interval_us(9999, 100_000, 0.0).accepted
    assert not s.set_interval_us(ids.ATTITUDE, float("nan"), 0.0).accepted
    assert not s.set_interval_us(ids.ATTITUDE, -5, 0.0).accepted
    assert s.interval_s(ids.ATTITUDE) is not None


def test_rate_is_capped_and_no_burst_after_a_gap() -> None:
    s = TelemetrySchedule()
    s.set_interval_us(ids.ATTITUDE, 1, 0.0)
    assert s.interval_s(ids.ATTITUDE) == 1.0 / ids.MAX_RATE_HZ
    s.due(0.0)
    assert s.due(100.0).count(ids.ATTITUDE) == 1  # one message, not 5000 owed ones


def test_data_streams_start_and_stop_groups() -> None:
    s = TelemetrySchedule()
    assert s.set_stream(6, 0, False, 0.0)  # POSITION off
    assert s.interval_s(ids.GLOBAL_POSITION_INT) is None
    assert s.interval_s(ids.LOCAL_POSITION_NED) is None
    assert s.set_stream(0, 4.0, True, 0.0)  # ALL at 4 Hz
    assert s.interval_s(ids.GLOBAL_POSITION_INT) == 0.25
    assert s.interval_s(ids.HEARTBEAT) == 1.0
    assert not s.set_stream(99, 4.0, True, 0.0)


def test_restart_after_reset() -> None:
    s = TelemetrySchedule()
    s.due(50.0)
    assert ids.HEARTBEAT not in s.due(0.0)
    s.restart(0.0)
    assert ids.HEARTBEAT in s.due(0.0)
