"""Execution of studies: points run in this process, on local worker processes or on a Dask
cluster, each claimed in the store before it runs and committed to it the moment it finishes.

Interruption: a study stops at once on SIGINT or SIGTERM (with
`drillstring.interrupt.handle_signals` active, checked between points and, by the integrator,
between bounded pieces of the kernel) or on a KeyboardInterrupt: local workers are terminated
without waiting for their points, Dask futures are cancelled, no interrupted point is stored,
and `run_studies` raises `drillstring.interrupt.Interrupted` with the number of the study's
points kept in the store. Local workers ignore SIGINT and SIGTERM (the parent decides: a SIGTERM
to the whole process group, as a container stop sends, stops the study as one to the parent
does), are killed by the parent when it stops, and end when their parent dies, however it dies
(``PR_SET_PDEATHSIG`` on Linux, and a thread that watches the parent process id everywhere). An
error after a signal (a pool broken because its workers were killed by someone else's signal)
is the interruption, with the same count of kept points. Every commit to the store is noted
(`drillstring.interrupt.note_points`) so that the command line can say what was kept however it
ends.
"""

from __future__ import annotations

import ctypes
import functools
import gc
import math
import os
import signal
import sys
import threading
import time as wallclock
from collections import deque
from collections.abc import Callable, Collection, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from contextlib import contextmanager, nullcontext
from dataclasses import asdict, dataclass
from multiprocessing import get_all_start_methods, get_context
from pathlib import Path
from typing import Any, Protocol, TypeVar

import xarray as xr

from drillstring import interrupt
from drillstring.errors import InputError, require
from drillstring.interrupt import Interrupted
from drillstring.physics.parameters import Parameters
from drillstring.simulation.runner import simulate
from drillstring.studies.datasets import assemble
from drillstring.studies.definitions import Study, design_study, sweep_study
from drillstring.studies.points import Point, PointFunction, PointResult
from drillstring.studies.store import Store

#: seconds between checks for an interruption while points run, and between looks at points
#: that another study has claimed
POLL = 0.1
#: seconds to wait for a Dask scheduler to answer before giving up
SCHEDULER_TIMEOUT = 5.0
#: seconds to wait for a Dask scheduler that answers to have a worker before giving up
WORKER_TIMEOUT = 30.0
#: prctl option: signal a process when its parent dies (Linux)
PR_SET_PDEATHSIG = 1
#: mallopt options of glibc (malloc.h): the free memory kept at the top of the heap, and the
#: most allocations served by mmap of their own
M_TRIM_THRESHOLD = -1
M_MMAP_MAX = -4
#: tasks handed to each slot of a runner beyond the one it runs, so that a worker starts its
#: next point at once instead of waiting for the parent to commit the last one and claim more
PREFETCH = 1


@dataclass
class StudyOutcome:
    """Datasets of the studies run together, and what the run did."""

    datasets: list[xr.Dataset]
    computed: int  #: points computed by this run
    reused: int  #: points found in the store (also those another study finished meanwhile)
    wall_time: float  #: [s]


#: what the function of `parallel_map` returns
Result = TypeVar("Result")

#: called after each point with (point, result, reused) in the parent process
OnPoint = Callable[[Point, PointResult, bool], None]

#: a worker task: keys, point function, parameters and points
Chunk = tuple[list[str], PointFunction, Parameters, list[Point]]
Tasks = dict[str, tuple[Point, Study]]


def default_jobs() -> int:
    """All cores available to this process."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def _run_chunk(
    function: PointFunction, params: Parameters, points: Sequence[Point]
) -> list[PointResult]:
    """One worker task: ``function`` at each of ``points``."""
    return [function(point, params) for point in points]


def _chunks(keys: Sequence[str], tasks: Tasks, slots: int) -> list[Chunk]:
    """Worker tasks for ``keys``: the points of each study in runs of at most its function's
    ``chunk`` points, and of no more than an even share of the study's points per slot."""
    by_study: dict[int, list[str]] = {}
    for key in keys:
        by_study.setdefault(id(tasks[key][1]), []).append(key)
    chunks = []
    for part_keys in by_study.values():
        study = tasks[part_keys[0]][1]
        size = max(1, min(study.function.chunk, math.ceil(len(part_keys) / slots)))
        for start in range(0, len(part_keys), size):
            part = part_keys[start : start + size]
            chunks.append((part, study.function, study.params, [tasks[k][0] for k in part]))
    return chunks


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


