"""The study point: its inputs (`Point`), its result (`PointResult`), the stored measures and
statuses, and the simulation point function (`run_point`, `Simulation`)."""

from __future__ import annotations

import json
import math
import signal
import time as wallclock
import traceback
from collections.abc import Callable
from dataclasses import Field, asdict, dataclass, field, replace
from typing import Any, ClassVar, Protocol

from drillstring.errors import InputError, as_float, require
from drillstring.interrupt import Interrupted, requested
from drillstring.numerics.integrator import SolverSettings
from drillstring.numerics.nominal import INITIAL_PERTURBATION, require_drilling
from drillstring.physics.conditions import Scenario
from drillstring.physics.controllers import TopDrive
from drillstring.physics.parameters import Parameters, load_parameters
from drillstring.simulation.drive import DRIVE_MEASURES, drive_measures
from drillstring.simulation.problem import MAX_DURATION, Problem, StoppingRule
from drillstring.simulation.rigs import RIG_MEASURES, RigSetup, speed_ranges
from drillstring.simulation.runner import STATUSES, SimulationResult, solve
from drillstring.studies.ensemble import (
    ENSEMBLE_GAIN,
    ENSEMBLE_MEASURES,
    Combined,
    Ensemble,
    solve_or_spread,
)

#: simulated time after which a study point that has not settled stops as "unsettled" [s]: that
#: of a single run (`drillstring.simulation.problem.MAX_DURATION`)
STUDY_MAX_DURATION = MAX_DURATION

#: statuses of a study point: those of `simulate`, plus "no_drilling" (W0 <= W_f) and "error"
POINT_STATUSES = (*STATUSES, "no_drilling", "error")

#: stored measures of a point: name -> (unit, long name)
MEASURES: dict[str, tuple[str, str]] = {
    "rop": ("m/s", "rate of penetration <U_b'> (eq. 52)"),
    "efficiency": ("1", "drilling efficiency <T^c>/(<T^c>+<T^f>), exact T^f (eq. 52)"),
    "rop_ci": (
        "m/s",
        "95 % half-width of rop (irregular motion: batch series with an effective "
        "sample size; periodic: spread between super-periods; nan: not available, fewer "
        "than 5 effective samples)",
    ),
    "efficiency_ci": ("1", "95 % half-width of efficiency (nan: not available)"),
    "motion": ("1", "kind of motion: 0 steady, 1 periodic, 2 irregular (nan: none)"),
    "super_period": ("1", "torsional cycles per repetition of periodic motion (0: not periodic)"),
    "efficiency_paper": ("1", "drilling efficiency with the paper's T^f = c W^f"),
    "stick_fraction": ("1", "share of the averaging window with the bit stuck"),
    "bit_speed_min": ("rad/s", "minimum bit angular velocity"),
    "bit_speed_max": ("rad/s", "maximum bit angular velocity"),
    "axial_speed_min": ("m/s", "minimum axial bit velocity"),
    "axial_speed_max": ("m/s", "maximum axial bit velocity"),
    "period": (
        "s",
        "mean period of the bit-angle oscillation (torsional or axial, see period_kind "
        "in `simulate`)",
    ),
    "cycles": ("1", "whole torsional cycles averaged"),
    "change": ("1", "relative change of the measures between the last two blocks of cycles"),
    "duration": ("s", "simulated time"),
    "wall_time": ("s", "wall-clock time of the point's computation"),
}

#: study cases: name -> (model, Delta); Delta is irrelevant for the benchmark model
CASES: dict[str, tuple[str, float]] = {
    "benchmark": ("benchmark", 1.0),
    "ast_delta0": ("ast", 0.0),
    "ast_delta1": ("ast", 1.0),
}
#: study cases of a rig (docs/rigs.md): its AST locked (the rig's benchmark; a rig without an
#: AST is this case alone) or free; its contacts along the well replace Delta
RIG_CASES: dict[str, tuple[str, float]] = {"benchmark": ("benchmark", 1.0), "ast": ("ast", 1.0)}
#: the stored measures of a rig's point beside `MEASURES`: the speeds along the string and at the
#: tool, and the top drive's (surface torque, top-drive speed, stick-slip severity)
RIG_POINT_MEASURES: dict[str, tuple[str, str]] = RIG_MEASURES | DRIVE_MEASURES
#: mitigation strategies of a rig (`drillstring.studies.mitigation`): name -> (case of
#: `RIG_CASES`, the name of its top drive in the study's point function)
STRATEGIES: dict[str, tuple[str, str]] = {
    "ideal": ("benchmark", "ideal"),
    "stiff_pi": ("benchmark", "stiff_pi"),
    "soft_speed": ("benchmark", "soft_speed"),
    "impedance": ("benchmark", "impedance"),
    "ast": ("ast", "ideal"),
    "ast_soft_speed": ("ast", "soft_speed"),
}
CASE_LABELS = {
    "benchmark": "benchmark (no AST)",
    "ast_delta0": "AST, Δ = 0 (friction below)",
    "ast_delta1": "AST, Δ = 1 (friction above)",
    "ast": "AST (the rig's tool)",
}

