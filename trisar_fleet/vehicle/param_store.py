"""A vehicle's parameters on disk: ArduPilot SITL's eeprom.bin role, as a readable .parm file.

One `NAME VALUE` line per parameter (ArduPilot's .parm format; `NAME,VALUE` and `#` comments
are read too), so a file saved by MAVProxy's `param save` loads as well. Every save writes a
temporary file beside the target and renames it over (os.replace), so a crash mid-write leaves
the old file whole. A line that is not NAME VALUE is an error naming its line; names the vehicle
does not have and values it refuses are the loader's to skip (docs/vehicle-mavlink.md#parameters).
Pure: the standard library only.
"""

from __future__ import annotations

import math
import os
import tempfile
from collections.abc import Mapping
from pathlib import Path

from trisar_fleet.contract.errors import TrisarError


class ParamFileError(TrisarError):
    """The parameter file cannot be read or written; the message names the file and line."""


class ParamStore:
    """The parameter file of one vehicle."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)

    def wipe(self) -> None:
        """Forget what was stored (`--wipe`: start from the defaults)."""
        self.path.unlink(missing_ok=True)

    def load(self) -> dict[str, float]:
        """Return the stored values by name (empty when there is no file yet)."""
        try:
            text = self.path.read_text(encoding="utf-8")
        except FileNotFoundError:
            return {}
        except (OSError, UnicodeDecodeError) as exc:
            raise ParamFileError(f"{self.path}: cannot read: {exc}") from exc
        values: dict[str, float] = {}
        for number, raw in enumerate(text.splitlines(), start=1):
            line = raw.split("#", 1)[0].strip()
            if not line:
                continue
            parts = line.replace(",", " ").split()
            value = _number(parts[1]) if len(parts) == 2 else None
            if value is None:
                raise ParamFileError(f"{self.path}:{number}: {raw.strip()!r} is not NAME VALUE")
            values[parts[0]] = value
        return values

    def save(self, values: Mapping[str, float], header: str = "") -> None:
        """Write every value, atomically (a temporary file renamed over the old one)."""
        lines = [f"# {header}"] if header else []
        lines += [f"{name} {_render(value)}" for name, value in values.items()]
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(prefix=f".{self.path.name}.", dir=self.path.parent)
        except OSError as exc:
            raise ParamFileError(f"{self.path}: cannot write: {exc}") from exc
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as out:
                out.write("\n".join(lines) + "\n")
                out.flush()
                os.fsync(out.fileno())
            os.replace(tmp, self.path)
        except OSError as exc:
            Path(tmp).unlink(missing_ok=True)
            raise ParamFileError(f"{self.path}: cannot write: {exc}") from exc


def _number(text: str) -> float | None:
    try:
        value = float(text)
    except ValueError:
        return None
    return value if math.isfinite(value) else None


def _render(value: float) -> str:
    return str(int(value)) if float(value).is_integer() else repr(float(value))
