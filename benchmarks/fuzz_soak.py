"""Soak a flying, signing-keyed drone with a million bad datagrams; it must fly on unchanged.

One real drone process (JSBSim, keyed with a signing key) hovers at 10 m in GUIDED, flown by
this process as a correctly signing pymavlink ground station. The flood, seeded, mixes:

- structured: valid-CRC frames of every message id the vehicle handles, random payload bytes
  (so random fields), each sent unsigned, signed with a wrong key, or signed with the right key
  but a timestamp two minutes old (a replay from a new stream);
- unstructured: random bytes, half of them starting with a MAVLink magic byte.

Between chunks a signed PARAM_REQUEST_READ is answered only once the chunk before it has been
handled (the drone reads in order), which is the flow control. Afterwards: the process lives,
mode and armed flag never changed in any heartbeat, the hover held, the parameters read back
unchanged, the vehicle still obeys a velocity setpoint, and no flooded frame became a message
(the link counters, from the drone's Zenoh stats key, account for every datagram). Baseline in
the same run: this process's own FrameParser on the same datagrams (the parse alone).

    python -m benchmarks.fuzz_soak [--count 1000000] [--seed 20261216] [--json]
"""

from __future__ import annotations

import math
import os
import socket
import subprocess
import tempfile
import threading
import time
import uuid
from pathlib import Path
from typing import Any

import numpy as np

os.environ.setdefault("MAVLINK20", "1")  # mavutil signs only when speaking MAVLink 2

from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from benchmarks._common import emit, parser, print_table
from trisar_fleet.contract import keys
from trisar_fleet.contract.launcher import FleetLauncher, FleetSpec
from trisar_fleet.contract.linkstats import LinkStats
from trisar_fleet.contract.signing import signing_timestamp
from trisar_fleet.contract.zenoh_config import ZenohMode, ZenohSettings
from trisar_fleet.mavlink.codec import FrameParser, LinkCounters
from trisar_fleet.mavlink.endpoint import MavlinkEndpoint

KEY = bytes(range(1, 33))
WRONG_KEY = bytes(range(33, 65))
CHUNK = 2_000
POOL = 4_000  # distinct structured frames per kind; the flood samples from them
PARAMS = ("FENCE_ENABLE", "ANGLE_MAX", "FS_GCS_TIMEOUT", "WPNAV_SPEED")
VELOCITY_ONLY = 3527
GUIDED = 4


def handled_ids() -> list[int]:
    """Return the message ids the vehicle's endpoint has a handler for."""
    by_name = {cls.msgname: msg_id for msg_id, cls in mavlink2.mavlink_map.items()}
    return sorted(by_name[name] for name in MavlinkEndpoint._HANDLERS)


def _raw_frame(msg_id: int, payload: bytes, seq: int) -> bytes:
    cls = mavlink2.mavlink_map[msg_id]
    header = bytes(
        [0xFD, len(payload), 0, 0, seq, 255, 190, msg_id & 0xFF, (msg_id >> 8) & 0xFF, msg_id >> 16]
    )
    crc = mavlink2.x25crc(header[1:] + payload)
    crc.accumulate(bytes([cls.crc_extra]))
    return header + payload + crc.crc.to_bytes(2, "little")


def _signer(key: bytes, timestamp: int, link_id: int) -> mavlink2.MAVLink:
    mav = mavlink2.MAVLink(None, srcSystem=255, srcComponent=190)
    mav.signing.secret_key = key
    mav.signing.sign_outgoing = True
    mav.signing.link_id = link_id
    mav.signing.timestamp = timestamp
    return mav


