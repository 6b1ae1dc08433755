"""Studies: operating-condition sweeps (Figs. 8-10) and the AST design study (Figs. 12-13).

A study is a set of grids over swept variables plus its point function: a `PointFunction`, a
frozen dataclass whose fields are its settings and whose call maps (point, parameters) to
measures plus status. `Simulation` (the pure function `run_point`: simulate until the limit cycle
has settled) serves the commands `sweep`, `design` and `reproduce` and the Python API (`sweep`,
`design`, `run_study`); `drillstring.stability.Linearisation` serves the stability maps. A
study's result is an `xarray.Dataset` whose dimensions are the swept variables, with units and
provenance as attributes (`save` writes NetCDF via h5netcdf).

Points run in this process (``jobs = 1``), on local worker processes (``jobs``), or on a Dask
distributed cluster (``scheduler``), in tasks of up to ``PointFunction.chunk`` points. Every
finished point is committed at once to a `drillstring.store.Store`, keyed by `point_key` (the
point function's name and settings included, so results of different point functions never
collide); rerunning a study reuses the stored points and computes only the missing ones. A
point that fails (bit bouncing, backward rotation, no drilling, non-converged steps, unsettled
limit cycle, an unexpected error) is data: it is stored with its status and never stops a study.
"""

from __future__ import annotations

import functools
import hashlib
import itertools
import json
import math
import os
import time as wallclock
import tomllib
import traceback
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field, replace
from importlib import resources
from multiprocessing import get_all_start_methods, get_context
from pathlib import Path
from typing import Any, ClassVar, Protocol

import numpy as np
import xarray as xr

from ._version import __version__
from .errors import InputError, closest_key_hint, require
from .nominal import PAPER_PERTURBATION, require_drilling
from .parameters import Parameters, load_parameters
from .scenario import RPM, OperatingConditions
from .simulation import STATUSES, build_model, simulate
from .stepper import SolverSettings
from .store import Store

#: simulated time after which a study point that has not settled stops as "unsettled" [s]
STUDY_MAX_DURATION = 600.0

#: statuses of a study point: those of `simulate`, plus "no_drilling" (W0 <= W_f) and "error"
POINT_STATUSES = STATUSES + ("no_drilling", "error")

#: stored measures of a point: name -> (unit, long name)
MEASURES: dict[str, tuple[str, str]] = {
    "rop": ("m/s", "rate of penetration <U_b'> (eq. 52)"),
    "efficiency": ("1", "drilling efficiency <T^c>/(<T^c>+<T^f>), exact T^f (eq. 52)"),
    "efficiency_paper": ("1", "drilling efficiency with the paper's T^f = c W^f"),
    "stick_fraction": ("1", "share of the averaging window with the bit stuck"),
    "bit_speed_min": ("rad/s", "minimum bit angular velocity"),
    "bit_speed_max": ("rad/s", "maximum bit angular velocity"),
    "axial_speed_min": ("m/s", "minimum axial bit velocity"),
    "axial_speed_max": ("m/s", "maximum axial bit velocity"),
    "period": ("s", "mean torsional limit-cycle period"),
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

#: defaults of the paper (section 3.3 and 4) at the default resolution (points per axis)
SWEEP_DEFAULTS = {"W0": (155e3, 225e3, 8), "Omega0": (30 * RPM, 150 * RPM, 7),
                  "W0_fixed": 184e3, "Omega0_fixed": 80 * RPM,
                  "inclinations": (0.0, 45.0, 90.0), "cases": tuple(CASES)}
DESIGN_DEFAULTS = {"lead_angle": (10.0, 70.0, 13), "K_b": (50e3, 11133e3, 5),
                   "Omega0s": (50 * RPM, 120 * RPM), "inclinations": (0.0, 45.0, 90.0),
                   "W0": 201e3, "Delta": 1.0}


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
    values = {name: float(getattr(m, name)) for name in MEASURES if hasattr(m, name)}
    values.update(duration=float(result.duration), wall_time=result.wall_time)
    return PointResult(result.status, values, dict(result.counters))


#: modules whose source determines a simulated point's result (their text enters its key)
PHYSICS_MODULES = ("analysis", "kernel", "models", "nominal", "parameters", "scenario",
                   "simulation", "stepper")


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


# ------------------------------------------------------------------------------------------
# Study definitions


@dataclass(frozen=True)
class Grid:
    """Points over the product of ``dims`` (name -> coordinate values), other inputs from
    ``fixed``; its variables in a dataset are named ``<measure><suffix>``."""

    dims: tuple[tuple[str, tuple[Any, ...]], ...]
    fixed: Point
    suffix: str = ""

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(values) for _, values in self.dims)

    def point_at(self, values: Sequence[Any]) -> Point:
        changes: dict[str, Any] = {}
        for (name, _), value in zip(self.dims, values):
            if name == "case":
                changes["model"], changes["Delta"] = CASES[value]
            else:
                changes[name] = float(value)
        return replace(self.fixed, **changes)

    def points(self) -> list[Point]:
        """Points in C order of the grid."""
        return [self.point_at(v) for v in itertools.product(*(vals for _, vals in self.dims))]


