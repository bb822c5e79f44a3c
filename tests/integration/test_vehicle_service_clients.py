"""DroneKit and MAVProxy use the service surface of real ArduCopter drones as on ArduPilot SITL.

DroneKit (dronekit2): `vehicle.version` and `vehicle.capabilities` from AUTOPILOT_VERSION, every
`send_calibrate_*` answered (COMMAND_ACK and the texts), `reboot()` refused armed and then taken:
the vehicle comes back disarmed, not armable until it settled again, with its clock restarted.
MAVProxy (headless, commands on its stdin): `accelcal` answered with Enter at each prompt,
`magcal start` to its report and MAVProxy's own accept, and `reboot`, all seen by a pymavlink
link on its --out port.
"""

from __future__ import annotations

import socket
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from tests.conftest import find_free_port
from tests.integration.mavproxy import MavproxyConsole
from tests.integration.plan_helpers import until
from tests.integration.pymavlink_gcs import PymavlinkGcs
from trisar_fleet.mavlink.calibration import POSITIONS

dronekit = pytest.importorskip("dronekit")
pytestmark = [pytest.mark.integration, pytest.mark.timeout(120)]
SPEEDUP = 4.0
MAG_CAL_SUCCESS = mavlink2.MAG_CAL_SUCCESS


class Heard:
    """What DroneKit's message listeners saw: COMMAND_ACKs, STATUSTEXTs, ATTITUDE boot times."""

    def __init__(self, vehicle) -> None:
        self.acks: list[tuple[int, int]] = []
        self.texts: list[str] = []
        self.boot_ms: list[int] = []
        vehicle.add_message_listener(
            "COMMAND_ACK", lambda v, n, m: self.acks.append((m.command, m.result))
        )
        vehicle.add_message_listener("STATUSTEXT", lambda v, n, m: self.texts.append(m.text))
        vehicle.add_message_listener(
            "ATTITUDE", lambda v, n, m: self.boot_ms.append(m.time_boot_ms)
        )

    def ack(self, command: int, since: int) -> int:
        until(f"ACK of {command}", lambda: any(c == command for c, _ in self.acks[since:]), 10.0)
        return next(r for c, r in self.acks[since:] if c == command)

    def text(self, text: str, since: int) -> None:
        until(text, lambda: text in self.texts[since:], 10.0)


def test_dronekit_version_capabilities_calibrations_and_reboot(fleet) -> None:
    drone = fleet(count=1, speedup=SPEEDUP).drones[0]
    vehicle = dronekit.connect(
        f"udpin:{drone.gcs_host}:{drone.gcs_port}", wait_ready=True, timeout=60
    )
    heard = Heard(vehicle)
    try:
        until("AUTOPILOT_VERSION", lambda: vehicle.version.major is not None, 10.0)
        assert str(vehicle.version) == "APM:Copter-4.5.7" and vehicle.version.is_stable()
        caps = vehicle.capabilities
        assert caps.mission_float and caps.mission_int and caps.command_int and caps.param_float
        assert caps.set_attitude_target_local_ned and caps.set_altitude_target_global_int
        assert caps.compass_calibration
        assert not (caps.ftp or caps.set_attitude_target or caps.terrain or caps.flight_termination)

        cal = mavlink2.MAV_CMD_PREFLIGHT_CALIBRATION
        for send in (
            vehicle.send_calibrate_gyro,
            vehicle.send_calibrate_barometer,
            vehicle.send_calibrate_vehicle_level,
            lambda: vehicle.send_calibrate_accelerometer(simple=True),
        ):
            k = len(heard.acks)
            send()
            assert heard.ack(cal, k) == mavlink2.MAV_RESULT_ACCEPTED
        assert "Barometer calibration complete" in heard.texts
        assert any(t.startswith("Trim OK: ") for t in heard.texts)
        k, t = len(heard.acks), len(heard.texts)
        vehicle.send_calibrate_accelerometer()  # the six-point one: it asks for the first position
        assert heard.ack(cal, k) == mavlink2.MAV_RESULT_ACCEPTED
        heard.text("Place vehicle level and press any key.", t)
        k = len(heard.acks)
        vehicle.send_calibrate_magnetometer()  # DO_START_MAG_CAL on ArduPilot
        assert heard.ack(mavlink2.MAV_CMD_DO_START_MAG_CAL, k) == mavlink2.MAV_RESULT_ACCEPTED

        until("is_armable", lambda: vehicle.is_armable, 30.0)
        vehicle.armed = True
        until("armed", lambda: vehicle.armed, 10.0)
        reboot = mavlink2.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN
        k = len(heard.acks)
        vehicle.reboot()
        assert heard.ack(reboot, k) == mavlink2.MAV_RESULT_FAILED  # armed
        vehicle.armed = False
        until("disarmed", lambda: not vehicle.armed, 10.0)
        until("up 5 s", lambda: heard.boot_ms[-1] > 5000, 10.0)
        k, n = len(heard.acks), len(heard.boot_ms)
        vehicle.reboot()
        assert heard.ack(reboot, k) == mavlink2.MAV_RESULT_ACCEPTED
        until("rebooted", lambda: any(ms < 5000 for ms in heard.boot_ms[n:]), 10.0)
        assert not vehicle.armed and vehicle.mode.name == "STABILIZE"
        until("settling after boot", lambda: not vehicle.is_armable, 5.0)
        until("armable again", lambda: vehicle.is_armable, 30.0)
    finally:
        vehicle.close()


