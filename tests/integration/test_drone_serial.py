"""A drone flown over a serial line at 57,600 baud, as a flight controller behind a radio is.

Two pseudo-terminals joined by a relay that carries 5,760 bytes a second each way (57,600 baud,
8N1), as a telemetry radio pair does: the drone speaks MAVLink on one (--serial DEVICE,57600),
a pymavlink client (the ArduPilot-docs way, `/dev/...` with a baud) on the other, then the
ground station's own link (`DEVICE,BAUD`, as `trisar gcs` and `trisar bridge` take it). The
vehicle's telemetry must fit the line: the relay's backlog stays small.
"""

from __future__ import annotations

import contextlib
import os
import select
import threading
import time
import tty
from collections.abc import Iterator

import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

pytestmark = [pytest.mark.integration, pytest.mark.timeout(150)]
BAUD = 57600
BYTES_PER_S = BAUD / 10
GUIDED = 4


class RadioPair:
    """Two ptys and a thread moving bytes between their masters at BYTES_PER_S each way."""

    def __init__(self) -> None:
        self._fds = [os.openpty() for _ in range(2)]
        for _, slave in self._fds:
            tty.setraw(slave)  # no echo before the ends open them
        self.devices = [os.ttyname(slave) for _, slave in self._fds]
        self.carried = [0, 0]  # bytes vehicle -> ground, ground -> vehicle
        self.max_backlog = [0, 0]
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        masters = [m for m, _ in self._fds]
        queues = [bytearray(), bytearray()]
        last = time.monotonic()
        budget = [0.0, 0.0]
        while not self._stop.is_set():
            readable, _, _ = select.select(masters, [], [], 0.005)
            for k, fd in enumerate(masters):
                if fd in readable:
                    with contextlib.suppress(OSError):  # EIO: the other end not open yet
                        queues[k] += os.read(fd, 4096)
            now = time.monotonic()
            for k in range(2):
                budget[k] = min(budget[k] + (now - last) * BYTES_PER_S, BYTES_PER_S * 0.05)
                n = min(len(queues[k]), int(budget[k]))
                if n:
                    os.write(masters[1 - k], queues[k][:n])
                    del queues[k][:n]
                    budget[k] -= n
                    self.carried[k] += n
                self.max_backlog[k] = max(self.max_backlog[k], len(queues[k]))
            last = now

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5)
        for master, slave in self._fds:
            os.close(master)
            os.close(slave)


@pytest.fixture
def radio() -> Iterator[RadioPair]:
    pair = RadioPair()
    try:
        yield pair
    finally:
        pair.close()


def test_drone_flies_over_a_57600_baud_serial_pair(
    fleet, radio: RadioPair, monkeypatch: pytest.MonkeyPatch
) -> None:
    from trisar_gcs.links.mavlink_link import MavlinkLink, message_interval_command

    monkeypatch.setenv("MAVLINK20", "1")
    vehicle_dev, ground_dev = radio.devices
    fleet(count=1, speedup=2.0, extra_args=(f"--serial={vehicle_dev},{BAUD}",))
    conn = mavutil.mavlink_connection(ground_dev, baud=BAUD, source_system=255)
    try:
        assert conn.wait_heartbeat(timeout=15) is not None
        conn.target_system, conn.target_component = 1, 1
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:  # ArduCopter's recipe: GUIDED, arm, take off
            conn.mav.heartbeat_send(6, 8, 0, 0, 0)
            msg = conn.recv_match(type="SYS_STATUS", blocking=True, timeout=1)
            if msg and msg.onboard_control_sensors_health & mavlink2.MAV_SYS_STATUS_PREARM_CHECK:
                break
        conn.mav.set_mode_send(1, mavlink2.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, GUIDED)
        conn.mav.command_long_send(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)
        ack = conn.recv_match(type="COMMAND_ACK", blocking=True, timeout=5)
        assert ack is not None and ack.result == mavlink2.MAV_RESULT_ACCEPTED, ack
        conn.mav.command_long_send(1, 1, 22, 0, 0, 0, 0, 0, 0, 0, 5.0)
        carried0, t0 = radio.carried[0], time.monotonic()
        alt_m = 0.0
        while time.monotonic() < t0 + 40 and alt_m < 4.7:
            conn.mav.heartbeat_send(6, 8, 0, 0, 0)
            msg = conn.recv_match(type="GLOBAL_POSITION_INT", blocking=True, timeout=1)
            if msg is not None:
                alt_m = msg.relative_alt / 1000.0
        rate = (radio.carried[0] - carried0) / (time.monotonic() - t0)
    finally:
        conn.close()
    assert alt_m >= 4.7, "did not climb to 5 m over the serial line"
    assert rate <= BYTES_PER_S * 1.01
    assert radio.max_backlog[0] < BYTES_PER_S  # the telemetry fits the line: under 1 s queued
    with MavlinkLink(f"{ground_dev},{BAUD}") as link:  # the ground station's own serial link
        assert link.wait_heartbeat(10.0).system_id == 1
        link.command(message_interval_command(mavlink2.MAVLINK_MSG_ID_ATTITUDE, 2.0))
