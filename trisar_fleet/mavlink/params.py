"""The parameter protocol's view of the vehicle: one ordered table, each personality's encoding.

PARAM_VALUE carries a float. ArduPilot casts integer parameters to float (C cast); PX4 copies the
int32's bytes into the float (bytewise); MAVSDK picks by HEARTBEAT.autopilot, so each personality
encodes consistently (docs/vehicle-mavlink.md#parameters). Sources are anything with `ParamSource`'s
four methods: the vehicle's own table (through an adapter) and the endpoint's own PX4 offboard
parameters. Aliases give a personality's wire name to a source parameter (PX4 MIS_TAKEOFF_ALT),
optionally in other units (`ScaledAlias`: ArduCopter's WPNAV_SPEED is in cm/s of WP_SPEED's m/s).
"""

from __future__ import annotations

import math
import struct
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol

from trisar_fleet.contract.personality import Personality
from trisar_fleet.vehicle.errors import ParamError

PARAM_ID_MAX_CHARS = 16
MAV_PARAM_TYPE_INT32 = 6
MAV_PARAM_TYPE_REAL32 = 9
_INT_TYPES = frozenset(range(1, 9))  # UINT8 .. INT64


class ParamSource(Protocol):
    """Named numeric parameters with range checks."""

    def names(self) -> Sequence[str]:
        """Return every parameter name, in a stable order."""
        ...

    def get(self, name: str) -> float:
        """Return a parameter's value; raise KeyError for an unknown name."""
        ...

    def set(self, name: str, value: float) -> float:
        """Store a value and return what is stored; raise ValueError if refused, KeyError."""
        ...

    def is_integer(self, name: str) -> bool:
        """Return whether the parameter holds an integer."""
        ...


@dataclass(frozen=True, slots=True)
class ParamEntry:
    """One parameter as PARAM_VALUE carries it."""

    name: str
    wire_value: float
    param_type: int
    index: int
    count: int


@dataclass(frozen=True, slots=True)
class ScaledAlias:
    """A wire name whose value is `scale` times the source parameter's (units differ)."""

    target: str
    scale: float


class ParamRefused(ValueError):
    """A PARAM_SET the vehicle will not apply; the message says why."""


def encode_value(value: float, is_integer: bool, personality: Personality) -> float:
    """Return PARAM_VALUE.param_value for a stored value under a personality's encoding."""
    if not is_integer:
        return float(value)
    if personality is Personality.PX4:
        return float(struct.unpack("<f", struct.pack("<i", int(value)))[0])
    return float(int(value))


def decode_value(wire_value: float, param_type: int, personality: Personality) -> float:
    """Return the number a PARAM_SET meant, from its float and declared type."""
    if personality is Personality.PX4 and param_type in _INT_TYPES:
        return float(struct.unpack("<i", struct.pack("<f", wire_value))[0])
    return float(wire_value)


