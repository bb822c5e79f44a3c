"""Typed command-line values, checked at the argparse edge for every command (docs/trust.md).

Each converter turns one option's text into its typed value or raises ArgumentTypeError with a
sentence saying what is wrong; argparse then prints one line and exits with code 2, before any
process, socket or file is opened. `OneLineParser` makes that one line: the error alone, with a
pointer to --help, instead of the usage block. Pure: argparse only.
"""

from __future__ import annotations

import argparse
import logging
import math
from collections.abc import Callable
from typing import Any, NoReturn

from trisar_fleet.contract.errors import TrisarError
from trisar_fleet.contract.rates import check_physics_hz
from trisar_fleet.contract.zenoh_config import check_endpoint

SEED_MAX = 2**63 - 1  # numpy's generators take any non-negative int; the record keeps it as JSON
MAX_SYSID = 255


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line on stderr and exit code 2."""

    def error(self, message: str) -> NoReturn:
        """Print `PROG: error: MESSAGE (see PROG --help)` and exit 2."""
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def argtype(parse: Callable[[str], Any], name: str) -> Callable[[str], Any]:
    """Wrap a parser so argparse reports its ValueError's (or TrisarError's) own message."""

    def convert(text: str) -> Any:
        try:
            return parse(text)
        except (ValueError, TrisarError) as exc:
            raise argparse.ArgumentTypeError(str(exc)) from exc

    convert.__name__ = name  # argparse names the type in its messages
    return convert


def _number(text: str, kind: type) -> Any:
    try:
        value = kind(text)
    except ValueError:
        what = "an integer" if kind is int else "a number"
        raise argparse.ArgumentTypeError(f"{text!r} is not {what}") from None
    if kind is float and not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def physics_rate(text: str) -> float:
    """A JSBSim rate in Hz: a whole multiple of the control rate, in range (contract/rates.py)."""
    try:
        return check_physics_hz(_number(text, float))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def int_in(low: int, high: int | None = None, name: str = "integer") -> Callable[[str], int]:
    """Return a converter to an int in [low, high] (no upper bound if high is None)."""

    def convert(text: str) -> int:
        value: int = _number(text, int)
        if value < low or (high is not None and value > high):
            bound = f">= {low}" if high is None else f"in [{low}, {high}]"
            raise argparse.ArgumentTypeError(f"{value} must be {bound}")
        return value

    convert.__name__ = name
    return convert


def float_in(
    low: float = -math.inf,
    high: float = math.inf,
    *,
    low_open: bool = False,
    name: str = "number",
) -> Callable[[str], float]:
    """Return a converter to a finite float in [low, high] (or (low, high] if low_open)."""

    def convert(text: str) -> float:
        value: float = _number(text, float)
        if value < low or value > high or (low_open and value == low):
            if high == math.inf:
                bound = f"> {low:g}" if low_open else f">= {low:g}"
            else:
                bound = f"in {'(' if low_open else '['}{low:g}, {high:g}]"
            raise argparse.ArgumentTypeError(f"{value:g} must be {bound}")
        return value

    convert.__name__ = name
    return convert


def log_level(text: str) -> str:
    """Return a logging level name (any case given), or refuse it."""
    level = text.upper()
    if not isinstance(logging.getLevelName(level), int):
        raise argparse.ArgumentTypeError(
            f"{text!r} is not a log level (DEBUG, INFO, WARNING, ERROR, CRITICAL)"
        )
    return level


seed = int_in(0, SEED_MAX, "seed")
port = int_in(1, 65535, "port")
sysid = int_in(1, MAX_SYSID, "system id")
instance = int_in(0, MAX_SYSID - 2, "instance")  # system id instance + 1 stays a vehicle's
positive_int = int_in(1, name="count")
nonnegative_int = int_in(0, name="count")
positive_float = float_in(0.0, low_open=True, name="positive number")
nonnegative_float = float_in(0.0, name="non-negative number")
finite_float = float_in(name="number")
zenoh_endpoint = argtype(check_endpoint, "zenoh endpoint")
