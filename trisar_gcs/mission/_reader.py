"""Typed, strict reading of a parsed TOML document, with errors that name file, field and line.

tomllib gives lines only for syntax errors; for semantic ones (unknown key, wrong type, out of
range, missing) the line is found by scanning the text for the table header and the key. Pure: no
I/O beyond the text it is handed.
"""

from __future__ import annotations

import dataclasses
import math
import re
from enum import Enum
from typing import Any, TypeVar

from trisar_gcs.errors import ScenarioError

E = TypeVar("E", bound=Enum)
D = TypeVar("D")

_HEADER = re.compile(r"^\s*(\[\[?)\s*([A-Za-z0-9_.\-]+)\s*\]\]?")
_SEGMENT = re.compile(r"^([A-Za-z0-9_\-]+)(?:\[(\d+)\])?$")


class Source:
    """The mission file's path and text; locates a dotted field path's line in the text."""

    def __init__(self, path: str, text: str) -> None:
        self.path = path
        self.lines = text.splitlines()

    def error(self, field: str, message: str) -> ScenarioError:
        """Return a ScenarioError for this field with the line where it (or its table) stands."""
        return ScenarioError(self.path, field, message, self.locate(field))

    def locate(self, field: str) -> int | None:
        """Return the 1-based line of a field like ``targets[3].urgency``, or its table's line.

        Handles top-level keys, ``[table]`` and ``[[array]]`` headers one level deep; anything else
        falls back to the nearest enclosing header found.
        """
        segments = [_SEGMENT.match(s) for s in field.split(".")] if field else []
        if not segments or any(m is None for m in segments):
            return None
        first = segments[0]
        assert first is not None
        name, index = first.group(1), first.group(2)
        if len(segments) == 1 and index is None:
            top = self._key_line(0, name)
            if top is not None:
                return top
        header = self._header_line(name, int(index) if index is not None else None)
        if header is None or len(segments) == 1:
            return header
        key = segments[1]
        assert key is not None
        return self._key_line(header, key.group(1)) or header

    def _header_line(self, name: str, index: int | None) -> int | None:
        seen = 0
        for number, line in enumerate(self.lines, start=1):
            m = _HEADER.match(line)
            if m is None or m.group(2) != name:
                continue
            if index is None or seen == index:
                return number
            seen += 1
        return None

    def _key_line(self, after: int, key: str) -> int | None:
        """Return the line of ``key = ...`` in the table starting after line ``after`` (0: root)."""
        pattern = re.compile(rf"^\s*{re.escape(key)}\s*=")
        for number in range(after + 1, len(self.lines) + 1):
            line = self.lines[number - 1]
            if _HEADER.match(line):
                return None
            if pattern.match(line):
                return number
        return None


