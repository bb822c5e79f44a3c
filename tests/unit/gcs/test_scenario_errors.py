"""Every loader error path: the error names the file, the field and the line."""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path

import pytest

from trisar_gcs.errors import ScenarioError
from trisar_gcs.mission.scenario import default_scenario_path, load_scenario, obstacle_conflict

BASE = default_scenario_path().read_text(encoding="utf-8")


def _nth_line(text: str, needle: str, n: int = 0) -> int:
    """Return the 1-based line of the n-th line that starts with needle (after spaces)."""
    hits = [i for i, line in enumerate(text.splitlines(), 1) if line.strip().startswith(needle)]
    return hits[n]


def _target_block(n: int) -> tuple[int, int]:
    """Return the character span of the n-th [[targets]] table in BASE."""
    starts = [m.start() for m in re.finditer(r"^\[\[targets\]\]", BASE, flags=re.M)]
    end = BASE.index("\n\n", starts[n])
    return starts[n], end


def _edit_target(n: int, old: str, new: str) -> str:
    start, end = _target_block(n)
    block = BASE[start:end]
    assert old in block
    return BASE[:start] + block.replace(old, new) + BASE[end:]


def _load_error(tmp_path: Path, text: str) -> ScenarioError:
    path = tmp_path / "bad.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    err = info.value
    assert err.path == str(path)
    assert str(err).startswith(str(path))
    return err


def test_urgency_out_of_range_message(tmp_path: Path) -> None:
    text = _edit_target(3, "urgency = 7.0", "urgency = 12")
    err = _load_error(tmp_path, text)
    line = _nth_line(text, "urgency", 3)
    assert err.field == "targets[3].urgency"
    assert err.line == line
    assert str(err) == f"{tmp_path / 'bad.toml'}:{line}: targets[3].urgency: 12 is outside [1, 10]"


def test_syntax_error_has_the_parsers_line(tmp_path: Path) -> None:
    text = BASE.replace("radius_m = 4.0", "radius_m = = 4.0")
    err = _load_error(tmp_path, text)
    assert err.line == _nth_line(text, "radius_m")
    assert "not valid TOML" in str(err)


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match="cannot read") as info:
        load_scenario(tmp_path / "absent.toml")
    assert info.value.line is None


def test_not_utf8(tmp_path: Path) -> None:
    path = tmp_path / "latin.toml"
    path.write_bytes(b'name = "caf\xe9"\n')
    with pytest.raises(ScenarioError, match="cannot read"):
        load_scenario(path)


@pytest.mark.parametrize(
    ("old", "new", "field", "line_of", "message"),
    [
        (
            'name = "metropolis"',
            'name = "metropolis"\ncolour = "red"',
            "colour",
            "colour",
            "unknown key",
        ),
        ("elites = 2", "elites = 2\nislands = 4", "ga.islands", "islands", "unknown key"),
        ("[energy]", "[weather]\nwind = 3.0\n\n[energy]", "weather", "[weather]", "unknown key"),
        (
            "max_steps = 1000",
            "max_steps = 10.5",
            "thresholds.max_steps",
            "max_steps",
            "not an integer",
        ),
        (
            "repulsion = true",
            "repulsion = 1",
            "avoidance.repulsion",
            "repulsion",
            "not true or false",
        ),
        ("radius_m = 4.0", "radius_m = true", "spawn_ring.radius_m", "radius_m", "not a number"),
        ("radius_m = 4.0", "radius_m = -1.0", "spawn_ring.radius_m", "radius_m", "below 0"),
        ("radius_m = 4.0", "radius_m = nan", "spawn_ring.radius_m", "radius_m", "not finite"),
        ('id = "UAV_1"', "id = 1", "agents[0].id", "id", "not a non-empty string"),
        ('role = "search"', 'role = "scout"', "agents[0].role", "role", "not one of"),
        (
            "centre_enu_m = [0.0, 0.0]",
            "centre_enu_m = [0.0]",
            "spawn_ring.centre_enu_m",
            "centre_enu_m",
            "not a list of 2 numbers",
        ),
        (
            "station_enu_m = [-30.0, 18.0, 19.0]",
            'station_enu_m = [-30.0, "a", 19.0]',
            "agents[3].station_enu_m",
            "station_enu_m",
            "not a list of 3 numbers",
        ),
        ("population = 40", "population = 1", "ga.population", "population", "must be >= 2"),
        ("dt_s = 0.1", "dt_s = 0.0", "thresholds.dt_s", "dt_s", "must be > 0"),
        ("lat_deg = 47.397742", "lat_deg = 95.0", "origin.lat_deg", "lat_deg", "outside"),
        ("c_drag = 7e-5", "c_drag = -7e-5", "energy.c_drag", "c_drag", ">= 0"),
        ("d_safe_m = 2.5", "d_safe_m = 0.0", "avoidance.d_safe_m", "d_safe_m", "> 0"),
        (
            "max_enu_m = [32.0, 32.0, 15.0]",
            "max_enu_m = [32.0, 10.0, 15.0]",
            "obstacles[0].min_enu_m",
            "min_enu_m",
            "below max_enu_m",
        ),
    ],
)
def test_bad_value(  # noqa: PLR0917
    tmp_path: Path, old: str, new: str, field: str, line_of: str, message: str
) -> None:
    assert old in BASE
    text = BASE.replace(old, new, 1)
    err = _load_error(tmp_path, text)
    assert err.field == field
    assert message in str(err)
    assert err.line == _nth_line(text, line_of)


