"""Zenoh session settings as plain data: explicit tcp endpoints, multicast scouting off.

Pure: it builds the JSON5 key/value pairs; the one module per side that imports `zenoh` turns them
into a `zenoh.Config`. Topology on one machine: one process opens a router-mode session listening
on tcp/127.0.0.1:PORT (the ground station, the fleet launcher or `trisar zenoh-router`), every
other process is a client that connects to it. Across hosts the same, with the router's address.
"""

from __future__ import annotations

import enum
import json
import re
from dataclasses import dataclass

from trisar_fleet.contract.errors import ContractError

DEFAULT_ZENOH_ENDPOINT = "tcp/127.0.0.1:7447"
_ENDPOINT = re.compile(r"^tcp/[^\s:]+:\d{1,5}$|^tcp/\[[0-9a-fA-F:]+\]:\d{1,5}$")


class ZenohMode(enum.Enum):
    """The session role."""

    ROUTER = "router"
    PEER = "peer"
    CLIENT = "client"


def check_endpoint(endpoint: str) -> str:
    """Return a tcp endpoint if well formed ('tcp/HOST:PORT'), else raise ContractError."""
    if not _ENDPOINT.match(endpoint):
        raise ContractError(f"zenoh endpoint {endpoint!r} is not of the form tcp/HOST:PORT")
    return endpoint


@dataclass(frozen=True, slots=True)
class ZenohSettings:
    """Everything a session needs; `json5_items` feeds `zenoh.Config.insert_json5`."""

    mode: ZenohMode = ZenohMode.CLIENT
    connect: tuple[str, ...] = ()
    listen: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        for endpoint in (*self.connect, *self.listen):
            check_endpoint(endpoint)
        if self.mode is ZenohMode.CLIENT and not self.connect:
            raise ContractError("a zenoh client needs at least one connect endpoint")

    def json5_items(self) -> list[tuple[str, str]]:
        """Return (key, JSON5 value) pairs for zenoh.Config.insert_json5."""
        return [
            ("mode", json.dumps(self.mode.value)),
            ("connect/endpoints", json.dumps(list(self.connect))),
            ("listen/endpoints", json.dumps(list(self.listen))),
            ("scouting/multicast/enabled", "false"),
        ]
