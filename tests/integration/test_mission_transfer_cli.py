"""`trisar mission` against real drones of both personalities: upload a .plan, read it back as
.plan and as QGC WPL 110, a refused upload (exit 1, the stored mission unchanged), clear.

The command runs in this process (`main(argv)`, what the console script calls) so the test pays
no interpreter start per call; the drone, its UDP socket and the protocol are real.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.integration.plan_helpers import METROPOLIS_ORIGIN, MISSION_FILES
from trisar_fleet.contract.personality import Personality
from trisar_gcs.cli.main import main
from trisar_gcs.plans import load_plan

pytestmark = [pytest.mark.integration, pytest.mark.timeout(120)]


@pytest.mark.parametrize("personality", list(Personality))
def test_upload_download_refuse_clear(
    fleet, tmp_path: Path, capsys: pytest.CaptureFixture[str], personality: Personality
) -> None:
    drone = fleet(count=1, personality=personality, origin=METROPOLIS_ORIGIN).drones[0]
    url = ["--mavlink", f"udpin:{drone.gcs_host}:{drone.gcs_port}"]
    plan = load_plan(MISSION_FILES / "square.plan")

    def mission(*args: str) -> tuple[int, str, str]:
        code = main(["mission", *args])
        out, err = capsys.readouterr()
        return code, out, err

    code, out, err = mission("upload", *url, str(MISSION_FILES / "square.plan"))
    assert code == 0, err
    assert "uploaded 6 mission, 5 fence, 2 rally" in out

    code, _, err = mission("download", *url, str(tmp_path / "back.plan"))
    assert code == 0, err
    back = load_plan(tmp_path / "back.plan")
    assert (back.mission, back.fence, back.rally) == (plan.mission, plan.fence, plan.rally)
    assert back.home is not None

    odd = (MISSION_FILES / "square.waypoints").read_text().replace("\t178\t", "\t31000\t")
    (tmp_path / "odd.waypoints").write_text(odd)  # MAV_CMD_USER_1: no autopilot flies it
    code, _, err = mission("upload", *url, str(tmp_path / "odd.waypoints"))
    assert code == 1
    assert "refused by the vehicle: UNSUPPORTED" in err

    code, _, err = mission("download", *url, str(tmp_path / "kept.waypoints"))
    assert code == 0, err
    assert load_plan(tmp_path / "kept.waypoints").mission == plan.mission

    code, _, err = mission("clear", *url, "--type", "all")
    assert code == 0, err
    code, _, err = mission("download", *url, str(tmp_path / "empty.plan"))
    assert code == 0, err
    empty = load_plan(tmp_path / "empty.plan")
    assert (empty.mission, empty.fence, empty.rally) == ((), (), ())
