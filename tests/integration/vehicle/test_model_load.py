"""The JSBSim model loads from the package data silently, and the pure cores never load jsbsim."""

from __future__ import annotations

import subprocess
import sys

import pytest

pytestmark = [pytest.mark.integration, pytest.mark.timeout(60)]

PURE = ("params", "control", "failsafe", "battery", "autopilot", "commands", "types", "errors")


def _run(code: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True
    )


def test_model_loads_without_any_jsbsim_output() -> None:
    out = _run(
        "from trisar_fleet.vehicle.fdm import QuadFdm\n"
        "f = QuadFdm(); f.reset((1.0, 2.0, 3.0), 0.5); f.step(200)\n"
        "s = f.sample(); assert abs(s.pos_enu_m[2] - 3.0) < 0.01, s\n"
    )
    assert out.stdout == "" and out.stderr == ""


def test_pure_vehicle_cores_do_not_import_jsbsim() -> None:
    mods = ", ".join(f"trisar_fleet.vehicle.{m}" for m in PURE)
    out = _run(
        f"import sys, {mods}\nprint(sorted(m for m in sys.modules "
        "if m.split('.')[0] in ('jsbsim', 'zenoh', 'pymavlink', 'trisar_gcs')))"
    )
    assert out.stdout.strip() == "[]"
