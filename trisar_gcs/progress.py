"""Progress on a terminal: one tqdm bar per long task (study, fleet start-up, episode).

Only on a terminal: a log file or CI gets plain lines from the caller instead (one per finished
episode for a study, every so many steps for an episode), so they stay readable and greppable.
"""

from __future__ import annotations

import sys
from typing import TextIO

from tqdm import tqdm


def is_terminal(stream: TextIO) -> bool:
    """True when stream is a terminal (a bar can redraw its line)."""
    return bool(getattr(stream, "isatty", lambda: False)())


def terminal_bar(
    desc: str, total: int | None, unit: str, stream: TextIO, *, initial: int = 0
) -> tqdm | None:
    """Return a tqdm bar on stream if it is a terminal, else None (the caller writes lines)."""
    if not is_terminal(stream):
        return None
    return tqdm(
        total=total,
        initial=initial,
        desc=desc,
        unit=unit,
        file=stream,
        dynamic_ncols=True,
        leave=True,
    )


def note(text: str, stream: TextIO | None = None) -> None:
    """Write one line to stream (stderr by default) above any bar, which is redrawn under it."""
    tqdm.write(text, file=stream if stream is not None else sys.stderr)
