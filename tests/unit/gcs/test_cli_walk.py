"""Every option of every `trisar` subcommand refuses bad values with one line and exit code 2.

The walk reads the parser itself: each option with a value type or choices gets the bad values
of its type (BAD_VALUES, keyed by the converter's name), so an option added later with a type
this table does not know fails here until its bad values are written down. Parsing stops at the
bad value, so nothing runs; a few cases that only the run can check (files) go through main().
"""

from __future__ import annotations

import argparse
from collections.abc import Iterator
from pathlib import Path

import pytest

from trisar_gcs.cli.main import build_parser, main

NOT_A_NUMBER = ["x", "nan", "inf"]
BAD_VALUES: dict[str, list[str]] = {
    "seed": ["x", "-5", "1.5", str(2**64)],
    "count": ["x", "-5", "1.5"],
    "instance": ["x", "-1", "254"],
    "port": ["x", "0", "70000"],
    "system id": ["x", "0", "256"],
    "positive number": [*NOT_A_NUMBER, "0", "-1"],
    "non-negative number": [*NOT_A_NUMBER, "-1"],
    "number": NOT_A_NUMBER,
    "rate": [*NOT_A_NUMBER, "0.5", "5000"],
    "physics_rate": [*NOT_A_NUMBER, "75", "0", "5000"],
    "log_level": ["LOUD"],
    "MAVLink URL": ["foo:bar", "udpin:127.0.0.1:99999", "/dev/ttyUSB0,12345"],
    "zenoh endpoint": ["127.0.0.1:7447", "tcp/nohost"],
    "signing_key_arg": ["/nonexistent/key"],
    "origin": ["1,2", "91,0,0", "0,0,nan"],
    "_origin": ["1,2", "91,0,0"],
    "spawn": ["1,2", "0,nan,0"],
    "geofence": ["1,2,3"],
    "address": ["nohost", "127.0.0.1:0"],
    "_wind": ["1,2", "x,0,0"],
    "Personality": ["bogus"],
    "ClockMode": ["bogus"],
    "link impairment": ["loss=2", "speed=1", "latency_ms=x"],
    "serial link": ["/dev/ttyUSB0", "ttyUSB0,57600", "/dev/ttyUSB0,12345"],
    "scheduler_address": ["nonsense", "tcp://127.0.0.1", "127.0.0.1:8786"],
    "share": [*NOT_A_NUMBER, "-0.1", "1.5"],
    "param file": ["vehicle{id}.parm", "vehicle{.parm", "", "params/"],
}
UNCHECKED_TYPES = {"str", "Path"}  # free text and paths: checked when used (see RUN_CASES)
FILL = {  # valid values for required arguments, so only the option under test is wrong
    "mavlink": "udpin:127.0.0.1:14550",
    "agents": "2",
    "targets": "3",
    "seed": "1",
    "out": "out.toml",
    "file": "plan.plan",
}


def _walk(
    parser: argparse.ArgumentParser, path: tuple[str, ...] = ()
) -> Iterator[tuple[tuple[str, ...], argparse.ArgumentParser, argparse.Action]]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _walk(sub, (*path, name))
        elif action.option_strings and action.nargs != 0:
            yield path, parser, action


def _required(
    parser: argparse.ArgumentParser, skip: argparse.Action
) -> tuple[list[str], list[str]]:
    options: list[str] = []
    positionals: list[str] = []
    for action in parser._actions:
        if action is skip or isinstance(action, argparse._SubParsersAction):
            continue
        if not action.option_strings:
            positionals.append(FILL[action.dest])
        elif action.required:
            options += [action.option_strings[0], FILL[action.dest]]
    return options, positionals


def _cases() -> Iterator[object]:
    for path, parser, action in _walk(build_parser()):
        type_name = getattr(action.type, "__name__", None)
        if type_name in BAD_VALUES:
            bad = BAD_VALUES[type_name]
        elif action.choices is not None:
            bad = ["bogus"]
        else:
            assert type_name in (None, *UNCHECKED_TYPES), (
                f"trisar {' '.join(path)} {action.option_strings[0]}: type {type_name!r} has no "
                "bad values in BAD_VALUES"
            )
            continue
        options, positionals = _required(parser, action)
        flag = action.option_strings[0]
        for value in bad:
            argv = [*path, *options, f"{flag}={value}", *positionals]
            yield pytest.param(argv, flag, id=" ".join([*path, flag, value]))


@pytest.mark.parametrize(("argv", "flag"), list(_cases()))
def test_bad_value_is_one_line_and_exit_2(
    argv: list[str], flag: str, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit) as exit_info:
        build_parser().parse_args(argv)
    err = capsys.readouterr().err
    assert exit_info.value.code == 2
    assert len(err.strip().splitlines()) == 1, err
    assert flag in err and "Traceback" not in err


def test_the_walk_covers_every_subcommand() -> None:
    walked = {path[0] for path, _, _ in _walk(build_parser()) if path}
    assert {"run", "drone", "fleet", "gcs", "mission", "ablation", "scenario"} <= walked


def test_main_turns_a_negative_seed_into_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(["run", "--seed", "-5"])
    err = capsys.readouterr().err
    assert exit_info.value.code == 2
    assert err.strip() == (
        "trisar run: error: argument --seed: -5 must be in [0, 9223372036854775807] "
        "(see trisar run --help)"
    )


@pytest.mark.parametrize(
    "argv",
    [
        ["run", "--scenario", "/nonexistent/mission.toml"],
        ["mission", "upload", "/nonexistent/plan.plan"],
    ],
)
def test_missing_files_are_one_line_and_exit_2(
    argv: list[str], capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "/nonexistent/" in err, err
