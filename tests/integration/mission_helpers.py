"""Helpers of the mission tests: run `trisar` as a subprocess, find drones it left behind."""

from __future__ import annotations

import os
import subprocess
import sys

TRISAR = [sys.executable, "-m", "trisar_gcs.cli.main"]


def drone_pids(fleet_prefix: str) -> list[int]:
    """Return pids of live drone processes whose --fleet starts with fleet_prefix."""
    found = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/cmdline", "rb") as f:
                argv = f.read().split(b"\0")
            with open(f"/proc/{entry}/stat") as f:
                zombie = f.read().rsplit(")", 1)[1].split()[0] == "Z"
        except OSError:
            continue
        if zombie or b"trisar_fleet" not in argv:
            continue
        prefix = fleet_prefix.encode()
        if any(  # "--fleet NAME" or "--fleet=NAME", as the drone's option table writes it
            (a == b"--fleet" and i + 1 < len(argv) and argv[i + 1].startswith(prefix))
            or a.startswith(b"--fleet=" + prefix)
            for i, a in enumerate(argv)
        ):
            found.append(int(entry))
    return found


def run_trisar(args: list[str], timeout_s: float = 120.0) -> subprocess.CompletedProcess[str]:
    """Run `trisar ARGS` to its end; assert afterwards that it left no drone behind."""
    proc = subprocess.Popen(
        [*TRISAR, *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        out, err = proc.communicate(timeout=timeout_s)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, 9)
            proc.wait()
    assert drone_pids(f"run{proc.pid}") == [], "trisar run left drone processes behind"
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)
