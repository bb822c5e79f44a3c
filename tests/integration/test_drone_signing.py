"""MAVLink 2 signing against real drone processes: pymavlink's signing, MAVProxy's `signing`.

A keyed vehicle obeys a client signing with its key; unsigned, wrong-key and replayed frames
change nothing (mode, parameters) and show in its link counters (Zenoh stats key). SETUP_SIGNING
sets the key over the link and clears it again, and never reaches the vehicle's tlog. MAVProxy,
given the passphrase whose SHA-256 is the vehicle's key, re-signs what an unsigned client sends
through it, which the vehicle then obeys.
"""

from __future__ import annotations

import contextlib
import hashlib
import socket
import threading
from collections.abc import Iterator
from pathlib import Path

import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from tests.conftest import find_free_port
from tests.integration.mavproxy import mavproxy_daemon
from tests.integration.pymavlink_gcs import PymavlinkGcs
from trisar_fleet.contract import keys
from trisar_fleet.contract.linkstats import LinkStats
from trisar_fleet.contract.signing import signing_timestamp
from trisar_fleet.contract.zenoh_config import ZenohSettings

pytestmark = [pytest.mark.integration, pytest.mark.timeout(120)]
KEY = hashlib.sha256(b"trisar-test").digest()
OTHER_KEY = hashlib.sha256(b"not-the-key").digest()
GUIDED, LOITER = 4, 5
CUSTOM = mavlink2.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED


@pytest.fixture(autouse=True)
def _mavlink2(monkeypatch: pytest.MonkeyPatch) -> None:
    """mavutil speaks MAVLink 1 (which cannot sign) unless MAVLINK20 is set when it connects."""
    monkeypatch.setenv("MAVLINK20", "1")


def _key_file(tmp_path: Path, key: bytes) -> Path:
    path = tmp_path / "signing.key"
    path.write_text(key.hex() + "\n")
    return path


def _sender(key: bytes | None, link_id: int = 7) -> mavlink2.MAVLink:
    """A pymavlink codec packing as a GCS (255/190), signing with key if given."""
    mav = mavlink2.MAVLink(None, srcSystem=255, srcComponent=190)
    if key is not None:
        mav.signing.secret_key = key
        mav.signing.sign_outgoing = True
        mav.signing.link_id = link_id
        mav.signing.timestamp = signing_timestamp()
    return mav


def _set_mode(mav: mavlink2.MAVLink, mode: int) -> bytes:
    return bytes(mav.set_mode_encode(1, CUSTOM, mode).pack(mav))


@contextlib.contextmanager
def _stats(router: str, fleet_name: str, sysid: int) -> Iterator[list[LinkStats]]:
    """Collect the drone's link-counter samples while the block runs."""
    from trisar_fleet.bus import open_session

    samples: list[LinkStats] = []
    lock = threading.Lock()

    def on_stats(sample: object) -> None:
        with lock:
            samples.append(LinkStats.decode(sample.payload.to_bytes()))  # type: ignore[attr-defined]

    session = open_session(ZenohSettings(connect=(router,)))
    sub = session.declare_subscriber(keys.vehicle_stats(fleet_name, sysid), on_stats)
    try:
        yield samples
    finally:
        sub.undeclare()
        session.close()


def _signed_gcs(host: str, port: int, key: bytes | None) -> PymavlinkGcs:
    gcs = PymavlinkGcs(host, port)
    if key is not None:
        gcs.conn.setup_signing(key, sign_outgoing=True)
    gcs.connect()
    return gcs


def _custom_mode(gcs: PymavlinkGcs) -> int:
    return int(gcs.last["HEARTBEAT"].custom_mode)


def _read_param(gcs: PymavlinkGcs, name: str) -> float:
    k = len(gcs.seen)
    gcs.mav.param_request_read_send(1, 1, name.encode(), -1)
    return gcs.wait_msg("PARAM_VALUE", lambda m: m.param_id == name, 10.0, since=k).param_value


