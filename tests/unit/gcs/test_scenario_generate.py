"""`trisar scenario generate` writes mission files that round-trip through the loader."""

from __future__ import annotations

import dataclasses
import itertools
import math
from pathlib import Path

import numpy as np
import pytest

from trisar_gcs.cli.main import main
from trisar_gcs.experiments.scenario_gen import (
    SPAWN_SPACING_M,
    GenerateSpec,
    Layout,
    generate_scenario,
)
from trisar_gcs.mission.scenario import (
    Role,
    Scenario,
    TargetType,
    default_scenario_path,
    dump_scenario,
    load_scenario,
)


def _same(a: Scenario, b: Scenario) -> bool:
    return dataclasses.replace(a, path="", sha256="") == dataclasses.replace(b, path="", sha256="")


@pytest.mark.parametrize("layout", [x.value for x in Layout])
def test_generated_file_round_trips_through_the_loader(tmp_path: Path, layout: str) -> None:
    out = tmp_path / f"{layout}.toml"
    code = main(
        [
            "scenario",
            "generate",
            "--agents",
            "12",
            "--targets",
            "20",
            "--layout",
            layout,
            "--seed",
            "7",
            "--out",
            str(out),
        ]
    )
    assert code == 0
    s = load_scenario(out)
    assert len(s.agents) == 12 and len(s.targets) == 20
    assert len(s.relay_agents()) == 4 and len(s.search_agents()) == 8
    again = tmp_path / "again.toml"
    again.write_text(dump_scenario(s))
    assert _same(load_scenario(again), s)
    base = load_scenario(default_scenario_path())
    assert (s.ga, s.pso, s.cost, s.energy, s.thresholds) == (
        base.ga,
        base.pso,
        base.cost,
        base.energy,
        base.thresholds,
    )


@pytest.mark.parametrize("layout", list(Layout))
def test_generated_world_is_flyable(layout: Layout) -> None:
    base = load_scenario(default_scenario_path())
    s = generate_scenario(base, GenerateSpec(25, 30, layout), np.random.default_rng(3))
    spawns = np.array([a.spawn_enu_m for a in s.agents])
    gaps = [float(np.linalg.norm(p - q)) for p, q in itertools.combinations(spawns[:, :2], 2)]
    assert min(gaps) >= SPAWN_SPACING_M - 1e-6
    for t in s.targets:
        inside = [b for b in s.obstacles if b.contains(t.pos_enu_m)]
        assert not inside, f"{t.target_id} inside {inside}"
        if t.target_type is TargetType.ROOFTOP:
            assert any(
                b.min_enu_m[0] < t.pos_enu_m[0] < b.max_enu_m[0]
                and b.min_enu_m[1] < t.pos_enu_m[1] < b.max_enu_m[1]
                for b in s.obstacles
            )
    for a in s.agents:
        assert not any(b.contains(a.spawn_enu_m) for b in s.obstacles)
        assert (a.station_enu_m is not None) == (a.role is Role.RELAY)


def test_asymmetric_layout_is_one_sided_and_ring_is_not() -> None:
    base = load_scenario(default_scenario_path())
    asym = generate_scenario(base, GenerateSpec(5, 12, Layout.ASYMMETRIC), np.random.default_rng(1))
    ring = generate_scenario(base, GenerateSpec(5, 12, Layout.RING), np.random.default_rng(1))
    angle = [math.atan2(t.pos_enu_m[1], t.pos_enu_m[0]) for t in asym.targets]
    assert max(abs(a) for a in angle) <= math.pi / 3 + 1e-9
    centroid = np.mean([t.pos_enu_m[:2] for t in ring.targets], axis=0)
    assert float(np.linalg.norm(centroid)) < 1.0


def test_same_seed_same_file_other_seed_other_file(tmp_path: Path) -> None:
    paths = [tmp_path / f"{k}.toml" for k in range(3)]
    for path, seed in zip(paths, (5, 5, 6), strict=True):
        assert (
            main(
                [
                    "scenario",
                    "generate",
                    "--agents",
                    "6",
                    "--targets",
                    "9",
                    "--layout",
                    "asymmetric",
                    "--seed",
                    str(seed),
                    "--out",
                    str(path),
                ]
            )
            == 0
        )
    texts = [p.read_text() for p in paths]
    assert texts[0] == texts[1] != texts[2]


def test_bad_sizes_are_usage_errors(tmp_path: Path) -> None:
    out = tmp_path / "x.toml"
    assert (
        main(
            [
                "scenario",
                "generate",
                "--agents",
                "3",
                "--targets",
                "4",
                "--relays",
                "3",
                "--seed",
                "1",
                "--out",
                str(out),
            ]
        )
        == 2
    )
    assert not out.exists()
