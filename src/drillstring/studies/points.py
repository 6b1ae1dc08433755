"""The study point: its inputs (`Point`), its result (`PointResult`), the stored measures and
statuses, and the simulation point function (`run_point`, `Simulation`)."""

from __future__ import annotations

import json
import math
import time as wallclock
import traceback
from dataclasses import asdict, dataclass, field
from typing import Any, ClassVar, Protocol


from drillstring.errors import InputError
from drillstring.physics.nominal import PAPER_PERTURBATION, require_drilling
from drillstring.physics.parameters import Parameters, load_parameters
from drillstring.physics.conditions import RPM
from drillstring.simulation.runner import STATUSES, simulate
from drillstring.numerics.integrator import SolverSettings




#: simulated time after which a study point that has not settled stops as "unsettled" [s]
#: (the chaotic stick-slip of soft, low-lead designs at 50 RPM, cycles of ~35 s, needs ~60 cycles
#: for a 0.5 % interval)
STUDY_MAX_DURATION = 3000.0

#: statuses of a study point: those of `simulate`, plus "no_drilling" (W0 <= W_f) and "error"
POINT_STATUSES = STATUSES + ("no_drilling", "error")

#: stored measures of a point: name -> (unit, long name)
MEASURES: dict[str, tuple[str, str]] = {
    "rop": ("m/s", "rate of penetration <U_b'> (eq. 52)"),
    "efficiency": ("1", "drilling efficiency <T^c>/(<T^c>+<T^f>), exact T^f (eq. 52)"),
    "rop_ci": ("m/s", "95 % half-width of rop (irregular motion: batch series with an effective "
                      "sample size; periodic: spread between super-periods)"),
    "efficiency_ci": ("1", "95 % half-width of efficiency"),
    "motion": ("1", "kind of motion: 0 steady, 1 periodic, 2 irregular (nan: none)"),
    "super_period": ("1", "torsional cycles per repetition of periodic motion (0: not periodic)"),
    "efficiency_paper": ("1", "drilling efficiency with the paper's T^f = c W^f"),
    "stick_fraction": ("1", "share of the averaging window with the bit stuck"),
    "bit_speed_min": ("rad/s", "minimum bit angular velocity"),
    "bit_speed_max": ("rad/s", "maximum bit angular velocity"),
    "axial_speed_min": ("m/s", "minimum axial bit velocity"),
    "axial_speed_max": ("m/s", "maximum axial bit velocity"),
    "period": ("s", "mean period of the bit-angle oscillation (torsional or axial, see period_kind "
                    "in `simulate`)"),
    "cycles": ("1", "whole torsional cycles averaged"),
    "change": ("1", "relative change of the measures between the last two blocks of cycles"),
    "duration": ("s", "simulated time"),
    "wall_time": ("s", "wall-clock time of the point's computation"),
}

#: study cases: name -> (model, Delta); Delta is irrelevant for the benchmark model
CASES: dict[str, tuple[str, float]] = {
    "benchmark": ("benchmark", 1.0), "ast_delta0": ("ast", 0.0), "ast_delta1": ("ast", 1.0),
}
CASE_LABELS = {"benchmark": "benchmark (no AST)", "ast_delta0": "AST, Δ = 0 (friction below)",
               "ast_delta1": "AST, Δ = 1 (friction above)"}

#: swept variables: name -> (unit, long name)
AXES: dict[str, tuple[str, str]] = {
    "case": ("", "model and friction distribution"),
    "W0": ("N", "nominal weight on bit W0"),
    "Omega0": ("rad/s", "top-drive rotary speed Omega0"),
    "inclination": ("deg", "borehole inclination Theta"),
    "Delta": ("1", "share Delta of stabilizer friction above the AST"),
    "lead_angle": ("deg", "AST lead angle beta"),
    "K_b": ("N/m", "AST spring stiffness K_b"),
}


# ------------------------------------------------------------------------------------------
# The point function


@dataclass(frozen=True)
class Point:
    """Inputs of one study point (SI units, angles in degrees); None: the parameter set's value."""

    model: str = "benchmark"
    W0: float = 192e3
    Omega0: float = 80 * RPM
    inclination: float = 0.0
    Delta: float = 1.0
    lead_angle: float | None = None
    K_b: float | None = None


