"""Progress of one episode on stderr, for `trisar run` and `trisar gcs`.

On a terminal a tqdm bar over the scenario's step cut-off with the targets reached; in a log
(not a terminal) a line "step K  targets R/T" every LOG_EVERY_STEPS steps and when the last
target is reached.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager

from trisar_gcs.progress import terminal_bar

LOG_EVERY_STEPS = 100
Progress = Callable[[int, int, int], None]


@contextmanager
def episode_progress(quiet: bool, max_steps: int) -> Iterator[Progress | None]:
    """Yield the loop's progress callback (None when quiet); the bar ends on leaving."""
    if quiet:
        yield None
        return
    bar = terminal_bar("episode", max_steps, "step", sys.stderr)
    if bar is None:

        def line(step: int, reached: int, total: int) -> None:
            if step % LOG_EVERY_STEPS == 0 or reached == total:
                print(f"step {step:5d}  targets {reached}/{total}", file=sys.stderr, flush=True)

        yield line
        return

    def show(step: int, reached: int, total: int) -> None:
        bar.set_postfix_str(f"targets {reached}/{total}", refresh=False)
        bar.update(step - bar.n)

    try:
        yield show
    finally:
        bar.close()