@dataclass(frozen=True)
class Study:
    """A named study: grids, parameter set and the point function with its settings."""

    kind: str  #: "sweep", "design", "headline" or "stability"
    grids: tuple[Grid, ...]
    params: Parameters
    function: PointFunction = Simulation()
    attrs: tuple[tuple[str, Any], ...] = ()  #: extra dataset attributes

    def canonical(self, point: Point) -> Point:
        """The point with inputs that cannot change its result normalised (Delta when there is
        no stabilizer friction, the tool's design for the benchmark), so equal results share one
        key and are computed once."""
        if point.model == "benchmark":
            return replace(point, Delta=1.0, lead_angle=None, K_b=None)
        if self.params.mu_w * self.params.normal_force(point.inclination) == 0.0:
            point = replace(point, Delta=1.0)
        defaults = {"lead_angle": self.params.lead_angle, "K_b": self.params.K_b}
        return replace(point, **{k: None for k, v in defaults.items()
                                 if getattr(point, k) == v})

    @functools.cached_property
    def context(self) -> str:
        """`context_key` of the study's parameters and point function (computed once)."""
        return context_key(self.params, self.function)

    def key(self, point: Point) -> str:
        return point_key(self.canonical(point), self.params, self.context)


@functools.cache
def code_fingerprint(modules: tuple[str, ...] = PHYSICS_MODULES) -> str:
    """SHA-256 of the source of ``modules`` of this package: a store never serves a point
    computed by other code, even at an unchanged package version."""
    digest = hashlib.sha256()
    for name in modules:
        digest.update(resources.files(__package__).joinpath(f"{name}.py").read_bytes())
    return digest.hexdigest()


def _sha256(payload: dict[str, Any]) -> str:
    return hashlib.sha256(json.dumps(payload, sort_keys=True, default=repr).encode()).hexdigest()


def context_key(params: Parameters, function: PointFunction) -> str:
    """SHA-256 of what the points of a study share: every parameter value, the point
    function's name and settings, the package version and the source of the function's
    modules."""
    return _sha256({"parameters": {k: v for k, v in asdict(params).items() if k != "units"},
                    "function": function.name, "settings": asdict(function),
                    "version": __version__, "code": code_fingerprint(function.modules)})


def point_key(point: Point, params: Parameters, context: str) -> str:
    """SHA-256 of everything that determines a point's result: its inputs (model, scenario,
    AST design; `Study.canonical` normalises those that cannot matter) and the `context_key`
    ``context`` of ``params`` and the point function. Invalid inputs raise `InputError` here,
    before any work starts."""
    build_model(point.model, _conditions(point), params, point.lead_angle, point.K_b)
    return _sha256({"point": asdict(point), "context": context})


def _conditions(point: Point) -> OperatingConditions:
    return OperatingConditions(W0=point.W0, Omega0=point.Omega0, inclination=point.inclination,
                               Delta=point.Delta)