def test_unknown_key_in_an_array_table(tmp_path: Path) -> None:
    text = _edit_target(3, "jitter_m = 0.0", 'jitter_m = 0.0\ncolour = "red"')
    err = _load_error(tmp_path, text)
    assert err.field == "targets[3].colour"
    assert err.line == _nth_line(text, "colour")


def test_missing_field_points_at_its_table(tmp_path: Path) -> None:
    text = _edit_target(2, "urgency = 8.0\n", "")
    err = _load_error(tmp_path, text)
    assert err.field == "targets[2].urgency"
    assert "missing" in str(err)
    assert err.line == _nth_line(text, "[[targets]]", 2)


@pytest.mark.parametrize("table", ["ga", "pso", "cost", "energy", "thresholds", "bounds"])
def test_missing_table(tmp_path: Path, table: str) -> None:
    text = BASE.replace(f"[{table}]", "[removed_for_test]")
    err = _load_error(tmp_path, text)
    assert err.field in {table, "removed_for_test"}


def test_missing_top_level_key(tmp_path: Path) -> None:
    err = _load_error(tmp_path, BASE.replace('name = "metropolis"\n', ""))
    assert err.field == "name"
    assert "missing" in str(err)


def test_wrong_shapes_of_tables(tmp_path: Path) -> None:
    err = _load_error(tmp_path, "origin = 5\n" + BASE.replace("[origin]", "[was_origin]"))
    assert err.field == "origin"
    assert "not a table" in str(err)
    err = _load_error(tmp_path, "agents = 3\n" + BASE.replace("[[agents]]", "[[crew]]"))
    assert err.field == "agents"
    assert "array of tables" in str(err)


