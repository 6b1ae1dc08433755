"""Execution of studies: points run in this process, on local worker processes or on a Dask
cluster, every finished point committed to the store at once."""

from __future__ import annotations

import math
import os
import time as wallclock
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass
from multiprocessing import get_all_start_methods, get_context
from pathlib import Path
from typing import Any

import xarray as xr

from drillstring.errors import require
from drillstring.physics.parameters import Parameters

from drillstring.studies.points import (Point, PointFunction, PointResult)
from drillstring.studies.definitions import (Study, design_study, sweep_study)
from drillstring.studies.datasets import assemble
from drillstring.studies.store import Store


# ------------------------------------------------------------------------------------------
# Execution


@dataclass
class StudyOutcome:
    """Datasets of the studies run together, and what the run did."""

    datasets: list[xr.Dataset]
    computed: int  #: points computed by this run
    reused: int  #: points found in the store
    wall_time: float  #: [s]


#: called after each point with (point, result, reused) in the parent process
OnPoint = Callable[[Point, PointResult, bool], None]


def default_jobs() -> int:
    """All cores available to this process."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def _run_chunk(function: PointFunction, params: Parameters,
               points: Sequence[Point]) -> list[PointResult]:
    """One worker task: ``function`` at each of ``points``."""
    return [function(point, params) for point in points]


def _chunks(tasks: dict[str, tuple[Point, Study]], jobs: int
            ) -> list[tuple[list[str], PointFunction, Parameters, list[Point]]]:
    """Worker tasks: the points of each study in runs of at most its function's ``chunk``
    points, and of no more than an even share of the study's points per worker."""
    by_study: dict[int, list[str]] = {}
    for key, (_, study) in tasks.items():
        by_study.setdefault(id(study), []).append(key)
    chunks = []
    for keys in by_study.values():
        study = tasks[keys[0]][1]
        size = max(1, min(study.function.chunk, math.ceil(len(keys) / jobs)))
        for start in range(0, len(keys), size):
            part = keys[start:start + size]
            chunks.append((part, study.function, study.params, [tasks[k][0] for k in part]))
    return chunks


def _execute(tasks: dict[str, tuple[Point, Study]], jobs: int, scheduler: str | None
             ) -> Iterable[list[tuple[str, PointResult]]]:
    """Yield the (key, result) pairs of each task of `_chunks` as it finishes: in this process
    (jobs = 1), on a local process pool, or on the Dask cluster at ``scheduler``. Workers load
    the compiled kernel from numba's on-disk cache (kernel functions use cache=True), so no
    point recompiles it."""
    if not tasks:
        return
    if scheduler is not None:
        from dask.distributed import Client
        from dask.distributed import as_completed as dask_completed

        with Client(scheduler) as client:
            workers = max(1, sum(client.nthreads().values()))
            futures = {client.submit(_run_chunk, function, params, points,
                                     key=f"drillstring-points-{keys[0]}"): keys
                       for keys, function, params, points in _chunks(tasks, workers)}
            for future in dask_completed(futures):
                yield list(zip(futures[future], future.result()))
        return
    chunks = _chunks(tasks, jobs)
    if jobs == 1 or len(chunks) == 1:
        for keys, function, params, points in chunks:
            yield list(zip(keys, _run_chunk(function, params, points)))
        return
    # fork: workers inherit the imported package and need no `if __name__ == "__main__"` guard
    method = "fork" if "fork" in get_all_start_methods() else "spawn"
    pool = ProcessPoolExecutor(max_workers=min(jobs, len(chunks)), mp_context=get_context(method))
    try:
        pending = {pool.submit(_run_chunk, function, params, points): keys
                   for keys, function, params, points in chunks}
        for future in as_completed(pending):
            yield list(zip(pending[future], future.result()))
    finally:  # on Ctrl-C or an early stop, drop the points not started yet
        pool.shutdown(wait=True, cancel_futures=True)


def run_studies(studies: Sequence[Study], store: Store | str | Path | None = None,
                jobs: int | None = None, scheduler: str | None = None,
                on_point: OnPoint | None = None,
                on_start: Callable[[int, int], None] | None = None) -> StudyOutcome:
    """Run ``studies`` together (one pool for all their points) and assemble their datasets.

    ``store``: a `Store` or the path of its SQLite file (None: no store, nothing is kept).
    ``jobs``: local worker processes (default: all cores); ``scheduler``: address of a Dask
    distributed scheduler to run on instead. ``on_start(total, reused)`` is called once the
    work is known, ``on_point`` after every point. Invalid inputs raise `InputError` before any
    point runs."""
    jobs = default_jobs() if jobs is None else jobs
    require(isinstance(jobs, int) and jobs >= 1, "jobs", jobs, "", "must be an integer >= 1")
    start = wallclock.perf_counter()
    wanted: dict[str, tuple[Point, Study]] = {}
    for study in studies:
        for grid in study.grids:
            for point in grid.points():
                wanted.setdefault(study.key(point), (study.canonical(point), study))
    own_store = store is not None and not isinstance(store, Store)
    db = Store(Path(store)) if own_store else store
    try:
        results = {k: PointResult.from_json(text)
                   for k, text in (db.get_many(list(wanted)) if db is not None else {}).items()}
        reused = len(results)
        if on_start is not None:
            on_start(len(wanted), reused)
        if on_point is not None:
            for key, result in results.items():
                on_point(wanted[key][0], result, True)
        missing = {k: v for k, v in wanted.items() if k not in results}
        for batch in _execute(missing, jobs, scheduler):
            if db is not None:
                db.put([(key, asdict(wanted[key][0]) | {"function": wanted[key][1].function.name},
                         result.status, result.as_json(), result.measures.get("wall_time"))
                        for key, result in batch])
            for key, result in batch:
                results[key] = result
                if on_point is not None:
                    on_point(wanted[key][0], result, False)
    finally:
        if own_store and db is not None:
            db.close()
    datasets = [assemble(study, results) for study in studies]
    return StudyOutcome(datasets, len(missing), reused, wallclock.perf_counter() - start)


def run_study(study: Study, **kwargs: Any) -> xr.Dataset:
    """Run one study (keyword arguments of `run_studies`) and return its dataset."""
    return run_studies([study], **kwargs).datasets[0]


def sweep(*, store: Store | str | Path | None = None, jobs: int | None = None,
          scheduler: str | None = None, on_point: OnPoint | None = None,
          **study: Any) -> xr.Dataset:
    """Run an operating-condition study (keyword arguments of `sweep_study`)."""
    return run_study(sweep_study(**study), store=store, jobs=jobs, scheduler=scheduler,
                     on_point=on_point)


def design(*, store: Store | str | Path | None = None, jobs: int | None = None,
           scheduler: str | None = None, on_point: OnPoint | None = None,
           **study: Any) -> xr.Dataset:
    """Run an AST design study (keyword arguments of `design_study`)."""
    return run_study(design_study(**study), store=store, jobs=jobs, scheduler=scheduler,
                     on_point=on_point)
