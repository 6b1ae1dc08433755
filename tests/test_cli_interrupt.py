"""Real signals: SIGINT and SIGTERM stop a running ``drillstring`` command promptly with exit
status 1 and say what was kept.

A long simulation stops within seconds only because the integrator checks
`drillstring.interrupt.check` between bounded kernel chunks, and a study says how many points it
kept only because `drillstring.studies.run_studies` raises `Interrupted(kept=..., store=...)`:
the command line's part is to run every command inside `drillstring.interrupt.handle_signals`
and to turn `Interrupted` into the message and the exit status.
"""

from __future__ import annotations

import re
import signal
import sqlite3
import subprocess
import sys
import time
from collections.abc import Callable
from contextlib import closing
from pathlib import Path

import pytest

from cli_support import strict_json

#: time given to the command to start and to be inside its work [s]
RUNNING = 3.0
#: time within which an interrupted command must have ended [s] (a bounded kernel chunk)
PROMPT = 15.0


def _interrupt(
    args: list[str], signum: int, ready: Callable[[], bool] | None = None
) -> tuple[int, str, str]:
    """Status, stdout and stderr of ``drillstring ARGS`` sent ``signum`` after `RUNNING` s or,
    with ``ready``, once ``ready()`` (a loaded machine may take seconds to import and set up a
    study, and a signal then stops it before it has a store: "nothing kept")."""
    process = subprocess.Popen(
        [sys.executable, "-m", "drillstring.cli", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    if ready is None:
        time.sleep(RUNNING)
    else:
        deadline = time.monotonic() + 240
        while not ready() and process.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
    assert process.poll() is None, "the command ended before the signal"
    process.send_signal(signum)
    try:
        out, err = process.communicate(timeout=PROMPT)
    except subprocess.TimeoutExpired:
        process.kill()
        process.communicate()
        pytest.fail(f"not stopped within {PROMPT:g} s of {signal.Signals(signum).name}")
    return process.returncode, out, err


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_signal_stops_a_long_simulation(signum) -> None:
    status, out, err = _interrupt(
        # a fine step keeps the run going for tens of seconds however fast the kernel is
        ["simulate", "--model", "benchmark", "--duration", "2000", "--dt", "1e-5", "--json"],
        signum,
    )
    assert status == 1  # (0, 1 or 2 only)
    assert err == "drillstring: interrupted: nothing kept\n"
    assert strict_json(out) == {"status": "interrupted", "message": "interrupted: nothing kept"}


def _stored(store: Path) -> int:
    """Points in the study store ``store`` (0 while it is created)."""
    try:
        with closing(sqlite3.connect(f"file:{store}?mode=ro", uri=True)) as db:
            return int(db.execute("SELECT COUNT(*) FROM points").fetchone()[0])
    except sqlite3.Error:
        return 0


@pytest.mark.parametrize("jobs", ["1", "2"])
def test_sigint_stops_a_study_and_says_what_it_kept(tmp_path: Path, jobs) -> None:
    store = tmp_path / "store.sqlite"
    status, _, err = _interrupt(
        [
            "sweep",
            "--wob-axis",
            "160:225:27",
            "--rpm-axis",
            "30:150:25",
            "--inclinations",
            "0",
            "--cases",
            "benchmark",
            "--jobs",
            jobs,
            "--out",
            str(tmp_path / "s.nc"),
            "--store",
            str(store),
            "--quiet",
        ],
        signal.SIGINT,
        ready=lambda: _stored(store) > 0,
    )
    assert status == 1
    match = re.fullmatch(
        rf"drillstring: interrupted: (\d+) points kept in {re.escape(str(store))}"
        r", rerun to continue\n",
        err,
    )
    assert match is not None, err
    assert 1 <= int(match[1]) < 27 * 25  # stopped before the end
    assert not (tmp_path / "s.nc").exists()
