"""Where a study's points run: this process or local worker processes (the `Runner` protocol,
also implemented by the Dask runner of `drillstring.studies.cluster`), and `background_map` and
`parallel_map`, plain function calls on local workers for the paper's report.

Local workers ignore SIGINT and SIGTERM (the parent decides: a SIGTERM to the whole process
group, as a container stop sends, stops the work as one to the parent does), are killed by the
parent when it stops, and end when their parent dies, however it dies (``PR_SET_PDEATHSIG`` on
Linux, and a thread that watches the parent process id everywhere). An error after a signal (a
pool broken because its workers were killed by someone else's signal) is the interruption
(`signal_of`).
"""

from __future__ import annotations

import ctypes
import functools
import gc
import os
import signal
import sys
import threading
import time as wallclock
from collections.abc import Callable, Collection, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from contextlib import contextmanager
from multiprocessing import get_all_start_methods, get_context
from typing import Any, Protocol, TypeVar

from drillstring import interrupt
from drillstring.errors import require
from drillstring.interrupt import Interrupted
from drillstring.physics.parameters import Parameters
from drillstring.simulation.runner import simulate
from drillstring.studies.ensemble import Ensemble, Replica, Segment
from drillstring.studies.points import Point, PointFunction, PointResult

#: seconds between checks for an interruption while points run, and between looks at points
#: that another study has claimed
POLL = 0.1
#: prctl option: signal a process when its parent dies (Linux)
PR_SET_PDEATHSIG = 1
#: mallopt options of glibc (malloc.h): the free memory kept at the top of the heap, and the
#: most allocations served by mmap of their own
M_TRIM_THRESHOLD = -1
M_MMAP_MAX = -4
#: tasks handed to each slot of a runner beyond the one it runs, so that a worker starts its
#: next point at once instead of waiting for the parent to commit the last one and claim more
PREFETCH = 1

#: what the function of `parallel_map` returns
Result = TypeVar("Result")
#: what a worker task gives for each of its points: a point's result, the `Ensemble` it goes on
#: as, or an ensemble's replica's `Segment`
Outcome = PointResult | Ensemble | Segment
#: a worker task: keys, point function (or an ensemble's replica,
#: `drillstring.studies.ensemble.Replica`), parameters and points
Chunk = tuple[list[str], PointFunction | Replica, Parameters, list[Point]]


