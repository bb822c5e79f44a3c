"""The physics rate is a whole multiple of the control rate, checked where it is given."""

from __future__ import annotations

import argparse
import math

import pytest

from trisar_fleet.contract.argtypes import physics_rate
from trisar_fleet.contract.launcher import FleetSpec
from trisar_fleet.contract.rates import CONTROL_HZ, DEFAULT_PHYSICS_HZ, check_physics_hz


@pytest.mark.parametrize("hz", [50.0, 100, 200.0, 400.0, 1200.0, 2000.0])
def test_whole_multiples_of_the_control_rate_in_range_are_rates(hz: float) -> None:
    assert check_physics_hz(hz) == float(hz)


@pytest.mark.parametrize("hz", [0.0, 25.0, 75.0, 125.5, 2050.0, math.nan, math.inf, -200.0])
def test_anything_else_is_refused_with_the_rule(hz: float) -> None:
    with pytest.raises(ValueError, match=f"whole multiple of the {CONTROL_HZ:g} Hz control rate"):
        check_physics_hz(hz)


def test_the_cli_type_says_what_is_wrong() -> None:
    assert physics_rate("100") == 100.0
    with pytest.raises(argparse.ArgumentTypeError, match="'fast' is not a number"):
        physics_rate("fast")
    with pytest.raises(argparse.ArgumentTypeError, match="physics rate 75 Hz"):
        physics_rate("75")


def test_a_fleet_passes_a_rate_other_than_the_default_to_every_process() -> None:
    assert not any("--physics-hz" in a for a in FleetSpec(count=1).command(0))
    assert "--physics-hz=100.0" in FleetSpec(count=3, physics_hz=100.0).command(0)
    assert DEFAULT_PHYSICS_HZ == 200.0  # the docs' figures are at this rate
    with pytest.raises(ValueError, match="physics rate 175 Hz"):
        FleetSpec(count=1, physics_hz=175.0)
