"""A drone's MAVLink link counters as published on trisar/<fleet>/vehicle/<id>/stats.

How many datagrams arrived and how many were dropped, by reason (bad CRC or length, bad prefix,
truncated, unknown id, addressed elsewhere, invalid values, unsupported, and on a signed link
unsigned, bad signature, replayed), plus messages sent and, with an impaired radio, what it lost.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from trisar_fleet.contract import _json_wire as wire
from trisar_fleet.contract.errors import ContractError

LINKSTATS_SCHEMA_VERSION = 1
_KIND = "link_stats"


@dataclass(frozen=True, slots=True)
class LinkStats:
    """Counters of one vehicle's link at one sim time; `counters` maps name -> count."""

    vehicle_id: int
    sim_time_s: float
    counters: dict[str, int] = field(default_factory=dict)

    def encode(self) -> bytes:
        """Return the wire payload."""
        return wire.dump(
            _KIND,
            LINKSTATS_SCHEMA_VERSION,
            {"id": self.vehicle_id, "t": self.sim_time_s, "counters": self.counters},
        )

    @classmethod
    def decode(cls, payload: bytes) -> LinkStats:
        """Parse a wire payload; raise ContractError if malformed."""
        obj = wire.load(payload, _KIND, LINKSTATS_SCHEMA_VERSION)
        raw = obj.get("counters")
        if not isinstance(raw, dict) or not all(
            isinstance(v, int) and not isinstance(v, bool) for v in raw.values()
        ):
            raise ContractError(f"{_KIND}.counters = {raw!r} is not name -> int")
        return cls(
            vehicle_id=wire.field(obj, "id", _KIND, int),
            sim_time_s=wire.field(obj, "t", _KIND, float),
            counters={str(k): int(v) for k, v in raw.items()},
        )
