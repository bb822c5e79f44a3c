"""Fuzz a hovering drone with >= 100,000 random and mutated datagrams: it keeps flying, unchanged.

Inputs (seeded): random bytes (some starting with a MAVLink magic), valid frames with bits flipped
in payload or CRC (CRC-16 catches every 1-2 bit error), truncated frames, frames of unknown
message ids, valid frames for another system id (force-disarm among them), valid NaN setpoints
and out-of-range PARAM_SETs. The counters come from the drone's Zenoh stats key.

What must hold: not one fuzzed frame is taken as a message (the count of clean frames grows by
the valid frames sent and the GCS's own traffic, no more), every position report during the
flood stays near the hover point, heartbeats keep mode and armed flag, the parameters the flood
tries to set read back unchanged, and the drone still obeys a velocity setpoint afterwards.
"""

from __future__ import annotations

import math
import socket
import threading

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from tests.integration.pymavlink_gcs import PymavlinkGcs
from trisar_fleet.contract import keys
from trisar_fleet.contract.linkstats import LinkStats
from trisar_fleet.contract.zenoh_config import ZenohSettings

pytestmark = [pytest.mark.integration, pytest.mark.timeout(150)]
SEED = 20261213
TOTAL = 100_000
CHUNK = 1_000
FUZZED_PARAMS = ("FENCE_ENABLE", "ANGLE_MAX", "FS_GCS_TIMEOUT")
VELOCITY_ONLY = 3527  # POSITION_TARGET_TYPEMASK: ignore position, acceleration, yaw, yaw rate
RANDOM_CLEAN_MAX = 20  # random bytes with a magic first byte that parse clean (CRC odds 1/65536)


def _frames(sysid: int) -> dict[str, list[bytes]]:
    """Valid frames, packed as a GCS (255/190) would send them."""
    mav = mavlink2.MAVLink(None, srcSystem=255, srcComponent=190)
    pack = lambda m: bytes(m.pack(mav))  # noqa: E731
    dangerous = [
        pack(mav.command_long_encode(sysid, 1, 400, 0, 0, 21196, 0, 0, 0, 0, 0)),
        pack(mav.command_long_encode(sysid, 1, 21, 0, 0, 0, 0, 0, 0, 0, 0)),
        pack(
            mav.set_position_target_local_ned_encode(
                0, sysid, 1, 1, VELOCITY_ONLY, 0, 0, 0, 9.0, 9.0, -3.0, 0, 0, 0, 0, 0
            )
        ),
        pack(mav.set_mode_encode(sysid, 1, 9)),
        pack(mav.param_set_encode(sysid, 1, b"FENCE_ENABLE", 0.0, 6)),
    ]
    other = [
        pack(mav.command_long_encode(sysid + 6, 1, 400, 0, 0, 21196, 0, 0, 0, 0, 0)),
        pack(mav.set_mode_encode(sysid + 6, 1, 9)),
    ]
    nan = [
        pack(
            mav.set_position_target_local_ned_encode(
                0, sysid, 1, 1, VELOCITY_ONLY, 0, 0, 0, math.nan, 0.0, 0.0, 0, 0, 0, 0, 0
            )
        )
    ]
    bad_param = [pack(mav.param_set_encode(sysid, 1, b"ANGLE_MAX", 1e6, 9))]
    return {"dangerous": dangerous, "other": other, "nan": nan, "bad_param": bad_param}


def _unknown_id_frame(rng: np.random.Generator) -> bytes:
    payload = rng.bytes(int(rng.integers(1, 40)))
    msgid = 0xFFF00 + int(rng.integers(0, 200))
    header = bytes(
        [
            0xFD,
            len(payload),
            0,
            0,
            int(rng.integers(0, 256)),
            255,
            190,
            msgid & 0xFF,
            (msgid >> 8) & 0xFF,
            msgid >> 16,
        ]
    )
    return header + payload + rng.bytes(2)