class _Runner(Protocol):
    slots: int  #: tasks run at once
    prefetch: int  #: tasks handed out beyond those (queued where they will run)

    def submit(self, chunk: Chunk) -> Any: ...

    def wait(self, futures: Collection[Any], timeout: float) -> set[Any]: ...

    def close(self, futures: Collection[Any], stop: bool) -> None: ...


class _InProcess:
    """Points in this process, one task at a time (an interruption raises from `submit`)."""

    slots = 1
    prefetch = 0  # a task runs when submitted

    def submit(self, chunk: Chunk) -> Future[list[PointResult]]:
        future: Future[list[PointResult]] = Future()
        future.set_result(_run_chunk(*chunk[1:]))
        return future

    def wait(self, futures: Collection[Any], timeout: float) -> set[Any]:
        return set(futures)

    def close(self, futures: Collection[Any], stop: bool) -> None:
        pass


class _LocalPool:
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

    def submit(self, chunk: Chunk) -> Future[list[PointResult]]:
        return self.pool.submit(_run_chunk, *chunk[1:])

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


def _check_scheduler(scheduler: str) -> None:
    """`InputError` unless ``scheduler`` is a well-formed Dask address."""
    from distributed.comm.addressing import parse_address, parse_host_port

    try:
        scheme, location = parse_address(scheduler)
        if scheme in ("tcp", "tls", "ws", "wss"):
            parse_host_port(location)
    except (TypeError, ValueError) as error:
        raise InputError(
            f"scheduler = {scheduler!r} is invalid: write the address of a Dask "
            f"scheduler, e.g. tcp://host:8786 ({error})"
        ) from None


class _Dask:
    """Points on the Dask cluster at ``scheduler`` (connecting within ``timeout`` s)."""

    def __init__(self, scheduler: str, timeout: float) -> None:
        from dask.distributed import Client

        try:
            self.client = Client(scheduler, timeout=timeout)
        except (OSError, TimeoutError) as error:
            raise InputError(
                f"scheduler = {scheduler!r}: no Dask scheduler answered within "
                f"{timeout:g} s ({error}); check the address or start one with "
                f"`dask scheduler`"
            ) from None
        self.slots = self._workers(scheduler)
        self.prefetch = PREFETCH * self.slots

    def _workers(self, scheduler: str) -> int:
        """The threads of the cluster's workers, once it has one; `InputError` if none joins
        within `WORKER_TIMEOUT` s (interruptible meanwhile)."""
        deadline = wallclock.monotonic() + WORKER_TIMEOUT
        while not (threads := int(sum(self.client.nthreads().values()))):
            if wallclock.monotonic() >= deadline:
                self.client.close()
                raise InputError(
                    f"scheduler = {scheduler!r}: the Dask scheduler answers but has no "
                    f"workers (none joined within {WORKER_TIMEOUT:g} s); start one with "
                    f"`dask worker {scheduler}`"
                )
            try:
                interrupt.check()
            except Interrupted:
                self.client.close()
                raise
            wallclock.sleep(POLL)
        return threads

    def submit(self, chunk: Chunk) -> Any:
        return self.client.submit(_run_chunk, *chunk[1:], key=f"drillstring-points-{chunk[0][0]}")

    def wait(self, futures: Collection[Any], timeout: float) -> set[Any]:
        from dask.distributed import wait as dask_wait

        try:
            return set(dask_wait(list(futures), timeout=timeout, return_when=FIRST_COMPLETED).done)
        except TimeoutError:
            return set()

    def close(self, futures: Collection[Any], stop: bool) -> None:
        if stop and futures:
            self.client.cancel(list(futures))
        self.client.close()


def _stored(db: Store, keys: list[str]) -> dict[str, PointResult]:
    """Verified results of those ``keys`` that ``db`` holds."""
    found = {}
    for key, data in db.get_many(keys).items():
        try:
            found[key] = PointResult.from_dict(data)
        except ValueError as error:
            raise db.damaged(f"the row of key {key[:16]}... is {error}") from None
    return found


