"""Interrupting a study: SIGINT and SIGTERM stop it promptly with exit
status 1, no interrupted point is stored, a rerun completes it with the results of an
uninterrupted run, and no worker process outlives its parent, however that dies."""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import textwrap
import time
from contextlib import closing
from pathlib import Path

import pytest
import xarray as xr

from drillstring import RPM, studies
from drillstring.interrupt import Interrupted

OPTIONS = dict(
    W0=tuple(165e3 + 2.5e3 * i for i in range(32)),
    Omega0=(80 * RPM,),
    inclinations=(0.0,),
    cases=("benchmark",),
    max_duration=200.0,
)

#: a study in a subprocess: argv store, jobs, "handled" (cooperative handling of SIGINT and
#: SIGTERM) or "default" (Python's own handlers: KeyboardInterrupt anywhere, also inside the
#: compiled kernel); on `Interrupted` prints the signal and what was kept, exits with its status
SCRIPT = textwrap.dedent(f"""
    import sys
    from drillstring import RPM, interrupt
    import drillstring.studies as studies
    store, jobs, mode = sys.argv[1], int(sys.argv[2]), sys.argv[3]
    study = studies.sweep_study(**{OPTIONS!r})
    try:
        if mode == "handled":
            with interrupt.handle_signals():
                studies.run_studies([study], store=store, jobs=jobs)
        else:
            studies.run_studies([study], store=store, jobs=jobs)
    except interrupt.Interrupted as stop:
        print(f"interrupted by {{stop.signum}}: {{stop.kept}} points kept in {{stop.store}}",
              flush=True)
        sys.exit(stop.exit_code)
""")
TOTAL = 33  # 32 W0 points + 1 Omega0 point (~15 ms each: the study outlasts the signal)


def _rows(store: Path) -> list[tuple[str, str, int]]:
    """(key, status, computations) of every stored point; empty while the store is created."""
    try:
        with closing(sqlite3.connect(f"file:{store}?mode=ro", uri=True)) as db:
            return db.execute("SELECT key, status, computations FROM points").fetchall()
    except sqlite3.Error:
        return []