def _mutate(frame: bytes, rng: np.random.Generator) -> bytes:
    buf = bytearray(frame)
    if rng.random() < 0.3:
        return bytes(buf[: int(rng.integers(1, len(buf)))])  # truncated
    bits = rng.choice((len(buf) - 10) * 8, size=int(rng.integers(1, 3)), replace=False)
    for bit in bits:  # 1-2 distinct bit flips after the 10-byte header
        buf[10 + int(bit) // 8] ^= 1 << (int(bit) % 8)
    return bytes(buf)


def _datagrams(sysid: int, rng: np.random.Generator) -> tuple[list[bytes], dict[str, int]]:
    frames = _frames(sysid)
    out: list[bytes] = []
    counts = dict.fromkeys(("random", "mutated", "unknown", "other", "nan", "bad_param"), 0)
    for _ in range(TOTAL):
        r = rng.random()
        if r < 0.40:
            data = bytearray(rng.bytes(int(rng.integers(1, 280))))
            if rng.random() < 0.5:
                data[0] = 0xFD if rng.random() < 0.7 else 0xFE
            out.append(bytes(data))
            counts["random"] += 1
        elif r < 0.85:
            pool = frames["dangerous"]
            out.append(_mutate(pool[int(rng.integers(0, len(pool)))], rng))
            counts["mutated"] += 1
        elif r < 0.92:
            out.append(_unknown_id_frame(rng))
            counts["unknown"] += 1
        elif r < 0.97:
            out.append(frames["other"][int(rng.integers(0, 2))])
            counts["other"] += 1
        elif r < 0.995:
            out.append(frames["nan"][0])
            counts["nan"] += 1
        else:
            out.append(frames["bad_param"][0])
            counts["bad_param"] += 1
    return out, counts


def test_fuzz_does_not_change_a_hovering_drone(fleet, zenoh_router: str, fleet_name: str) -> None:
    from trisar_fleet.bus import open_session

    drone = fleet(count=1, speedup=2.0).drones[0]
    latest: list[LinkStats] = []
    lock = threading.Lock()

    def on_stats(sample: object) -> None:
        with lock:
            latest.append(LinkStats.decode(sample.payload.to_bytes()))  # type: ignore[attr-defined]

    session = open_session(ZenohSettings(connect=(zenoh_router,)))
    sub = session.declare_subscriber(keys.vehicle_stats(fleet_name, drone.sysid), on_stats)
    gcs = PymavlinkGcs(drone.gcs_host, drone.gcs_port)
    try:
        gcs.connect()
        gcs.wait(
            "pre-arm",
            lambda: (
                "SYS_STATUS" in gcs.last
                and bool(
                    gcs.last["SYS_STATUS"].onboard_control_sensors_health
                    & mavlink2.MAV_SYS_STATUS_PREARM_CHECK
                )
            ),
            20.0,
        )
        # The flood may delay the GCS's own heartbeats on a loaded machine; this test is about
        # bad input, not the GCS-loss failsafe, so give that one room.
        gcs.mav.param_set_send(1, 1, b"FS_GCS_TIMEOUT", 60.0, 9)
        gcs.wait_msg(
            "PARAM_VALUE", lambda m: m.param_id == "FS_GCS_TIMEOUT" and m.param_value == 60.0, 5.0
        )
        gcs.conn.set_mode("GUIDED")
        gcs.wait("GUIDED", lambda: gcs.mode() == "GUIDED", 5.0)
        assert gcs.command(400, 1).result == mavlink2.MAV_RESULT_ACCEPTED
        assert gcs.command(22, 0, 0, 0, 0, 0, 0, 10.0).result == mavlink2.MAV_RESULT_ACCEPTED
        gcs.wait("10 m", lambda: gcs.rel_alt_m() > 9.7, 30.0)
        t_up = gcs.last["LOCAL_POSITION_NED"].time_boot_ms
        gcs.wait("settled", lambda: gcs.last["LOCAL_POSITION_NED"].time_boot_ms > t_up + 5000, 30.0)
        params_before = {name: _read_param(gcs, name) for name in FUZZED_PARAMS}
        before = gcs.last["LOCAL_POSITION_NED"]
        mode_before = gcs.last["HEARTBEAT"].custom_mode
        with lock:
            latest.clear()
        gcs.wait("a stats sample before the flood", lambda: bool(latest), 30.0)
        with lock:
            c0 = latest[-1].counters
        gcs_sent0, seen_before = gcs.mav.total_packets_sent, len(gcs.seen)

        datagrams, counts = _datagrams(drone.sysid, np.random.default_rng(SEED))
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx:
            target = ("127.0.0.1", drone.local_port)
            for i in range(0, TOTAL, CHUNK):
                for d in datagrams[i : i + CHUNK]:
                    tx.sendto(d, target)
                # Flow control: the drone handles datagrams in order, so the answer to this
                # request (sent from the GCS link) means the chunk has been consumed.
                k, index = len(gcs.seen), i // CHUNK % 30
                gcs.mav.param_request_read_send(1, 1, b"", index)
                gcs.wait_msg("PARAM_VALUE", lambda m, j=index: m.param_index == j, 20.0, since=k)

        def all_counted() -> bool:
            with lock:
                return bool(latest) and latest[-1].counters["datagrams"] >= TOTAL

        gcs.wait("stats counting every datagram", all_counted, 30.0)
        t_end = gcs.last["LOCAL_POSITION_NED"].time_boot_ms
        gcs.wait(
            "one more second",
            lambda: gcs.last["LOCAL_POSITION_NED"].time_boot_ms > t_end + 1000,
            30.0,
        )
        with lock:
            c = latest[-1].counters
        gcs_sent = gcs.mav.total_packets_sent - gcs_sent0
        during = gcs.seen[seen_before:]
        _assert_counted({k: c[k] - c0[k] for k in c}, counts, gcs_sent)
        params_after = {name: _read_param(gcs, name) for name in FUZZED_PARAMS}
        north_m_s = _obeys_velocity_north(gcs, 3.0)
    finally:
        gcs.close()
        sub.undeclare()
        session.close()
    beats = [m for m in during if m.get_type() == "HEARTBEAT"]
    assert len(beats) >= 3 and all(m.base_mode & 128 for m in beats), "kept flying, armed"
    assert {m.custom_mode for m in beats} == {mode_before}, "mode changed during the flood"
    track = [m for m in during if m.get_type() == "LOCAL_POSITION_NED"]
    assert len(track) >= 10
    assert max(abs(m.z - before.z) for m in track) < 0.5
    assert max(math.hypot(m.x - before.x, m.y - before.y) for m in track) < 1.0
    assert params_after == params_before
    assert north_m_s > 2.5, "no longer obeys a velocity setpoint"


def _assert_counted(d: dict[str, int], counts: dict[str, int], gcs_sent: int) -> None:
    """Every fuzzed datagram was counted as dropped; none became a message."""
    valid = counts["other"] + counts["nan"] + counts["bad_param"]
    # Clean frames: the valid ones sent, the GCS's own (heartbeats, parameter requests), and a
    # few of the random ones that happen to carry a right CRC; a fuzzed frame taken as a message
    # would add thousands.
    assert valid <= d["messages"] <= valid + gcs_sent + RANDOM_CLEAN_MAX
    assert d["other_target"] >= counts["other"]
    assert d["invalid_values"] >= counts["nan"] + counts["bad_param"]
    assert d["unknown_ids"] >= counts["unknown"] * 0.9
    assert (
        d["bad_frames"] + d["bad_prefix"] + d["truncated"] >= counts["mutated"] + counts["random"]
    )
    assert d["dropped"] >= counts["mutated"] + counts["random"] + counts["other"] + counts["nan"]


def _read_param(gcs: PymavlinkGcs, name: str) -> float:
    """Return the value PARAM_REQUEST_READ by name gets back."""
    k = len(gcs.seen)
    gcs.mav.param_request_read_send(1, 1, name.encode(), -1)
    return gcs.wait_msg("PARAM_VALUE", lambda m: m.param_id == name, 20.0, since=k).param_value


def _obeys_velocity_north(gcs: PymavlinkGcs, speed_m_s: float) -> float:
    """Stream a north velocity setpoint until the vehicle flies it; return the speed reached."""

    def fast() -> bool:
        gcs.mav.set_position_target_local_ned_send(
            0, 1, 1, 1, VELOCITY_ONLY, 0, 0, 0, speed_m_s, 0.0, 0.0, 0, 0, 0, 0, 0
        )
        return gcs.last["LOCAL_POSITION_NED"].vx > speed_m_s - 0.5

    gcs.wait("velocity setpoint flown", fast, 60.0)
    return float(gcs.last["LOCAL_POSITION_NED"].vx)
