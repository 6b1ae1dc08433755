"""Progress where a person waits and stderr is not a terminal (a log, CI, a notebook, a pipe):
plain lines at a bounded rate, with points done, failures and time left; silent with -q."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from cli_support import run
from drillstring.cli.progress import PlainProgress, ticking


class Clock:
    """A clock that the test moves."""

    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def test_plain_progress_writes_at_most_one_line_per_interval_and_always_the_last() -> None:
    lines: list[str] = []
    clock = Clock()
    progress = PlainProgress(lines.append, "sweep", interval=5.0, clock=clock)
    progress.total = 10
    for k in range(10):
        clock.now += 1.0  # one point a second
        progress.advance(failed=k in (3, 7))
    # lines at 5 s and 10 s (the last point); none in between
    assert len(lines) == 2
    assert lines[0].startswith("sweep: 5/10 points (1 failed), 1 points/s, about 5 s left")
    assert lines[1].startswith("sweep: 10/10 points (2 failed)")
    assert "about 0 s left" in lines[1] and lines[1].endswith("10 s elapsed")


def test_plain_progress_without_a_total_gives_no_time_left() -> None:
    lines: list[str] = []
    clock = Clock()
    progress = PlainProgress(lines.append, interval=0.0, clock=clock)
    clock.now += 200.0
    progress.advance()
    assert lines == ["points: 1/? points (0 failed), 0.005 points/s, 3.3 min elapsed"]


def test_ticking_reports_a_blocking_call_while_it_lasts() -> None:
    lines: list[str] = []
    with ticking(lines.append, "compiling", interval=0.05):
        time.sleep(0.5)
    assert lines[0] == "compiling"
    assert 3 <= len(lines) - 1 <= 11  # about 10 ticks, however loaded the machine
    assert all(line.startswith("... still working (") for line in lines[1:])
    count = len(lines)
    time.sleep(0.2)
    assert len(lines) == count  # the ticks stop with the block


def test_a_study_in_a_log_shows_its_points_and_is_silent_with_quiet(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """Under capsys stderr is not a terminal: the plain progress lines appear there (the last
    one always), none on stdout, and none with -q."""
    args = ("sweep", "--wob-axis", "180:200:2", "--rpm-axis", "80", "--inclinations", "0")
    args += ("--cases", "benchmark")
    code, out, err = run(capsys, *args, "--out", str(tmp_path / "a.nc"))
    assert code == 0, err
    # (2 points of the W0 sweep and 1 of the Omega0 sweep)
    assert "points: 3/3 points (0 failed)" in err and "points:" not in out
    code, out, err = run(capsys, *args, "--out", str(tmp_path / "b.nc"), "-q")
    assert code == 0, err
    assert "points:" not in err


def test_live_line_starts_after_a_few_seconds_and_shows_time_and_interval() -> None:
    from drillstring.cli.progress import LIVE_AFTER, LiveLine

    lines: list[str] = []
    clock = Clock()
    line = LiveLine(lines.append, "benchmark run", 6000.0, interval=5.0, clock=clock)
    clock.now += LIVE_AFTER - 1.0
    line(10.0, float("nan"))
    assert lines == []  # a short run stays silent
    clock.now += 1.0
    line(20.0, 0.012)
    clock.now += 1.0
    line(25.0, float("nan"))  # within the interval: no line; the last interval is kept
    clock.now += 5.0
    line(40.0, float("nan"))
    assert lines == [
        "benchmark run: t = 20.0 s simulated (of at most 6000 s), ROP and η known to ±1.2 %, "
        "3 s elapsed",
        "benchmark run: t = 40.0 s simulated (of at most 6000 s), ROP and η known to ±1.2 %, "
        "9 s elapsed",
    ]


def test_a_single_run_reports_its_simulated_time_between_kernel_pieces() -> None:
    """`drillstring.reporting`: a run reports a rising simulated time up to its end from the
    integrator's pieces and the runner's chunks, and nothing once the reporter is removed."""
    import drillstring as ds
    from drillstring import reporting

    seen: list[float] = []
    with reporting.reporting(lambda t, interval: seen.append(t)):
        result = ds.simulate("ast", duration=1000.0)  # 1.4e6 steps: 5 kernel pieces
    assert len(seen) >= 3 and seen == sorted(seen) and 0 < seen[-1] <= result.duration
    count = len(seen)
    ds.simulate("benchmark", duration=1.0)
    assert len(seen) == count
