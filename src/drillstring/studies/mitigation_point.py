"""The point function of the mitigation study "AST or soft-speed?" (`drillstring.studies.
mitigation`, docs/studies.md): a rig's point on one of the strategies' top drives, for a fixed
simulated time. The study's definition, run and summary live in `drillstring.studies.mitigation`,
so that a change there never invalidates the stored points."""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, replace
from functools import partial
from pathlib import Path
from typing import Any, ClassVar

from drillstring.errors import InputError, as_float, require
from drillstring.numerics.integrator import SolverSettings
from drillstring.physics.controllers import ImpedanceDrive, PIDrive, SoftSpeed, TopDrive
from drillstring.physics.drive import SpeedSchedule
from drillstring.physics.formations import Formation
from drillstring.physics.schedule import Schedule
from drillstring.physics.schedule_file import load_schedule
from drillstring.physics.top_drive import rig_context
from drillstring.simulation.phases import OPERATION_MEASURES
from drillstring.simulation.problem import Problem
from drillstring.simulation.rigs import RigSetup
from drillstring.simulation.runner import SimulationResult, solve
from drillstring.studies.ensemble import Ensemble
from drillstring.studies.points import (
    MEASURES,
    RIG_POINT_MEASURES,
    Point,
    PointResult,
    RigSimulation,
    run_point,
)

#: top-drive inertia J_td of the controlled strategies [kg m^2]: a mid-size top drive's rotor
#: and gearbox referred to the string
DRIVE_INERTIA = 2000.0
#: the stiff PI drive's proportional gain k_p as a multiple of the top pipe's characteristic
#: impedance zeta: it reflects torsional waves almost as the ideal drive does (|r| ~ 0.98)
STIFF_FACTOR = 100.0
#: simulated time of a mitigation point [s]: about six cycles of the first torsional mode of the
#: 3000 m examples (period ~6.2 s); the measures are those of the run's averaging window
MITIGATION_DURATION = 40.0
#: the top drives of the strategies (`drillstring.studies.points.STRATEGIES`)
DRIVES = ("ideal", "stiff_pi", "soft_speed", "impedance")


def strategy_drives(rig: RigSetup, J_td: float = DRIVE_INERTIA) -> tuple[tuple[str, Any], ...]:
    """The drives of `DRIVES` on ``rig`` as (name, drive) pairs (docs/theory.md §4.6): ideal
    (None), ``stiff_pi`` (a `PIDrive` of inertia ``J_td`` [kg m^2] with k_p = `STIFF_FACTOR`
    zeta and soft-speed's integral gain k_i = J_td omega_1^2), ``soft_speed`` (`SoftSpeed`, a = 1,
    tuned to the first torsional mode) and ``impedance`` (`ImpedanceDrive` with its defaults);
    zeta is the top pipe's impedance and omega_1 the string's first torsional frequency with the
    top held and the tool locked (`drillstring.physics.top_drive.rig_context`)."""
    soft = SoftSpeed(J_td=J_td)  # J_td checked here
    context = rig_context(rig.rig, rig.discretisation.resolved(rig.rig), tool=False)
    assert context.zeta is not None, "a rig has a pipe"
    stiff = PIDrive(J_td=J_td, k_p=STIFF_FACTOR * context.zeta, k_i=J_td * context.omega_1**2)
    impedance = ImpedanceDrive()
    return (("ideal", None), ("stiff_pi", stiff), ("soft_speed", soft), ("impedance", impedance))


def study_schedule(
    schedule: Schedule | SpeedSchedule | str | Path | None,
) -> tuple[tuple[tuple[float, float], ...], tuple[Formation, ...], float | None]:
    """The operation of a mitigation study from ``schedule`` (a `Schedule`, its file's path, a
    `SpeedSchedule` or None): its speed as (time [s], speed / its first speed) pairs, the shape
    every point follows from its own Omega0 (`scaled_schedule`; () for a constant speed), its
    formations and the bit's depth at t = 0 [m] (None: the rig's). `InputError` for anything
    else and for an axial set-point (the study's W0 is its axis)."""
    if isinstance(schedule, str | Path):
        schedule = load_schedule(schedule)
    if isinstance(schedule, SpeedSchedule):
        schedule = Schedule(speed=schedule)
    if schedule is None:
        return (), (), None
    if not isinstance(schedule, Schedule):
        raise InputError(
            f"schedule = {schedule!r} is invalid: give a drillstring.physics.schedule.Schedule, "
            "a schedule file's path or a drillstring.physics.drive.SpeedSchedule"
        )
    if schedule.axial is not None:
        raise InputError(
            f"schedule: its axial set-point ({schedule.axial.quantity}) is invalid in a "
            "mitigation study: its W0 is the study's axis; give the speed and the formations"
        )
    speed = schedule.speed
    shape = (
        ()
        if speed is None
        else tuple(
            (float(t), float(w / speed.speeds[0]))
            for t, w in zip(speed.times, speed.speeds, strict=True)
        )
    )
    return shape, schedule.formations, schedule.bit_depth


