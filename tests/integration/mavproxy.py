"""Start headless MAVProxy beside a test's drone, and stop it with every process it spawned."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from tests.integration.console_scripts import console_script


def start_mavproxy(
    master: str, out_port: int, workdir: Path, *extra: str, **popen: Any
) -> subprocess.Popen:
    """Start mavproxy.py (README install: pip install --no-deps MAVProxy) in its own session.

    It reads `master`, forwards to udp:127.0.0.1:`out_port` and keeps its state in `workdir`;
    `extra` are further mavproxy.py options, `popen` overrides the quiet stdio defaults.
    """
    stdio: dict[str, Any] = {
        "stdin": subprocess.DEVNULL,
        "stdout": subprocess.DEVNULL,
        "stderr": subprocess.DEVNULL,
    }
    return subprocess.Popen(
        [
            console_script("mavproxy.py"),
            f"--master={master}",
            f"--out=udp:127.0.0.1:{out_port}",
            f"--state-basedir={workdir}",
            *extra,
        ],
        **(stdio | popen),
        start_new_session=True,
        cwd=workdir,
    )


def stop_process_group(proc: subprocess.Popen) -> None:
    """SIGTERM the process group, give it 5 s, then SIGKILL whatever of the group is left."""
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGTERM)
    with contextlib.suppress(subprocess.TimeoutExpired):
        proc.wait(timeout=5)
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGKILL)  # any helper MAVProxy left in its group
    proc.wait(timeout=5)


@contextlib.contextmanager
def mavproxy_daemon(master: str, out_port: int, workdir: Path, *extra: str) -> Iterator[None]:
    """Run MAVProxy as a daemon with a tlog for the block; fail if it died inside it."""
    proxy = start_mavproxy(
        master,
        out_port,
        workdir,
        "--daemon",
        "--non-interactive",
        "--logfile",
        str(workdir / "proxy.tlog"),
        *extra,
    )
    try:
        yield
        assert proxy.poll() is None, "MAVProxy died"
    finally:
        stop_process_group(proxy)


class MavproxyConsole:
    """mavproxy.py reading commands from a pipe, in its own process group; stopped on exit."""

    def __init__(self, master: str, out_port: int, workdir: Path) -> None:
        self.log = workdir / "mavproxy.out"
        self._log_file = self.log.open("w")
        self.proc = start_mavproxy(
            master,
            out_port,
            workdir,
            "--nowait",
            stdin=subprocess.PIPE,
            stdout=self._log_file,
            stderr=subprocess.STDOUT,
            text=True,
        )

    def send(self, command: str) -> None:
        assert self.proc.poll() is None, f"MAVProxy exited: {self.log.read_text()[-2000:]}"
        assert self.proc.stdin is not None
        self.proc.stdin.write(command + "\n")
        self.proc.stdin.flush()

    def __enter__(self) -> MavproxyConsole:
        return self

    def __exit__(self, *exc: object) -> None:
        stop_process_group(self.proc)
        if self.proc.stdin is not None:
            self.proc.stdin.close()
        self._log_file.close()