def axis_values(start: float, stop: float, points: int, log: bool = False,
                name: str = "axis", unit: str = "") -> tuple[float, ...]:
    """``points`` values from ``start`` to ``stop`` (log-spaced with ``log``)."""
    require(isinstance(points, int) and points >= 1, f"{name} points", points, "",
            "must be an integer >= 1")
    require(math.isfinite(start) and math.isfinite(stop) and stop >= start, f"{name} range",
            (start, stop), unit, "needs finite start <= stop")
    if log:
        require(start > 0, f"{name} range", (start, stop), unit, "a log axis must start > 0")
        values = np.geomspace(start, stop, points) if points > 1 else np.array([start])
    else:
        values = np.linspace(start, stop, points) if points > 1 else np.array([start])
    return tuple(float(v) for v in values)


def _with(values: Iterable[float], extra: float) -> tuple[float, ...]:
    """Sorted values with ``extra`` included (the current design on the design axes)."""
    merged = sorted(set(float(v) for v in values) | {float(extra)})
    return tuple(merged)


def _check_cases(cases: Sequence[str]) -> tuple[str, ...]:
    for case in cases:
        if case not in CASES:
            raise InputError(f"case = {case!r} is invalid: choose from {', '.join(CASES)}"
                             + closest_key_hint(case, tuple(CASES)))
    require(len(cases) > 0, "cases", list(cases), "", "needs at least one case")
    return tuple(cases)


def _provenance(params: Parameters, function: PointFunction) -> dict[str, Any]:
    return {"drillstring_version": __version__, "parameter_set": params.name,
            "parameters": json.dumps({k: v for k, v in asdict(params).items() if k != "units"},
                                     sort_keys=True),
            "point_function": function.name, **function.provenance()}


def _solver(settings: SolverSettings | None) -> SolverSettings:
    return settings if settings is not None else SolverSettings()


def sweep_study(*, W0: Sequence[float] | None = None, Omega0: Sequence[float] | None = None,
                W0_fixed: float = SWEEP_DEFAULTS["W0_fixed"],
                Omega0_fixed: float = SWEEP_DEFAULTS["Omega0_fixed"],
                inclinations: Sequence[float] = SWEEP_DEFAULTS["inclinations"],
                cases: Sequence[str] = SWEEP_DEFAULTS["cases"], params: Parameters | None = None,
                settings: SolverSettings | None = None,
                max_duration: float = STUDY_MAX_DURATION) -> Study:
    """Operating-condition study (Figs. 8-10): ROP and efficiency against W0 [N] at
    ``Omega0_fixed`` [rad/s] and against Omega0 [rad/s] at ``W0_fixed`` [N], per inclination
    [deg] and case (see `CASES`). Defaults: the paper's ranges at `SWEEP_DEFAULTS` resolution."""
    W0 = tuple(W0) if W0 is not None else axis_values(*SWEEP_DEFAULTS["W0"])
    Omega0 = tuple(Omega0) if Omega0 is not None else axis_values(*SWEEP_DEFAULTS["Omega0"])
    cases = _check_cases(cases)
    params = params if params is not None else load_parameters()
    head = (("inclination", tuple(float(i) for i in inclinations)), ("case", cases))
    grids = (Grid(head + (("W0", W0),), Point(Omega0=Omega0_fixed), "_vs_W0"),
             Grid(head + (("Omega0", Omega0),), Point(W0=W0_fixed), "_vs_Omega0"))
    return Study("sweep", grids, params, Simulation(_solver(settings), max_duration),
                 (("W0_fixed", W0_fixed), ("Omega0_fixed", Omega0_fixed)))