@pytest.mark.parametrize(
    ("edit", "field", "message"),
    [
        (lambda t: t.replace('id = "UAV_2"', 'id = "UAV_1"'), "agents[1].id", "earlier agent"),
        (lambda t: t.replace('id = "T2"', 'id = "T1"'), "targets[1].id", "earlier target"),
        (
            lambda t: t.replace("station_enu_m = [-30.0, 18.0, 19.0]\n", ""),
            "agents[3].station_enu_m",
            "missing",
        ),
        (
            lambda t: t.replace(
                'role = "search"', 'role = "search"\nstation_enu_m = [1.0, 1.0, 1.0]', 1
            ),
            "agents[0].station_enu_m",
            "only for relay",
        ),
        (
            lambda t: t.replace(
                'role = "search"', 'role = "relay"\nstation_enu_m = [1.0, 1.0, 1.0]'
            ),
            "agents",
            "no search agent",
        ),
        (
            lambda t: t.replace(
                'role = "search"', 'role = "search"\nspawn_enu_m = [1.0, 1.0, 1.0]', 1
            ),
            "agents[0].spawn_enu_m",
            "spawn_ring",
        ),
        (
            lambda t: t.replace("[spawn_ring]", "[ring_removed]").replace(
                "[ring_removed]\ncentre_enu_m = [0.0, 0.0]\nradius_m = 4.0\nalt_base_m = 10.0\n"
                "alt_step_m = 0.5\n",
                "",
            ),
            "agents[0].spawn_enu_m",
            "no [spawn_ring]",
        ),
        (
            lambda t: t.replace(
                "station_enu_m = [30.0, -18.0, 19.0]", "station_enu_m = [300.0, -18.0, 19.0]"
            ),
            "agents[4].station_enu_m",
            "outside the bounds",
        ),
        (
            lambda t: t.replace("radius_m = 4.0", "radius_m = 400.0"),
            "spawn_ring",
            "outside the bounds",
        ),
        (
            lambda t: t.replace("pos_enu_m = [0.0, -35.0, 3.0]", "pos_enu_m = [0.0, -249.0, 3.0]"),
            "targets[7].pos_enu_m",
            "outside the bounds",
        ),
    ],
)
def test_semantic_errors(
    tmp_path: Path, edit: Callable[[str], str], field: str, message: str
) -> None:
    text = edit(BASE)
    assert text != BASE
    err = _load_error(tmp_path, text)
    assert err.field == field
    assert message in str(err)
    assert err.line is not None


def test_rooftop_targets_do_not_jitter(tmp_path: Path) -> None:
    err = _load_error(tmp_path, _edit_target(0, "jitter_m = 0.0", "jitter_m = 1.0"))
    assert err.field == "targets[0].jitter_m"
    assert "rooftop" in str(err)


def test_negative_jitter(tmp_path: Path) -> None:
    err = _load_error(tmp_path, _edit_target(5, "jitter_m = 2.0", "jitter_m = -2.0"))
    assert err.field == "targets[5].jitter_m"
    assert "below 0" in str(err)


def test_target_type_must_be_known(tmp_path: Path) -> None:
    err = _load_error(tmp_path, _edit_target(4, 'type = "ground"', 'type = "sky"'))
    assert err.field == "targets[4].type"
    assert "'rooftop', 'ground'" in str(err)


@pytest.mark.parametrize(
    ("old", "new", "field", "line_of", "names"),
    [
        (  # the old decision: 1 m above office_nw's roof, inside its inflated box
            "station_enu_m = [-30.0, 18.0, 19.0]",
            "station_enu_m = [-30.0, 18.0, 16.0]",
            "agents[3].station_enu_m",
            ("station_enu_m", 0),
            ("station of UAV_4", "'office_nw'", "z [-2.5, 17.5]"),
        ),
        (  # a ground target whose jitter square reaches 1 m into office_se's inflated side
            "pos_enu_m = [35.0, 0.0, 3.0]",
            "pos_enu_m = [25.0, -14.5, 3.0]",
            "targets[5].pos_enu_m",
            ("pos_enu_m", 5),
            ("target T6 (+- jitter)", "'office_se'", "y [-34.5, -15.5]"),
        ),
        (  # a spawn ring that puts agents beside office_ne
            "centre_enu_m = [0.0, 0.0]",
            "centre_enu_m = [14.0, 20.0]",
            "spawn_ring",
            ("[spawn_ring]", 0),
            ("spawn of UAV_1", "'office_ne'"),
        ),
    ],
)
def test_a_point_inside_an_inflated_obstacle_is_refused_naming_item_and_obstacle(
    tmp_path: Path,
    *,
    old: str,
    new: str,
    field: str,
    line_of: tuple[str, int],
    names: tuple[str, ...],
) -> None:
    assert old in BASE
    text = BASE.replace(old, new, 1)
    err = _load_error(tmp_path, text)
    assert err.field == field
    assert err.line == _nth_line(text, *line_of)
    for name in names:
        assert name in str(err)
    assert "d_safe_m = 2.5 m" in str(err)


def test_the_shipped_metropolis_is_clear_of_every_inflated_obstacle() -> None:
    s = load_scenario(default_scenario_path())
    assert obstacle_conflict(s) is None
    stations = {a.station_enu_m for a in s.relay_agents()}
    assert stations == {(-30.0, 18.0, 19.0), (30.0, -18.0, 19.0)}
