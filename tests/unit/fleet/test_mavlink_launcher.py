"""The launcher's command lines and the drone option table they round-trip through."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import pytest

from trisar_fleet.contract.clock import ClockMode
from trisar_fleet.contract.drone_options import (
    DRONE_OPTIONS,
    add_drone_arguments,
    add_fleet_arguments,
    drone_argv,
    parse_vec3,
)
from trisar_fleet.contract.frames import GeodeticOrigin
from trisar_fleet.contract.launcher import FleetSpec, expected_gcs_ports, spread_cpus
from trisar_fleet.contract.personality import Personality


def _parse(argv: list[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser()
    add_drone_arguments(p)
    return p.parse_args(argv)


def test_command_of_each_drone() -> None:
    spec = FleetSpec(
        count=3,
        personality=Personality.PX4,
        fleet="f1",
        clock=ClockMode.LOCKSTEP,
        mavlink_port_base=20000,
        zenoh_connect=("tcp/127.0.0.1:7000",),
        spawns=((0.0, 0.0, 0.0), (1.0, 2.0, 0.0), (3.0, 4.0, 0.0)),
        tlog_dir=Path("/tmp/x"),
        geofence=(-50.0, -50.0, 0.0, 50.0, 50.0, 40.0),
        origin=GeodeticOrigin(-35.0, 149.0, 584.0),
    )
    args = _parse(spec.command(1)[3:])
    assert args.instance == 1 and args.personality is Personality.PX4 and args.fleet == "f1"
    assert args.clock is ClockMode.LOCKSTEP and args.mavlink_port_base == 20000
    assert args.zenoh_connect == ["tcp/127.0.0.1:7000"]
    assert args.spawn == [(1.0, 2.0, 0.0)] and args.vehicles_per_process == 1
    assert args.tlog == [Path("/tmp/x/vehicle2.tlog")] and args.parent_pid == os.getpid()
    assert args.geofence == (-50.0, -50.0, 0.0, 50.0, 50.0, 40.0)
    assert args.origin == GeodeticOrigin(-35.0, 149.0, 584.0)
    assert list(expected_gcs_ports(spec)) == [20000, 20001, 20002]


def test_vehicles_per_process_splits_the_fleet_and_its_per_vehicle_options() -> None:
    spawns = tuple((float(k), 0.0, 0.0) for k in range(5))
    spec = FleetSpec(
        count=5, spawns=spawns, tlog_dir=Path("/t"), vehicles_per_process=2, cpus=(0, 1)
    )
    assert spec.processes == 3 and [list(spec.vehicles_of(p)) for p in range(3)] == [
        [0, 1],
        [2, 3],
        [4],
    ]
    args = _parse(spec.command(1)[3:])
    assert args.instance == 2 and args.vehicles_per_process == 2 and args.cpu == 1
    assert args.spawn == [(2.0, 0.0, 0.0), (3.0, 0.0, 0.0)]
    assert args.tlog == [Path("/t/vehicle3.tlog"), Path("/t/vehicle4.tlog")]
    last = _parse(spec.command(2)[3:])
    assert last.instance == 4 and last.vehicles_per_process == 1 and last.spawn == [spawns[4]]
    assert _parse(FleetSpec(count=2, vehicles_per_process=2).command(0)[3:]).spawn == []


def test_per_vehicle_options_are_given_once_per_vehicle_or_not_at_all() -> None:
    from trisar_fleet.__main__ import configs_from_args

    two = ["--vehicles-per-process", "2", "--instance", "3"]
    configs = configs_from_args(_parse([*two, "--spawn=1,0,0", "--spawn=2,0,0"]))
    assert [(c.instance, c.spawn_enu_m) for c in configs] == [(3, (1, 0, 0)), (4, (2, 0, 0))]
    assert [c.spawn_enu_m for c in configs_from_args(_parse(two))] == [(0, 0, 0)] * 2
    with pytest.raises(ValueError, match="--spawn given 1 times for 2 vehicles"):
        configs_from_args(_parse([*two, "--spawn=1,0,0"]))
    files = [c.param_file for c in configs_from_args(_parse([*two, "--param-file=v{sysid}.parm"]))]
    assert files == [Path("v4.parm"), Path("v5.parm")]
    with pytest.raises(ValueError, match="past the last system id"):
        configs_from_args(_parse(["--vehicles-per-process", "3", "--instance", "252"]))


def test_drone_argv_round_trips_non_defaults() -> None:
    argv = [
        "--instance",
        "4",
        "--speedup",
        "2.5",
        "--zenoh-connect",
        "tcp/h:1",
        "--zenoh-connect",
        "tcp/h:2",
        "--spawn=-3,-4,0",
        "--origin=-35.3,149.1,584",
    ]
    again = _parse(drone_argv(_parse(argv)))
    assert again.instance == 4 and again.speedup == 2.5
    assert again.spawn == [(-3.0, -4.0, 0.0)] and again.origin == GeodeticOrigin(-35.3, 149.1, 584)
    assert again.zenoh_connect == ["tcp/h:1", "tcp/h:2"]
    assert drone_argv(_parse([])) == []


def test_one_table_drives_the_parser_and_the_argv_of_every_option() -> None:
    parser = argparse.ArgumentParser()
    add_drone_arguments(parser)
    flags = {a.option_strings[0] for a in parser._actions if a.option_strings[1:2] != ["--help"]}
    assert flags - {"-h"} == {o.flag for o in DRONE_OPTIONS}
    fleet_wide = argparse.ArgumentParser()
    add_fleet_arguments(fleet_wide)
    assert {"--personality", "--clock", "--origin"} <= {
        a.option_strings[0] for a in fleet_wide._actions
    }
    assert "--instance" not in {a.option_strings[0] for a in fleet_wide._actions}


def test_choices_come_from_the_enums_and_bad_values_are_refused(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert _parse(["--clock", "lockstep", "--personality", "px4"]).clock is ClockMode.LOCKSTEP
    for bad in (["--clock", "warp"], ["--origin", "1,2"], ["--spawn", "a,b,c"]):
        with pytest.raises(SystemExit):
            _parse(bad)
    assert "--origin = '1,2' is not 3 comma-separated numbers" in capsys.readouterr().err


def test_bad_specs_and_vectors() -> None:
    with pytest.raises(ValueError, match="count"):
        FleetSpec(count=0)
    with pytest.raises(ValueError, match="spawns"):
        FleetSpec(count=2, spawns=((0.0, 0.0, 0.0),))
    with pytest.raises(ValueError, match="--spawn"):
        parse_vec3("1,2", "--spawn")


def test_drones_are_pinned_in_turn_over_the_cpus_given() -> None:
    spec = FleetSpec(count=5, cpus=(1, 0))
    assert [_parse(spec.command(k)[3:]).cpu for k in range(5)] == [1, 0, 1, 0, 1]
    assert _parse(FleetSpec(count=1).command(0)[3:]).cpu is None


def test_spread_cpus_rotates_the_allowed_set(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(os, "sched_getaffinity", lambda _pid: {0, 2, 3})
    assert spread_cpus() == (0, 2, 3)
    assert spread_cpus(1) == (2, 3, 0)
    assert spread_cpus(4) == (2, 3, 0)
    monkeypatch.setattr(os, "sched_getaffinity", lambda _pid: {5})
    assert spread_cpus() == ()  # one CPU: nothing to spread
