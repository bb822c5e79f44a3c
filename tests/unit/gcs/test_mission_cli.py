"""`trisar mission`: exit 2 for a bad file before any traffic, 1 when no vehicle answers."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.conftest import find_free_port
from trisar_gcs.cli.main import main


def test_bad_file_is_exit_2_naming_line_and_field(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    bad = tmp_path / "bad.waypoints"
    bad.write_text(
        "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t47.4\t8.5\t488\t1\n1\t0\t3\t16\t0\t0\t0\t0\t"
        "95.0\t8.5\t10\t1\n"
    )
    assert main(["mission", "upload", "--mavlink", "udpin:127.0.0.1:1", str(bad)]) == 2
    err = capsys.readouterr().err
    assert f"{bad}:3: x/latitude: 95.0 is not a latitude" in err


def test_no_vehicle_is_exit_1(capsys) -> None:  # type: ignore[no-untyped-def]
    url = f"udpin:127.0.0.1:{find_free_port()}"
    square = Path(__file__).resolve().parents[3] / "mission_files" / "square.plan"
    assert (
        main(["mission", "upload", "--mavlink", url, "--connect-timeout", "0.3", str(square)]) == 1
    )
    assert "no HEARTBEAT" in capsys.readouterr().err


@pytest.mark.parametrize("argv", [["mission", "download", "--type", "all", "x.waypoints"]])
def test_text_file_holds_one_list(argv: list[str]) -> None:
    assert main([*argv[:1], argv[1], "--mavlink", "udpin:127.0.0.1:1", *argv[2:]]) == 2