@dataclass(frozen=True)
class PointResult:
    """Measures (see `MEASURES`, SI units) and status of one point; ``message`` explains an
    "error" or "no_drilling" status."""

    status: str
    measures: dict[str, float]
    counters: dict[str, int] = field(default_factory=dict)
    message: str = ""

    def as_json(self) -> str:
        return json.dumps(asdict(self), sort_keys=True)

    @classmethod
    def from_json(cls, text: str) -> "PointResult":
        return cls(**json.loads(text))


def _nan_measures(**known: float) -> dict[str, float]:
    values = {name: math.nan for name in MEASURES}
    values.update(known)
    return values


def run_point(point: Point, params: Parameters | None = None,
              settings: SolverSettings | None = None,
              max_duration: float = STUDY_MAX_DURATION,
              perturbation: float = PAPER_PERTURBATION) -> PointResult:
    """The study point function: simulate ``point`` until its limit cycle has settled (at most
    ``max_duration`` [s]) and return its measures and status. It never raises for a failing
    point: W0 <= W_f gives status "no_drilling", an unexpected exception status "error"."""
    params = params if params is not None else load_parameters()
    try:
        require_drilling(params, point.W0)
    except InputError as error:
        return PointResult("no_drilling", _nan_measures(), message=str(error))
    start = wallclock.perf_counter()
    try:
        result = simulate(point.model, W0=point.W0, Omega0=point.Omega0,
                          inclination=point.inclination, Delta=point.Delta,
                          lead_angle=point.lead_angle, K_b=point.K_b, params=params,
                          max_duration=max_duration, settings=settings,
                          perturbation=perturbation)
    except Exception as error:  # a failing point is data, never the end of a study
        return PointResult("error", _nan_measures(wall_time=wallclock.perf_counter() - start),
                           message="".join(traceback.format_exception_only(error)).strip())
    m = result.measures
    values = {name: float(getattr(m, name)) for name in MEASURES
              if hasattr(m, name) and name != "motion"}
    values["motion"] = m.motion_index
    values.update(duration=float(result.duration), wall_time=result.wall_time)
    return PointResult(result.status, values, dict(result.counters))


#: modules whose source determines a simulated point's result (their text enters its key)
PHYSICS_MODULES = ("simulation/analysis", "simulation/statistics", "numerics/kernel", "physics/models", "physics/nominal",
                   "physics/parameters", "physics/conditions", "simulation/runner",
                   "numerics/integrator")


class PointFunction(Protocol):
    """A study's point function: a frozen dataclass whose fields are its settings (they enter
    every point's key), importable at module level (workers unpickle it by name). Calling it
    maps (point, parameters) to a `PointResult` and never raises for a failing point."""

    name: ClassVar[str]  #: enters the key: results of different functions never collide
    measures: ClassVar[dict[str, tuple[str, str]]]  #: name -> (unit, long name)
    statuses: ClassVar[tuple[str, ...]]
    modules: ClassVar[tuple[str, ...]]  #: modules whose source enters the key
    chunk: ClassVar[int]  #: points per worker task (> 1 for points much faster than a task)

    def __call__(self, point: Point, params: Parameters) -> PointResult: ...

    def provenance(self) -> dict[str, Any]:
        """Dataset attributes describing the settings."""
        ...


@dataclass(frozen=True)
class Simulation:
    """The simulation point function `run_point` with its solver settings, stopping rule
    ``max_duration`` [s] and initial perturbation."""

    settings: SolverSettings = field(default_factory=SolverSettings)
    max_duration: float = STUDY_MAX_DURATION
    perturbation: float = PAPER_PERTURBATION

    name: ClassVar[str] = "simulation"
    measures: ClassVar[dict[str, tuple[str, str]]] = MEASURES
    statuses: ClassVar[tuple[str, ...]] = POINT_STATUSES
    modules: ClassVar[tuple[str, ...]] = PHYSICS_MODULES
    chunk: ClassVar[int] = 1  # 0.2-15 s a point: one task each balances the load

    def __call__(self, point: Point, params: Parameters) -> PointResult:
        return run_point(point, params, self.settings, self.max_duration, self.perturbation)

    def provenance(self) -> dict[str, Any]:
        return {"solver_settings": json.dumps(asdict(self.settings), sort_keys=True),
                "max_duration_s": self.max_duration, "perturbation": self.perturbation}