#: swept variables: name -> (unit, long name)
AXES: dict[str, tuple[str, str]] = {
    "case": ("", "model and friction distribution"),
    "W0": ("N", "nominal weight on bit W0"),
    "Omega0": ("rad/s", "top-drive rotary speed Omega0"),
    "inclination": ("deg", "borehole inclination Theta"),
    "Delta": ("1", "share Delta of stabilizer friction above the AST"),
    "lead_angle": ("deg", "AST lead angle beta"),
    "K_b": ("N/m", "AST spring stiffness K_b"),
    "ast_position": ("m", "AST position above the bit (a rig's)"),
    "strategy": ("", "mitigation strategy: the AST locked or free and the top drive"),
}


# ------------------------------------------------------------------------------------------
# The point function


@dataclass(frozen=True)
class Point(Scenario):
    """Inputs of one study point: the model and its `Scenario` (SI units, angles in degrees,
    validated on creation; None: the parameter set's value) and, for a rig, the AST's position
    [m above the bit] (None: the rig file's). In a rig study, ``model`` is the case of
    `RIG_CASES` and ``inclination`` the rig's inclination at the bit (its survey's: informative,
    it does not enter the rig's model). ``drive`` names a top drive of the study's point function
    (a mitigation study's, `STRATEGIES`); None: the one of its model."""

    model: str = "benchmark"
    ast_position: float | None = None
    drive: str | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.drive is not None and not isinstance(self.drive, str):
            raise InputError(f"drive = {self.drive!r} is invalid: give the name of a top drive")
        if self.ast_position is not None:
            number = as_float("ast_position", self.ast_position, "m")
            require(
                math.isfinite(number) and number >= 0,
                "ast_position",
                self.ast_position,
                "m",
                "must be a finite distance >= 0 above the bit",
            )
            object.__setattr__(self, "ast_position", number)


@dataclass(frozen=True)
class PointResult:
    """Measures (see `MEASURES`, SI units) and status of one point; ``message`` explains an
    "error" or "no_drilling" status."""

    status: str
    measures: dict[str, float]
    counters: dict[str, int | float] = field(default_factory=dict)
    message: str = ""

    def as_json(self) -> str:
        return json.dumps(asdict(self), sort_keys=True)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> PointResult:
        """The result of `as_json`'s object; ValueError unless it has exactly this shape."""
        numbers = (int, float, type(None))
        shaped = (
            set(data) == {"status", "measures", "counters", "message"}
            and isinstance(data["status"], str)
            and isinstance(data["message"], str)
            and isinstance(data["measures"], dict)
            and isinstance(data["counters"], dict)
        )
        if (
            not shaped
            or not all(isinstance(v, numbers) for v in data["measures"].values())
            or not all(
                isinstance(v, (int, float)) and not isinstance(v, bool)
                for v in data["counters"].values()
            )
        ):
            raise ValueError("not a point result: " + json.dumps(data)[:80])
        return cls(data["status"], data["measures"], data["counters"], data["message"])


def interruption(error: BaseException) -> Interrupted | None:
    """The interruption behind ``error``, if any: an `Interrupted`, a KeyboardInterrupt, or an
    exception caused by one (the compiled kernel turns a KeyboardInterrupt into "SystemError:
    CPUDispatcher(...) returned a result with an exception set")."""
    seen: set[int] = set()
    cause: BaseException | None = error
    while cause is not None and id(cause) not in seen:
        if isinstance(cause, Interrupted):
            return cause
        if isinstance(cause, KeyboardInterrupt):
            return Interrupted(requested() or signal.SIGINT)
        seen.add(id(cause))
        cause = cause.__cause__ or cause.__context__
    return None


def _nan_measures(extra: tuple[str, ...] = (), **known: float) -> dict[str, float]:
    values = {name: math.nan for name in (*MEASURES, *extra)}
    values.update(known)
    return values