def _default_signals() -> None:
    """In the child before exec: SIGINT and SIGTERM at their default dispositions, whatever
    the test process has set (a study's worker initializer ignores them)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _start(store: Path, jobs: int, mode: str) -> subprocess.Popen[str]:
    """The study in a subprocess, returned once it has stored two points (kernel loaded,
    points running)."""
    process = subprocess.Popen(
        [sys.executable, "-c", SCRIPT, str(store), str(jobs), mode],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        # the signals' default dispositions, as a shell gives them: an ignored SIGINT is
        # inherited across exec, and Python then installs no KeyboardInterrupt handler
        preexec_fn=_default_signals,
    )
    deadline = time.monotonic() + 240
    while len(_rows(store)) < 2 and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    assert process.poll() is None, process.communicate()
    return process


def _comparable(dataset: xr.Dataset) -> xr.Dataset:
    return dataset.drop_vars([v for v in dataset.data_vars if v.startswith("wall_time")])


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> xr.Dataset:
    """The dataset of the uninterrupted study."""
    return studies.sweep(jobs=1, store=tmp_path_factory.mktemp("ref") / "s.sqlite", **OPTIONS)


SLOW = pytest.mark.slow  # ~10 s each: the default run keeps one case of each feature


@pytest.mark.parametrize(
    "jobs, mode, signum",
    [
        (1, "default", signal.SIGINT),  # Ctrl-C inside the kernel: the poisoned point
        (2, "handled", signal.SIGTERM),
        pytest.param(1, "handled", signal.SIGINT, marks=SLOW),
        pytest.param(2, "handled", signal.SIGINT, marks=SLOW),
        pytest.param(2, "default", signal.SIGINT, marks=SLOW),
        pytest.param(1, "handled", signal.SIGTERM, marks=SLOW),
    ],
)
def test_signal_stops_a_study_and_the_rerun_completes_it(tmp_path, reference, jobs, mode, signum):
    store = tmp_path / "s.sqlite"
    process = _start(store, jobs, mode)
    time.sleep(0.01)  # inside a point (each ~15 ms, of which ~5 in the kernel)
    process.send_signal(signum)
    out, err = process.communicate(timeout=120)
    assert process.returncode == 1, err
    kept = _rows(store)
    assert out.strip() == f"interrupted by {int(signum)}: {len(kept)} points kept in {store}", err
    assert 2 <= len(kept) < TOTAL  # stopped before the end
    assert all(status != "error" for _, status, _ in kept), kept  # no poisoned point
    with closing(sqlite3.connect(store)) as db:
        assert db.execute("SELECT COUNT(*) FROM claims").fetchone()[0] == 0
    outcome = studies.run_studies([studies.sweep_study(**OPTIONS)], store=store, jobs=1)
    assert (outcome.computed, outcome.reused) == (TOTAL - len(kept), len(kept))
    assert all(n == 1 for _, _, n in _rows(store))  # nothing computed twice
    xr.testing.assert_identical(_comparable(outcome.datasets[0]), _comparable(reference))


def test_interruption_inside_a_point_is_no_error_point(monkeypatch):
    """Python's KeyboardInterrupt inside the compiled kernel comes out of numba as a
    SystemError: the point function raises `Interrupted`, it returns no "error" result."""
    try:
        raise SystemError(
            "CPUDispatcher(<function advance>) returned a result with an exception set"
        ) from KeyboardInterrupt()
    except SystemError as error:
        wrapped = error
    assert isinstance(studies.interruption(wrapped), Interrupted)
    assert studies.interruption(Interrupted(signal.SIGTERM)).signum == signal.SIGTERM
    assert studies.interruption(ValueError("a failing point")) is None

    def solve(*args: object, **kwargs: object) -> None:
        raise wrapped

    monkeypatch.setattr(studies.points, "solve", solve)
    with pytest.raises(Interrupted):
        studies.run_point(studies.Point())
    monkeypatch.setattr(studies.points, "solve", lambda *a, **k: 1 / 0)
    assert studies.run_point(studies.Point()).status == "error"  # a real failure is data


def _children(pid: int) -> list[int]:
    """Process ids whose parent is ``pid`` (from /proc)."""
    found = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                stat = Path(f"/proc/{entry}/stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                found.append(int(entry))
    return found


def _alive(pid: int) -> bool:
    """True for a process that exists and is no zombie."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state not in ("Z", "X")


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")
def test_workers_die_with_a_killed_parent(tmp_path, reference):
    store = tmp_path / "s.sqlite"
    process = _start(store, 2, "handled")
    workers = _children(process.pid)
    assert len(workers) == 2 and all(_alive(pid) for pid in workers)
    process.kill()
    process.wait()
    deadline = time.monotonic() + 10.0
    while any(_alive(pid) for pid in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not any(_alive(pid) for pid in workers)
    # the killed study's claims belong to a dead process: the rerun takes them over at once
    kept = len(_rows(store))
    outcome = studies.run_studies([studies.sweep_study(**OPTIONS)], store=store, jobs=2)
    assert (outcome.computed, outcome.reused) == (TOTAL - kept, kept)
    assert len(_rows(store)) == TOTAL and all(n == 1 for _, _, n in _rows(store))
    xr.testing.assert_identical(_comparable(outcome.datasets[0]), _comparable(reference))


ORPHAN = textwrap.dedent("""
    import os, threading, time
    from drillstring.studies.runners import _exit_with_parent
    child = os.fork()
    if child == 0:  # a worker without PR_SET_PDEATHSIG: only the watching thread ends it
        threading.Thread(target=_exit_with_parent, args=(os.getppid(),), daemon=True).start()
        time.sleep(60)
        os._exit(0)
    print(child, flush=True)
""")


@pytest.mark.skipif(
    not hasattr(os, "fork") or not Path("/proc/self/stat").exists(), reason="needs fork and /proc"
)
def test_parent_watch_ends_an_orphaned_worker():
    parent = subprocess.run(
        [sys.executable, "-c", ORPHAN], capture_output=True, text=True, check=True
    )
    child = int(parent.stdout)
    deadline = time.monotonic() + 10.0
    while _alive(child) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not _alive(child)