def scaled_schedule(shape: tuple[tuple[float, float], ...], Omega0: float) -> SpeedSchedule:
    """The `SpeedSchedule` of ``shape`` (`study_schedule`) starting at ``Omega0`` [rad/s]."""
    return SpeedSchedule(tuple(t for t, _ in shape), tuple(Omega0 * f for _, f in shape))


def scheduled_problem(problem: Problem, schedule: Schedule) -> Problem:
    """``problem`` going through the operation ``schedule`` (docs/schedules.md)."""
    return replace(problem, schedule=schedule)


def solve_on_schedule(
    problem: Problem, schedule: Schedule, settings: SolverSettings | None = None
) -> SimulationResult:
    """`solve` ``problem`` on ``schedule`` (`scheduled_problem`)."""
    return solve(scheduled_problem(problem, schedule), settings=settings)


def operation_values(result: SimulationResult) -> dict[str, float]:
    """The whole run's measures of an operation (`OPERATION_MEASURES`: peak surface torque and
    weight on bit, stalls)."""
    return result.operation_measures.values()


def describe(drive: TopDrive | None) -> dict[str, Any] | None:
    """A drive as JSON-ready data: its control's name and constants (SI); None: the ideal."""
    return None if drive is None else {"control": drive.name, **asdict(drive)}


@dataclass(frozen=True)
class MitigationSimulation(RigSimulation):
    """`RigSimulation` of a point on the top drive that the point names (``point.drive``, a
    name of ``drives``), for exactly ``duration`` [s] of simulated time, its set-point
    following ``speed_schedule`` from the point's Omega0 (`study_schedule`; () for a constant
    speed) through the ``formations`` (from ``bit_depth``; () for the rig's rock). The rig's
    own ``[top_drive]`` control is dropped: each strategy's drive replaces it (the ideal one
    too). Beside the rig's measures it stores the whole run's of an operation
    (`OPERATION_MEASURES`: peak surface torque and weight on bit, stalls)."""

    duration: float = MITIGATION_DURATION
    drives: tuple[tuple[str, Any], ...] = ()  #: (name, drive or None for the ideal one)
    #: (time [s], speed / first speed) of the set-point (`study_schedule`); (): constant
    speed_schedule: tuple[tuple[float, float], ...] = ()
    formations: tuple[Formation, ...] = ()  #: the rock by depth (): the rig's
    bit_depth: float | None = None  #: the bit's depth at t = 0 [m] (None: the rig's)

    name: ClassVar[str] = "mitigation"
    measures: ClassVar[dict[str, tuple[str, str]]] = (
        MEASURES | RIG_POINT_MEASURES | OPERATION_MEASURES
    )

    def __post_init__(self) -> None:
        super().__post_init__()
        assert self.rig is not None, "checked by RigSimulation"
        object.__setattr__(self, "rig", replace(self.rig, rig=replace(self.rig.rig, drive=None)))
        number = as_float("duration", self.duration, "s")
        require(
            math.isfinite(number) and number > 0,
            "duration",
            self.duration,
            "s",
            "must be a finite number > 0",
        )
        object.__setattr__(self, "duration", number)
        shape = tuple((float(t), float(f)) for t, f in self.speed_schedule)
        if shape:
            scaled_schedule(shape, 1.0)  # (InputError for a bad table)
        object.__setattr__(self, "speed_schedule", shape)

    def drive_of(self, point: Point) -> TopDrive | None:
        """The top drive that ``point`` names (None: the ideal one); `InputError` for a name
        that is not one of ``drives``."""
        drives = dict(self.drives)
        if point.drive not in drives:
            raise InputError(
                f"drive = {point.drive!r} is invalid for this mitigation study: choose from "
                f"{', '.join(drives)}"
            )
        drive: TopDrive | None = drives[point.drive]
        return drive

    def schedule_of(self, point: Point) -> Schedule | None:
        """The operation of ``point``: the speed schedule from its Omega0, the formations
        (None: a constant speed in the rig's rock)."""
        if not self.speed_schedule and not self.formations:
            return None
        assert point.Omega0 is not None, "a mitigation point has its speed"
        speed = scaled_schedule(self.speed_schedule, point.Omega0) if self.speed_schedule else None
        return Schedule(speed=speed, formations=self.formations, bit_depth=self.bit_depth)

    def __call__(self, point: Point, params: Any) -> PointResult | Ensemble:
        schedule = self.schedule_of(point)
        return run_point(
            point,
            params,
            self.settings,
            self.max_duration,
            self.perturbation,
            self.rig,
            drive=self.drive_of(point),
            duration=self.duration,
            solver=solve if schedule is None else partial(solve_on_schedule, schedule=schedule),
            more_measures=operation_values,
        )

    def provenance(self) -> dict[str, Any]:
        return {
            **super().provenance(),
            "duration_s": self.duration,
            "drives": json.dumps({k: describe(v) for k, v in self.drives}, sort_keys=True),
            "speed_schedule": json.dumps([list(row) for row in self.speed_schedule]),
            "formations": json.dumps([asdict(f) for f in self.formations], sort_keys=True),
        }
