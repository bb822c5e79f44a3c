"""Shared JSON framing of contract payloads: versioned, strict, with one error type."""

from __future__ import annotations

import json
import math
from typing import Any

from trisar_fleet.contract.errors import ContractError, SchemaVersionError


def dump(kind: str, version: int, body: dict[str, Any]) -> bytes:
    """Encode a payload as compact UTF-8 JSON tagged with its kind and schema version."""
    return json.dumps({"kind": kind, "v": version, **body}, separators=(",", ":")).encode()


def load(payload: bytes, kind: str, version: int) -> dict[str, Any]:
    """Decode and check a payload's kind and version; raise ContractError if it is not one."""
    try:
        obj = json.loads(payload)
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ContractError(f"{kind} payload is not JSON: {exc}") from exc
    if not isinstance(obj, dict) or obj.get("kind") != kind:
        raise ContractError(f"payload is not a {kind}")
    if obj.get("v") != version:
        raise SchemaVersionError(obj.get("v", -1), version)
    return obj


def vec3(obj: dict[str, Any], field: str, kind: str) -> tuple[float, float, float]:
    """Read a finite 3-vector field."""
    value = obj.get(field)
    if not (isinstance(value, list) and len(value) == 3):
        raise ContractError(f"{kind}.{field} = {value!r} is not a 3-vector")
    out = tuple(float(x) for x in value)
    if not all(math.isfinite(x) for x in out):
        raise ContractError(f"{kind}.{field} = {value!r} is not finite")
    return out  # type: ignore[return-value]


def field(obj: dict[str, Any], name: str, kind: str, type_: type) -> Any:
    """Read a required scalar field of the given type (int accepted for float)."""
    if name not in obj:
        raise ContractError(f"{kind}.{name} is missing")
    value = obj[name]
    if type_ is float and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if not isinstance(value, type_) or (type_ is int and isinstance(value, bool)):
        raise ContractError(f"{kind}.{name} = {value!r} is not {type_.__name__}")
    return value
