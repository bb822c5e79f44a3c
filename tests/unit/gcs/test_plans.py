"""Plan files: round trips, pymavlink's mavwp reading ours and ours its, every error path."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from pymavlink import mavutil, mavwp
from pymavlink.dialects.v20 import common as mavlink2

from trisar_gcs.errors import ScenarioError
from trisar_gcs.plans import MissionType, Plan, PlanItem, load_plan, read_plan, save_plan
from trisar_gcs.plans import items as plan_items
from trisar_gcs.plans.wpl import read_wpl

MISSION_FILES = Path(__file__).resolve().parents[3] / "mission_files"
SQUARE_PLAN = MISSION_FILES / "square.plan"
SQUARE_WPL = MISSION_FILES / "square.waypoints"


def test_constants_are_mavlinks() -> None:
    for name in dir(plan_items):
        if name.startswith(("CMD_", "FRAME_")):
            assert getattr(plan_items, name) == getattr(mavlink2, f"MAV_{name}"), name
    for kind in MissionType:
        assert kind.value == getattr(mavlink2, f"MAV_MISSION_TYPE_{kind.name}")


def test_sample_plan_holds_a_square_fence_and_rally() -> None:
    plan = load_plan(SQUARE_PLAN)
    waypoints = [i for i in plan.mission if i.command == plan_items.CMD_NAV_WAYPOINT]
    assert len(waypoints) == 4
    assert plan.home is not None and plan.home.alt_m == 488.0
    assert {i.command for i in plan.fence} == {5001, 5004}
    assert len(plan.rally) == 2
    assert plan.kinds() == (MissionType.MISSION, MissionType.FENCE, MissionType.RALLY)


def test_wpl_and_plan_samples_hold_the_same_mission() -> None:
    assert load_plan(SQUARE_WPL).mission == load_plan(SQUARE_PLAN).mission
    assert load_plan(MISSION_FILES / "square_fence.waypoints").fence == load_plan(SQUARE_PLAN).fence
    assert load_plan(MISSION_FILES / "square_rally.waypoints").rally == load_plan(SQUARE_PLAN).rally


@pytest.mark.parametrize("name", ["square.plan", "square.waypoints"])
def test_round_trip_through_both_formats(tmp_path: Path, name: str) -> None:
    plan = load_plan(MISSION_FILES / name)
    for out in ("copy.plan", "copy.waypoints"):
        save_plan(tmp_path / out, plan, MissionType.MISSION)
        assert load_plan(tmp_path / out).mission == plan.mission


def test_nan_params_survive_both_formats(tmp_path: Path) -> None:
    item = PlanItem(plan_items.CMD_NAV_WAYPOINT, param4=math.nan, x=47.0, y=8.0, z=5.0)
    plan = Plan(mission=(item,))
    save_plan(tmp_path / "n.plan", plan, MissionType.MISSION)
    assert json.loads((tmp_path / "n.plan").read_text())["mission"]["items"][0]["params"][3] is None
    for name in ("n.plan", "n.waypoints"):
        save_plan(tmp_path / name, plan, MissionType.MISSION)
        assert math.isnan(load_plan(tmp_path / name).mission[0].param4)


def test_mavwp_reads_what_we_write_and_we_read_what_it_writes(tmp_path: Path) -> None:
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(SQUARE_WPL)) == 1 + len(load_plan(SQUARE_WPL).mission)
    wp3 = loader.wp(3)
    ours = load_plan(SQUARE_WPL).mission[2]
    assert (wp3.command, wp3.frame) == (ours.command, ours.frame)
    assert wp3.x == pytest.approx(ours.x, abs=1e-7) and wp3.y == pytest.approx(ours.y, abs=1e-7)
    loader.save(str(tmp_path / "mavwp.waypoints"))  # mavwp writes %f: 6 decimals
    again = load_plan(tmp_path / "mavwp.waypoints").mission
    assert [i.command for i in again] == [i.command for i in ours_all()]
    assert all(abs(a.x - b.x) < 1e-6 for a, b in zip(again, ours_all(), strict=True))


def ours_all() -> tuple[PlanItem, ...]:
    return load_plan(SQUARE_WPL).mission


def test_mavproxy_fence_and_rally_loaders_read_our_files(monkeypatch: pytest.MonkeyPatch) -> None:
    from pymavlink.dialects.v20 import ardupilotmega

    monkeypatch.setenv("MAVLINK20", "1")  # what MAVProxy sets before it loads fences
    monkeypatch.setattr(mavutil, "mavlink", ardupilotmega)
    fence = mavwp.MissionItemProtocol_Fence()
    fence.load(str(MISSION_FILES / "square_fence.waypoints"))
    assert fence.count() == len(load_plan(SQUARE_PLAN).fence)
    rally = mavwp.MissionItemProtocol_Rally()
    rally.load(str(MISSION_FILES / "square_rally.waypoints"))
    assert rally.count() == 2 and rally.item(0).command == 5100


def test_kind_is_inferred_from_a_wpl_files_commands() -> None:
    assert load_plan(MISSION_FILES / "square_fence.waypoints").fence
    assert load_plan(MISSION_FILES / "square_rally.waypoints").rally


def test_do_jump_targets_map_from_jump_ids_to_seq() -> None:
    doc = json.loads(SQUARE_PLAN.read_text())
    items = doc["mission"]["items"]
    for n, item in enumerate(items):
        item["doJumpId"] = 10 + n
    items.append(dict(items[0], command=177, frame=2, doJumpId=99, params=[12, 2, 0, 0, 0, 0, 0]))
    plan = read_plan(json.dumps(doc), "jump.plan")
    assert plan.mission[-1].param1 == 3.0  # doJumpId 12 is the third item: seq 3 (home = 0)


# -- errors: file, line, field -----------------------------------------------------------------

WPL_LINES = SQUARE_WPL.read_text().splitlines()


def _wpl_error(line_no: int, cell: int, value: str) -> ScenarioError:
    lines = list(WPL_LINES)
    cells = lines[line_no - 1].split("\t")
    cells[cell] = value
    lines[line_no - 1] = "\t".join(cells)
    with pytest.raises(ScenarioError) as info:
        read_wpl("\n".join(lines), "bad.waypoints", MissionType.MISSION)
    return info.value


@pytest.mark.parametrize(
    ("line_no", "cell", "value", "field"),
    [
        (4, 0, "7", "seq"),
        (4, 0, "x", "seq"),
        (5, 3, "sixteen", "command"),
        (5, 2, "99", "frame"),
        (5, 8, "91.5", "x/latitude"),
        (5, 9, "nan", "y/longitude"),
        (5, 10, "inf", "z/altitude"),
        (5, 11, "2", "autocontinue"),
        (5, 4, "1.5e", "param1"),
        (5, 3, "5001", "command"),
    ],
)
def test_wpl_errors_name_line_and_field(line_no: int, cell: int, value: str, field: str) -> None:
    err = _wpl_error(line_no, cell, value)
    assert (err.path, err.line, err.field) == ("bad.waypoints", line_no, field)
    assert str(err).startswith(f"bad.waypoints:{line_no}: {field}: ")


def test_wpl_header_and_value_count_errors() -> None:
    with pytest.raises(ScenarioError, match=r"x.waypoints:1: header: "):
        read_wpl("QGC WPL 100\n", "x.waypoints", MissionType.MISSION)
    with pytest.raises(ScenarioError, match=r"x.waypoints:3: line: 11 values"):
        read_wpl(
            "\n".join([*WPL_LINES[:2], WPL_LINES[2].rsplit("\t", 1)[0]]),
            "x.waypoints",
            MissionType.MISSION,
        )


def test_wpl_fence_rejects_a_mission_command() -> None:
    with pytest.raises(ScenarioError, match=r"f.waypoints:2: command: 16 is not a fence command"):
        read_wpl("\n".join(WPL_LINES[:2]), "f.waypoints", MissionType.FENCE)


def _plan_error(edit) -> ScenarioError:  # type: ignore[no-untyped-def]
    doc = json.loads(SQUARE_PLAN.read_text())
    edit(doc)
    text = json.dumps(doc, indent=4)
    with pytest.raises(ScenarioError) as info:
        read_plan(text, "bad.plan")
    err = info.value
    assert err.line is not None
    return err


def test_plan_error_names_the_items_line_and_path() -> None:
    def edit(doc):  # type: ignore[no-untyped-def]
        doc["mission"]["items"][3]["params"][4] = 123.0

    err = _plan_error(edit)
    assert err.field == "mission.items[3].x/latitude"
    doc = json.loads(SQUARE_PLAN.read_text())
    edit(doc)
    lines = json.dumps(doc, indent=4).splitlines()
    assert '"autoContinue"' in lines[err.line]  # the line after the item's opening brace


@pytest.mark.parametrize(
    ("edit", "field"),
    [
        (lambda d: d.update(fileType="Mission"), "fileType"),
        (lambda d: d.update(version=2), "version"),
        (lambda d: d["mission"].update(version=1), "mission.version"),
        (lambda d: d["mission"]["items"][1].update(command="x"), "mission.items[1].command"),
        (lambda d: d["mission"]["items"][1].update(params=[0] * 6), "mission.items[1].params"),
        (
            lambda d: d["mission"]["items"][1]["params"].__setitem__(0, "a"),
            "mission.items[1].params[0]",
        ),
        (lambda d: d["mission"]["items"][1].update(type="Survey"), "mission.items[1].type"),
        (
            lambda d: d["mission"]["items"][1].update(type="ComplexItem", complexItemType="survey"),
            "mission.items[1].complexItemType",
        ),
        (
            lambda d: d["mission"]["items"][1].update(autoContinue=1),
            "mission.items[1].autoContinue",
        ),
        (lambda d: d["mission"].update(plannedHomePosition=[1, 2]), "mission.plannedHomePosition"),
        (
            lambda d: d["geoFence"]["polygons"][0]["polygon"].__setitem__(1, [47.0]),
            "geoFence.polygons[0].polygon[1]",
        ),
        (
            lambda d: d["geoFence"]["polygons"][0].update(polygon=[[47, 8], [47.1, 8]]),
            "geoFence.polygons[0].polygon[0].param1",
        ),
        (
            lambda d: d["geoFence"]["circles"][0]["circle"].update(radius=-5),
            "geoFence.circles[0].param1",
        ),
        (
            lambda d: d["rallyPoints"]["points"].__setitem__(0, [47, 200, 10]),
            "rallyPoints.points[0].y/longitude",
        ),
        (lambda d: d["rallyPoints"].update(version=1), "rallyPoints.version"),
    ],
)
def test_plan_errors_name_the_field(edit, field: str) -> None:  # type: ignore[no-untyped-def]
    assert _plan_error(edit).field == field


def test_plan_json_syntax_error_has_its_line() -> None:
    text = SQUARE_PLAN.read_text().replace('"fileType": "Plan",', '"fileType": "Plan"', 1)
    with pytest.raises(ScenarioError, match=r"^bad.plan:3: json: ") as info:
        read_plan(text, "bad.plan")
    assert info.value.line == 3


def test_do_jump_to_nowhere_is_refused() -> None:
    def edit(doc):  # type: ignore[no-untyped-def]
        doc["mission"]["items"].append(
            {
                "type": "SimpleItem",
                "command": 177,
                "frame": 2,
                "autoContinue": True,
                "params": [40, 1, 0, 0, 0, 0, 0],
            }
        )

    assert _plan_error(edit).field == f"mission.items[{6}].params[0]"


def test_unknown_file_is_a_usage_error(tmp_path: Path) -> None:
    (tmp_path / "x.txt").write_text("hello\n")
    with pytest.raises(ScenarioError, match="neither"):
        load_plan(tmp_path / "x.txt")
    with pytest.raises(ScenarioError, match="cannot read"):
        load_plan(tmp_path / "missing.plan")