def test_keyed_vehicle_obeys_only_fresh_frames_signed_with_its_key(
    fleet, zenoh_router: str, fleet_name: str, tmp_path: Path
) -> None:
    drone = fleet(count=1, speedup=2.0, signing_key=_key_file(tmp_path, KEY)).drones[0]
    target = ("127.0.0.1", drone.local_port)
    with (
        _stats(zenoh_router, fleet_name, drone.sysid) as stats,
        socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx,
    ):
        gcs = _signed_gcs(drone.gcs_host, drone.gcs_port, KEY)
        try:
            assert gcs.last["HEARTBEAT"].get_header().incompat_flags & 0x01, "vehicle not signing"
            replay = _set_mode(_sender(KEY), GUIDED)
            tx.sendto(replay, target)
            gcs.wait("GUIDED from a signed frame", lambda: _custom_mode(gcs) == GUIDED, 10.0)
            gcs.conn.set_mode(LOITER)
            gcs.wait("LOITER from the signed link", lambda: _custom_mode(gcs) == LOITER, 10.0)
            timeout_before = _read_param(gcs, "FS_GCS_TIMEOUT")
            seen = len(gcs.seen)
            unsigned, forged = _sender(None), _sender(OTHER_KEY)
            for _ in range(5):
                tx.sendto(replay, target)  # captured earlier, timestamp no longer fresh
                tx.sendto(_set_mode(unsigned, GUIDED), target)
                tx.sendto(_set_mode(forged, GUIDED), target)
                param = unsigned.param_set_encode(1, 1, b"FS_GCS_TIMEOUT", 33.0, 9)
                tx.sendto(bytes(param.pack(unsigned)), target)
                arm = forged.command_long_encode(1, 1, 400, 0, 1, 21196, 0, 0, 0, 0, 0)
                tx.sendto(bytes(arm.pack(forged)), target)

            def counted() -> bool:
                c = stats[-1].counters if stats else {}
                return (
                    c.get("replayed", 0) >= 5
                    and c.get("unsigned", 0) >= 10
                    and c.get("bad_signature", 0) >= 10
                )

            gcs.wait("the refused frames counted", counted, 20.0)
            gcs.wait("two more heartbeats", lambda: _beats(gcs, seen) >= 2, 10.0)
            assert _read_param(gcs, "FS_GCS_TIMEOUT") == timeout_before
            beats = [m for m in gcs.seen[seen:] if m.get_type() == "HEARTBEAT"]
            assert {m.custom_mode for m in beats} == {LOITER}
            assert not any(m.base_mode & mavlink2.MAV_MODE_FLAG_SAFETY_ARMED for m in beats)
            ack = gcs.command(mavlink2.MAV_CMD_REQUEST_MESSAGE, 148)  # AUTOPILOT_VERSION
            assert ack.result == mavlink2.MAV_RESULT_ACCEPTED
        finally:
            gcs.close()


def _beats(gcs: PymavlinkGcs, since: int) -> int:
    return sum(1 for m in gcs.seen[since:] if m.get_type() == "HEARTBEAT")


def test_setup_signing_sets_and_clears_the_key_and_stays_out_of_the_tlog(
    fleet, tmp_path: Path
) -> None:
    launcher = fleet(count=1, speedup=2.0, tlog_dir=tmp_path)
    drone = launcher.drones[0]
    target = ("127.0.0.1", drone.local_port)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx:
        gcs = _signed_gcs(drone.gcs_host, drone.gcs_port, None)
        try:
            gcs.mav.setup_signing_send(1, 1, list(KEY), signing_timestamp())
            gcs.conn.setup_signing(KEY, sign_outgoing=True)
            gcs.wait(
                "signed heartbeats",
                lambda: bool(gcs.last["HEARTBEAT"].get_header().incompat_flags & 0x01),
                10.0,
            )
            seen = len(gcs.seen)
            tx.sendto(_set_mode(_sender(None), GUIDED), target)
            gcs.wait("two heartbeats", lambda: _beats(gcs, seen) >= 2, 10.0)
            assert _custom_mode(gcs) != GUIDED, "unsigned SET_MODE obeyed after SETUP_SIGNING"
            gcs.conn.set_mode(GUIDED)
            gcs.wait("GUIDED, signed", lambda: _custom_mode(gcs) == GUIDED, 10.0)
            gcs.mav.setup_signing_send(1, 1, [0] * 32, 0)  # signed: the vehicle takes it
            gcs.conn.disable_signing()
            gcs.wait(
                "unsigned heartbeats",
                lambda: not gcs.last["HEARTBEAT"].get_header().incompat_flags & 0x01,
                10.0,
            )
            tx.sendto(_set_mode(_sender(None), LOITER), target)
            gcs.wait("LOITER, unsigned again", lambda: _custom_mode(gcs) == LOITER, 10.0)
        finally:
            gcs.close()
    launcher.stop()  # the tlog is complete once the drone has closed it
    tlog = tmp_path / "vehicle1.tlog"
    log = mavutil.mavlink_connection(str(tlog), dialect="ardupilotmega")
    types = set()
    while (m := log.recv_match()) is not None:
        types.add(m.get_type())
    log.close()
    assert "SET_MODE" in types and "SETUP_SIGNING" not in types
    assert KEY not in tlog.read_bytes()