class ParamBridge:
    """All parameters of one vehicle in one index space, as one personality shows them."""

    def __init__(
        self,
        sources: Sequence[ParamSource],
        personality: Personality,
        aliases: dict[str, str | ScaledAlias] | None = None,
    ) -> None:
        self._personality = personality
        self._where: dict[str, tuple[ParamSource, str]] = {}
        self._scale: dict[str, float] = {}
        for source in sources:
            for name in source.names():
                if len(name) <= PARAM_ID_MAX_CHARS:
                    self._where.setdefault(name, (source, name))
        for wire_name, alias in (aliases or {}).items():
            target = alias.target if isinstance(alias, ScaledAlias) else alias
            for source in sources:
                if target in source.names():
                    self._where.setdefault(wire_name, (source, target))
                    if isinstance(alias, ScaledAlias):
                        self._scale[wire_name] = alias.scale
                    break
        self._order = list(self._where)

    @property
    def count(self) -> int:
        """Return how many parameters PARAM_REQUEST_LIST streams."""
        return len(self._order)

    def names(self) -> list[str]:
        """Return the wire names in index order."""
        return list(self._order)

    def entry(self, name: str) -> ParamEntry:
        """Return a parameter by wire name; raise KeyError if there is none."""
        source, target = self._where[name]
        is_int = source.is_integer(target)
        return ParamEntry(
            name=name,
            wire_value=encode_value(
                source.get(target) * self._scale.get(name, 1.0), is_int, self._personality
            ),
            param_type=MAV_PARAM_TYPE_INT32 if is_int else MAV_PARAM_TYPE_REAL32,
            index=self._order.index(name),
            count=len(self._order),
        )

    def entry_at(self, index: int) -> ParamEntry:
        """Return a parameter by index; raise KeyError if out of range."""
        if not 0 <= index < len(self._order):
            raise KeyError(index)
        return self.entry(self._order[index])

    def set(self, name: str, wire_value: float, param_type: int) -> ParamEntry:
        """Apply a PARAM_SET; raise KeyError (unknown) or ParamRefused (bad value)."""
        source, target = self._where[name]
        value = decode_value(wire_value, param_type, self._personality)
        if not math.isfinite(value):
            raise ParamRefused(f"{name}: {value} is not a number")
        if source.is_integer(target) and value != int(value):
            raise ParamRefused(f"{name}: {value:g} is not an integer")
        try:
            source.set(target, value / self._scale.get(name, 1.0))
        except ValueError as exc:
            raise ParamRefused(f"{name}: {exc}") from exc
        return self.entry(name)

    def stored_values(self) -> dict[str, float]:
        """Return each parameter's value under its own name, aliases left out (for saving)."""
        return {
            name: source.get(target)
            for name, (source, target) in self._where.items()
            if name == target
        }

    def restore(self, name: str, value: float) -> None:
        """Set a saved value by its own name; raise KeyError (unknown) or ParamRefused."""
        source, target = self._where[name]
        if name != target:
            raise KeyError(name)
        try:
            source.set(target, value)
        except ValueError as exc:
            raise ParamRefused(f"{name}: {exc}") from exc


class LocalParams:
    """A small ParamSource of the endpoint's own settings: name -> (value, lo, hi, is_integer)."""

    def __init__(self, table: dict[str, tuple[float, float, float, bool]]) -> None:
        self._table = {k: list(v) for k, v in table.items()}

    def names(self) -> Sequence[str]:
        """Return every name in definition order."""
        return list(self._table)

    def get(self, name: str) -> float:
        """Return the stored value."""
        return float(self._table[name][0])

    def set(self, name: str, value: float) -> float:
        """Store a value inside its range."""
        row = self._table[name]
        lo, hi = row[1], row[2]
        if not lo <= value <= hi:
            raise ValueError(f"{value:g} is outside [{lo:g}, {hi:g}]")
        row[0] = value
        return value

    def is_integer(self, name: str) -> bool:
        """Return whether the parameter holds an integer."""
        return bool(self._table[name][3])


class ParamTableSource:
    """Adapts the vehicle's ParamTable (trisar_fleet.vehicle.params) to ParamSource."""

    def __init__(self, table: Any) -> None:
        self._table = table

    def names(self) -> Sequence[str]:
        """Return the table's names in its order."""
        return [spec.name for spec in self._table.list()]

    def get(self, name: str) -> float:
        """Return the value; KeyError for an unknown name."""
        if name not in self._table:
            raise KeyError(name)
        return float(self._table.get(name))

    def set(self, name: str, value: float) -> float:
        """Store a value; the table's ParamError becomes ValueError, as ParamSource says."""
        if name not in self._table:
            raise KeyError(name)
        try:
            return float(self._table.set(name, value))
        except ParamError as exc:
            raise ValueError(str(exc)) from exc

    def is_integer(self, name: str) -> bool:
        """Return whether the table declares the parameter an int."""
        return self._table.spec(name).kind is int
