"""The compiled control loops work where numba can write no cache
(docs/scaling.md#the-control-step-compiled).

A read-only install with a read-only home (some containers) leaves numba no cache directory;
a cached njit then raises at decoration, and the ground station failed on import. In a fresh
interpreter numba's cache locators are emptied, which is what it finds in that case.
"""

from __future__ import annotations

import subprocess
import sys

NO_CACHE_DIRECTORY = """
import logging, sys
logging.basicConfig(stream=sys.stdout, format="%(name)s %(message)s")
from numba.core import caching
caching.CacheImpl._locator_classes = []  # no directory numba could write its cache to
import numpy as np
from trisar_gcs.control import kernels
pos = kernels.frozen(np.array([[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [3.0, 0.0, 0.0]]))
i, j = kernels.close_pairs(pos, 1.0)
print("pairs", i.tolist(), j.tolist())
"""


def test_kernels_compile_uncached_and_say_so_when_no_cache_directory_is_writable() -> None:
    run = subprocess.run(
        [sys.executable, "-c", NO_CACHE_DIRECTORY],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert run.returncode == 0, run.stderr
    assert "pairs [0] [1]" in run.stdout
    warnings = [line for line in run.stdout.splitlines() if "no writable cache directory" in line]
    assert len(warnings) == 1, run.stdout  # once for the module, not once per loop
    assert "NUMBA_CACHE_DIR" in warnings[0]
