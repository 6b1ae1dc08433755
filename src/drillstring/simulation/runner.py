"""One simulation: `solve` takes a `Problem` (model, scenario, parameters, initial state,
stopping rule) and a method of `METHODS`, steps it until the limit cycle has settled (or for a
fixed duration) and returns a `SimulationResult` (trajectory, measures, `Status`, counters).
`solve` is the one way to run; `simulate` is its documented shortcut (keywords in, `Problem`
built, `solve` called), and `build_model` only builds a model (to inspect it, or to solve it
as ``solve(Problem(model))``). The methods are listed in
`drillstring.simulation.methods.METHODS`."""

from __future__ import annotations

import dataclasses
import hashlib
import inspect
import json
import math
import numbers
import time as wallclock
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field, replace
from functools import cached_property
from pathlib import Path
from typing import Any, Literal

import numpy as np

from drillstring import reporting
from drillstring._version import __version__
from drillstring.errors import InputError, closest_key_hint, renamed_key, require
from drillstring.numerics.counters import Counters
from drillstring.numerics.integrator import (
    MIN_STEPS_PER_PERIOD,
    SolverSettings,
    accurate_dt,
    default_dt,
    stability_limit,
)
from drillstring.numerics.nominal import INITIAL_PERTURBATION, NominalSolution, nominal_solution
from drillstring.physics.conditions import RPM, Scenario
from drillstring.physics.controllers import TopDrive
from drillstring.physics.drive import SpeedSchedule
from drillstring.physics.hoisting import AxialSchedule
from drillstring.physics.models import MODELS, Model, require_regular_mass, stiffest_frequency
from drillstring.physics.parameters import Parameters
from drillstring.physics.rig import Rig
from drillstring.physics.schedule import Schedule
from drillstring.physics.string_model import RigModel
from drillstring.simulation import phases
from drillstring.simulation.analysis import Trajectory
from drillstring.simulation.drive import drive_measures
from drillstring.simulation.measures import Measures
from drillstring.simulation.methods import DEFAULT_METHOD, get_method
from drillstring.simulation.operation import Operation, operation_of, schedule_summary
from drillstring.simulation.problem import CHUNK as CHUNK  # read by benchmarks/run.py
from drillstring.simulation.problem import CHUNK_GROWTH as CHUNK_GROWTH  # read by benchmarks/run.py
from drillstring.simulation.problem import (
    MAX_DURATION,
    Problem,
    StoppingRule,
    resolve_schedule,
    schedule_start,
)
from drillstring.simulation.records import RunRecords
from drillstring.simulation.rigs import RigSetup, as_rig_setup, rig_extras
from drillstring.simulation.statistics import Accuracy
from drillstring.simulation.status import (
    NOT_SETTLED_NOTE,
    SIMULATION_STATUSES,
    Status,
    status_of,
)

#: refuse runs longer than this many steps (about an hour of kernel time), or storing more
#: records or delay-history samples than this (about 1 GB)
MAX_STEPS = 1e10
MAX_RECORDS = 5e6

#: statuses of a run in order of precedence (see `status_of`); "ok" is the only valid one
STATUSES: tuple[str, ...] = tuple(s.value for s in SIMULATION_STATUSES)


