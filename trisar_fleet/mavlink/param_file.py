"""Ties a vehicle's parameter file (vehicle/param_store.py) to its MAVLink parameter table.

At start the file's values are applied over the defaults (a name the vehicle does not have, or a
value it refuses, is skipped with a warning, as ArduPilot skips what its table lacks), then the
whole table is written back, so the file exists from the first run; every accepted PARAM_SET
rewrites it atomically (docs/vehicle-mavlink.md#reboot).
"""

from __future__ import annotations

import logging
from pathlib import Path

from trisar_fleet.mavlink.params import ParamBridge, ParamRefused
from trisar_fleet.vehicle.param_store import ParamFileError, ParamStore

logger = logging.getLogger(__name__)


class ParamFile:
    """One vehicle's parameters kept in `path`; `save()` is the endpoint's on_param_set."""

    def __init__(self, path: Path, params: ParamBridge, system_id: int, wipe: bool = False) -> None:
        """Load the file into params (after wiping it if asked); raise ParamFileError if broken."""
        self.store = ParamStore(path)
        self._params = params
        self._header = f"TriSAR SITL parameters of vehicle {system_id} (NAME VALUE)"
        if wipe:
            self.store.wipe()
        self.skipped: list[str] = []
        for name, value in self.store.load().items():
            try:
                params.restore(name, value)
            except KeyError:
                self.skipped.append(f"{name}: no such parameter")
            except ParamRefused as exc:
                self.skipped.append(str(exc))
        for reason in self.skipped:
            logger.warning("%s: skipped %s", path, reason)
        self.store.save(params.stored_values(), self._header)

    def save(self) -> None:
        """Write the table as it is now; a failed write is logged, the vehicle flies on."""
        try:
            self.store.save(self._params.stored_values(), self._header)
        except ParamFileError as exc:
            logger.error("%s", exc)