def test_mavproxy_signing_module_flies_a_keyed_vehicle(fleet, tmp_path: Path) -> None:
    passphrase = "trisar-mavproxy"
    key = hashlib.sha256(passphrase.encode()).digest()  # MAVProxy's passphrase_to_key
    drone = fleet(count=1, speedup=2.0, signing_key=_key_file(tmp_path, key)).drones[0]
    out_port = find_free_port(socket.SOCK_DGRAM)
    master = f"udpin:{drone.gcs_host}:{drone.gcs_port}"
    with mavproxy_daemon(master, out_port, tmp_path, f"--cmd=signing key {passphrase}"):
        gcs = _signed_gcs("127.0.0.1", out_port, None)  # unsigned: MAVProxy signs for it
        try:
            gcs.conn.set_mode(GUIDED)
            gcs.wait("GUIDED through MAVProxy", lambda: _custom_mode(gcs) == GUIDED, 15.0)
            ack = gcs.command(mavlink2.MAV_CMD_REQUEST_MESSAGE, 148)
            assert ack.result == mavlink2.MAV_RESULT_ACCEPTED
        finally:
            gcs.close()


def test_ground_link_signs_its_commands_and_names_a_wrong_key(
    fleet, tmp_path: Path, caplog: pytest.LogCaptureFixture, capsys: pytest.CaptureFixture[str]
) -> None:
    from trisar_gcs.cli.main import main as trisar
    from trisar_gcs.errors import CommandTimeout, ConnectTimeout
    from trisar_gcs.links.mavlink_link import MavlinkLink, message_interval_command

    drone = fleet(count=1, speedup=2.0, signing_key=_key_file(tmp_path, KEY)).drones[0]
    url = f"udpin:{drone.gcs_host}:{drone.gcs_port}"
    with (
        MavlinkLink(url, signing_key=OTHER_KEY) as wrong,
        pytest.raises(ConnectTimeout, match="refused for their signature"),
    ):
        wrong.wait_heartbeat(3.0)
    hint = "the vehicle signs its frames and refuses unsigned ones: pass its key with --signing-key"
    with MavlinkLink(url) as plain:  # no key: hears the vehicle, says why it will be refused
        plain.wait_heartbeat(10.0)
        ask = message_interval_command(mavlink2.MAVLINK_MSG_ID_ATTITUDE, 4.0)
        with pytest.raises(CommandTimeout, match=hint):  # what `trisar gcs` then shows
            plain.command(ask, timeout_s=1.0)
    assert "the vehicle signs its frames" in caplog.text
    code = trisar(["mission", "clear", "--mavlink", url, "--timeout", "0.3", "--retries", "1"])
    assert code == 1 and hint in capsys.readouterr().err  # not a bare timeout
    with MavlinkLink(url, signing_key=KEY, tlog_path=tmp_path / "gcs.tlog") as link:
        assert link.wait_heartbeat(10.0).system_id == drone.sysid
        link.command(message_interval_command(mavlink2.MAVLINK_MSG_ID_ATTITUDE, 4.0))
        link.mav.setup_signing_send(1, 1, list(KEY), signing_timestamp())
        link.command(message_interval_command(mavlink2.MAVLINK_MSG_ID_ATTITUDE, 10.0))
    assert KEY not in (tmp_path / "gcs.tlog").read_bytes()
