"""Execution of studies: points run in this process, on local worker processes
(`drillstring.studies.runners`) or on a Dask cluster (`drillstring.studies.cluster`), each
claimed in the store before it runs and committed to it the moment it finishes.

Interruption: a study stops at once on SIGINT or SIGTERM (with
`drillstring.interrupt.handle_signals` active, checked between points and, by the integrator,
between bounded pieces of the kernel) or on a KeyboardInterrupt: local workers are terminated
without waiting for their points, Dask futures are cancelled, no interrupted point is stored,
and `run_studies` raises `drillstring.interrupt.Interrupted` with the number of the study's
points kept in the store. Local workers ignore SIGINT and SIGTERM and die with their parent
(`drillstring.studies.runners`); an error after a signal (a pool broken because its workers
were killed by someone else's signal) is the interruption, with the same count of kept points.
Every commit to the store is noted (`drillstring.interrupt.note_points`) so that the command
line can say what was kept however it ends.
"""

from __future__ import annotations

import math
import time as wallclock
from collections import deque
from collections.abc import Callable, Sequence
from contextlib import nullcontext
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import xarray as xr

from drillstring import interrupt
from drillstring.errors import require
from drillstring.interrupt import Interrupted
from drillstring.studies.cluster import SCHEDULER_TIMEOUT, DaskCluster, check_scheduler
from drillstring.studies.datasets import assemble
from drillstring.studies.definitions import Study, design_study, sweep_study
from drillstring.studies.ensemble import Combined, Ensemble, Segment, advance
from drillstring.studies.points import Point, PointResult, ensemble_result
from drillstring.studies.runners import (
    POLL,
    Chunk,
    InProcess,
    LocalPool,
    Runner,
    default_jobs,
    signal_of,
)
from drillstring.studies.store import Store


@dataclass
class StudyOutcome:
    """Datasets of the studies run together, and what the run did."""

    datasets: list[xr.Dataset]
    computed: int  #: points computed by this run
    reused: int  #: points found in the store (also those another study finished meanwhile)
    wall_time: float  #: [s]


#: called after each point with (point, result, reused) in the parent process
OnPoint = Callable[[Point, PointResult, bool], None]
#: the points of a run by key: (the canonical point, its study)
Tasks = dict[str, tuple[Point, Study]]


def _chunks(keys: Sequence[str], tasks: Tasks, slots: int) -> list[Chunk]:
    """Worker tasks for ``keys``: the points of each study in runs of at most its function's
    ``chunk`` points, and of no more than an even share of the study's points per slot."""
    by_study: dict[int, list[str]] = {}
    for key in keys:
        by_study.setdefault(id(tasks[key][1]), []).append(key)
    chunks: list[Chunk] = []
    for part_keys in by_study.values():
        study = tasks[part_keys[0]][1]
        size = max(1, min(study.function.chunk, math.ceil(len(part_keys) / slots)))
        for start in range(0, len(part_keys), size):
            part = part_keys[start : start + size]
            chunks.append((part, study.function, study.params, [tasks[k][0] for k in part]))
    return chunks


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
        #: points going on as ensembles: key -> (the ensemble, its round's segments so far)
        self.ensembles: dict[str, tuple[Ensemble, list[Segment | None]]] = {}
        #: the futures of replicas: future -> (key, replica)
        self.replicas: dict[Any, tuple[str, int]] = {}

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

    def _finished(
        self, runner: Runner, pending: dict[Any, list[str]], future: Any, keys: list[str]
    ) -> None:
        """Commit the points of a finished task, or spread those going on as ensembles into
        replica tasks (`_spread`); a finished replica joins its round (`_joined`)."""
        if future in self.replicas:
            key, index = self.replicas.pop(future)
            self._joined(runner, pending, key, index, future.result()[0])
            return
        done = []
        for key, outcome in zip(keys, future.result(), strict=True):
            if isinstance(outcome, Ensemble):
                self._spread(runner, pending, key, outcome)
            else:
                done.append((key, outcome))
        if done:
            self._commit(done)

    def _spread(
        self, runner: Runner, pending: dict[Any, list[str]], key: str, ensemble: Ensemble
    ) -> None:
        """Submit the next round of ``ensemble`` (the point ``key``), one task per replica."""
        point, study = self.tasks[key]
        self.ensembles[key] = (ensemble, [None] * len(ensemble.next_round))
        for index, replica in enumerate(ensemble.next_round):
            name = f"{key}-replica-{len(ensemble.members) + index}"
            future = runner.submit(([name], replica, study.params, [point]))
            pending[future] = [name]
            self.replicas[future] = (key, index)

    def _joined(
        self,
        runner: Runner,
        pending: dict[Any, list[str]],
        key: str,
        index: int,
        segment: Segment,
    ) -> None:
        """A replica's ``segment`` in its round; with the round complete, the next round or
        the point's result (committed)."""
        ensemble, segments = self.ensembles[key]
        segments[index] = segment
        if any(s is None for s in segments):
            return
        del self.ensembles[key]
        outcome = advance(ensemble, [s for s in segments if s is not None])
        if isinstance(outcome, Combined):
            self._commit([(key, ensemble_result(outcome))])
        else:
            self._spread(runner, pending, key, outcome)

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

    def run(self, runner: Runner, missing: list[str]) -> None:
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
                            self._finished(runner, pending, future, pending.pop(future))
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
        Address of a Dask distributed scheduler to run on instead: ``tcp://HOST:PORT`` or an
        ``inproc://`` address of a scheduler in this process
        (`drillstring.studies.cluster.SCHEMES`); it is reached, and has a worker, before the
        store is opened.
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
        any point runs (and, for a scheduler, before any file is made).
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
        check_scheduler(scheduler)
    start = wallclock.perf_counter()
    wanted: Tasks = {}
    for study in studies:
        for grid in study.grids:
            for point in grid.points():
                wanted.setdefault(study.key(point), (study.canonical(point), study))
    # the cluster first: an unreachable scheduler, or one without workers, leaves no file
    cluster = DaskCluster(scheduler, scheduler_timeout) if scheduler is not None else None
    db = store if store is None or isinstance(store, Store) else None
    own_store = db is not store
    try:
        if own_store:
            db = Store(Path(str(store)))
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
            runner = cluster if cluster is not None else _local_runner(missing, wanted, jobs)
            cluster = None
            run.run(runner, missing)  # (which closes the runner)
    except BaseException as stop:
        signum = signal_of(stop)
        if signum is None:
            raise
        kept = db.count(list(wanted)) if db is not None else 0
        if db is not None:
            interrupt.note_points(kept, db.path)
        raise Interrupted(
            signum, kept=kept, store=str(db.path) if db is not None else None
        ) from None
    finally:
        if cluster is not None:
            cluster.close([], stop=False)
        if own_store and db is not None:
            db.close()
    datasets = [assemble(study, results) for study in studies]
    return StudyOutcome(
        datasets, run.computed, len(wanted) - run.computed, wallclock.perf_counter() - start
    )


def _local_runner(missing: list[str], tasks: Tasks, jobs: int) -> Runner:
    """This process for one job or one task, else a pool of at most ``jobs`` local workers (all
    of them for a study whose points can spread into ensembles of replicas)."""
    tasks_needed = len(_chunks(missing, tasks, jobs))
    spreads = any(
        math.isfinite(getattr(study.function, "ensemble", math.inf)) for _, study in tasks.values()
    )
    if jobs == 1 or (tasks_needed == 1 and not spreads):
        return InProcess()
    return LocalPool(jobs if spreads else min(jobs, tasks_needed))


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
