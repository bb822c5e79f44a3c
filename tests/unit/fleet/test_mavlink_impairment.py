"""The impaired radio's statistics are what was asked: loss, latency, jitter, baud; seeded."""

from __future__ import annotations

import statistics

import pytest

from trisar_fleet.contract.link_impairment import LinkImpairment
from trisar_fleet.mavlink.impairment import ImpairedPipe

N = 20_000
DT_S = 0.01


def _fly(imp: LinkImpairment, seed: int = 7, size: int = 50) -> tuple[ImpairedPipe, list[float]]:
    """Push one datagram every DT_S seconds; return the pipe and each delivered one's delay."""
    pipe = ImpairedPipe(imp, seed, "up")
    sent: dict[bytes, float] = {}
    delays: list[float] = []
    t = 0.0
    for k in range(N):
        data = k.to_bytes(4, "little") + bytes(size - 4)
        sent[data] = t
        pipe.push(data, 84, t)
        delays += [t - sent[d] for d in pipe.release(t)]
        t += DT_S
    return pipe, delays


def test_loss_latency_and_jitter_are_within_tolerance_of_what_was_asked() -> None:
    pipe, delays = _fly(LinkImpairment(loss=0.1, latency_s=0.1, jitter_s=0.02))
    c = pipe.counters
    assert c.lost / c.offered == pytest.approx(0.1, abs=0.01)  # binomial sd 0.002
    # delivery is checked every DT_S, so a delay reads up to one DT_S late
    assert statistics.mean(delays) == pytest.approx(0.1 + DT_S / 2, abs=0.004)
    assert min(delays) >= 0.08 - 1e-9 and max(delays) <= 0.12 + DT_S + 1e-9
    assert statistics.stdev(delays) > 0.008  # the jitter shows (uniform +-20 ms: sd 11.5 ms)


def test_a_57600_baud_cap_carries_5760_bytes_per_second_and_overflows_beyond() -> None:
    # 50-byte datagrams every 10 ms offer 5000 B/s: under the cap, each waits its 8.7 ms line time
    pipe, delays = _fly(LinkImpairment(baud=57600))
    assert pipe.counters.overflow == 0
    line_s = 50 * 10 / 57600
    assert all(line_s - 1e-9 <= d <= line_s + DT_S for d in delays)
    # 100-byte datagrams offer 10,000 B/s: the backlog fills, then about 42 % overflow
    pipe, _ = _fly(LinkImpairment(baud=57600), size=100)
    delivered_share = 1 - pipe.counters.overflow / pipe.counters.offered
    assert delivered_share == pytest.approx(5760 / 10_000, abs=0.02)


def test_same_seed_same_fate_per_stream_whatever_else_passes() -> None:
    imp = LinkImpairment(loss=0.3)
    quiet, busy = ImpairedPipe(imp, 5, "up"), ImpairedPipe(imp, 5, "up")
    for k in range(500):
        quiet.push(bytes([k % 256]), 84, k * 0.1)
        busy.push(bytes([k % 256]), 84, k * 0.1)
        busy.push(b"heartbeat", 0, k * 0.1)  # another stream in between
    kept_quiet = quiet.release(1e9)
    kept_busy = [d for d in busy.release(1e9) if d != b"heartbeat"]
    assert kept_quiet == kept_busy and 300 < len(kept_quiet) < 400
    other = ImpairedPipe(imp, 6, "up")
    for k in range(500):
        other.push(bytes([k % 256]), 84, k * 0.1)
    assert other.release(1e9) != kept_quiet


def test_spec_text_round_trips_and_bad_specs_say_why() -> None:
    imp = LinkImpairment.parse("loss=0.1, latency_ms=100,jitter_ms=20,baud=57600")
    assert imp == LinkImpairment(0.1, 0.1, 0.02, 57600.0)
    assert LinkImpairment.parse(imp.render()) == imp
    assert not LinkImpairment.parse("").active
    for bad, why in (("loss=2", "loss"), ("speed=3", "not one of"), ("latency_ms=-1", "latency")):
        with pytest.raises(ValueError, match=why):
            LinkImpairment.parse(bad)


def test_while_sim_time_stands_still_only_wall_timed_datagrams_get_through() -> None:
    pipe = ImpairedPipe(LinkImpairment(latency_s=0.1), 1, "down")
    pipe.push(b"setpoint", 84, now_s=5.0)  # sim-timed only
    pipe.push(b"ack", 77, now_s=5.0, wall_s=100.0)  # also wall-timed
    assert pipe.release(5.0, wall_s=100.05) == []
    assert pipe.release(5.0, wall_s=100.1) == [b"ack"]  # sim time has not moved
    assert pipe.release(5.1, wall_s=100.1) == [b"setpoint"]


def test_a_fleet_spec_hands_its_radio_to_every_drone() -> None:
    from trisar_fleet.__main__ import build_parser
    from trisar_fleet.contract.launcher import FleetSpec

    radio = LinkImpairment(loss=0.1, latency_s=0.1, baud=57600.0)
    argv = FleetSpec(count=2, link_up=radio, link_down=radio, link_seed=9).command(1)[3:]
    args = build_parser().parse_args(argv)
    assert (args.link_up, args.link_down, args.link_seed) == (radio, radio, 9)
