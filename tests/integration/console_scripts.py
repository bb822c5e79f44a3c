"""Find a console script of the running interpreter's environment, whatever PATH says."""

from __future__ import annotations

import sys
import sysconfig
from pathlib import Path


def console_script(name: str) -> str:
    """Return the path of `name` installed beside this interpreter (its scripts folder or bin).

    Tests run clients as the environment that runs pytest has them, so a venv used without
    activating it (its bin not on PATH) still finds its own scripts and never another install's.
    """
    folders = [Path(sysconfig.get_path("scripts")), Path(sys.executable).parent]
    for folder in folders:
        if (folder / name).is_file():
            return str(folder / name)
    raise AssertionError(f"{name} is not installed beside {sys.executable} (looked in {folders})")