def design_study(*, lead_angle: Sequence[float] | None = None,
                 K_b: Sequence[float] | None = None,
                 Omega0s: Sequence[float] = DESIGN_DEFAULTS["Omega0s"],
                 inclinations: Sequence[float] = DESIGN_DEFAULTS["inclinations"],
                 W0: float = DESIGN_DEFAULTS["W0"], Delta: float = DESIGN_DEFAULTS["Delta"],
                 params: Parameters | None = None, settings: SolverSettings | None = None,
                 max_duration: float = STUDY_MAX_DURATION) -> Study:
    """AST design study (Figs. 12-13): the AST model over lead angle [deg] x spring stiffness
    [N/m] per rotary speed [rad/s] and inclination [deg]. The current design of the parameter
    set (45 deg, 1522.5 kN/m) is always added to the axes so that it is a grid point."""
    params = params if params is not None else load_parameters()
    lead = lead_angle if lead_angle is not None else axis_values(*DESIGN_DEFAULTS["lead_angle"])
    stiff = K_b if K_b is not None else axis_values(*DESIGN_DEFAULTS["K_b"], log=True)
    dims = (("Omega0", tuple(float(w) for w in Omega0s)),
            ("inclination", tuple(float(i) for i in inclinations)),
            ("lead_angle", _with(lead, params.lead_angle)), ("K_b", _with(stiff, params.K_b)))
    grid = Grid(dims, Point(model="ast", W0=W0, Delta=Delta))
    return Study("design", (grid,), params, Simulation(_solver(settings), max_duration),
                 (("W0", W0), ("Delta", Delta), ("current_lead_angle", params.lead_angle),
                  ("current_K_b", params.K_b)))


def headline_study(params: Parameters | None = None, settings: SolverSettings | None = None,
                   max_duration: float = STUDY_MAX_DURATION) -> Study:
    """The paper's headline case (W0 = 192 kN, 80 RPM, Theta = 0) for both models."""
    params = params if params is not None else load_parameters()
    grid = Grid((("case", ("benchmark", "ast_delta1")),), Point(W0=192e3, Omega0=80 * RPM))
    return Study("headline", (grid,), params, Simulation(_solver(settings), max_duration))


# ------------------------------------------------------------------------------------------
# Study files (TOML, field units like the command line)

SWEEP_KEYS = ("wob", "rpm", "fixed_wob", "fixed_rpm", "inclinations", "cases")
DESIGN_KEYS = ("lead_angle", "spring_stiffness", "rpms", "inclinations", "wob", "delta")
COMMON_KEYS = ("kind", "max_duration", "params")


def parse_axis(text: str | Sequence[float], name: str, unit: str,
               log: bool = False) -> tuple[float, ...]:
    """An axis typed as ``START:STOP:POINTS`` or as a comma list ``A,B,C`` (or a list)."""
    if not isinstance(text, str):
        values = tuple(float(v) for v in text)
    elif ":" in text:
        parts = text.split(":")
        require(len(parts) == 3, name, text, unit, "write START:STOP:POINTS, e.g. 155:225:8")
        try:
            start, stop, points = float(parts[0]), float(parts[1]), int(parts[2])
        except ValueError:
            raise InputError(f"{name} = {text!r} is invalid: write START:STOP:POINTS with "
                             f"numbers, e.g. 155:225:8") from None
        return axis_values(start, stop, points, log=log, name=name, unit=unit)
    else:
        try:
            values = tuple(float(v) for v in text.split(",") if v.strip())
        except ValueError:
            raise InputError(f"{name} = {text!r} is invalid: write a comma list of numbers "
                             f"[{unit}] or START:STOP:POINTS") from None
    require(len(values) > 0 and all(math.isfinite(v) for v in values), name, text, unit,
            "needs at least one finite value")
    return values