def point_problem(
    point: Point,
    params: Parameters,
    max_duration: float = STUDY_MAX_DURATION,
    perturbation: float = INITIAL_PERTURBATION,
    rig: RigSetup | None = None,
    *,
    drive: TopDrive | None = None,
    duration: float | None = None,
) -> Problem:
    """The `Problem` of ``point``: its model with ``params``, or with a ``rig`` the rig with its
    AST free (case ``ast``) or locked at the point's W0, Omega0, AST design and position, on the
    top ``drive`` (None: the rig file's, else the ideal one); stopped once settled, after at most
    ``max_duration`` [s], or after exactly ``duration`` [s] when given."""
    stop = StoppingRule(duration=duration, max_duration=max_duration)
    if rig is None:
        scenario = Scenario(
            W0=point.W0,
            Omega0=point.Omega0,
            inclination=point.inclination,
            Delta=point.Delta,
            lead_angle=point.lead_angle,
            K_b=point.K_b,
        )
        return Problem(
            point.model,
            scenario,
            params,
            perturbation=perturbation,
            stop=stop,
            drive=drive,
        )
    return Problem(
        replace(rig, tool=point.model == "ast"),
        Scenario(W0=point.W0, Omega0=point.Omega0, lead_angle=point.lead_angle, K_b=point.K_b),
        perturbation=perturbation,
        stop=stop,
        ast_position=point.ast_position,
        drive=drive,
    )


def run_point(
    point: Point,
    params: Parameters | None = None,
    settings: SolverSettings | None = None,
    max_duration: float = STUDY_MAX_DURATION,
    perturbation: float = INITIAL_PERTURBATION,
    rig: RigSetup | None = None,
    *,
    drive: TopDrive | None = None,
    duration: float | None = None,
    ensemble: float = math.inf,
    solver: Callable[..., SimulationResult] | None = None,
    more_measures: Callable[[SimulationResult], dict[str, float]] | None = None,
) -> PointResult | Ensemble:
    """The study point function: simulate ``point`` (`point_problem`: with a ``rig``, the rig's
    model, ``params`` its lumped reduction, on the top ``drive``) until its limit cycle has
    settled (at most ``max_duration`` [s]; exactly ``duration`` [s] when given) and return its
    measures and status (with a rig also `RIG_POINT_MEASURES`, and those ``more_measures``
    finds in the result when given); ``solver`` solves the problem (None: `solve`; or a point
    function's variant taking the same arguments). With a finite ``ensemble`` (the gain of
    `drillstring.studies.ensemble.solve_or_spread`; inf: a single run by ``solver``), an
    irregular point handed over returns the `Ensemble` it goes on as (its replicas run as tasks
    of their own, `ensemble_result` gives the point's result).
    It never raises for a failing point: W0 <= W_f gives status "no_drilling", an unexpected
    exception status "error". An interruption (see `interruption`) is no failure of the point:
    it raises `Interrupted`."""
    params = params if params is not None else load_parameters()
    extra = tuple(RIG_POINT_MEASURES) if rig is not None else ()
    try:
        require_drilling(params, point.W0)
    except InputError as error:
        return PointResult("no_drilling", _nan_measures(extra), message=str(error))
    start = wallclock.perf_counter()
    try:
        problem = point_problem(
            point, params, max_duration, perturbation, rig, drive=drive, duration=duration
        )
        result = (
            solve_or_spread(
                problem, settings if settings is not None else SolverSettings(), ensemble
            )
            if math.isfinite(ensemble)
            else (solver or solve)(problem, settings=settings)
        )
    except Exception as error:  # a failing point is data, never the end of a study
        stop = interruption(error)
        if stop is not None:
            raise stop from None
        return PointResult(
            "error",
            _nan_measures(extra, wall_time=wallclock.perf_counter() - start),
            message="".join(traceback.format_exception_only(error)).strip(),
        )
    if isinstance(result, Ensemble):
        return result
    m = result.measures
    values = {
        name: float(getattr(m, name)) for name in MEASURES if hasattr(m, name) and name != "motion"
    }
    values["motion"] = m.motion_index
    values.update(duration=float(result.duration), wall_time=result.wall_time)
    if result.rig is not None:
        values.update(speed_ranges(result.rig, result.trajectory, m))
        values.update(drive_measures(result.model, result.trajectory, m, result.dt))
    if math.isfinite(ensemble):
        values.update(replicas=0.0, motions=1.0, motion_share=1.0)  # (a single run)
    if more_measures is not None:
        values.update(more_measures(result))
    return PointResult(result.status, values, result.counters.as_dict())


