"""Free ports on 127.0.0.1 for fleets, routers and tests: the one finder, on the port convention.

A fleet of N drones needs N ground-station ports base + stride * i (ports.py: ArduCopter's
stride 10, PX4's 1); `free_port_block` asks the OS for a free port, then probes every port of
the block, and can keep clear of ports already handed out (parallel fleets of one study). The
OS may still give a probed port to someone else before it is bound: callers bind promptly.
Imports `socket` (an adapter), so no pure core may import it.
"""

from __future__ import annotations

import socket

from trisar_fleet.contract.errors import TrisarError
from trisar_fleet.contract.personality import Personality
from trisar_fleet.contract.ports import port_stride

LOOPBACK = "127.0.0.1"
MAX_PORT = 65535
ATTEMPTS = 500


class NoFreePorts(TrisarError):
    """No block of free ports was found on 127.0.0.1."""


def free_port(kind: int = socket.SOCK_DGRAM) -> int:
    """Return a port the OS just handed out on 127.0.0.1 for this socket kind."""
    with socket.socket(socket.AF_INET, kind) as s:
        s.bind((LOOPBACK, 0))
        return int(s.getsockname()[1])


def port_is_free(port: int, kind: int = socket.SOCK_DGRAM) -> bool:
    """Return True if a socket of this kind can bind 127.0.0.1:port now."""
    with socket.socket(socket.AF_INET, kind) as s:
        try:
            s.bind((LOOPBACK, port))
        except OSError:
            return False
    return True


def free_port_block(
    count: int,
    stride: int,
    *,
    taken: set[int] | None = None,
    kind: int = socket.SOCK_DGRAM,
) -> int:
    """Return a base port with base + stride * i free for every i < count.

    Ports in `taken` are avoided, and the block's ports are added to it, so successive calls
    hand out disjoint blocks.

    Raises:
        NoFreePorts: when no such block turned up.
    """
    for _ in range(ATTEMPTS):
        base = free_port(kind)
        ports = {base + stride * i for i in range(count)}
        if max(ports) > MAX_PORT or (taken is not None and ports & taken):
            continue
        if all(port_is_free(p, kind) for p in ports):
            if taken is not None:
                taken |= ports
            return base
    raise NoFreePorts(f"no free block of {count} ports with stride {stride} on {LOOPBACK}")


def free_mavlink_block(
    count: int, personality: Personality, *, taken: set[int] | None = None
) -> int:
    """Return a free MAVLink UDP base port for `count` drones of this personality."""
    return free_port_block(count, port_stride(personality), taken=taken)


def free_tcp_endpoint() -> str:
    """Return a Zenoh tcp endpoint on a free 127.0.0.1 port."""
    return f"tcp/{LOOPBACK}:{free_port(socket.SOCK_STREAM)}"