def study_from_options(kind: str, options: dict[str, Any], params: Parameters | None = None,
                       settings: SolverSettings | None = None) -> Study:
    """A study from field-unit options (the command line's and a study file's keys): sweep
    keys `SWEEP_KEYS`, design keys `DESIGN_KEYS`, both `COMMON_KEYS`; missing keys take the
    paper's defaults. Axes accept ``START:STOP:POINTS``, ``A,B,C`` or a list."""
    require(kind in ("sweep", "design"), "kind", kind, "", "must be 'sweep' or 'design'")
    valid = (SWEEP_KEYS if kind == "sweep" else DESIGN_KEYS) + COMMON_KEYS
    for key in options:
        if key not in valid:
            raise InputError(f"unknown {kind} option '{key}'" + closest_key_hint(key, valid)
                             + f"; valid: {', '.join(valid)}")
    o = {k: v for k, v in options.items() if v is not None}
    if "params" in o and params is None:
        params = load_parameters(Path(o["params"]))
    max_duration = float(o.get("max_duration", STUDY_MAX_DURATION))
    require(math.isfinite(max_duration) and max_duration > 0, "max_duration", max_duration, "s",
            "must be a finite number > 0")
    common = dict(params=params, settings=settings, max_duration=max_duration)
    inclinations = parse_axis(o["inclinations"], "inclinations", "deg") \
        if "inclinations" in o else None
    if kind == "sweep":
        kw: dict[str, Any] = {}
        if "wob" in o:
            kw["W0"] = tuple(v * 1e3 for v in parse_axis(o["wob"], "wob", "kN"))
        if "rpm" in o:
            kw["Omega0"] = tuple(v * RPM for v in parse_axis(o["rpm"], "rpm", "RPM"))
        if "fixed_wob" in o:
            kw["W0_fixed"] = float(o["fixed_wob"]) * 1e3
        if "fixed_rpm" in o:
            kw["Omega0_fixed"] = float(o["fixed_rpm"]) * RPM
        if inclinations is not None:
            kw["inclinations"] = inclinations
        if "cases" in o:
            cases = o["cases"]
            kw["cases"] = tuple(c.strip() for c in cases.split(",")) if isinstance(cases, str) \
                else tuple(cases)
        return sweep_study(**kw, **common)
    kw = {}
    if "lead_angle" in o:
        kw["lead_angle"] = parse_axis(o["lead_angle"], "lead_angle", "deg")
    if "spring_stiffness" in o:
        kw["K_b"] = tuple(v * 1e3 for v in parse_axis(o["spring_stiffness"], "spring_stiffness",
                                                      "kN/m", log=True))
    if "rpms" in o:
        kw["Omega0s"] = tuple(v * RPM for v in parse_axis(o["rpms"], "rpms", "RPM"))
    if inclinations is not None:
        kw["inclinations"] = inclinations
    if "wob" in o:
        kw["W0"] = float(o["wob"]) * 1e3
    if "delta" in o:
        kw["Delta"] = float(o["delta"])
    return design_study(**kw, **common)


def load_study_file(path: Path) -> tuple[str, dict[str, Any]]:
    """Read a TOML study file: top-level ``kind = "sweep" | "design"`` and the options of
    `study_from_options`. Returns (kind, options)."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"study file not found: tried '{path}'")
    try:
        with path.open("rb") as handle:
            document = tomllib.load(handle)
    except tomllib.TOMLDecodeError as error:
        raise InputError(f"malformed TOML in '{path}': {error}") from None
    kind = document.pop("kind", None)
    require(kind in ("sweep", "design"), "kind", kind, "", f"'{path}' must set kind = "
            "\"sweep\" or \"design\"")
    if "params" in document:
        document["params"] = str((path.parent / document["params"]).resolve())
    return kind, document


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


# ------------------------------------------------------------------------------------------
# Datasets


def _coordinate(name: str, values: tuple[Any, ...]) -> xr.Variable:
    unit, long_name = AXES[name]
    data = np.array(values, dtype=str if name == "case" else float)
    return xr.Variable((name,), data, {"units": unit, "long_name": long_name})


def assemble(study: Study, results: dict[str, PointResult]) -> xr.Dataset:
    """The dataset of ``study`` from results by key: per grid, every measure and the status as
    variables over the grid's dimensions (units in attributes), provenance as attributes."""
    variables: dict[str, xr.Variable] = {}
    coords: dict[str, xr.Variable] = {}
    for grid in study.grids:
        names = [name for name, _ in grid.dims]
        for name, values in grid.dims:
            coords[name] = _coordinate(name, values)
        points = grid.points()
        found = [results[study.key(p)] for p in points]
        for measure, (unit, long_name) in study.function.measures.items():
            data = np.array([r.measures.get(measure, math.nan) for r in found],
                            dtype=float).reshape(grid.shape)
            variables[measure + grid.suffix] = xr.Variable(
                names, data, {"units": unit, "long_name": long_name})
        status = np.array([r.status for r in found], dtype=str).reshape(grid.shape)
        variables["status" + grid.suffix] = xr.Variable(
            names, status,
            {"long_name": "status of the point: " + ", ".join(study.function.statuses)})
    attrs = {"study": study.kind, **_provenance(study.params, study.function),
             **dict(study.attrs)}
    return xr.Dataset(variables, coords=coords, attrs=attrs)


