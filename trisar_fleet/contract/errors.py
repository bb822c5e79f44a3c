"""The root of every TriSAR error, shared by the fleet and the ground station.

Tree (each package's ``errors.py`` adds its own branch under the root)::

    TrisarError
    ├── ContractError            a wire message or a contract value is malformed
    │   └── SchemaVersionError   a telemetry sample of a schema version we do not speak
    ├── trisar_fleet ...         (vehicle-side errors, see trisar_fleet.vehicle.errors)
    └── trisar_gcs ...           (ground-side errors, see trisar_gcs.errors)
"""

from __future__ import annotations


class TrisarError(Exception):
    """Anything TriSAR raises on purpose; the CLI prints it as one line."""


class ContractError(TrisarError):
    """A message on a TriSAR wire (Zenoh payload, port, key) does not follow the contract."""


class SchemaVersionError(ContractError):
    """A payload carries a schema version this build cannot read."""

    def __init__(self, got: int, expected: int) -> None:
        super().__init__(f"telemetry schema version {got} is not {expected}; upgrade both sides")
        self.got = got
        self.expected = expected
