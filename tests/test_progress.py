"""Progress output: a tqdm bar on a terminal, plain periodic lines in a log."""

from __future__ import annotations

import io

from tqdm import tqdm

from hab.core.progress import LineProgress, progress


def test_log_progress_is_plain_lines_with_counts_and_rate() -> None:
    out = io.StringIO()
    bar = LineProgress(total=1000, desc="eval 2023-07", unit="episode", every_s=0.0, file=out)
    bar.update(250)
    bar.update(750)
    bar.close()
    bar.close()  # once only
    lines = out.getvalue().splitlines()
    assert "\r" not in out.getvalue() and len(lines) == 3
    assert lines[0].startswith("eval 2023-07: 250/1,000 episode (25 %), ")
    assert lines[-1].startswith("eval 2023-07: 1,000/1,000 episode (100 %), ") and lines[-1].endswith("episode/s")


def test_log_progress_is_quiet_between_intervals_and_iterates() -> None:
    out = io.StringIO()
    items = list(LineProgress(range(5), desc="read", unit="ascent", every_s=3600.0, file=out))
    assert items == [0, 1, 2, 3, 4]
    assert out.getvalue().splitlines() == [out.getvalue().strip()]  # only the final line
    assert out.getvalue().startswith("read: 5/5 ascent (100 %)")


def test_progress_picks_by_terminal() -> None:
    assert isinstance(progress(total=3, tty=False), LineProgress)
    bar = progress(total=3, tty=True, disable=True)
    assert isinstance(bar, tqdm)
    bar.close()
    # pytest captures stderr, which is then not a terminal: the log form is chosen by itself
    assert isinstance(progress(total=3), LineProgress)
