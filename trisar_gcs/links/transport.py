"""Byte transports of a MAVLink link, named by pymavlink's URL vocabulary.

`udpin:HOST:PORT` listens (SITL vehicles send to the ground station's port; replies go back to the
source of the last datagram), `udpout:HOST:PORT` sends to a vehicle that listens, `tcp:HOST:PORT`
connects to a vehicle's TCP server (ArduPilot SITL's 5760), `DEVICE,BAUD` opens a serial line
(`/dev/ttyUSB0,57600`, a telemetry radio or a flight controller's port). Non-blocking; waits go
through `wait_readable` with a bound. Imports no pymavlink.
"""

from __future__ import annotations

import logging
import re
import select
import socket
from dataclasses import dataclass

from trisar_fleet.contract.serial_port import SerialPort, parse_serial
from trisar_gcs.errors import LinkError

logger = logging.getLogger(__name__)

_URL = re.compile(r"^(udpin|udpout|udp|tcp):([^:\s]*):(\d{1,5})$")
_MAX_DATAGRAM = 65535
_RCVBUF_BYTES = 1 << 21


@dataclass(frozen=True, slots=True)
class MavlinkUrl:
    """A parsed link address; `udp:` is read as pymavlink reads it, `udpin:`."""

    scheme: str
    host: str
    port: int

    @classmethod
    def parse(cls, url: str) -> MavlinkUrl:
        """Parse `udpin:HOST:PORT`, `udpout:HOST:PORT`, `tcp:HOST:PORT` or `DEVICE,BAUD`.

        Raises:
            LinkError: for anything else.
        """
        if url.strip().startswith("/"):
            try:
                device, baud = parse_serial(url.strip())
            except ValueError as exc:
                raise LinkError(f"MAVLink URL {url!r}: {exc}") from None
            return cls("serial", device, baud)
        match = _URL.match(url.strip())
        if not match or not 0 < int(match.group(3)) <= 65535:
            raise LinkError(
                f"MAVLink URL {url!r} is not udpin:HOST:PORT, udpout:HOST:PORT, tcp:HOST:PORT "
                "or DEVICE,BAUD"
            )
        scheme = "udpin" if match.group(1) == "udp" else match.group(1)
        return cls(scheme, match.group(2) or "127.0.0.1", int(match.group(3)))

    def __str__(self) -> str:
        if self.scheme == "serial":
            return f"{self.host},{self.port}"
        return f"{self.scheme}:{self.host}:{self.port}"


class Transport:
    """One socket to one vehicle; `stream` says whether frames may straddle reads (tcp)."""

    def __init__(self, url: MavlinkUrl, connect_timeout_s: float = 5.0) -> None:
        self.url = url
        self.stream = url.scheme in ("tcp", "serial")
        self._peer: tuple[str, int] | None = None
        self.unsent = 0
        self._serial: SerialPort | None = None
        try:
            if url.scheme == "serial":
                self._serial = SerialPort(url.host, url.port)
                return
            if self.stream:
                self._sock = socket.create_connection((url.host, url.port), connect_timeout_s)
            else:
                self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
                self._sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, _RCVBUF_BYTES)
                if url.scheme == "udpin":
                    self._sock.bind((url.host, url.port))
                else:
                    self._peer = (url.host, url.port)
        except OSError as exc:
            raise LinkError(f"cannot open MAVLink link {url}: {exc}") from exc
        self._sock.setblocking(False)

    def fileno(self) -> int:
        """Return the socket's (or serial device's) descriptor, for select."""
        return (self._serial or self._sock).fileno()

    def wait_readable(self, timeout_s: float) -> bool:
        """Block up to timeout_s until bytes are waiting; True if they are."""
        readable, _, _ = select.select([self.fileno()], [], [], max(0.0, timeout_s))
        return bool(readable)

    def receive(self) -> bytes | None:
        """Return one datagram (or stream chunk) if one is waiting, else None (non-blocking)."""
        if self._serial is not None:
            return self._serial.read()
        try:
            data, addr = self._sock.recvfrom(_MAX_DATAGRAM)
        except (BlockingIOError, InterruptedError):
            return None
        except OSError as exc:  # e.g. ECONNREFUSED from a vanished udpout peer
            logger.debug("MAVLink %s: receive failed: %s", self.url, exc)
            return None
        if self.stream and not data:
            raise LinkError(f"MAVLink link {self.url}: vehicle closed the connection")
        if self.url.scheme == "udpin":
            self._peer = addr
        return data

    def send(self, data: bytes) -> None:
        """Send bytes to the vehicle; before a udpin link has heard it, count them as unsent."""
        if self._serial is not None:
            self._serial.write(data)
            return
        try:
            if self.stream:
                self._sock.sendall(data)
            elif self._peer is not None:
                self._sock.sendto(data, self._peer)
            else:
                self.unsent += 1
        except OSError as exc:
            self.unsent += 1
            logger.debug("MAVLink %s: send failed: %s", self.url, exc)

    def close(self) -> None:
        """Close the socket (or serial device)."""
        (self._serial or self._sock).close()
