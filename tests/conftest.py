"""Fixtures every test may use: free ports, unique fleet names, Zenoh endpoints, leak checks.

Nothing here sleeps for synchronisation and nothing uses a fixed port, so tests run in parallel
(pytest-xdist workers, docs/testing.md "Wall time"). A module whose tests share a module-scoped
fixture runs on one worker, so that fixture (a fleet's eight episodes, a Dask study) is built once;
tests marked `long` are handed out first.
"""

from __future__ import annotations

import os
import socket
import uuid
from collections.abc import Iterator

import pytest

from trisar_fleet.contract.free_ports import free_port, free_port_block


def find_free_port(kind: int = socket.SOCK_DGRAM) -> int:
    """Return a port the OS just handed out for this socket kind on 127.0.0.1."""
    return free_port(kind)


def find_free_port_block(count: int, stride: int, kind: int = socket.SOCK_DGRAM) -> int:
    """Return a base port such that base + stride * i is free for every i < count."""
    return free_port_block(count, stride, kind=kind)


@pytest.hookimpl(tryfirst=True)  # before xdist turns xdist_group marks into its scheduling groups
def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Start the `long` tests first, and keep the tests of a module that share a module-scoped
    fixture on one xdist worker.

    A test of a minute started last would end the run a minute after every other worker is idle.
    """
    items.sort(key=lambda item: item.get_closest_marker("long") is None)  # stable: order kept
    for item in items:
        info = getattr(item, "_fixtureinfo", None)
        if info is None:
            continue
        if item.get_closest_marker("xdist_group") is not None:
            continue  # grouped by its module already (the CPU-bound studies: one at a time)
        if any(d.scope == "module" for defs in info.name2fixturedefs.values() for d in defs):
            item.add_marker(pytest.mark.xdist_group(item.module.__name__))


@pytest.fixture
def free_udp_port() -> int:
    """A free UDP port on 127.0.0.1."""
    return find_free_port(socket.SOCK_DGRAM)


@pytest.fixture
def free_tcp_port() -> int:
    """A free TCP port on 127.0.0.1."""
    return find_free_port(socket.SOCK_STREAM)


@pytest.fixture
def fleet_name() -> str:
    """A fleet name no other test uses."""
    return f"t{uuid.uuid4().hex[:12]}"


@pytest.fixture
def zenoh_endpoint(free_tcp_port: int) -> str:
    """An explicit tcp Zenoh endpoint on a free port."""
    return f"tcp/127.0.0.1:{free_tcp_port}"


def _children_of(pid: int) -> list[int]:
    """Return the pids of every live descendant of pid, read from /proc."""
    parent_of: dict[int, int] = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if fields[0] != "Z":
            parent_of[int(entry)] = int(fields[1])
    found: list[int] = []
    frontier = [pid]
    while frontier:
        current = frontier.pop()
        kids = [p for p, pp in parent_of.items() if pp == current]
        found.extend(kids)
        frontier.extend(kids)
    return found


@pytest.fixture(scope="session", autouse=True)
def no_process_left_behind() -> Iterator[None]:
    """Fail the session if any child process of the test run is still alive at its end."""
    yield
    left = _children_of(os.getpid())
    if left:
        pytest.fail(f"processes left running after the tests: {left}")
