"""Helpers every benchmark shares: machine and version info, timing statistics, table and JSON.

A benchmark times with ``time.perf_counter_ns``, summarises with ``stats_ms`` (median and p95),
prints one table with ``print_table`` (its baseline in the same run) and, with ``--json``, writes
the same rows plus ``environment()`` through ``emit``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
from collections.abc import Callable, Iterable, Sequence
from importlib import metadata
from typing import Any

import numpy as np

NS_PER_MS = 1e6
DEFAULT_PACKAGES = ("numpy", "deap", "scipy", "jsbsim", "eclipse-zenoh", "pymavlink")


def environment(packages: Iterable[str] = DEFAULT_PACKAGES) -> dict[str, Any]:
    """Return machine, Python and package versions for a benchmark record."""
    versions = {}
    for name in packages:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return {
        "machine": platform.machine(),
        "processor": _cpu_model(),
        "cpus": os.cpu_count(),
        "system": f"{platform.system()} {platform.release()}",
        "python": sys.version.split()[0],
        "packages": versions,
    }


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def stats_ms(samples_ns: Sequence[int]) -> dict[str, float]:
    """Return n, median, p95, mean and min of nanosecond samples, in milliseconds."""
    ms = np.asarray(samples_ns, dtype=float) / NS_PER_MS
    return {
        "n": int(ms.size),
        "median_ms": float(np.median(ms)),
        "p95_ms": float(np.percentile(ms, 95)),
        "mean_ms": float(ms.mean()),
        "min_ms": float(ms.min()),
    }


def median_of(rows: Iterable[dict[str, Any]], key: str) -> float:
    """Return the median of one field over result rows (episodes, repeats)."""
    return float(np.median([r[key] for r in rows]))


def time_ns(fn: Callable[[], object]) -> tuple[int, object]:
    """Return (elapsed ns, result) of one call."""
    from time import perf_counter_ns

    start = perf_counter_ns()
    result = fn()
    return perf_counter_ns() - start, result


def parser(description: str) -> argparse.ArgumentParser:
    """Return an argument parser with the shared ``--json`` option."""
    p = argparse.ArgumentParser(description=description)
    p.add_argument("--json", action="store_true", help="print the results as one JSON object")
    return p


def print_table(title: str, columns: Sequence[str], rows: Sequence[Sequence[Any]]) -> None:
    """Print a fixed-width table; floats with 4 significant decimals."""
    cells = [[_cell(v) for v in row] for row in rows]
    widths = [max(len(c), *(len(r[i]) for r in cells)) for i, c in enumerate(columns)]
    print(title)
    print("  ".join(c.ljust(w) for c, w in zip(columns, widths, strict=True)))
    print("  ".join("-" * w for w in widths))
    for r in cells:
        print("  ".join(v.ljust(w) for v, w in zip(r, widths, strict=True)))


def _cell(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4g}" if abs(value) < 1e4 else f"{value:.0f}"
    return str(value)


def print_environment(env: dict[str, Any]) -> None:
    """Print the environment as one line under a table."""
    pkgs = ", ".join(f"{k} {v}" for k, v in env["packages"].items() if v)
    print(
        f"\n{env['processor']} ({env['cpus']} cpus), {env['system']}, Python {env['python']}; "
        f"{pkgs}"
    )


def emit(as_json: bool, results: dict[str, Any], show: Callable[[dict[str, Any]], None]) -> None:
    """Print results as JSON (with the environment) or through ``show`` plus the environment."""
    env = environment()
    if as_json:
        print(json.dumps({**results, "environment": env}, indent=2))
        return
    show(results)
    print_environment(env)