def test_mavproxy_accelcal_magcal_and_reboot(fleet, tmp_path: Path) -> None:
    pytest.importorskip("MAVProxy")
    drone = fleet(count=1, speedup=SPEEDUP).drones[0]
    out_port = find_free_port(socket.SOCK_DGRAM)
    with MavproxyConsole(f"udpin:{drone.gcs_host}:{drone.gcs_port}", out_port, tmp_path) as proxy:
        watch = PymavlinkGcs("127.0.0.1", out_port)
        try:
            watch.connect(timeout_s=30.0)
            # accelcal: MAVProxy answers each "Place vehicle ..." prompt on Enter (COMMAND_ACK).
            k = len(watch.seen)
            proxy.send("accelcal")
            for where in POSITIONS:
                prompt = f"Place vehicle {where} and press any key."
                watch.wait_msg("STATUSTEXT", lambda m, p=prompt: m.text == p, 10.0, since=k)
                k = len(watch.seen)
                proxy.send("")
            watch.wait_msg("STATUSTEXT", lambda m: m.text == "Calibration successful", 10.0)
            # magcal: the report, then MAVProxy's own DO_ACCEPT_MAG_CAL, ACCEPTED.
            k = len(watch.seen)
            proxy.send("magcal start")
            watch.wait_msg(
                "MAG_CAL_REPORT", lambda m: m.cal_status == MAG_CAL_SUCCESS, 10.0, since=k
            )
            accept = watch.wait_msg(
                "COMMAND_ACK",
                lambda m: m.command == mavlink2.MAV_CMD_DO_ACCEPT_MAG_CAL,
                10.0,
                since=k,
            )
            assert accept.result == mavlink2.MAV_RESULT_ACCEPTED
            # reboot: ACCEPTED, the gap, the banner after it.
            watch.wait("up 5 s", lambda: watch.last["ATTITUDE"].time_boot_ms > 5000, 15.0)
            k = len(watch.seen)
            proxy.send("reboot")
            watch.wait_msg("ATTITUDE", lambda m: m.time_boot_ms < 5000, 15.0, since=k)
            watch.wait_msg("STATUSTEXT", lambda m: m.text == "Frame: QUAD/X", 5.0, since=k)
            acks = [m for m in watch.seen[k:] if m.get_type() == "COMMAND_ACK"]
            assert acks and acks[0].command == mavlink2.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN
            assert acks[0].result == mavlink2.MAV_RESULT_ACCEPTED
        finally:
            watch.close()