class _Run:
    """The points of one `run_studies` call that are not stored yet: claimed chunk by chunk,
    run on ``runner``, committed as they finish; points claimed by another study are taken
    from the store when it has finished them, or claimed when its claim lapses."""

    def __init__(
        self,
        tasks: Tasks,
        results: dict[str, PointResult],
        db: Store | None,
        on_point: OnPoint | None,
    ) -> None:
        self.tasks, self.results, self.db, self.on_point = tasks, results, db, on_point
        self.computed = 0

    def _take(self, keys: list[str]) -> None:
        """Results another study stored meanwhile."""
        if self.db is None or not keys:
            return
        taken = _stored(self.db, keys)
        self.results.update(taken)
        self._note()
        for key, result in taken.items():
            if self.on_point is not None:
                self.on_point(self.tasks[key][0], result, True)

    def _commit(self, batch: list[tuple[str, PointResult]]) -> None:
        if interrupt.requested() is not None:
            # a point function that swallowed the interruption returns "error": never store it
            batch = [(key, result) for key, result in batch if result.status != "error"]
        rows = [
            (
                key,
                asdict(self.tasks[key][0]) | {"function": self.tasks[key][1].function.name},
                result.status,
                result.as_json(),
                result.measures.get("wall_time"),
            )
            for key, result in batch
        ]
        with interrupt.critical():  # the commit and its count go together
            if self.db is not None:
                self.db.put(rows)
            for key, result in batch:
                self.results[key] = result
                self.computed += 1
            self._note()
        for key, result in batch:
            if self.on_point is not None:
                self.on_point(self.tasks[key][0], result, False)

    def _note(self) -> None:
        """Note the study's points in the store (`drillstring.interrupt.note_points`)."""
        if self.db is not None:
            interrupt.note_points(len(self.results), self.db.path)

    def _claim(self, keys: list[str]) -> tuple[list[str], list[str]]:
        """(claimed, claimed by another study) of ``keys``; stored ones are taken."""
        if self.db is None:
            return list(keys), []
        claimed, stored = self.db.claim(keys)
        self._take(stored)
        return claimed, [k for k in keys if k not in claimed and k not in stored]

    def run(self, runner: _Runner, missing: list[str]) -> None:
        queue = deque(_chunks(missing, self.tasks, runner.slots))
        pending: dict[Any, list[str]] = {}
        waiting: list[str] = []
        stop = True
        try:
            with self.db.leases() if self.db is not None else nullcontext():
                while queue or pending or waiting:
                    interrupt.check()
                    while queue and len(pending) < runner.slots + runner.prefetch:
                        keys, function, params, _ = queue.popleft()
                        claimed, others = self._claim(keys)
                        waiting += others
                        if claimed:
                            chunk = (claimed, function, params, [self.tasks[k][0] for k in claimed])
                            pending[runner.submit(chunk)] = claimed
                    if pending:
                        for future in runner.wait(pending, POLL):
                            keys = pending.pop(future)
                            self._commit(list(zip(keys, future.result(), strict=True)))
                    elif waiting:
                        wallclock.sleep(POLL)
                        claimed, waiting = self._claim(waiting)
                        queue.extend(_chunks(claimed, self.tasks, runner.slots))
                stop = False
        finally:
            runner.close(pending, stop)