class Table:
    """One TOML table being read; every key must be taken once, leftovers are unknown keys."""

    def __init__(self, source: Source, data: dict[str, Any], path: str = "") -> None:
        self.source = source
        self.data = data
        self.path = path
        self._taken: set[str] = set()

    def field(self, key: str) -> str:
        """Return the dotted path of a key of this table."""
        return f"{self.path}.{key}" if self.path else key

    def error(self, key: str, message: str) -> ScenarioError:
        """Return an error about one key (or the table itself when key is empty)."""
        return self.source.error(self.field(key) if key else self.path, message)

    def has(self, key: str) -> bool:
        """Return whether the key is present."""
        return key in self.data

    def take(self, key: str) -> Any:
        """Return a required key's raw value."""
        if key not in self.data:
            raise self.error(key, "is missing")
        self._taken.add(key)
        return self.data[key]

    def number(self, key: str, low: float | None = None, high: float | None = None) -> float:
        """Return a finite float (TOML integers accepted) in [low, high] where given."""
        value = self.take(key)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.error(key, f"{value!r} is not a number")
        value = float(value)
        if not math.isfinite(value):
            raise self.error(key, f"{value} is not finite")
        _check_range(self, key, value, low, high)
        return value

    def integer(self, key: str, low: int | None = None, high: int | None = None) -> int:
        """Return an integer in [low, high] where given."""
        value = self.take(key)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(key, f"{value!r} is not an integer")
        _check_range(self, key, value, low, high)
        return value

    def boolean(self, key: str) -> bool:
        """Return a boolean."""
        value = self.take(key)
        if not isinstance(value, bool):
            raise self.error(key, f"{value!r} is not true or false")
        return value

    def string(self, key: str) -> str:
        """Return a non-empty string."""
        value = self.take(key)
        if not isinstance(value, str) or not value:
            raise self.error(key, f"{value!r} is not a non-empty string")
        return value

    def vector(self, key: str, size: int = 3) -> tuple[float, ...]:
        """Return a list of ``size`` finite numbers as a tuple of floats."""
        value = self.take(key)
        if (
            not isinstance(value, list)
            or len(value) != size
            or any(isinstance(v, bool) or not isinstance(v, int | float) for v in value)
        ):
            raise self.error(key, f"{value!r} is not a list of {size} numbers")
        if not all(math.isfinite(v) for v in value):
            raise self.error(key, f"{value!r} is not finite")
        return tuple(float(v) for v in value)

    def choice(self, key: str, enum_type: type[E]) -> E:
        """Return the enum member whose value is the key's string."""
        value = self.take(key)
        try:
            return enum_type(value)
        except ValueError:
            allowed = ", ".join(repr(m.value) for m in enum_type)
            raise self.error(key, f"{value!r} is not one of {allowed}") from None

    def table(self, key: str) -> Table:
        """Return a required sub-table."""
        value = self.take(key)
        if not isinstance(value, dict):
            raise self.error(key, "is not a table")
        return Table(self.source, value, self.field(key))

    def tables(self, key: str) -> list[Table]:
        """Return a required, non-empty array of tables."""
        value = self.take(key)
        if not isinstance(value, list) or not value or not all(isinstance(v, dict) for v in value):
            raise self.error(key, "is not a non-empty array of tables ([[...]])")
        return [Table(self.source, v, f"{self.field(key)}[{i}]") for i, v in enumerate(value)]

    def finish(self) -> None:
        """Raise for the first key that nobody took."""
        for key in self.data:
            if key not in self._taken:
                raise self.error(key, "is an unknown key")

    def dataclass(self, cls: type[D], **given: Any) -> D:
        """Read every other field of a frozen dataclass by its annotation, then build it.

        Annotations understood: float, int, bool, str, Vec3. A ValueError from the dataclass's own
        validation becomes a ScenarioError on the field its message names (or on the table).
        """
        values: dict[str, Any] = dict(given)
        readers = {
            "float": self.number,
            "int": self.integer,
            "bool": self.boolean,
            "str": self.string,
            "Vec3": self.vector,
        }
        names = [f.name for f in dataclasses.fields(cls)]  # type: ignore[arg-type]
        for f in dataclasses.fields(cls):  # type: ignore[arg-type]
            if f.name not in values:
                kind = f.type if isinstance(f.type, str) else getattr(f.type, "__name__", "")
                if kind not in readers:
                    raise TypeError(f"{cls.__name__}.{f.name}: cannot read a {f.type!r} field")
                values[f.name] = readers[kind](f.name)
        self.finish()
        try:
            return cls(**values)
        except ValueError as exc:
            text = str(exc)
            named = [n for n in names if re.search(rf"\b{re.escape(n)}\b", text)]
            raise self.error(named[0] if named else "", text) from None


def _check_range(
    table: Table, key: str, value: float, low: float | None, high: float | None
) -> None:
    if low is not None and high is not None and not low <= value <= high:
        raise table.error(key, f"{value:g} is outside [{low:g}, {high:g}]")
    if low is not None and value < low:
        raise table.error(key, f"{value:g} is below {low:g}")
    if high is not None and value > high:
        raise table.error(key, f"{value:g} is above {high:g}")