@dataclass
class SimulationResult:
    """Time series, measures and status of one run (SI units), returned by `simulate` and
    `solve`; only a result whose `status` is `Status.OK` is valid (`ok`).

    Attributes
    ----------
    model
        The model that was simulated (its parameters and operating conditions).
    nominal
        The nominal drilling solution of the model (steady ROP V0 [m/s], eq. 32).
    settings
        The solver settings used.
    dt
        Step size [s].
    trajectory
        The recorded time series (`Trajectory`: time [s], bit velocity [m/s], bit speed
        [rad/s], WOB [N], TOB [N m], ...; spacing `SolverSettings.record_interval`).
    measures
        Averages over the settled window (`Measures`: ROP [m/s], efficiency [-], stick
        fraction [-], bit speed range [rad/s], limit-cycle period [s], their 95 % intervals).
    status
        The outcome (`Status`); `Status.OK` is the only valid one.
    counters
        Step counters of the method's stepper over the whole run (`Counters`: steps,
        uncertified, bouncing and backward steps, iterations, ...).
    diverged_at
        Simulated time at which the run diverged [s], or None.
    duration
        Simulated time [s].
    wall_time
        Wall-clock time of the run [s].
    history_capacity
        Delay-history samples held at the end [-].
    duration_request
        The requested fixed duration [s] (None: stop when settled).
    method
        Name of the method in `METHODS`.
    options
        The method's options (None: it takes none).
    accuracy
        Tolerance of the averages and the step rule used.
    rig
        The built rig when the problem's model is a rig (its extras enter `summary`), else
        None.
    schedule
        The operation that was run (`drillstring.physics.schedule.Schedule`: the set-points
        and the formations; None: one operating point in one rock).
    operation
        The phases of the run (`drillstring.simulation.operation.Operation`: the set-point
        phases from the schedule's breakpoints, the formation phases and the crossing times and
        depths); None for a diverged run without records.
    """

    model: Model
    nominal: NominalSolution
    settings: SolverSettings
    dt: float
    trajectory: Trajectory
    measures: Measures
    status: Status
    counters: Counters  #: the stepper's, over the whole run
    diverged_at: float | None
    duration: float
    wall_time: float
    history_capacity: int  #: delay-history samples held at the end [-]
    duration_request: float | None  #: the requested fixed duration (None: stop when settled)
    method: str = DEFAULT_METHOD  #: name of the method in `METHODS`
    options: Any = None  #: the method's options (None: it takes none)
    #: tolerance of the averages and the step rule used
    accuracy: Accuracy = field(default_factory=Accuracy)
    #: the built rig when the problem's model is a rig (its extras enter `summary`)
    rig: RigModel | None = None
    schedule: Schedule | None = None  #: the operation run (None: one point, one rock)
    operation: Operation | None = None  #: its phases and formation crossings

    @property
    def bit_depth(self) -> np.ndarray:
        """The bit's measured depth at the trajectory's times [m]: its depth at t = 0
        (`Operation.bit_depth`) advanced by its own axial displacement U_b(t) - U_b(0)."""
        U_b = self.model.bit_axial(self.trajectory.q)
        start = self.operation.bit_depth if self.operation is not None else 0.0
        depth: np.ndarray = start + (U_b - U_b[0])
        return depth

    @cached_property
    def operation_measures(self) -> phases.OperationMeasures:
        """The measures of the run's phases and of the whole run (`drillstring.simulation.
        phases`: peak surface torque and weight on bit, stalls, settle times) with the default
        rules; other rules or phases: `drillstring.simulation.phases.operation_measures`."""
        cut = self.operation.phases if self.operation is not None else None
        return phases.operation_measures(self.trajectory, self.dt, cut)

    @property
    def window_counters(self) -> dict[str, int]:
        """Bouncing and backward-rotation steps inside the averaging window (`counters`: the
        whole run)."""
        return {
            "bouncing_steps": self.measures.window_bouncing_steps,
            "backward_steps": self.measures.window_backward_steps,
        }

    @property
    def ok(self) -> bool:
        """True if the status is "ok" (a valid result, docs/theory.md §8)."""
        return self.status == Status.OK

    @property
    def note(self) -> str | None:
        """Information about a valid result: `NOT_SETTLED_NOTE` for a fixed-duration run whose
        averages did not settle to the tolerance within it, else None."""
        if self.ok and self.duration_request is not None and not self.measures.settled:
            return NOT_SETTLED_NOTE
        return None

    @property
    def rop(self) -> float:
        """Rate of penetration [m/s] (`measures.rop`)."""
        return self.measures.rop

    @property
    def efficiency(self) -> float:
        """Drilling efficiency [-] with the exact wearflat torque (`measures.efficiency`)."""
        return self.measures.efficiency

    def summary(self) -> dict[str, Any]:
        """A JSON-ready dict of the inputs, measures, status and provenance."""
        c = self.model.conditions
        p = self.model.params
        values = {
            "model": self.model.name,
            "status": str(self.status),
            "status_message": self.status.message,
            "note": self.note,
            "method": self.method,
            "rop_m_per_s": self.measures.rop,
            "rop_m_per_h": self.measures.rop * 3600.0,
            "efficiency": self.measures.efficiency,
            "efficiency_paper": self.measures.efficiency_paper,
            "stick_fraction": self.measures.stick_fraction,
            "bit_speed_min_rpm": self.measures.bit_speed_min / RPM,
            "bit_speed_max_rpm": self.measures.bit_speed_max / RPM,
            "mean_wob_kN": self.measures.mean_wob / 1e3,
            "mean_tob_kN_m": self.measures.mean_tob / 1e3,
            "nominal_rop_m_per_s": self.nominal.V0,
            "cycles": self.measures.cycles,
            "period_s": self.measures.period,
            "period_kind": self.measures.period_kind,
            "super_period_cycles": self.measures.super_period or None,  # as super_period_s
            "super_period_s": self.measures.super_period_time,
            "motion": self.measures.motion,
            "rop_ci_m_per_s": self.measures.rop_ci,
            "efficiency_ci": self.measures.efficiency_ci,
            "effective_samples": self.measures.effective_samples,
            "settled": self.measures.settled,
            "rtol": self.accuracy.interval_rtol,
            "window_s": [self.measures.t_start, self.measures.t_end],
            "dt_s": self.dt,
            "duration_s": self.duration,
            "wob_kN": c.W0 / 1e3,
            "rpm": c.rpm,
            "inclination_deg": c.inclination,
            "delta": c.Delta,
            "lead_angle_deg": p.lead_angle,
            "spring_stiffness_kN_per_m": p.K_b / 1e3,
            "counters": self.counters.as_dict(),
            "window_counters": self.window_counters,
            "diverged_at_s": self.diverged_at,
            "settings": asdict(self.settings),
            "parameters": p.name,
            "version": __version__,
            "input_hash": input_hash(
                self.model,
                self.settings,
                self.duration_request,
                self.method,
                self.options,
                self.accuracy,
            ),
            "wall_time_s": self.wall_time,
        }
        values.update(drive_measures(self.model, self.trajectory, self.measures, self.dt))
        if self.schedule is not None:  # (runs without one keep their summary)
            values["schedule"] = schedule_summary(self.schedule)
            values["operation"] = self.operation.as_dict() if self.operation else None
        values.update(self.operation_measures.as_dict())  # docs/theory.md §5.1
        if self.rig is not None:  # docs/rigs.md: stick-slip along the string, the tool
            values.update(rig_extras(self.rig, self))
        return {
            k: (None if isinstance(v, float) and not math.isfinite(v) else v)
            for k, v in values.items()
        }


