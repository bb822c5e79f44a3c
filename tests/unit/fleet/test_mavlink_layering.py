"""Layering of the drone side: pure cores import no adapter library; one importer per library."""

from __future__ import annotations

import subprocess
import sys

import pytest

ADAPTERS = ("pymavlink", "zenoh", "jsbsim", "trisar_gcs")


def _loaded(module: str) -> set[str]:
    code = f"import sys, {module}; print(' '.join(m for m in {ADAPTERS!r} if m in sys.modules))"
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True
    ).stdout
    return set(out.split())


@pytest.mark.parametrize(
    "module",
    [
        "trisar_fleet.mavlink.schedule",
        "trisar_fleet.mavlink.offboard",
        "trisar_fleet.mavlink.setpoints",
        "trisar_fleet.mavlink.params",
        "trisar_fleet.contract.launcher",
        "trisar_fleet.contract.linkstats",
    ],
)
def test_pure_modules_import_no_adapter(module: str) -> None:
    assert _loaded(module) == set()


def test_endpoint_has_pymavlink_but_not_zenoh_and_bus_the_reverse() -> None:
    assert _loaded("trisar_fleet.mavlink.endpoint") == {"pymavlink"}
    assert "pymavlink" not in _loaded("trisar_fleet.bus")
    assert "trisar_gcs" not in _loaded("trisar_fleet.drone")