def run_studies(
    studies: Sequence[Study],
    store: Store | str | Path | None = None,
    jobs: int | None = None,
    scheduler: str | None = None,
    on_point: OnPoint | None = None,
    on_start: Callable[[int, int], None] | None = None,
    scheduler_timeout: float = SCHEDULER_TIMEOUT,
) -> StudyOutcome:
    """Run ``studies`` together (one pool for all their points) and assemble their datasets.

    Parameters
    ----------
    studies
        The studies (`sweep_study`, `design_study`, a stability study, ...).
    store
        A `Store` or the path of its SQLite file: finished points are kept and reused on a
        rerun; None: no store, nothing is kept.
    jobs
        Local worker processes, >= 1; None: all cores.
    scheduler
        Address of a Dask distributed scheduler to run on instead (``tcp://HOST:8786``).
    on_point
        Called after every point.
    on_start
        ``on_start(total, reused)``, called once the work is known.
    scheduler_timeout
        How long the scheduler may take to answer [s] (default 5 s).

    Returns
    -------
    StudyOutcome
        The datasets (one `xarray.Dataset` per study, in order) and the counts of points
        computed and reused.

    Raises
    ------
    InputError
        For invalid inputs (also a malformed or unreachable scheduler, a damaged store), before
        any point runs.
    drillstring.interrupt.Interrupted
        On an interruption (see the module docstring), with ``kept``, the study's points in
        the store, and ``store``, its path.
    """
    jobs = default_jobs() if jobs is None else jobs
    require(isinstance(jobs, int) and jobs >= 1, "jobs", jobs, "", "must be an integer >= 1")
    require(
        isinstance(scheduler_timeout, (int, float))
        and math.isfinite(scheduler_timeout)
        and scheduler_timeout > 0,
        "scheduler_timeout",
        scheduler_timeout,
        "s",
        "must be a finite number > 0",
    )
    if scheduler is not None:
        _check_scheduler(scheduler)
    start = wallclock.perf_counter()
    wanted: Tasks = {}
    for study in studies:
        for grid in study.grids:
            for point in grid.points():
                wanted.setdefault(study.key(point), (study.canonical(point), study))
    db = store if store is None or isinstance(store, Store) else Store(Path(store))
    own_store = db is not store
    try:
        results = _stored(db, list(wanted)) if db is not None else {}
        if on_start is not None:
            on_start(len(wanted), len(results))
        if on_point is not None:
            for key, result in results.items():
                on_point(wanted[key][0], result, True)
        missing = [k for k in wanted if k not in results]
        run = _Run(wanted, results, db, on_point)
        run._note()
        if missing:
            run.run(_runner(missing, wanted, jobs, scheduler, scheduler_timeout), missing)
    except BaseException as stop:
        signum = _signal_of(stop)
        if signum is None:
            raise
        kept = db.count(list(wanted)) if db is not None else 0
        if db is not None:
            interrupt.note_points(kept, db.path)
        raise Interrupted(
            signum, kept=kept, store=str(db.path) if db is not None else None
        ) from None
    finally:
        if own_store and db is not None:
            db.close()
    datasets = [assemble(study, results) for study in studies]
    return StudyOutcome(
        datasets, run.computed, len(wanted) - run.computed, wallclock.perf_counter() - start
    )


def _signal_of(error: BaseException) -> int | None:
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


def _runner(
    missing: list[str], tasks: Tasks, jobs: int, scheduler: str | None, timeout: float
) -> _Runner:
    """The Dask cluster at ``scheduler``; else this process for one job or one task, else a
    pool of at most ``jobs`` local workers."""
    if scheduler is not None:
        return _Dask(scheduler, timeout)
    tasks_needed = len(_chunks(missing, tasks, jobs))
    if jobs == 1 or tasks_needed == 1:
        return _InProcess()
    return _LocalPool(min(jobs, tasks_needed))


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
    runner = _LocalPool(min(jobs, len(arguments)))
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
            signum = _signal_of(error)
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


def run_study(study: Study, **kwargs: Any) -> xr.Dataset:
    """Run one study and return its dataset.

    Parameters
    ----------
    study
        The study (`sweep_study`, `design_study`, ...).
    **kwargs
        The keyword arguments of `run_studies`: ``store``, ``jobs``, ``scheduler``,
        ``on_point``, ``on_start``, ``scheduler_timeout``.

    Returns
    -------
    xarray.Dataset
        One variable per measure (ROP [m/s], efficiency [-], ... with their 95 % intervals)
        and a status, over the study's grid dimensions, with units and provenance attributes.
    """
    return run_studies([study], **kwargs).datasets[0]


def sweep(
    *,
    store: Store | str | Path | None = None,
    jobs: int | None = None,
    scheduler: str | None = None,
    on_point: OnPoint | None = None,
    **study: Any,
) -> xr.Dataset:
    """Define and run an operating-condition study: `sweep_study` then `run_study`.

    Parameters
    ----------
    store, jobs, scheduler, on_point
        As for `run_studies`.
    **study
        The keyword arguments of `sweep_study` (W0 [N], Omega0 [rad/s], inclinations [deg],
        ...).

    Returns
    -------
    xarray.Dataset
        The sweep dataset (as `run_study`).
    """
    return run_study(
        sweep_study(**study), store=store, jobs=jobs, scheduler=scheduler, on_point=on_point
    )


def design(
    *,
    store: Store | str | Path | None = None,
    jobs: int | None = None,
    scheduler: str | None = None,
    on_point: OnPoint | None = None,
    **study: Any,
) -> xr.Dataset:
    """Define and run an AST design study: `design_study` then `run_study`.

    Parameters
    ----------
    store, jobs, scheduler, on_point
        As for `run_studies`.
    **study
        The keyword arguments of `design_study` (lead_angle [deg], K_b [N/m], Omega0s
        [rad/s], ...).

    Returns
    -------
    xarray.Dataset
        The design dataset (as `run_study`).
    """
    return run_study(
        design_study(**study), store=store, jobs=jobs, scheduler=scheduler, on_point=on_point
    )
