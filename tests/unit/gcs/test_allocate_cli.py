"""`trisar allocate`: JSON fields, the table, seeds, and a bad mission file (exit 2)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from trisar_gcs.allocation import make_allocator
from trisar_gcs.cli.main import main
from trisar_gcs.mission.problem import allocation_problem
from trisar_gcs.mission.scenario import default_scenario_path, load_scenario


def _json(capsys: pytest.CaptureFixture[str], *argv: str) -> dict:
    assert main(["allocate", *argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_json_fields(capsys: pytest.CaptureFixture[str]) -> None:
    out = _json(capsys, "--allocator", "ga", "--seed", "4")
    s = load_scenario(default_scenario_path())
    assert [a["id"] for a in out["agents"]] == ["UAV_1", "UAV_2", "UAV_3"]
    assert out["agents"][1]["position"] == list(s.agents[1].spawn_enu_m)
    assert all(a["battery"] == 100.0 for a in out["agents"])
    assert [t["id"] for t in out["tasks"]] == [f"T{i}" for i in range(1, 9)]
    assert out["tasks"][0] == {
        "id": "T1",
        "position": [25.0, 25.0, 33.0],
        "type": "rooftop",
        "urgency": 9.0,
    }
    assert out["tasks"][4]["type"] == "ground"
    assert out["tasks"][4]["position"] != [0.0, 35.0, 3.0]  # jittered by the seed
    assert out["v_max"] == 15.0
    assert sorted(t for q in out["assignment"].values() for t in q) == sorted(
        t["id"] for t in out["tasks"]
    )
    assert out["generations"] >= 15
    assert out["time_ms"] > 0
    assert out["seed"] == 4 and out["allocator"] == "ga"


def test_matches_the_library_with_the_episode_draw_order(
    capsys: pytest.CaptureFixture[str],
) -> None:
    out = _json(capsys, "--allocator", "ga", "--seed", "9")
    s = load_scenario(default_scenario_path())
    rng = np.random.default_rng(9)
    problem = allocation_problem(s, s.jittered_targets(rng))
    expected = make_allocator("ga", s.ga).allocate(problem, rng)
    assert out["assignment"] == {a: list(q) for a, q in expected.assignment.items()}
    assert out["cost"] == expected.cost
    assert out["generations"] == expected.generations


def test_same_seed_same_output_and_greedy(capsys: pytest.CaptureFixture[str]) -> None:
    a = _json(capsys, "--allocator", "ga", "--seed", "2")
    b = _json(capsys, "--allocator", "ga", "--seed", "2")
    assert (a["assignment"], a["cost"]) == (b["assignment"], b["cost"])
    greedy = _json(capsys, "--allocator", "greedy", "--seed", "2")
    assert greedy["generations"] == 0
    assert greedy["cost"] >= a["cost"] - 1e-12


def test_table(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["allocate", "--allocator", "greedy", "--seed", "1"]) == 0
    text = capsys.readouterr().out
    assert "UAV_1" in text and "T8" in text and "generations 0" in text
    assert " -> " in text


def test_bad_scenario_exits_2_with_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(default_scenario_path().read_text().replace("urgency = 7.0", "urgency = 12"))
    assert main(["allocate", "--scenario", str(bad), "--json"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1
    assert "targets[3].urgency: 12 is outside [1, 10]" in lines[0]


def test_console_script_in_a_subprocess(tmp_path: Path) -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "trisar_gcs.cli.main", "allocate", "--seed", "5", "--json"],
        capture_output=True,
        text=True,
        timeout=60,
        cwd=tmp_path,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert set(out) >= {"agents", "tasks", "v_max", "assignment", "cost", "generations", "time_ms"}
    missing = subprocess.run(
        [
            sys.executable,
            "-m",
            "trisar_gcs.cli.main",
            "allocate",
            "--scenario",
            str(tmp_path / "none.toml"),
        ],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert missing.returncode == 2
    assert "none.toml" in missing.stderr and "Traceback" not in missing.stderr
