"""The parameter file: .parm lines read and written back, atomic saves, wipes, broken lines."""

from __future__ import annotations

from pathlib import Path

import pytest

from trisar_fleet.__main__ import build_parser, config_from_args, configs_from_args
from trisar_fleet.contract.launcher import FleetSpec
from trisar_fleet.contract.personality import Personality
from trisar_fleet.mavlink.param_file import ParamFile
from trisar_fleet.mavlink.params import ParamBridge, ParamTableSource
from trisar_fleet.vehicle.param_store import ParamFileError, ParamStore
from trisar_fleet.vehicle.params import ParamTable
from trisar_gcs.cli.main import main


def _bridge(personality: Personality = Personality.ARDUCOPTER) -> tuple[ParamTable, ParamBridge]:
    table = ParamTable()
    return table, ParamBridge(
        [ParamTableSource(table)], personality, {"MIS_TAKEOFF_ALT": "TKOFF_ALT"}
    )


def test_save_then_load_round_trips_and_leaves_no_temporary_file(tmp_path: Path) -> None:
    store = ParamStore(tmp_path / "sub" / "v1.parm")
    store.save({"RTL_ALT": 42.0, "WP_SPEED": 7.25, "FENCE_ENABLE": 0.0}, header="vehicle 1")
    text = store.path.read_text()
    assert text.splitlines() == ["# vehicle 1", "RTL_ALT 42", "WP_SPEED 7.25", "FENCE_ENABLE 0"]
    assert store.load() == {"RTL_ALT": 42.0, "WP_SPEED": 7.25, "FENCE_ENABLE": 0.0}
    assert [p.name for p in store.path.parent.iterdir()] == ["v1.parm"]


def test_a_save_that_fails_midway_leaves_the_old_file_whole(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    store = ParamStore(tmp_path / "v1.parm")
    store.save({"RTL_ALT": 15.0})
    before = store.path.read_text()

    def crash(src: object, dst: object) -> None:
        raise OSError("power lost")

    monkeypatch.setattr("os.replace", crash)
    with pytest.raises(ParamFileError, match="cannot write"):
        store.save({"RTL_ALT": 42.0})
    assert store.path.read_text() == before
    assert [p.name for p in tmp_path.iterdir()] == ["v1.parm"]


def test_mavproxy_style_lines_and_comments_load(tmp_path: Path) -> None:
    path = tmp_path / "p.parm"
    path.write_text("# saved by param save\nRTL_ALT,30  # metres\n\n  WP_SPEED   5\n")
    assert ParamStore(path).load() == {"RTL_ALT": 30.0, "WP_SPEED": 5.0}


@pytest.mark.parametrize("line", ["RTL_ALT", "RTL_ALT x", "RTL_ALT 1 2", "RTL_ALT nan"])
def test_a_broken_line_is_an_error_naming_file_and_line(tmp_path: Path, line: str) -> None:
    path = tmp_path / "p.parm"
    path.write_text(f"WP_SPEED 5\n{line}\n")
    with pytest.raises(ParamFileError, match=r"p\.parm:2: .*is not NAME VALUE"):
        ParamStore(path).load()


def test_missing_file_is_empty_and_wipe_removes_it(tmp_path: Path) -> None:
    store = ParamStore(tmp_path / "p.parm")
    assert store.load() == {}
    store.save({"RTL_ALT": 1.0})
    store.wipe()
    assert not store.path.exists()
    store.wipe()  # nothing to wipe is fine


def test_param_file_applies_saved_values_skips_unknown_and_refused(tmp_path: Path) -> None:
    path = tmp_path / "v1.parm"
    path.write_text("RTL_ALT 42\nNO_SUCH_PARAM 1\nWP_SPEED 999\nMIS_TAKEOFF_ALT 3\n")
    table, bridge = _bridge()
    pf = ParamFile(path, bridge, system_id=1)
    assert table.get("RTL_ALT") == 42.0
    assert table.get("WP_SPEED") == 10.0  # out of range: the default stays
    assert table.get("TKOFF_ALT") == 10.0  # an alias is not a stored name
    assert len(pf.skipped) == 3
    saved = ParamStore(path).load()
    assert saved["RTL_ALT"] == 42.0 and "NO_SUCH_PARAM" not in saved
    assert "MIS_TAKEOFF_ALT" not in saved and len(saved) == len(table)
    table.set("LAND_SPEED", 0.7)
    pf.save()
    assert ParamStore(path).load()["LAND_SPEED"] == 0.7


def test_wipe_starts_from_the_defaults_and_writes_them(tmp_path: Path) -> None:
    path = tmp_path / "v1.parm"
    path.write_text("RTL_ALT 42\n")
    table, bridge = _bridge()
    ParamFile(path, bridge, system_id=1, wipe=True)
    assert table.get("RTL_ALT") == 15.0
    assert ParamStore(path).load()["RTL_ALT"] == 15.0


def test_a_failed_save_is_logged_not_raised(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    _, bridge = _bridge()
    pf = ParamFile(tmp_path / "v1.parm", bridge, system_id=1)
    (tmp_path / "a_file").write_text("")
    pf.store = ParamStore(tmp_path / "a_file" / "v1.parm")  # its folder is a file: unwritable
    pf.save()
    assert "cannot write" in caplog.text


def test_a_fleet_needs_sysid_in_its_param_file_and_passes_it_to_every_drone() -> None:
    with pytest.raises(ValueError, match=r"shared by 2 drones: put \{sysid\}"):
        FleetSpec(count=2, param_file="params/fleet.parm")
    FleetSpec(count=1, param_file="params/one.parm")  # one drone may have a plain path
    spec = FleetSpec(count=2, param_file="params/v{sysid}.parm", wipe_params=True)
    for k in range(2):
        argv = spec.command(k)
        assert "--param-file=params/v{sysid}.parm" in argv and "--wipe" in argv
    assert "--wipe" not in FleetSpec(count=1, param_file="p.parm").command(0)


def test_fleet_up_refuses_a_shared_param_file_before_starting_anything(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert main(["fleet", "up", "--count", "3", "--param-file", "/tmp/shared.parm"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "{sysid}" in err[0]


def test_each_drone_resolves_sysid_in_its_param_file() -> None:
    args = build_parser().parse_args(["--instance", "4", "--param-file", "p/v{sysid}.parm"])
    assert config_from_args(args).param_file == Path("p/v5.parm")
    two = build_parser().parse_args(["--vehicles-per-process", "2", "--param-file", "p.parm"])
    with pytest.raises(ValueError, match=r"several vehicles needs \{sysid\}"):
        configs_from_args(two)
    wipe_alone = build_parser().parse_args(["--wipe"])
    with pytest.raises(ValueError, match="--wipe needs --param-file"):
        config_from_args(wipe_alone)
