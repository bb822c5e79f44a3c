"""One ground-station port for a whole fleet (`--mavlink-out`), as QGroundControl listens on 14550.

Two drones also stream to one shared UDP port; a plain socket there hears both system ids, and a
command sent back to each vehicle's source address (what QGC does) is answered by that vehicle,
on the shared port. The drones' own GCS ports keep their streams.
"""

from __future__ import annotations

import socket
import time

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from tests.conftest import find_free_port

pytestmark = [pytest.mark.integration, pytest.mark.timeout(60)]


def _receive(sock: socket.socket, parser, seen: dict, acks: list, until_s: float) -> None:
    while time.monotonic() < until_s:
        try:
            data, addr = sock.recvfrom(4096)
        except TimeoutError:
            continue
        for msg in parser.parse_buffer(data) or []:
            if msg.get_type() == "HEARTBEAT":
                seen[msg.get_srcSystem()] = addr
            elif msg.get_type() == "COMMAND_ACK":
                acks.append((msg.get_srcSystem(), msg.command, addr))


def test_every_vehicle_streams_to_one_shared_port_and_answers_there(fleet) -> None:
    port = find_free_port(socket.SOCK_DGRAM)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind(("127.0.0.1", port))
        sock.settimeout(0.2)
        launcher = fleet(count=2, mavlink_out=("127.0.0.1", port))
        parser = mavlink2.MAVLink(None)
        parser.robust_parsing = True
        seen: dict[int, tuple[str, int]] = {}
        acks: list[tuple[int, int, tuple[str, int]]] = []
        deadline = time.monotonic() + 20.0
        while len(seen) < 2 and time.monotonic() < deadline:
            _receive(sock, parser, seen, acks, time.monotonic() + 0.5)
        assert set(seen) == {1, 2}
        ports = {d.sysid: d.local_port for d in launcher.drones}
        assert {sysid: addr[1] for sysid, addr in seen.items()} == ports
        gcs = mavlink2.MAVLink(None, srcSystem=255, srcComponent=190)
        for sysid, addr in seen.items():
            msg = gcs.command_long_encode(sysid, 1, 512, 0, 148, 0, 0, 0, 0, 0, 0)
            sock.sendto(bytes(msg.pack(gcs)), addr)
        _receive(sock, parser, seen, acks, time.monotonic() + 3.0)
        answered = {(s, c) for s, c, _ in acks}
        assert {(1, 512), (2, 512)} <= answered
