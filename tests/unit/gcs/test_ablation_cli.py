"""`trisar ablation --dask-scheduler`: a malformed address is refused before anything runs."""

from __future__ import annotations

from pathlib import Path

import pytest

from trisar_gcs.cli.main import main


@pytest.mark.parametrize("address", ["tcp://127.0.0.1:8786", "tls://[::1]:8786", "tcp://node-7:1"])
def test_scheduler_addresses_dask_takes_are_accepted(address: str) -> None:
    from trisar_gcs.cli.ablation import scheduler_address

    assert scheduler_address(address) == address


@pytest.mark.parametrize(
    "address", ["nonsense", "tcp://127.0.0.1", "127.0.0.1:8786", "tcp://a b:1"]
)
def test_a_malformed_scheduler_address_exits_2_and_writes_nothing(
    address: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "study"
    with pytest.raises(SystemExit) as exit_:
        main(["ablation", "--backend", "kinematic", "--out", str(out), "--dask-scheduler", address])
    assert exit_.value.code == 2
    assert "is not a scheduler address tcp://HOST:PORT" in capsys.readouterr().err
    assert not out.exists()