def ensemble_result(combined: Combined) -> PointResult:
    """The `PointResult` of a finished ensemble (`MEASURES` and `ENSEMBLE_MEASURES`)."""
    names = (*MEASURES, *ENSEMBLE_MEASURES)
    values = {name: float(combined.measures.get(name, math.nan)) for name in names}
    return PointResult(combined.status, values, combined.counters, combined.message)


class PointFunction(Protocol):
    """A study's point function: a frozen dataclass whose fields are its settings (they enter
    every point's key), importable at module level (workers unpickle it by name). Calling it
    maps (point, parameters) to a `PointResult` (or to the `Ensemble` the point goes on as,
    whose replicas the study runs as tasks of their own) and never raises for a failing point
    (but lets an interruption through, see `interruption`). The source of its module and of every
    module that one imports enters the key (`drillstring.studies.keys.code_modules`)."""

    name: ClassVar[str]  #: enters the key: results of different functions never collide
    measures: ClassVar[dict[str, tuple[str, str]]]  #: name -> (unit, long name); in the key
    statuses: ClassVar[tuple[str, ...]]
    chunk: ClassVar[int]  #: points per worker task (> 1 for points much faster than a task)
    __dataclass_fields__: ClassVar[dict[str, Field[Any]]]  #: a dataclass (its fields: `asdict`)

    def __call__(self, point: Point, params: Parameters) -> PointResult | Ensemble: ...

    def provenance(self) -> dict[str, Any]:
        """Dataset attributes describing the settings."""
        ...


@dataclass(frozen=True)
class Simulation:
    """The simulation point function `run_point` with its solver settings, stopping rule
    ``max_duration`` [s] and initial perturbation; ``ensemble``: an irregular point whose
    single run is predicted to need at least this many times the simulated time of an ensemble
    of replicas goes on as one, on the study's workers (`drillstring.studies.ensemble`,
    docs/theory.md §5; inf: never)."""

    settings: SolverSettings = field(default_factory=SolverSettings)
    max_duration: float = STUDY_MAX_DURATION
    perturbation: float = INITIAL_PERTURBATION
    ensemble: float = ENSEMBLE_GAIN

    name: ClassVar[str] = "simulation"
    measures: ClassVar[dict[str, tuple[str, str]]] = MEASURES | ENSEMBLE_MEASURES
    statuses: ClassVar[tuple[str, ...]] = POINT_STATUSES
    chunk: ClassVar[int] = 1  # 0.2-15 s a point: one task each balances the load

    def __call__(self, point: Point, params: Parameters) -> PointResult | Ensemble:
        return run_point(
            point,
            params,
            self.settings,
            self.max_duration,
            self.perturbation,
            ensemble=self.ensemble,
        )

    def provenance(self) -> dict[str, Any]:
        return {
            "solver_settings": json.dumps(asdict(self.settings), sort_keys=True),
            "max_duration_s": self.max_duration,
            "perturbation": self.perturbation,
            "ensemble_gain": str(self.ensemble),
        }


@dataclass(frozen=True)
class RigSimulation(Simulation):
    """`Simulation` of a rig's points (docs/rigs.md): `run_point` on the multi-element model of
    ``rig`` (a `RigSetup`: the rig file's content and discretisation; its ``tool`` is the
    point's case), with the stick-slip severity along the string, the vibration at the tool and
    the top drive's measures (`RIG_POINT_MEASURES`) stored beside the measures."""

    rig: RigSetup | None = None
    ensemble: float = math.inf  # (a rig's points run as single runs)

    name: ClassVar[str] = "rig_simulation"
    measures: ClassVar[dict[str, tuple[str, str]]] = MEASURES | RIG_POINT_MEASURES

    def __post_init__(self) -> None:
        if not isinstance(self.rig, RigSetup):
            raise InputError(f"rig = {self.rig!r} is invalid: give a RigSetup")

    def __call__(self, point: Point, params: Parameters) -> PointResult | Ensemble:
        return run_point(
            point, params, self.settings, self.max_duration, self.perturbation, self.rig
        )

    def provenance(self) -> dict[str, Any]:
        assert self.rig is not None, "checked on creation"
        mesh = self.rig.discretisation
        return {
            **super().provenance(),
            "rig": self.rig.rig.name,
            "rig_hash": self.rig.digest,
            "rig_element_length_m": "file" if mesh.element_length is None else mesh.element_length,
            "rig_elements_per_section": (
                "file" if mesh.elements_per_section is None else mesh.elements_per_section
            ),
        }
