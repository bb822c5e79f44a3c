"""A .tlog writer: each frame preceded by its 8-byte big-endian microsecond timestamp.

The format MAVProxy and QGC write and pymavlink's `mavlogdump.py` reads (mavutil.mavlogfile).
Timestamps are wall-clock epoch microseconds so the tools show real dates; the frames' own
time_boot_ms carries sim time.
"""

from __future__ import annotations

import struct
import time
from pathlib import Path
from typing import BinaryIO

from trisar_fleet.contract.closing import Closing

_STAMP = struct.Struct(">Q")


class TlogWriter(Closing):
    """Append frames to a .tlog file; a context manager, close() flushes."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file: BinaryIO = self.path.open("wb")

    def write(self, frame: bytes) -> None:
        """Record one MAVLink frame (sent or received) stamped now."""
        self._file.write(_STAMP.pack(time.time_ns() // 1000))
        self._file.write(frame)

    def close(self) -> None:
        """Flush and close the file; safe to call twice."""
        if not self._file.closed:
            self._file.close()
