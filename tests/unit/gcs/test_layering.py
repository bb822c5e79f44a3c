"""Layering: each pure core imports, in a fresh module table, no adapter library, and no fleet
module pulls in the ground station.

To cover a new core module, add its dotted name to GCS_CORES or FLEET_CORES.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

ADAPTER_LIBRARIES = ("socket", "zenoh", "jsbsim", "pymavlink")

GCS_CORES = (
    "trisar_gcs.errors",
    "trisar_gcs.backends",
    "trisar_gcs.mission.scenario",
    "trisar_gcs.mission.problem",
    "trisar_gcs.allocation",
    "trisar_gcs.allocation.params",
    "trisar_gcs.allocation.problem",
    "trisar_gcs.allocation.decode",
    "trisar_gcs.allocation.base",
    "trisar_gcs.allocation.ga",
    "trisar_gcs.allocation.greedy",
    "trisar_gcs.allocation.exhaustive",
    "trisar_gcs.allocation.registry",
    "trisar_gcs.allocation.tour",
    "trisar_gcs.allocation.auction",
    "trisar_gcs.allocation.cbba",
    "trisar_gcs.allocation.ga_tour",
    "trisar_gcs.control.params",
    "trisar_gcs.control.config",
    "trisar_gcs.control.geometry",
    "trisar_gcs.control.pso",
    "trisar_gcs.control.repulsion",
    "trisar_gcs.control.step",
    "trisar_gcs.control.registry",
    "trisar_gcs.control.orca",
    "trisar_gcs.control.repulsion_code",
    "trisar_gcs.experiments.diagnose",
    "trisar_gcs.episode.fleet",
    "trisar_gcs.episode.kinematic",
    "trisar_gcs.episode.blackboard",
    "trisar_gcs.episode.metrics",
    "trisar_gcs.episode.variants",
    "trisar_gcs.episode.record",
    "trisar_gcs.episode.loop",
    "trisar_gcs.episode.result",
    "trisar_gcs.episode.outputs",
    "trisar_gcs.experiments.errors",
    "trisar_gcs.experiments.design",
    "trisar_gcs.experiments.seeds",
    "trisar_gcs.experiments.paper_reference",
    "trisar_gcs.experiments.fmt",
    "trisar_gcs.experiments.summary",
    "trisar_gcs.experiments.scenario_gen",
    "trisar_gcs.plans",
    "trisar_gcs.plans.items",
    "trisar_gcs.plans.wpl",
    "trisar_gcs.plans.qgc_plan",
    "trisar_gcs.plans.files",
    "trisar_gcs.plans.wire",
    "trisar_gcs.links.mavframe",
    "trisar_gcs.links.bridge",
    # Not listed: experiments.stats (and analysis, reading through it) import scipy.stats, which
    # pulls in the standard library's socket via email.utils; control.kernels imports numba,
    # which pulls it in too (the control modules import kernels inside their functions).
)

FLEET_CORES = (
    "trisar_fleet.contract.errors",
    "trisar_fleet.contract.frames",
    "trisar_fleet.contract.energy",
    "trisar_fleet.contract.keys",
    "trisar_fleet.contract.ports",
    "trisar_fleet.contract.rates",
    "trisar_fleet.contract.clock",
    "trisar_fleet.contract.drone_options",
    "trisar_fleet.contract.personality",
    "trisar_fleet.contract.telemetry",
    "trisar_fleet.contract.simcontrol",
    "trisar_fleet.contract.zenoh_config",
    "trisar_fleet.vehicle.types",
    "trisar_fleet.vehicle.errors",
    "trisar_fleet.vehicle.params",
    "trisar_fleet.vehicle.battery",
    "trisar_fleet.vehicle.control",
    "trisar_fleet.vehicle.commands",
    "trisar_fleet.vehicle.failsafe",
    "trisar_fleet.vehicle.autopilot",
)

# One interpreter that imports nothing of the project; each module is imported in a child forked
# from it (a fresh module table but for the standard library and numpy, which the parent checks
# carry no adapter library), so all modules cost one interpreter start.
_PROBE = """
import importlib, json, os, sys
import numpy
forbidden = set(sys.argv[1].split(","))
assert not forbidden & {m.split(".")[0] for m in sys.modules}, "the probe itself is tainted"
assert not any(m.startswith("trisar") for m in sys.modules)
found = {}
for module in sys.argv[2:]:
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:
        os.close(read)
        try:
            importlib.import_module(module)
            payload = json.dumps(sorted(sys.modules)).encode()
        except BaseException as exc:
            payload = json.dumps({"error": repr(exc)}).encode()
        with os.fdopen(write, "wb") as f:
            f.write(payload)
        os._exit(0)
    os.close(write)
    with os.fdopen(read, "rb") as f:
        found[module] = json.loads(f.read())
    os.waitpid(pid, 0)
print(json.dumps(found))
"""


@pytest.fixture(scope="module")
def imported() -> dict[str, set[str]]:
    """Module -> every module loaded after importing it (see _PROBE)."""
    forbidden = ",".join((*ADAPTER_LIBRARIES, "trisar_gcs"))
    done = subprocess.run(
        [sys.executable, "-c", _PROBE, forbidden, *GCS_CORES, *FLEET_CORES],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    found = json.loads(done.stdout)
    errors = {m: v["error"] for m, v in found.items() if isinstance(v, dict)}
    assert not errors, errors
    return {m: set(v) for m, v in found.items()}


def _roots(modules: set[str]) -> set[str]:
    return {m.split(".")[0] for m in modules}


@pytest.mark.parametrize("module", GCS_CORES)
def test_gcs_core_pulls_in_no_adapter_library(module: str, imported: dict[str, set[str]]) -> None:
    modules = imported[module]
    roots = _roots(modules)
    assert module in modules
    assert not roots & set(ADAPTER_LIBRARIES), sorted(roots & set(ADAPTER_LIBRARIES))


@pytest.mark.parametrize("module", FLEET_CORES)
def test_fleet_core_pulls_in_no_adapter_library_and_no_ground_station(
    module: str, imported: dict[str, set[str]]
) -> None:
    modules = imported[module]
    roots = _roots(modules)
    assert module in modules
    forbidden = {*ADAPTER_LIBRARIES, "trisar_gcs"}
    assert not roots & forbidden, sorted(roots & forbidden)
