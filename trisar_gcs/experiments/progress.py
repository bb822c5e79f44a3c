"""The study's progress on stderr: a tqdm bar on a terminal, one line per finished episode else.

The plain line (a log file, CI) carries the count, the share done, failures, elapsed time and an
estimate of the time left from this run's pace; time comes from an injected monotonic clock so
the estimate can be tested. On a terminal tqdm draws the same figures as one redrawn bar.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TextIO

from trisar_gcs.progress import terminal_bar

BAR_WIDTH = 28
TICK_INTERVAL_S = 1.0


def clock_text(seconds: float) -> str:
    """Format seconds as H:MM:SS or M:SS."""
    s = max(0, round(seconds))
    h, rem = divmod(s, 3600)
    m, sec = divmod(rem, 60)
    return f"{h}:{m:02d}:{sec:02d}" if h else f"{m}:{sec:02d}"


class ProgressBar:
    """Counts finished episodes of `total` (of which `skipped` were done before this run)."""

    def __init__(
        self, total: int, skipped: int, stream: TextIO, clock: Callable[[], float] = time.monotonic
    ) -> None:
        self._total, self._skipped, self._stream, self._clock = total, skipped, stream, clock
        self._done = skipped
        self._failed = 0
        self._start = clock()
        self._last_draw = -1e9
        self._bar = terminal_bar("ablation", total, "episode", stream, initial=skipped)

    def eta_s(self) -> float | None:
        """Seconds left, from this run's mean pace; None before the first episode finishes."""
        ran = self._done - self._skipped
        if ran <= 0:
            return None
        return (self._clock() - self._start) / ran * (self._total - self._done - self._failed)

    def line(self) -> str:
        """The plain line's text now."""
        frac = self._done / self._total if self._total else 1.0
        fill = round(BAR_WIDTH * frac)
        eta = self.eta_s()
        eta_text = "ETA --:--" if eta is None else f"ETA {clock_text(eta)}"
        failed = f", {self._failed} failed" if self._failed else ""
        return (
            f"ablation [{'#' * fill}{'.' * (BAR_WIDTH - fill)}] {self._done}/{self._total} "
            f"({100 * frac:.0f} %){failed}, elapsed {clock_text(self._clock() - self._start)}"
            f", {eta_text}"
        )

    def advance(self, ok: bool = True) -> None:
        """Count one finished (or failed) episode and show it."""
        if ok:
            self._done += 1
        else:
            self._failed += 1
        if self._bar is not None:
            self._bar.update(1)
            if self._failed:
                self._bar.set_postfix_str(f"{self._failed} failed")
        self.draw(force=True)

    def draw(self, force: bool = False) -> None:
        """Redraw: the bar at most once per TICK_INTERVAL_S (so elapsed time moves), or a line
        when forced and not on a terminal."""
        if self._bar is not None:
            now = self._clock()
            if force or now - self._last_draw >= TICK_INTERVAL_S:
                self._bar.refresh()
                self._last_draw = now
        elif force:
            self._stream.write(self.line() + "\n")
            self._stream.flush()

    def close(self) -> None:
        """End the bar."""
        if self._bar is not None:
            self._bar.close()