def save(dataset: xr.Dataset, path: str | Path) -> Path:
    """Write ``dataset`` as NetCDF-4 (h5netcdf engine)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    dataset.to_netcdf(path, engine="h5netcdf")
    return path


def load(path: str | Path) -> xr.Dataset:
    """Read a dataset written by `save` (fully into memory; the file is closed)."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"dataset not found: tried '{path}'")
    with xr.open_dataset(path, engine="h5netcdf") as dataset:
        return dataset.load()


# ------------------------------------------------------------------------------------------
# Optimum search on a design dataset


@dataclass(frozen=True)
class Design:
    """Best design of one panel (Omega0 [rad/s], inclination [deg]) of a design study."""

    Omega0: float
    inclination: float
    lead_angle: float | None  #: [deg]; None when no point of the panel is ok
    K_b: float | None  #: [N/m]
    efficiency: float
    rop: float  #: [m/s]
    current_efficiency: float  #: of the current design (nan when it failed)
    gain: float  #: efficiency gain over the current design, best / current - 1
    ignored: int  #: failed points left out of the search


def best_designs(dataset: xr.Dataset) -> list[Design]:
    """Best design (highest efficiency among ok points) of every panel of a design dataset."""
    current = (dataset.attrs["current_lead_angle"], dataset.attrs["current_K_b"])
    designs = []
    for Omega0 in dataset["Omega0"].values:
        for inclination in dataset["inclination"].values:
            panel = dataset.sel(Omega0=Omega0, inclination=inclination)
            ok = (panel["status"] == "ok").values
            eff = np.where(ok, panel["efficiency"].values, np.nan)
            here = panel.sel(lead_angle=current[0], K_b=current[1])
            current_eff = float(here["efficiency"]) if str(here["status"].values) == "ok" \
                else math.nan
            if not ok.any():
                designs.append(Design(float(Omega0), float(inclination), None, None, math.nan,
                                      math.nan, current_eff, math.nan, int(ok.size)))
                continue
            i, j = np.unravel_index(int(np.nanargmax(eff)), eff.shape)
            best = float(eff[i, j])
            designs.append(Design(
                float(Omega0), float(inclination), float(panel["lead_angle"][i]),
                float(panel["K_b"][j]), best, float(panel["rop"].values[i, j]), current_eff,
                best / current_eff - 1.0, int(ok.size - ok.sum())))
    return designs


@dataclass(frozen=True)
class RobustDesign:
    lead_angle: float | None  #: [deg]
    K_b: float | None  #: [N/m]
    worst_relative: float  #: min over panels of efficiency / panel's best efficiency
    ignored: int  #: designs left out because they failed in at least one panel


def robust_design(dataset: xr.Dataset) -> RobustDesign:
    """The design that maximises the worst-case efficiency relative to each panel's best, among
    designs that are ok in every panel."""
    ok = dataset["status"] == "ok"
    eff = dataset["efficiency"].where(ok)
    relative = eff / eff.max(dim=("lead_angle", "K_b"))
    everywhere = ok.all(dim=("Omega0", "inclination")).values
    worst = relative.min(dim=("Omega0", "inclination")).values
    ignored = int(everywhere.size - everywhere.sum())
    if not everywhere.any():
        return RobustDesign(None, None, math.nan, ignored)
    worst = np.where(everywhere, worst, -np.inf)
    i, j = np.unravel_index(int(np.argmax(worst)), worst.shape)
    return RobustDesign(float(dataset["lead_angle"][i]), float(dataset["K_b"][j]),
                        float(worst[i, j]), ignored)


# ------------------------------------------------------------------------------------------
# Time responses (Figs. 7 and 11)