def default_jobs() -> int:
    """All cores available to this process."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def run_chunk(
    function: PointFunction | Replica, params: Parameters, points: Sequence[Point]
) -> list[Outcome]:
    """One worker task: ``function`` at each of ``points`` (a point's result, the `Ensemble` it
    goes on as, or a replica's `Segment`)."""
    return [function(point, params) for point in points]


def _worker_init(parent: int) -> None:
    """Initializer of a local worker process: SIGINT and SIGTERM ignored (the parent decides
    and kills its workers when it stops; a forked worker inherits the parent's handlers), and
    it dies with its parent."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    interrupt.clear()
    # the imported package, numba, SciPy and xarray are permanent: the cyclic garbage collector
    # no longer walks their objects (a full collection took 0.1 s of a worker)
    gc.freeze()
    _reuse_freed_memory()
    if sys.platform.startswith("linux"):
        ctypes.CDLL(None).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    threading.Thread(
        target=_exit_with_parent, args=(parent,), name="drillstring-parent-watch", daemon=True
    ).start()


@functools.cache
def _load_kernel() -> None:
    """Load the compiled kernel into this process once, before workers fork from it: they
    inherit it instead of each loading it from numba's cache at its first point (0.3-0.6 s of
    every worker of every pool). A run of a few steps of the benchmark model."""
    simulate("benchmark", duration=0.01)


def _reuse_freed_memory() -> None:
    """Let this worker's C heap keep the memory it frees and serve later allocations from it
    (glibc; elsewhere nothing changes). Every point allocates its records anew (up to a few
    hundred MB for a long one) and each analysis between its chunks allocates temporaries of
    the records' length: from mmap of their own (the default for large blocks), each block is
    returned on release and its pages are faulted in and zeroed by the operating system again
    for the next."""
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):  # pragma: no cover - not glibc
        return
    mallopt(M_MMAP_MAX, 0)
    mallopt(M_TRIM_THRESHOLD, 2**31 - 1)


def _exit_with_parent(parent: int) -> None:
    """End this worker as soon as its parent ``parent`` is gone (also if it died before
    PR_SET_PDEATHSIG was set, and where that does not exist)."""
    while os.getppid() == parent:
        wallclock.sleep(0.5)
    os._exit(1)


class Runner(Protocol):
    slots: int  #: tasks run at once
    prefetch: int  #: tasks handed out beyond those (queued where they will run)

    def submit(self, chunk: Chunk) -> Any: ...

    def wait(self, futures: Collection[Any], timeout: float) -> set[Any]: ...

    def close(self, futures: Collection[Any], stop: bool) -> None: ...


class InProcess:
    """Points in this process, one task at a time (an interruption raises from `submit`)."""

    slots = 1
    prefetch = 0  # a task runs when submitted

    def submit(self, chunk: Chunk) -> Future[list[Outcome]]:
        future: Future[list[Outcome]] = Future()
        future.set_result(run_chunk(*chunk[1:]))
        return future

    def wait(self, futures: Collection[Any], timeout: float) -> set[Any]:
        return set(futures)

    def close(self, futures: Collection[Any], stop: bool) -> None:
        pass


class LocalPool:
    """Points on ``jobs`` local worker processes (see `_worker_init`)."""

    def __init__(self, jobs: int) -> None:
        # fork: workers inherit the imported package and need no `if __name__ == "__main__"`
        method = "fork" if "fork" in get_all_start_methods() else "spawn"
        if method == "fork":
            _load_kernel()
        self.slots = jobs
        self.prefetch = PREFETCH * jobs
        self.pool = ProcessPoolExecutor(
            max_workers=jobs,
            mp_context=get_context(method),
            initializer=_worker_init,
            initargs=(os.getpid(),),
        )
        self.pool.submit(int).result()  # fork the workers now, before any thread of ours starts

    def submit(self, chunk: Chunk) -> Future[list[Outcome]]:
        return self.pool.submit(run_chunk, *chunk[1:])

    def wait(self, futures: Collection[Any], timeout: float) -> set[Any]:
        return set(wait(futures, timeout, FIRST_COMPLETED).done)

    def close(self, futures: Collection[Any], stop: bool) -> None:
        """Shut the pool down; with ``stop`` kill the workers first (they ignore SIGTERM), not
        waiting for the points they run."""
        processes = list(self.pool._processes.values()) if stop else []  # no public API
        for process in processes:
            process.kill()
        self.pool.shutdown(wait=not stop, cancel_futures=True)
        for process in processes:
            process.join(5.0)


def signal_of(error: BaseException) -> int | None:
    """The signal behind ``error``: an `Interrupted`'s, SIGINT for a KeyboardInterrupt, the
    signal received before any other error (e.g. `BrokenProcessPool`: the workers got the
    process group's SIGTERM); None for an error without a signal."""
    if isinstance(error, Interrupted):
        return error.signum
    if isinstance(error, KeyboardInterrupt):
        return signal.SIGINT
    if isinstance(error, Exception):
        return interrupt.requested()
    return None


@contextmanager
def background_map(
    function: Callable[..., Result], arguments: Sequence[tuple[Any, ...]], jobs: int | None = None
) -> Iterator[Callable[..., list[Result]]]:
    """Start ``[function(*a) for a in arguments]`` on at most ``jobs`` local worker processes
    (default: all cores; those of `run_studies`, started here and ended when the context is
    left), in the order given, and yield ``results(start=0, stop=None)``, which waits for the
    results of tasks ``start`` to ``stop`` (a slice of ``arguments``) and returns them in order:
    this process can do other work while the workers compute, and use the first tasks' results
    while the others still run. With one job or at most one task no worker starts, and
    ``results`` computes the tasks up to ``stop`` itself (each once). ``function`` must be
    importable at module level and its results picklable. An interruption while waiting (see
    the module docstring) or any error leaving the context terminates the workers without
    waiting for their tasks; waiting raises `drillstring.interrupt.Interrupted` on an
    interruption."""
    jobs = default_jobs() if jobs is None else jobs
    require(isinstance(jobs, int) and jobs >= 1, "jobs", jobs, "", "must be an integer >= 1")
    if jobs == 1 or len(arguments) <= 1:
        done: list[Result] = []

        def computed(start: int = 0, stop: int | None = None) -> list[Result]:
            for a in arguments[len(done) : stop]:
                done.append(function(*a))
            return done[start:stop]

        yield computed
        return
    runner = LocalPool(min(jobs, len(arguments)))
    futures = [runner.pool.submit(function, *a) for a in arguments]

    def results(start: int = 0, stop: int | None = None) -> list[Result]:
        chosen = futures[start:stop]
        running = set(chosen)
        while running:
            interrupt.check()
            running = wait(running, POLL, FIRST_COMPLETED).not_done
        try:
            return [future.result() for future in chosen]
        except Exception as error:
            signum = signal_of(error)
            if signum is None:
                raise
            raise Interrupted(signum) from None

    stop = True
    try:
        yield results
        stop = False
    finally:
        runner.close(futures, stop)


def parallel_map(
    function: Callable[..., Result], arguments: Sequence[tuple[Any, ...]], jobs: int | None = None
) -> list[Result]:
    """``[function(*a) for a in arguments]``, on at most ``jobs`` local worker processes
    (default: all cores) unless one job or one task needs none (`background_map`, waited for at
    once). An interruption (see the module docstring) terminates the workers and raises
    `drillstring.interrupt.Interrupted`."""
    with background_map(function, arguments, jobs) as results:
        return results()
