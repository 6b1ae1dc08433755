"""Study definitions: grids over swept variables, the `Study` that binds them to a parameter
set and a point function, and the paper's sweep, design and headline studies."""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from drillstring.errors import InputError, closest_key_hint, require
from drillstring.numerics.integrator import SolverSettings
from drillstring.physics.conditions import RPM
from drillstring.physics.parameters import Parameters, load_parameters
from drillstring.studies.keys import context_key, point_key
from drillstring.studies.points import CASES, STUDY_MAX_DURATION, Point, PointFunction, Simulation

#: defaults of the paper (section 3.3 and 4) at the default resolution (points per axis)
SWEEP_DEFAULTS: dict[str, Any] = {
    "W0": (155e3, 225e3, 8),
    "Omega0": (30 * RPM, 150 * RPM, 7),
    "W0_fixed": 184e3,
    "Omega0_fixed": 80 * RPM,
    "inclinations": (0.0, 45.0, 90.0),
    "cases": tuple(CASES),
}
DESIGN_DEFAULTS: dict[str, Any] = {
    "lead_angle": (10.0, 70.0, 13),
    "K_b": (50e3, 11133e3, 5),
    "Omega0s": (50 * RPM, 120 * RPM),
    "inclinations": (0.0, 45.0, 90.0),
    "W0": 201e3,
    "Delta": 1.0,
}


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
        for (name, _), value in zip(self.dims, values, strict=True):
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
    function: PointFunction = field(default_factory=Simulation)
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
        unset: dict[str, Any] = {k: None for k, v in defaults.items() if getattr(point, k) == v}
        return replace(point, **unset)

    @functools.cached_property
    def context(self) -> str:
        """`context_key` of the study's parameters and point function (computed once)."""
        return context_key(self.params, self.function)

    def key(self, point: Point) -> str:
        return point_key(self.canonical(point), self.params, self.context)


#: most values of one axis (a bound that keeps a typo from exhausting the memory)
MAX_AXIS_POINTS = 100_000


def axis_values(
    start: float, stop: float, points: int, log: bool = False, name: str = "axis", unit: str = ""
) -> tuple[float, ...]:
    """``points`` values from ``start`` to ``stop`` (log-spaced with ``log``)."""
    require(
        isinstance(points, int) and points >= 1,
        f"{name} points",
        points,
        "",
        "must be an integer >= 1",
    )
    require(
        points <= MAX_AXIS_POINTS,
        f"{name} points",
        points,
        "",
        f"at most {MAX_AXIS_POINTS} points per axis",
    )
    require(
        math.isfinite(start) and math.isfinite(stop) and stop >= start,
        f"{name} range",
        (start, stop),
        unit,
        "needs finite start <= stop",
    )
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
            raise InputError(
                f"case = {case!r} is invalid: choose from {', '.join(CASES)}"
                + closest_key_hint(case, tuple(CASES))
            )
    require(len(cases) > 0, "cases", list(cases), "", "needs at least one case")
    return tuple(cases)


def solver_settings(settings: SolverSettings | None) -> SolverSettings:
    """``settings``, or the default `SolverSettings` when None."""
    return settings if settings is not None else SolverSettings()


def sweep_study(
    *,
    W0: Sequence[float] | None = None,
    Omega0: Sequence[float] | None = None,
    W0_fixed: float = SWEEP_DEFAULTS["W0_fixed"],
    Omega0_fixed: float = SWEEP_DEFAULTS["Omega0_fixed"],
    inclinations: Sequence[float] = SWEEP_DEFAULTS["inclinations"],
    cases: Sequence[str] = SWEEP_DEFAULTS["cases"],
    params: Parameters | None = None,
    settings: SolverSettings | None = None,
    max_duration: float = STUDY_MAX_DURATION,
) -> Study:
    """Operating-condition study (Figs. 8-10): ROP and efficiency against W0 [N] at
    ``Omega0_fixed`` [rad/s] and against Omega0 [rad/s] at ``W0_fixed`` [N], per inclination
    [deg] and case (see `CASES`). Defaults: the paper's ranges at `SWEEP_DEFAULTS` resolution."""
    W0 = tuple(W0) if W0 is not None else axis_values(*SWEEP_DEFAULTS["W0"])
    Omega0 = tuple(Omega0) if Omega0 is not None else axis_values(*SWEEP_DEFAULTS["Omega0"])
    cases = _check_cases(cases)
    params = params if params is not None else load_parameters()
    head = (("inclination", tuple(float(i) for i in inclinations)), ("case", cases))
    grids = (
        Grid((*head, ("W0", W0)), Point(Omega0=Omega0_fixed), "_vs_W0"),
        Grid((*head, ("Omega0", Omega0)), Point(W0=W0_fixed), "_vs_Omega0"),
    )
    return Study(
        "sweep",
        grids,
        params,
        Simulation(solver_settings(settings), max_duration),
        (("W0_fixed", W0_fixed), ("Omega0_fixed", Omega0_fixed)),
    )


def design_study(
    *,
    lead_angle: Sequence[float] | None = None,
    K_b: Sequence[float] | None = None,
    Omega0s: Sequence[float] = DESIGN_DEFAULTS["Omega0s"],
    inclinations: Sequence[float] = DESIGN_DEFAULTS["inclinations"],
    W0: float = DESIGN_DEFAULTS["W0"],
    Delta: float = DESIGN_DEFAULTS["Delta"],
    params: Parameters | None = None,
    settings: SolverSettings | None = None,
    max_duration: float = STUDY_MAX_DURATION,
) -> Study:
    """AST design study (Figs. 12-13): the AST model over lead angle [deg] x spring stiffness
    [N/m] per rotary speed [rad/s] and inclination [deg]. The current design of the parameter
    set (45 deg, 1522.5 kN/m) is always added to the axes so that it is a grid point."""
    params = params if params is not None else load_parameters()
    lead = lead_angle if lead_angle is not None else axis_values(*DESIGN_DEFAULTS["lead_angle"])
    k_start, k_stop, k_points = DESIGN_DEFAULTS["K_b"]
    stiff = K_b if K_b is not None else axis_values(k_start, k_stop, k_points, log=True)
    dims = (
        ("Omega0", tuple(float(w) for w in Omega0s)),
        ("inclination", tuple(float(i) for i in inclinations)),
        ("lead_angle", _with(lead, params.lead_angle)),
        ("K_b", _with(stiff, params.K_b)),
    )
    grid = Grid(dims, Point(model="ast", W0=W0, Delta=Delta))
    return Study(
        "design",
        (grid,),
        params,
        Simulation(solver_settings(settings), max_duration),
        (
            ("W0", W0),
            ("Delta", Delta),
            ("current_lead_angle", params.lead_angle),
            ("current_K_b", params.K_b),
        ),
    )


def headline_study(
    params: Parameters | None = None,
    settings: SolverSettings | None = None,
    max_duration: float = STUDY_MAX_DURATION,
) -> Study:
    """The paper's headline case (W0 = 192 kN, 80 RPM, Theta = 0) for both models."""
    params = params if params is not None else load_parameters()
    grid = Grid((("case", ("benchmark", "ast_delta1")),), Point(W0=192e3, Omega0=80 * RPM))
    return Study("headline", (grid,), params, Simulation(solver_settings(settings), max_duration))