def structured_pools(rng: np.random.Generator) -> dict[str, list[bytes]]:
    """Frames of every handled id with random payloads: unsigned, wrong key, stale right key."""
    ids = handled_ids()
    decoder = mavlink2.MAVLink(None)
    wrong = _signer(WRONG_KEY, signing_timestamp(), 200)
    stale = _signer(KEY, signing_timestamp() - 120 * 100_000, 201)
    pools: dict[str, list[bytes]] = {"unsigned": [], "wrong_key": [], "replayed": []}
    while len(pools["unsigned"]) < POOL:
        msg_id = ids[int(rng.integers(len(ids)))]
        size = mavlink2.mavlink_map[msg_id].unpacker.size
        frame = _raw_frame(msg_id, rng.bytes(size), int(rng.integers(256)))
        try:
            msg = decoder.decode(bytearray(frame))
            signed_wrong = bytes(msg.pack(wrong))
            signed_stale = bytes(msg.pack(stale))
        except (mavlink2.MAVError, UnicodeError, ValueError, TypeError):
            continue  # random bytes pymavlink cannot re-pack (e.g. a char field); draw again
        pools["unsigned"].append(frame)
        pools["wrong_key"].append(signed_wrong)
        pools["replayed"].append(signed_stale)
    return pools


def flood(count: int, rng: np.random.Generator) -> tuple[list[bytes], dict[str, int]]:
    """Return the datagrams, seeded, and how many of each kind."""
    pools = structured_pools(rng)
    kinds = ("unsigned", "wrong_key", "replayed", "random")
    choice = rng.choice(len(kinds), size=count, p=(0.25, 0.25, 0.2, 0.3))
    picks = rng.integers(POOL, size=count)
    out: list[bytes] = []
    for k, pick in zip(choice, picks, strict=True):
        kind = kinds[k]
        if kind == "random":
            data = bytearray(rng.bytes(int(rng.integers(1, 280))))
            if rng.random() < 0.5:
                data[0] = 0xFD if rng.random() < 0.7 else 0xFE
            out.append(bytes(data))
        else:
            out.append(pools[kind][int(pick)])
    return out, {kind: int(np.sum(choice == i)) for i, kind in enumerate(kinds)}