def input_hash(
    model: Model,
    settings: SolverSettings,
    duration: float | None,
    method: str,
    options: Any,
    accuracy: Accuracy,
) -> str:
    """SHA-256 of everything that determines a result: model, parameters, scenario, solver
    settings, requested duration, accuracy rule, method with its options and package
    version."""
    p = model.params
    payload = {
        "model": model.name,
        "parameters": {k: v for k, v in asdict(p).items() if k != "units"},
        "conditions": asdict(model.conditions),
        "settings": asdict(settings),
        "duration": duration,
        "accuracy": asdict(accuracy),
        "version": __version__,
    }
    if model.controller is not None:  # (the ideal drive on bottom: the hashes stay as they were)
        payload["drive"] = {"name": model.controller.name, **asdict(model.controller)}
    if not model.on_bottom:
        payload["off_bottom"] = True
    if isinstance(model.top_drive, SpeedSchedule):
        drive = model.top_drive
        payload["drive_schedule"] = {"times": drive.times, "speeds": drive.speeds}
    if model.formations is not None:
        payload["formations"] = asdict(model.formations)
    if model.axial is not None:  # (a constant schedule attaches none: the hash stays)
        payload["axial"] = asdict(model.axial.schedule)
    if model.tag_height is not None:
        payload["tag_height"] = model.tag_height
    if method != DEFAULT_METHOD:  # hashes of the default method's results stay as they were
        payload["method"] = {
            "name": method,
            "options": asdict(options) if options is not None else None,
        }
    text = json.dumps(payload, sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()


def build_model(
    model: str = "benchmark",
    scenario: Scenario | None = None,
    params: Parameters | None = None,
    lead_angle: float | None = None,
    K_b: float | None = None,
) -> Model:
    """Model ``model`` ("benchmark" or "ast") for ``scenario`` and ``params``: a helper that
    builds a model to inspect it (matrices, laws, nominal solution). It does not run: a run is
    ``drillstring.solve(Problem(...))`` (or `simulate`), and a built model is solved as
    ``solve(Problem(model))``.

    Parameters
    ----------
    model
        "benchmark" (the conventional BHA) or "ast" (with the anti-stall tool).
    scenario
        The `Scenario` (W0 [N], Omega0 [rad/s], inclination [deg], Delta [-] and the AST
        design); None: the defaults (192 kN, 80 RPM, vertical, Delta = 1).
    params
        The parameter set; None: the built-in set (`load_parameters`).
    lead_angle
        AST lead angle beta [deg], in [0.1, 89.999], a shortcut for the scenario's; None: the
        scenario's, else the parameter set's.
    K_b
        AST spring stiffness [N/m], in (0, 1e12], a shortcut for the scenario's; None: the
        scenario's, else the parameter set's.

    Returns
    -------
    Model
        The linear model with its set-valued laws (mass matrix, smooth forces, law directions).

    Raises
    ------
    InputError
        If a value is outside its valid range, or a design input is given twice with
        different values (here and in the scenario, or in the scenario and a parameter set
        that changes it: see `Scenario`).
    """
    scenario = scenario if scenario is not None else Scenario()
    shortcut = {k: v for k, v in (("lead_angle", lead_angle), ("K_b", K_b)) if v is not None}
    for name, value in shortcut.items():
        given = getattr(scenario, name)
        if given is not None and given != value:
            raise InputError(
                f"{name} is given twice: {name} = {value!r} and the scenario's {name} = "
                f"{given!r}; give it in one place"
            )
    scenario = replace(scenario, **shortcut) if shortcut else scenario
    return Problem(model, scenario, params).build()


def resolve_settings(settings: object, dt: object = None) -> SolverSettings:
    """The solver settings meant by ``settings``: None (the defaults), a `SolverSettings` or a
    mapping of its fields; ``dt`` [s] overrides the step. `InputError` names the argument."""
    if settings is None:
        settings = SolverSettings()
    elif isinstance(settings, Mapping):
        valid = [f.name for f in dataclasses.fields(SolverSettings)]
        for key in settings:
            if key not in valid and renamed_key(SolverSettings, str(key)) is None:
                raise InputError(
                    f"settings key {key!r} is invalid: choose from "
                    f"{', '.join(valid)}" + closest_key_hint(str(key), valid)
                )
        settings = SolverSettings(**{k: _python_number(v) for k, v in settings.items()})
    elif not isinstance(settings, SolverSettings):
        raise InputError(
            f"settings = {settings!r} is invalid: give a SolverSettings or a "
            "mapping of its fields (dt, sweep_change_tol, max_iter, record_interval, ...)"
        )
    return replace(settings, dt=_python_number(dt)) if dt is not None else settings


def _python_number(value: Any) -> Any:
    """NumPy integer and floating scalars as Python int and float; anything else unchanged."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        return value
    return int(value) if isinstance(value, numbers.Integral) else float(value)


def simulate(
    model: str | Rig | RigSetup | Path = "benchmark",
    *,
    W0: float | None = None,
    Omega0: float | None = None,
    inclination: float = 0.0,
    Delta: float = 1.0,
    lead_angle: float | None = None,
    K_b: float | None = None,
    params: Parameters | str | Mapping[str, Any] | None = None,
    duration: float | None = None,
    dt: float | None = None,
    max_duration: float = MAX_DURATION,
    settings: SolverSettings | Mapping[str, Any] | None = None,
    perturbation: float = INITIAL_PERTURBATION,
    accuracy: Accuracy | None = None,
    method: str = DEFAULT_METHOD,
    options: Any = None,
    drive: TopDrive | Literal["ideal"] | None = None,
    off_bottom: bool = False,
    from_rest: bool = False,
    schedule: Schedule | str | Path | None = None,
    axial: AxialSchedule | None = None,
    tag_height: float | None = None,
    **option_keywords: Any,
) -> SimulationResult:
    """Simulate ``model`` from the paper's initial condition (the nominal solution of eq. (32)
    with an axial perturbation of the bit, section 2.4).

    A documented shortcut to `solve`, nothing more: the keywords build a `Scenario`, a
    `StoppingRule` and a `Problem`, and ``solve(problem, method, settings=..., options=...)``
    runs it. The scenario fields are those of `drillstring.physics.conditions.SCENARIO_FIELDS`.

    Parameters
    ----------
    model
        "benchmark" or "ast", or a rig (a `Rig`, a `RigSetup` or a rig file's path: see
        `Problem`).
    W0
        Nominal weight on bit [N] (eq. 53), in (0, 1e8] (for a rig at most its buoyed weight
        along the well). None: the paper's 192 kN (for a rig, its file's top drive).
    Omega0
        Top-drive rotary speed [rad/s], 1 to 1000 RPM (``80 * RPM`` for 80 RPM). None: the
        paper's 80 RPM (for a rig, its file's top drive).
    inclination
        Borehole inclination Theta [deg], in [0, 90]; 0 is vertical (for a rig: its survey's,
        keep the default).
    Delta
        Share of the stabilizer friction above the AST [-], in [0, 1], eqs. (22)-(23) (for a
        rig: its contacts', keep the default).
    lead_angle
        AST lead angle beta [deg], in [0.1, 89.999]; None: the parameter set's (for a rig: its
        AST's).
    K_b
        AST spring stiffness [N/m], in (0, 1e12]; None: the parameter set's (for a rig: its AST's).
        Given here, it replaces the parameter set's; a ``params`` that itself changes K_b (or
        lead_angle) from the built-in value together with a different value here is an
        `InputError` naming both (the precedence rule of `Scenario`).
    params
        A `Parameters`, the path of a TOML parameter file or a mapping of overrides
        (symbol -> SI value); None: the built-in set.
    duration
        Fixed simulated time [s], > 0: the run lasts exactly that long and is complete. None:
        stop as soon as the averages have settled to the tolerance of ``accuracy``.
    dt
        Step size [s], > 0; None: `default_dt` for the model. A ``dt`` coarser than
        `accurate_dt` is refused unless ``settings`` allow it (``allow_coarse_step``).
    max_duration
        Longest simulated time of an automatic stop [s], > 0 (default 6000 s).
    settings
        A `SolverSettings` or a mapping of its fields; None: the defaults.
    perturbation
        Initial axial offset of the bit in units of L* [-] (section 2.4).
    accuracy
        Tolerance of the averages (`Accuracy`: ``interval_rtol``, the relative 95 % half-width
        of ROP and efficiency); None: the defaults.
    method
        An entry of `METHODS`: "moreau" (default), "moreau-python" (its debugging backend) or
        "regularised".
    options
        The method's options object (`Method.options_class`, e.g. a
        `drillstring.numerics.regularised.Regularisation`); None: its defaults.
    drive
        The top drive (`drillstring.physics.controllers`: `PIDrive`, `SoftSpeed`,
        `ImpedanceDrive`); None: a rig file's control, else the ideal drive (`Problem`).
    off_bottom
        True: the bit lifted off bottom (needs ``duration``; `Problem`).
    from_rest
        True: start from rest (with ``off_bottom``; `Problem`).
    schedule
        The operation: a `drillstring.physics.schedule.Schedule` or a schedule file's path
        (docs/schedules.md; `Problem`); W0 and Omega0 left out start at its set-points.
    axial
        The axial set-point over time (`drillstring.physics.hoisting.AxialSchedule`: weight on
        bit, hook load or block speed; `Problem`); None: the constant W0.
    tag_height
        The bit starts this far above the rock [m] and drills once it reaches it (needs
        ``duration``; `Problem`); None: on the rock.
    **option_keywords
        The method's option fields as keywords instead of ``options`` (e.g. ``eps=1e-3`` for
        "regularised"; "moreau" takes none). Any other keyword is an `InputError` naming it and
        the closest argument or option.

    Returns
    -------
    SimulationResult
        Trajectory, measures (ROP [m/s], efficiency [-], ...) and `Status`; check
        ``result.ok`` before using the measures.

    Raises
    ------
    InputError
        If an input is invalid, before any work starts.

    Examples
    --------
    >>> import drillstring as ds
    >>> result = ds.simulate("ast", W0=192e3, Omega0=80 * ds.RPM, duration=40.0)
    >>> result.ok, result.rop * 3600  # ROP [m/h]
    """
    entry = get_method(method)
    chosen = entry.resolve_options(options, option_keywords, "simulate", SIMULATE_ARGUMENTS)
    rig = None if isinstance(model, str) and model in MODELS else as_rig_setup(model)
    operation = resolve_schedule(schedule, rig)
    if Omega0 is None:  # (the schedule's speed at 0 where it has one)
        Omega0 = schedule_start(operation).get("Omega0")
    if rig is not None and (W0 is None or Omega0 is None):
        top = rig.top_drive()
        W0, Omega0 = top[0] if W0 is None else W0, top[1] if Omega0 is None else Omega0
    point = {k: v for k, v in (("W0", W0), ("Omega0", Omega0)) if v is not None}
    problem = Problem(
        rig if rig is not None else model,
        Scenario(**point, inclination=inclination, Delta=Delta, lead_angle=lead_angle, K_b=K_b),
        params,
        perturbation=perturbation,
        drive=drive,
        off_bottom=off_bottom,
        from_rest=from_rest,
        schedule=operation,
        axial=axial,
        tag_height=tag_height,
        stop=StoppingRule(
            duration=duration,
            max_duration=max_duration,
            accuracy=accuracy if accuracy is not None else Accuracy(),
        ),
    )
    return solve(problem, method, settings=resolve_settings(settings, dt), options=chosen)


#: the arguments of `simulate` and `solve` (candidates of the hint for an unknown keyword)
SIMULATE_ARGUMENTS = tuple(
    name for name in inspect.signature(simulate).parameters if name != "option_keywords"
)


def _analyse(
    model: Model,
    records: RunRecords | np.ndarray,
    interval_rtol: float,
    decision_only: bool = False,
) -> tuple[Trajectory, Measures]:
    """Trajectory of the finite records so far and its steady measures; ``records``: the run's
    `RunRecords` (analysed channels kept as it grows) or a record array (analysed anew);
    ``decision_only``: only whether they settled is wanted (`Trajectory.steady_measures`)."""
    array = records.records if isinstance(records, RunRecords) else records
    state = slice(1, 1 + 2 * model.n_dof)  # t, q, u lead every record
    if not np.isfinite(array[-1, state]).all():  # diverged: analyse what was finite
        trajectory = Trajectory(model, array[np.isfinite(array[:, state]).all(axis=1)])
    elif isinstance(records, RunRecords):
        trajectory = Trajectory.of_run(records)
    else:
        trajectory = Trajectory(model, records)
    if len(trajectory.records) < 4:
        return trajectory, Measures.invalid()
    return trajectory, trajectory.steady_measures(
        interval_rtol=interval_rtol,
        decision_only=decision_only,
    )


def _relative_half_width(measures: Measures) -> float:
    """The larger relative 95 % half-width of ROP and efficiency (nan where none is known)."""
    widths = [
        abs(half / value) if math.isfinite(half) and value else math.nan
        for half, value in (
            (measures.rop_ci, measures.rop),
            (measures.efficiency_ci, measures.efficiency),
        )
    ]
    return max(widths) if all(math.isfinite(w) for w in widths) else math.nan


def _judged(model: Model, counters: Counters, measures: Measures) -> Counters:
    """The counters a status is judged by: bouncing and backward rotation inside the averaging
    window, the rest over the run; off bottom no cutter touches the rock, so turning backwards
    (and a delay lookup it misses) invalidates nothing."""
    return replace(
        counters,
        bouncing_steps=measures.window_bouncing_steps,
        backward_steps=measures.window_backward_steps if model.on_bottom else 0,
        history_misses=counters.history_misses if model.on_bottom else 0,
    )


def is_stalled(model: Model, measures: Measures, V0: float) -> bool:
    """The bit is stuck: less than one blade passage 2 pi/n of net rotation over the window, or
    on bottom an ROP that is zero to round-off (|ROP| <= 1e-9 V0, V0 the nominal ROP)."""
    return bool(
        measures.rotation < 2.0 * math.pi / model.params.n
        or (model.on_bottom and abs(measures.rop) <= 1e-9 * V0)
    )


def check_step(model: Model, dt: float, allow_coarse_step: bool = False) -> bool:
    """Whether a user-given step ``dt`` [s] is coarser than `accurate_dt` (then refused unless
    ``allow_coarse_step``, `SolverSettings.allow_coarse_step`); it must lie below the stability
    limit in any case."""
    limit = stability_limit(model)
    require(
        dt < limit,
        "dt",
        dt,
        "s",
        f"must be below the explicit stability limit 2/omega_max = {limit:.4g} s of the "
        f"'{model.name}' model",
    )
    shortest = 2.0 * math.pi / stiffest_frequency(model)
    delay = model.params.blade_delay(model.conditions.Omega0)
    largest = accurate_dt(model)
    coarse = dt > largest
    require(
        not coarse or allow_coarse_step,
        "dt",
        dt,
        "s",
        f"is too coarse for accurate averages: the largest accurate step is {largest:.4g} s "
        f"({MIN_STEPS_PER_PERIOD} steps per shortest natural period {shortest:.4g} s and per "
        f"time between two blades {delay:.4g} s); use it or the default, or allow_coarse_step "
        f"(--allow-coarse-step) to run with status 'coarse_step'",
    )
    return coarse


def solve(
    problem: Problem,
    method: str = DEFAULT_METHOD,
    *,
    settings: SolverSettings | Mapping[str, Any] | None = None,
    options: Any = None,
    hand_over: Callable[[float, Measures], bool] | None = None,
    **option_keywords: Any,
) -> SimulationResult:
    """Solve ``problem`` with the method called ``method`` and the solver ``settings``: the one
    way to run (`simulate` is its shortcut from keywords). Every method returns the same
    `SimulationResult`, stepping through a `drillstring.simulation.stepper.Stepper`.

    Parameters
    ----------
    problem
        What is to be solved: model, scenario, parameters, initial state, stopping rule.
    method
        An entry of `METHODS`: "moreau" (default, the event-free Moreau time-stepping of the
        set-valued laws), "moreau-python" (its debugging backend: the same kernel source run
        by the interpreter) or "regularised" (smoothed laws, an ODE solver).
    settings
        A `SolverSettings` or a mapping of its fields (step size [s], tolerances, record
        interval [s], allow_coarse_step, ...); None: the defaults.
    options
        The method's options object (`Method.options_class`); None: its defaults.
    hand_over
        ``hand_over(t, measures)`` after each unsettled check of an automatic stop: True ends
        the run there, status ``unsettled`` (`drillstring.studies.ensemble`); it only reads.
    **option_keywords
        The method's option fields as keywords instead of ``options``; any other keyword is an
        `InputError` naming it and the closest valid one.

    Returns
    -------
    SimulationResult
        Trajectory, measures and `Status` of the run.

    Raises
    ------
    InputError
        If the problem, the method, its options or the settings are invalid, before any work
        starts.
    """
    if not isinstance(problem, Problem):
        raise InputError(f"problem = {problem!r} is invalid: give a drillstring.Problem")
    entry = get_method(method)
    chosen = entry.resolve_options(options, option_keywords, "solve", SOLVE_ARGUMENTS)
    settings = resolve_settings(settings)
    rig = problem.build_rig() if isinstance(problem.model, RigSetup) else None
    model = rig.model if rig is not None else problem.build()
    stop = problem.stop
    require_regular_mass(model)
    longest = stop.longest
    accuracy = stop.accuracy
    coarse_step = _check_size(model, settings, entry.fixed_step, longest)
    nominal = nominal_solution(model)
    start = wallclock.perf_counter()
    q0, u0 = problem.start(model, nominal)
    stepper = entry.start(model, nominal, q0, u0, settings, stop, chosen)
    buffer = RunRecords(model, stepper.initial_record(), 1 + stepper.records_needed(longest))
    while True:
        before = stepper.t
        step = stop.next_chunk(before)
        written = stepper.advance(step, out=buffer.room(stepper.records_needed(step)))
        buffer.commit(len(written))
        last = (
            stop.fixed
            or stepper.diverged_at is not None
            or stepper.t >= stop.max_duration - 0.5 * stepper.dt
            or stepper.t <= before
        )
        # before the last chunk only a settled window ends the run: its measures are kept
        trajectory, measures = _analyse(
            model, buffer, accuracy.interval_rtol, decision_only=not last
        )
        if last or measures.settled or (hand_over and hand_over(stepper.t, measures)):
            break
        reporting.report(stepper.t, _relative_half_width(measures))
    if (
        last
        and not stop.fixed
        and not measures.settled
        and stepper.diverged_at is None
        and len(buffer.records) >= 4
    ):
        # at the time cap: judge the averages alone (docs/theory.md §5, irregular motion)
        measures = trajectory.steady_measures(interval_rtol=accuracy.interval_rtol, at_cap=True)
    counters = stepper.counters
    judged = _judged(model, counters, measures)
    # a fixed duration is a complete request: its averages are the result, settled or not
    # (`SimulationResult.note` says so); only the automatic rule fails at its cap
    status = status_of(
        judged,
        diverged=stepper.diverged_at is not None,
        settled=measures.settled or stop.fixed,
        coarse_step=coarse_step,
        stalled=is_stalled(model, measures, nominal.V0),
        too_short=stop.fixed and not math.isfinite(measures.rop),
    )
    return SimulationResult(
        model=model,
        nominal=nominal,
        settings=settings,
        dt=stepper.dt,
        trajectory=trajectory,
        measures=measures,
        status=status,
        counters=counters,
        diverged_at=stepper.diverged_at,
        duration=stepper.t,
        wall_time=wallclock.perf_counter() - start,
        history_capacity=stepper.history_capacity,
        duration_request=stop.duration,
        method=entry.name,
        options=chosen,
        accuracy=accuracy,
        rig=rig,
        schedule=problem.resolved_schedule,
        operation=operation_of(
            model,
            problem.resolved_schedule,
            getattr(stepper, "crossings", []),  # (formations: the Moreau stepper)
            stepper.t,
            rig.structure.rig.length if rig is not None else 0.0,
        ),
    )


def _check_size(model: Model, settings: SolverSettings, fixed_step: bool, longest: float) -> bool:
    """`InputError` for a run of ``longest`` [s] that needs too many steps, history samples or
    records (`MAX_STEPS`, `MAX_RECORDS`); whether a user-given step is coarse (`check_step`)."""
    coarse_step = False
    if fixed_step:
        coarse_step = settings.dt is not None and check_step(
            model, settings.dt, settings.allow_coarse_step
        )
        dt = settings.dt if settings.dt is not None else default_dt(model, settings.step_error_rtol)
        require(
            longest / dt <= MAX_STEPS,
            "duration",
            longest,
            "s",
            f"needs {longest / dt:.3g} steps of dt = {dt:.3g} s; at most {MAX_STEPS:.0e} "
            f"steps are allowed (shorten the run or enlarge dt)",
        )
        delay = model.params.blade_delay(model.conditions.Omega0)
        require(
            delay / dt <= MAX_RECORDS,
            "Omega0",
            model.conditions.Omega0,
            "rad/s",
            f"the time between two blades, 2 pi/(n Omega0) = {delay:.3g} s, would need "
            f"{delay / dt:.3g} history steps; at most {MAX_RECORDS:.0e} are allowed",
        )
    require(
        longest / settings.record_interval <= MAX_RECORDS,
        "duration",
        longest,
        "s",
        f"would store {longest / settings.record_interval:.3g} records; at most "
        f"{MAX_RECORDS:.0e} are allowed (shorten the run or enlarge record_interval)",
    )
    return coarse_step


SOLVE_ARGUMENTS = (
    "problem",
    "method",
    "settings",
    "options",
    "hand_over",
)  #: see `SIMULATE_ARGUMENTS`