#: figure -> (title, seconds at the end to plot (0: all, the transient of Fig. 7; Fig. 11 shows
#: the steady state), cases (name, model, inclination [deg], Delta, label)); 171 kN, 80 RPM
TIME_RESPONSES: dict[int, tuple[str, float, tuple[tuple[str, str, float, float, str], ...]]] = {
    7: ("Benchmark model, W0 = 171 kN, 80 RPM: axial bit velocity (paper Fig. 7)", 0.0, (
        ("benchmark_theta0", "benchmark", 0.0, 1.0,
         "benchmark, without spatial friction (Θ = 0°)"),
        ("benchmark_theta90", "benchmark", 90.0, 1.0,
         "benchmark, with spatial friction (Θ = 90°)"))),
    11: ("AST model, W0 = 171 kN, 80 RPM: steady axial bit velocity (paper Fig. 11)", 10.0, (
        ("ast_theta0", "ast", 0.0, 1.0, "AST, without spatial friction (Θ = 0°)"),
        ("ast_theta90_delta1", "ast", 90.0, 1.0,
         "AST, Θ = 90°, friction above the tool (Δ = 1)"),
        ("ast_theta90_delta0", "ast", 90.0, 0.0,
         "AST, Θ = 90°, friction below the tool (Δ = 0)"))),
}
TIME_RESPONSE_W0 = 171e3
TIME_RESPONSE_OMEGA0 = 80 * RPM


def time_responses(figure: int, params: Parameters | None = None,
                   settings: SolverSettings | None = None, interval: float | None = None,
                   max_duration: float = STUDY_MAX_DURATION) -> xr.Dataset:
    """Time responses of Fig. 7 or 11 from the paper's initial condition until the limit cycle
    has settled: axial bit velocity [m/s], bit speed [rad/s], WOB [N] and TOB [N m] over
    (case, t), sampled every ``interval`` [s] (NaN after a case's end), with each case's
    status and measures. ``interval`` defaults to the solver's record interval."""
    require(figure in TIME_RESPONSES, "figure", figure, "",
            f"time responses exist for figures {', '.join(map(str, TIME_RESPONSES))}")
    title, last, cases = TIME_RESPONSES[figure]
    params = params if params is not None else load_parameters()
    settings = _solver(settings)
    interval = interval if interval is not None else settings.record_interval
    results = [simulate(model, W0=TIME_RESPONSE_W0, Omega0=TIME_RESPONSE_OMEGA0,
                        inclination=inclination, Delta=Delta, params=params, settings=settings,
                        max_duration=max_duration)
               for _, model, inclination, Delta, _ in cases]
    end = max(r.trajectory.t[-1] for r in results)
    t = np.arange(0.0, end + 0.5 * interval, interval)
    series = {"bit_axial_speed": ("m/s", "axial bit velocity U_b'"),
              "bit_speed": ("rad/s", "bit angular velocity Phi_b'"),
              "wob": ("N", "weight on bit W^c + W^f"), "tob": ("N m", "torque on bit T^c + T^f")}
    variables: dict[str, Any] = {}
    for name, (unit, long_name) in series.items():
        rows = [np.interp(t, r.trajectory.t, getattr(r.trajectory, name), right=np.nan)
                for r in results]
        variables[name] = xr.Variable(("case", "t"), np.array(rows),
                                      {"units": unit, "long_name": long_name})
    per_case = {"model": [r.model.name for r in results], "status": [r.status for r in results],
                "label": [c[4] for c in cases], "inclination": [c[2] for c in cases],
                "Delta": [c[3] for c in cases], "rop": [r.rop for r in results],
                "efficiency": [r.efficiency for r in results]}
    for name, values in per_case.items():
        unit = {"rop": "m/s", "inclination": "deg"}.get(name, "")
        variables[name] = xr.Variable(("case",), np.array(values), {"units": unit} if unit
                                      else {})
    coords = {"case": [c[0] for c in cases], "t": xr.Variable(("t",), t, {"units": "s"})}
    attrs = {"study": "time_response", "figure": f"fig{figure:02d}", "title": title,
             "plot_last_s": last,
             "W0": TIME_RESPONSE_W0, "Omega0": TIME_RESPONSE_OMEGA0,
             **_provenance(params, Simulation(settings, max_duration))}
    return xr.Dataset(variables, coords=coords, attrs=attrs)
