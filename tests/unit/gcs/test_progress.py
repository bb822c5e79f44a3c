"""Progress: a tqdm bar on a terminal, plain lines in a log (the study's one line per episode)."""

from __future__ import annotations

import io

from trisar_gcs.experiments.progress import ProgressBar


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_on_a_terminal_the_study_draws_one_redrawn_bar() -> None:
    out = _Terminal()
    bar = ProgressBar(total=4, skipped=1, stream=out)
    for ok in (True, False, True):
        bar.advance(ok=ok)
    bar.close()
    text = out.getvalue()
    assert "ablation" in text and "4/4" in text and "1 failed" in text
    assert "\r" in text and text.count("\n") <= 1  # redrawn in place, one line left at the end


def test_in_a_log_the_study_writes_exactly_one_line_per_finished_episode() -> None:
    out = io.StringIO()
    bar = ProgressBar(total=4, skipped=0, stream=out)
    for ok in (True, True, False):
        bar.advance(ok=ok)
    bar.close()
    lines = out.getvalue().splitlines()
    assert len(lines) == 3 and "\r" not in out.getvalue()
    assert lines[-1].startswith("ablation [") and "2/4" in lines[-1] and "1 failed" in lines[-1]
