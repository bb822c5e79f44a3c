"""A serial MAVLink device, as autopilots and telemetry radios are wired: raw bytes at a baud.

Named as pymavlink names serial links, `DEVICE,BAUD` (e.g. `/dev/ttyUSB0,57600`); opened raw
(no echo, no line discipline), non-blocking, at that baud. Reads return what is waiting; a
write the driver cannot take now is dropped rather than blocking the loop, as ArduPilot skips
a message when the UART has no room. Shared by the vehicle's endpoint and the ground's
transport. Pure: os, termios and tty only.
"""

from __future__ import annotations

import os
import termios
import tty

from trisar_fleet.contract.closing import Closing

BAUDS = {
    9600: termios.B9600,
    19200: termios.B19200,
    38400: termios.B38400,
    57600: termios.B57600,
    115200: termios.B115200,
    230400: termios.B230400,
    460800: termios.B460800,
    921600: termios.B921600,
}
READ_BYTES = 4096


def parse_serial(text: str) -> tuple[str, int]:
    """Parse 'DEVICE,BAUD'; raise ValueError naming what is wrong."""
    device, sep, baud = text.rpartition(",")
    if not sep or not device.startswith("/") or not baud.isdigit():
        raise ValueError(f"serial link {text!r} is not DEVICE,BAUD (e.g. /dev/ttyUSB0,57600)")
    if int(baud) not in BAUDS:
        raise ValueError(f"baud {baud} is not one of {', '.join(map(str, BAUDS))}")
    return device, int(baud)


class SerialPort(Closing):
    """One open serial device; a context manager."""

    def __init__(self, device: str, baud: int) -> None:
        self.device = device
        self.baud = baud
        self.dropped_bytes = 0
        self._fd = os.open(device, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
        try:
            tty.setraw(self._fd)
            attrs = termios.tcgetattr(self._fd)
            attrs[4] = attrs[5] = BAUDS[baud]
            termios.tcsetattr(self._fd, termios.TCSANOW, attrs)
        except (OSError, termios.error):
            os.close(self._fd)
            raise

    def fileno(self) -> int:
        """Return the descriptor, for select()."""
        return self._fd

    def read(self) -> bytes | None:
        """Return the bytes waiting, or None when there are none."""
        try:
            return os.read(self._fd, READ_BYTES) or None
        except (BlockingIOError, InterruptedError):
            return None

    def write(self, data: bytes) -> None:
        """Write what the driver takes now; count and drop the rest."""
        view = memoryview(data)
        while view:
            try:
                view = view[os.write(self._fd, view) :]
            except (BlockingIOError, InterruptedError):
                self.dropped_bytes += len(view)
                return

    def close(self) -> None:
        """Close the device; safe to call twice."""
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1
