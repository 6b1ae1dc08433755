"""The mitigation study "AST or soft-speed?" (docs/studies.md): on one rig and a grid of W0 x
Omega0, the strategies of `drillstring.studies.points.STRATEGIES` side by side — the ideal drive
with the AST locked, a stiff PI drive, a soft-speed drive, a torque-feedback (impedance) drive,
the AST free on the ideal drive and the AST free on the soft-speed drive — each point a fixed
run of the rig's multi-element model (`drillstring.studies.mitigation_point`), stored and
resumed like every study (`drillstring.studies.run_studies`), on local processes or Dask."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from drillstring.errors import InputError, closest_key_hint, require
from drillstring.numerics.integrator import SolverSettings
from drillstring.physics.conditions import RPM
from drillstring.physics.drive import SpeedSchedule
from drillstring.physics.rig_data import Rig
from drillstring.physics.schedule import Schedule
from drillstring.simulation.problem import Problem
from drillstring.simulation.rigs import RigSetup, as_rig_setup
from drillstring.studies.definitions import (
    Grid,
    Study,
    axis_values,
    rig_attrs,
    rig_inclination,
    rig_inputs,
    solver_settings,
)
from drillstring.studies.execution import OnPoint, run_study
from drillstring.studies.mitigation_point import (
    DRIVE_INERTIA,
    MITIGATION_DURATION,
    MitigationSimulation,
    scheduled_problem,
    strategy_drives,
    study_schedule,
)
from drillstring.studies.points import STRATEGIES, Point, point_problem
from drillstring.studies.store import Store

MITIGATION_DEFAULTS: dict[str, Any] = {
    "W0": (170e3, 250e3, 5),
    "Omega0": (40 * RPM, 120 * RPM, 5),
    "duration": MITIGATION_DURATION,
    "drive_inertia": DRIVE_INERTIA,
}
"""Defaults of `mitigation_study`: W0 170-250 kN (5 points) [N], Omega0 40-120 RPM (5 points)
[rad/s], 40 s of simulated time per point [s], a top-drive inertia of 2000 kg m^2; axes as
(start, stop, points)."""

STRATEGY_LABELS = {
    "ideal": "ideal drive, AST locked",
    "stiff_pi": "stiff PI drive, AST locked",
    "soft_speed": "soft-speed drive, AST locked",
    "impedance": "impedance drive, AST locked",
    "ast": "AST, ideal drive",
    "ast_soft_speed": "AST and soft-speed drive",
}
"""Legend text of each strategy of `drillstring.studies.points.STRATEGIES`."""


def _strategies(names: Sequence[str] | None, rig: RigSetup) -> tuple[str, ...]:
    """The strategies asked for (None: all, those without the AST for a rig without one)."""
    if names is None:
        return tuple(
            n for n in STRATEGIES if rig.rig.ast is not None or STRATEGIES[n][0] == "benchmark"
        )
    names = tuple(names)
    require(len(names) > 0, "strategies", list(names), "", "needs at least one strategy")
    for name in names:
        if name not in STRATEGIES:
            raise InputError(
                f"strategy = {name!r} is invalid: choose from {', '.join(STRATEGIES)}"
                + closest_key_hint(str(name), tuple(STRATEGIES))
            )
        if STRATEGIES[name][0] == "ast" and rig.rig.ast is None:
            raise InputError(
                f"strategy = {name!r} is invalid with rig '{rig.rig.name}': it has no AST "
                '(add a [[bha]] table with type = "ast")'
            )
    require(len(set(names)) == len(names), "strategies", list(names), "", "lists one twice")
    return names


def _setup(rig: object) -> RigSetup:
    """The `RigSetup` of ``rig`` (a `RigSetup`, a `Rig`, a rig file's path or a built-in
    example's name); `InputError` for anything else."""
    setup = as_rig_setup(rig, "rig")
    if setup is None:
        raise InputError(
            f"rig = {rig!r} is invalid: give a RigSetup, a Rig, a rig file's path or a built-in "
            "example's name (the mitigation study compares drives on a rig)"
        )
    return setup


def mitigation_study(
    rig: RigSetup | Rig | str | Path,
    *,
    W0: Sequence[float] | None = None,
    Omega0: Sequence[float] | None = None,
    strategies: Sequence[str] | None = None,
    duration: float = MITIGATION_DURATION,
    drive_inertia: float = DRIVE_INERTIA,
    settings: SolverSettings | None = None,
    schedule: Schedule | SpeedSchedule | str | Path | None = None,
) -> Study:
    """The mitigation study of ``rig`` (module docstring): every strategy at every point of the
    grid W0 x Omega0, each a run of exactly ``duration`` [s] from the perturbed steady state.

    Parameters
    ----------
    rig
        The rig (a `RigSetup`: the rig file's content and discretisation, a `Rig`, a rig
        file's path or a built-in example's name; docs/rigs.md). Its ``[top_drive]`` control,
        if any, is replaced by each strategy's drive.
    W0
        Weights on bit [N], each above the rig's wearflat force; None: 170-250 kN, 5 points
        (`MITIGATION_DEFAULTS`).
    Omega0
        Rotary speeds [rad/s], each > 0; None: 40-120 RPM, 5 points.
    strategies
        Names of `drillstring.studies.points.STRATEGIES`; None: all (those without the AST for
        a rig without one).
    duration
        Simulated time of every point [s], > 0 (default 40 s).
    drive_inertia
        Top-drive inertia J_td of the controlled drives [kg m^2], in (0, 1e6] (default 2000).
    settings
        Solver settings of every point; None: the defaults.
    schedule
        The operation every strategy goes through (a `Schedule`, a schedule file's path or a
        `SpeedSchedule`; docs/schedules.md): its speed set-point scaled at each point to start
        at the point's Omega0 (the schedule's speeds relative to its first) and its formations;
        an axial set-point is refused (W0 is the study's axis). None: a constant speed in the
        rig's rock. The whole run's measures of the operation (peak surface torque and weight
        on bit, stalls: docs/theory.md §5.1) are stored beside the others either way.

    Returns
    -------
    Study
        Of kind "mitigation", one grid over (strategy, W0, Omega0); run it with `run_study` (or
        `mitigation`, which does both).

    Raises
    ------
    InputError
        If an axis value, strategy or option is invalid.
    """
    rig = _setup(rig)
    params = rig_inputs(rig, None, None)
    names = _strategies(strategies, rig)
    W0s = tuple(W0) if W0 is not None else axis_values(*MITIGATION_DEFAULTS["W0"])
    Omega0s = tuple(Omega0) if Omega0 is not None else axis_values(*MITIGATION_DEFAULTS["Omega0"])
    shape, formations, bit_depth = study_schedule(schedule)
    function = MitigationSimulation(
        solver_settings(settings),
        rig=rig,
        duration=duration,
        drives=strategy_drives(rig, drive_inertia),
        speed_schedule=shape,
        formations=formations,
        bit_depth=bit_depth,
    )
    grid = Grid(
        (("strategy", names), ("W0", W0s), ("Omega0", Omega0s)),
        Point(inclination=rig_inclination(rig)),
    )
    return Study(
        "mitigation",
        (grid,),
        params,
        function,
        (*rig_attrs(rig), ("duration_s", function.duration), ("drive_inertia", drive_inertia)),
    )


def strategy_problem(
    rig: RigSetup | Rig | str | Path,
    strategy: str,
    W0: float | None = None,
    Omega0: float | None = None,
    **study: Any,
) -> Problem:
    """The `Problem` that the point of ``strategy`` at (``W0`` [N], ``Omega0`` [rad/s]; None:
    the rig's top drive) of a mitigation study solves, e.g. to look at its time response with
    `drillstring.solve` and `drillstring.plotting.responses.time_response`.

    Parameters
    ----------
    rig
        The rig, as for `mitigation_study`.
    strategy
        A name of `drillstring.studies.points.STRATEGIES`.
    W0, Omega0
        The operating point; None: the rig file's top drive.
    **study
        ``duration`` [s], ``drive_inertia`` [kg m^2], ``settings`` and ``schedule``, as for
        `mitigation_study`.

    Returns
    -------
    Problem
        The rig (its AST locked or free) on the strategy's top drive, for the study's duration;
        with a ``schedule``, on it (`scheduled_problem`).
    """
    setup = _setup(rig)
    top = setup.top_drive()
    chosen = mitigation_study(
        setup,
        W0=(top[0] if W0 is None else W0,),
        Omega0=(top[1] if Omega0 is None else Omega0,),
        strategies=(strategy,),
        **study,
    )
    (point,) = chosen.grids[0].points()
    function = chosen.function
    assert isinstance(function, MitigationSimulation), "the study's point function"
    problem = point_problem(
        chosen.canonical(point),
        chosen.params,
        function.max_duration,
        function.perturbation,
        function.rig,
        drive=function.drive_of(point),
        duration=function.duration,
    )
    schedule = function.schedule_of(chosen.canonical(point))
    return problem if schedule is None else scheduled_problem(problem, schedule)


def mitigation(
    rig: RigSetup | Rig | str | Path,
    *,
    store: Store | str | Path | None = None,
    jobs: int | None = None,
    scheduler: str | None = None,
    on_point: OnPoint | None = None,
    **study: Any,
) -> xr.Dataset:
    """Define and run a mitigation study: `mitigation_study` then `run_study`.

    Parameters
    ----------
    rig
        The rig, as for `mitigation_study`.
    store, jobs, scheduler, on_point
        As for `drillstring.studies.run_studies`.
    **study
        The keyword arguments of `mitigation_study` (W0 [N], Omega0 [rad/s], strategies,
        duration [s], drive_inertia [kg m^2], settings).

    Returns
    -------
    xarray.Dataset
        Dims strategy, W0, Omega0; the measures of a rig's point (ROP [m/s], efficiency,
        stick_slip_severity, surface_torque_min_N_m / max_N_m, ...) and the status.
    """
    return run_study(
        mitigation_study(rig, **study),
        store=store,
        jobs=jobs,
        scheduler=scheduler,
        on_point=on_point,
    )


@dataclass(frozen=True)
class StrategySummary:
    """One strategy over the grid of a mitigation dataset (SI units): means over its ok
    points."""

    strategy: str
    ok: int  #: points with status "ok"
    points: int
    rop: float  #: mean ROP [m/s]
    efficiency: float  #: mean efficiency [-]
    severity: float  #: mean stick-slip severity [-]
    severity_max: float  #: largest stick-slip severity [-]
    torque_range: float  #: mean surface-torque range, max - min [N m]
    torque_peak: float  #: largest surface torque [N m]
    best: int  #: points where its severity is the lowest of the strategies' (ties to each)
    #: over each whole run (docs/theory.md §5.1; nan in a dataset without them): the largest
    #: surface torque [N m], the mean number of stalls and their mean total length [s]
    run_torque_peak: float = math.nan
    stalls: float = math.nan
    stall_time: float = math.nan


def surface_torque_range(dataset: xr.Dataset) -> xr.DataArray:
    """Surface-torque range max - min [N m] of every point of a mitigation dataset."""
    return dataset["surface_torque_max_N_m"] - dataset["surface_torque_min_N_m"]


def strategy_summaries(dataset: xr.Dataset) -> list[StrategySummary]:
    """`StrategySummary` of every strategy of a mitigation dataset (failed points left out)."""
    ok = dataset["status"] == "ok"
    severity = dataset["stick_slip_severity"].where(ok)
    lowest = severity.min("strategy")
    torque = surface_torque_range(dataset).where(ok)

    def mean(values: xr.DataArray) -> float:
        data = values.values
        return float(np.nanmean(data)) if np.isfinite(data).any() else math.nan

    def largest(values: xr.DataArray) -> float:
        data = values.values
        return float(np.nanmax(data)) if np.isfinite(data).any() else math.nan

    found = []
    for name in dataset["strategy"].values:
        one = {"strategy": str(name)}
        here = ok.sel(one)
        found.append(
            StrategySummary(
                str(name),
                int(here.sum()),
                int(here.size),
                mean(dataset["rop"].sel(one).where(here)),
                mean(dataset["efficiency"].sel(one).where(here)),
                mean(severity.sel(one)),
                largest(severity.sel(one)),
                mean(torque.sel(one)),
                largest(dataset["surface_torque_max_N_m"].sel(one).where(here)),
                int((severity.sel(one) <= lowest).sum()),
                *(
                    reduce(dataset[key].sel(one).where(here)) if key in dataset else math.nan
                    for key, reduce in (
                        ("peak_surface_torque_N_m", largest),
                        ("stall_count", mean),
                        ("stall_time_s", mean),
                    )
                ),
            )
        )
    return found
