"""`trisar run` compiles the control loops before its fleet starts, and says so when it is slow."""

from __future__ import annotations

import time

import pytest

from trisar_gcs.cli import run as run_cli
from trisar_gcs.control import step
from trisar_gcs.mission.scenario import default_scenario_path, load_scenario


@pytest.mark.parametrize(
    ("takes_s", "quiet", "said"), [(0.4, False, True), (0.0, False, False), (0.4, True, False)]
)
def test_a_slow_warm_up_is_announced_unless_quiet(
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    takes_s: float,
    quiet: bool,
    said: bool,
) -> None:
    warmed = []
    monkeypatch.setattr(
        step, "warm_up", lambda config: (time.sleep(takes_s), warmed.append(config))
    )
    monkeypatch.setattr(run_cli, "COMPILE_NOTICE_S", 0.1)
    run_cli._warm_up(load_scenario(default_scenario_path()), quiet)
    time.sleep(0.2)  # a notice the warm-up's end failed to cancel would come by now
    assert len(warmed) == 1
    assert ("compiling the control step's loops" in capsys.readouterr().err) is said