class SignedGcs:
    """A pymavlink ground station signing with the vehicle's key; remembers what it heard."""

    def __init__(self, host: str, port: int) -> None:
        self.conn = mavutil.mavlink_connection(
            f"udpin:{host}:{port}", source_system=255, source_component=190, dialect="ardupilotmega"
        )
        self.conn.setup_signing(KEY, sign_outgoing=True, link_id=1)
        self.mav = self.conn.mav
        self.last: dict[str, Any] = {}
        self.beats: list[Any] = []
        self.track: list[Any] = []
        self._next_beat = 0.0

    def pump(self, timeout_s: float = 0.02) -> list[Any]:
        if time.monotonic() >= self._next_beat:
            self.mav.heartbeat_send(mavlink2.MAV_TYPE_GCS, mavlink2.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            self._next_beat = time.monotonic() + 1.0
        got = []
        msg = self.conn.recv_match(blocking=True, timeout=timeout_s)
        while msg is not None:
            kind = msg.get_type()
            self.last[kind] = msg
            if kind == "HEARTBEAT" and msg.get_srcComponent() == 1:
                self.beats.append(msg)
            elif kind == "LOCAL_POSITION_NED":
                self.track.append(msg)
            got.append(msg)
            msg = self.conn.recv_match(blocking=False)
        return got

    def wait(self, what: str, pred: Any, timeout_s: float) -> Any:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            for msg in self.pump():
                if pred(msg):
                    return msg
        raise TimeoutError(f"{what} not within {timeout_s} s")

    def param(self, name: str) -> float:
        self.mav.param_request_read_send(1, 1, name.encode(), -1)
        return float(
            self.wait(
                name, lambda m: m.get_type() == "PARAM_VALUE" and m.param_id == name, 20
            ).param_value
        )

    def command(self, command: int, *params: float) -> int:
        p = [*params, *([0.0] * (7 - len(params)))]
        self.mav.command_long_send(1, 1, command, 0, *p)
        ack = self.wait(
            f"ACK {command}", lambda m: m.get_type() == "COMMAND_ACK" and m.command == command, 10
        )
        return int(ack.result)


def _take_off(gcs: SignedGcs) -> None:
    gcs.wait(
        "pre-arm",
        lambda m: (
            m.get_type() == "SYS_STATUS"
            and bool(m.onboard_control_sensors_health & mavlink2.MAV_SYS_STATUS_PREARM_CHECK)
        ),
        30,
    )
    gcs.mav.param_set_send(1, 1, b"FS_GCS_TIMEOUT", 60.0, 9)  # the flood may delay heartbeats
    gcs.wait("FS_GCS_TIMEOUT", lambda m: m.get_type() == "PARAM_VALUE", 5)
    gcs.mav.set_mode_send(1, mavlink2.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, GUIDED)
    gcs.wait("GUIDED", lambda m: m.get_type() == "HEARTBEAT" and m.custom_mode == GUIDED, 10)
    assert gcs.command(400, 1) == mavlink2.MAV_RESULT_ACCEPTED, "arm refused"
    assert gcs.command(22, 0, 0, 0, 0, 0, 0, 10.0) == mavlink2.MAV_RESULT_ACCEPTED
    gcs.wait("10 m", lambda m: m.get_type() == "GLOBAL_POSITION_INT" and m.relative_alt > 9700, 60)
    t_up = gcs.last["LOCAL_POSITION_NED"].time_boot_ms
    gcs.wait(
        "settled",
        lambda m: m.get_type() == "LOCAL_POSITION_NED" and m.time_boot_ms > t_up + 5000,
        60,
    )


def _send_flood(gcs: SignedGcs, datagrams: list[bytes], port: int, on_chunk: Any) -> float:
    """Send in chunks, each confirmed handled; return the wall seconds it took."""
    start = time.perf_counter()
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx:
        target = ("127.0.0.1", port)
        for i in range(0, len(datagrams), CHUNK):
            for data in datagrams[i : i + CHUNK]:
                tx.sendto(data, target)
            index = i // CHUNK % 20
            gcs.mav.param_request_read_send(1, 1, b"", index)
            gcs.wait(
                "chunk handled",
                lambda m, j=index: m.get_type() == "PARAM_VALUE" and m.param_index == j,
                60,
            )
            on_chunk(min(i + CHUNK, len(datagrams)))
    return time.perf_counter() - start


def _parse_baseline(datagrams: list[bytes]) -> float:
    """Return datagrams/s of this process's FrameParser (keyed like the drone) on the flood."""
    from trisar_fleet.mavlink.signing import LinkSigning

    parse = FrameParser(LinkCounters(), LinkSigning(KEY)).parse
    start = time.perf_counter()
    for data in datagrams:
        parse(data)
    return len(datagrams) / (time.perf_counter() - start)


def run(count: int, seed: int) -> dict[str, Any]:
    from trisar_fleet.bus import open_session

    rng = np.random.default_rng(seed)
    t0 = time.perf_counter()
    datagrams, kinds = flood(count, rng)
    build_s = time.perf_counter() - t0
    port = 20000 + int(uuid.uuid4().int % 20000) // 10 * 10
    endpoint = f"tcp/127.0.0.1:{port + 5}"
    latest: list[LinkStats] = []
    lock = threading.Lock()

    def on_stats(sample: Any) -> None:
        with lock:
            latest.append(LinkStats.decode(sample.payload.to_bytes()))

    fleet = f"soak{uuid.uuid4().hex[:8]}"
    router = open_session(ZenohSettings(mode=ZenohMode.ROUTER, listen=(endpoint,)))
    sub = router.declare_subscriber(keys.vehicle_stats(fleet, 1), on_stats)
    with tempfile.TemporaryDirectory() as tmp:
        key_file = Path(tmp) / "soak.key"
        key_file.write_text(KEY.hex())
        spec = FleetSpec(
            count=1,
            fleet=fleet,
            speedup=2.0,
            mavlink_port_base=port,
            zenoh_connect=(endpoint,),
            signing_key=key_file,
        )
        try:
            with FleetLauncher(spec, ready_timeout_s=60, stderr=subprocess.DEVNULL) as launcher:
                drone = launcher.drones[0]
                gcs = SignedGcs(drone.gcs_host, drone.gcs_port)
                try:
                    gcs.wait("heartbeat", lambda m: m.get_type() == "HEARTBEAT", 30)
                    _take_off(gcs)
                    before_params = {name: gcs.param(name) for name in PARAMS}
                    hover = gcs.last["LOCAL_POSITION_NED"]
                    beats0, track0 = len(gcs.beats), len(gcs.track)
                    sent0 = gcs.mav.total_packets_sent  # before the sample c0 is taken from
                    with lock:
                        latest.clear()
                    gcs.wait("a fresh stats sample", lambda m: bool(latest), 10)
                    with lock:
                        c0 = latest[-1].counters

                    def progress(done: int) -> None:
                        if done % (CHUNK * 50) == 0 or done == count:
                            print(f"  {done:>9,d} / {count:,d} datagrams", flush=True)

                    flood_s = _send_flood(gcs, datagrams, drone.local_port, progress)
                    gcs.wait(
                        "stats counting every datagram",
                        lambda m: bool(latest) and latest[-1].counters["datagrams"] >= count,
                        30,
                    )
                    with lock:
                        c1 = latest[-1].counters
                    gcs_sent = gcs.mav.total_packets_sent - sent0
                    after_params = {name: gcs.param(name) for name in PARAMS}
                    beats, track = gcs.beats[beats0:], gcs.track[track0:]
                    for _ in range(200):  # then fly north on a streamed velocity setpoint
                        gcs.mav.set_position_target_local_ned_send(
                            0, 1, 1, 1, VELOCITY_ONLY, 0, 0, 0, 3.0, 0, 0, 0, 0, 0, 0, 0
                        )
                        gcs.pump(0.05)
                        if gcs.last["LOCAL_POSITION_NED"].vx > 2.5:
                            break
                    north = float(gcs.last["LOCAL_POSITION_NED"].vx)
                    alive = all(launcher.alive())
                finally:
                    gcs.conn.close()
        finally:
            sub.undeclare()
            router.close()
    delta = {k: c1[k] - c0.get(k, 0) for k in c1}
    checks = {
        "alive": alive,
        "mode_and_armed_unchanged": bool(beats)
        and {b.custom_mode for b in beats} == {GUIDED}
        and all(b.base_mode & mavlink2.MAV_MODE_FLAG_SAFETY_ARMED for b in beats),
        "hover_held_m": max(math.dist((m.x, m.y, m.z), (hover.x, hover.y, hover.z)) for m in track),
        "params_unchanged": before_params == after_params,
        "no_flooded_frame_became_a_message": delta["messages"] <= gcs_sent,
        "obeys_velocity_after": north > 2.5,
        "signature_refusals_cover_the_signed_and_unsigned": (
            delta["unsigned"] >= kinds["unsigned"]
            and delta["bad_signature"] >= kinds["wrong_key"]
            and delta["replayed"] >= kinds["replayed"]
        ),
    }
    return {
        "count": count,
        "seed": seed,
        "kinds": kinds,
        "build_s": build_s,
        "flood_s": flood_s,
        "datagrams_per_s": count / flood_s,
        "baseline_parse_per_s": _parse_baseline(datagrams),
        "counters": delta,
        "checks": checks,
    }


def show(r: dict[str, Any]) -> None:
    print_table(
        f"Fuzz soak: {r['count']:,d} datagrams at a flying, keyed drone (seed {r['seed']})",
        ("what", "datagrams/s"),
        [
            ("drone process (send, handle, confirm per chunk)", r["datagrams_per_s"]),
            ("baseline: FrameParser alone, in this process", r["baseline_parse_per_s"]),
        ],
    )
    print(f"\nflood: {r['kinds']}")
    print("counters during the flood:", {k: v for k, v in r["counters"].items() if v})
    print("checks:", r["checks"])


def main() -> None:
    p = parser(__doc__.splitlines()[0])
    p.add_argument("--count", type=int, default=1_000_000, help="datagrams (default 1,000,000)")
    p.add_argument("--seed", type=int, default=20261216, help="flood seed (default 20261216)")
    args = p.parse_args()
    emit(args.json, run(args.count, args.seed), show)


if __name__ == "__main__":
    main()
