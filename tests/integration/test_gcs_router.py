"""Zenoh across processes: drones and the ground station as clients of one `trisar zenoh-router`,
and `trisar gcs` flying a lockstep fleet that was already running."""

from __future__ import annotations

import os
import signal
import subprocess
from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.conftest import find_free_port_block
from tests.integration.mission_helpers import TRISAR, run_trisar
from trisar_fleet.contract.clock import ClockMode
from trisar_fleet.contract.launcher import FleetLauncher, FleetSpec
from trisar_gcs.episode.record import read_record
from trisar_gcs.mission.scenario import default_scenario_path, load_scenario

pytestmark = [pytest.mark.integration, pytest.mark.timeout(180)]


@pytest.fixture
def router(zenoh_endpoint: str) -> Iterator[str]:
    """A `trisar zenoh-router` process; yields its endpoint once it says it listens."""
    proc = subprocess.Popen(
        [*TRISAR, "zenoh-router", "--listen", zenoh_endpoint],
        stdout=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        assert proc.stdout is not None
        assert proc.stdout.readline().strip() == f"listening on {zenoh_endpoint}"
        yield zenoh_endpoint
    finally:
        os.killpg(proc.pid, signal.SIGTERM)
        assert proc.wait(timeout=10) == 0
        proc.stdout.close()  # type: ignore[union-attr]


def test_run_with_drones_and_gcs_as_clients_of_one_router(router: str, tmp_path: Path) -> None:
    out = tmp_path / "r"
    done = run_trisar(
        [
            "run",
            "--backend",
            "jsbsim",
            "--zenoh-connect",
            router,
            "--seed",
            "4",
            "--out",
            str(out),
            "--no-plot",
            "--no-tlogs",
        ]
    )
    assert done.returncode == 0, done.stderr[-2000:]
    assert f"zenoh {router}" in done.stderr
    assert read_record(out)["completed"] is True


def test_gcs_flies_an_already_running_lockstep_fleet(
    router: str, fleet_name: str, tmp_path: Path
) -> None:
    scenario = load_scenario(default_scenario_path())
    base = find_free_port_block(5, 10)
    spec = FleetSpec(
        count=5,
        fleet=fleet_name,
        clock=ClockMode.LOCKSTEP,
        mavlink_port_base=base,
        zenoh_connect=(router,),
        spawns=scenario.ground_spawns_enu_m(),
    )
    out = tmp_path / "g"
    with FleetLauncher(spec):
        urls = [f"--mavlink=udpin:127.0.0.1:{base + 10 * i}" for i in range(5)]
        done = run_trisar(
            [
                "gcs",
                *urls,
                "--fleet",
                fleet_name,
                "--zenoh-connect",
                router,
                "--clock",
                "lockstep",
                "--seed",
                "4",
                "--out",
                str(out),
            ]
        )
    assert done.returncode == 0, done.stderr[-2000:]
    rec = read_record(out)
    assert rec["completed"] is True and rec["backend"] == "mavlink-lockstep"
    assert rec["backend_info"]["clock"] == "lockstep"
    assert sorted(p.name for p in (out / "tlogs").iterdir()) == [
        f"vehicle{i}.tlog" for i in range(1, 6)
    ]
