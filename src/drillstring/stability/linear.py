"""Linear stability of steady drilling: linearisation, characteristic roots and stability maps.

About the nominal motion q0(t) = q_off + q0' t (`drillstring.numerics.nominal`, docs/theory.md §3)
the perturbation x = q - q0 obeys, to first order, the linear delay equation with constant delay

    M x''(t) + C_eff x'(t) + K_eff x(t) + B x(t - tau0) = 0,      tau0 = 2 pi / (n Omega0),

with (derivation in docs/stability.md)

    cutting (6)-(8), (36)-(37):  d^ = e^T (x(t) - x(t - tau0)),  e = w_a - (V0/Omega0) w_t,
                                 K_eff = K + b e^T,  B = -b e^T,  b = n aez w_a + n ea2/2 w_t,
    wearflat (9)-(17):           sliding, lambda_b = lambda_b0 constant: no perturbation term,
    discs (18)-(26):             delta lambda = -(F/|gamma0|)(I - g g^T) W_d^T x',
                                 C_eff = C + sum_d (F_d/|gamma0_d|) W_d (I - g_d g_d^T) W_d^T.

The characteristic matrix is Delta(s) = s^2 M + s C_eff + K_eff + B exp(-s tau0). Its roots are
computed by Chebyshev collocation of the infinitesimal generator (Breda, Maset & Vermiglio, SIAM
J. Sci. Comput. 27 (2005) 482-495), which converges spectrally in the number of nodes, and each
candidate is refined by Newton's method on det Delta(s) = 0. The rigid axial translation
(x = axial pattern, K p = 0, e^T p cancels in the delay difference) is an exact root s = 0 of
every model; it moves the whole string, not the steady motion, and is removed.
"""

from __future__ import annotations

import itertools
import math
import time as wallclock
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import xarray as xr
from scipy.optimize import brentq, least_squares

from drillstring.errors import InputError, require
from drillstring.laws import law_module
from drillstring.laws.cutting import linear_directions
from drillstring.numerics.integrator import SolverSettings
from drillstring.numerics.nominal import (
    NominalSolution,
    nominal_solution,
    require_drilling,
    sliding_law_forces,
)
from drillstring.physics.conditions import SCENARIO, OperatingConditions, Scenario
from drillstring.physics.matrices import dense
from drillstring.physics.models import Model, require_regular_mass
from drillstring.physics.parameters import Parameters, load_parameters
from drillstring.physics.rig import rig_hash
from drillstring.physics.string_model import equivalent_parameters
from drillstring.simulation.rigs import RigSetup
from drillstring.simulation.runner import build_model, simulate
from drillstring.studies import Grid, OnPoint, Point, PointResult, Study, run_studies
from drillstring.studies.points import RIG_CASES
from drillstring.studies.store import Store

#: automatic number of Chebyshev intervals N of the collocation: NODES_PER_RADIAN per radian of
#: omega_max tau0 (omega_max: stiffest undamped frequency with the cutting stiffness), at least
#: MIN_NODES. Roots converge spectrally in N (convergence test, docs/stability.md).
NODES_PER_RADIAN = 0.8
MIN_NODES = 16
#: collocation candidates (rightmost first) refined by Newton's method
CANDIDATES = 4
#: Newton on det Delta: relative step tolerance and iteration cap
NEWTON_RTOL = 1e-12
NEWTON_MAX_ITER = 30
#: a growth rate within MARGINAL_RTOL |s| of zero (a damping ratio |Re s| / |s| below 1e-4) is
#: marginal, neither stable nor unstable: the amplitude changes by less than 2 pi 1e-4 = 0.06 %
#: per oscillation cycle, an e-folding time of at least 4500 s at the benchmark's torsional
#: root (|s| = 2.2 rad/s), near the 6000 s a simulation runs at most, and its sign rests on the
#: damping coefficients' fourth digit (the benchmark map at 150 RPM, 160-167 kN: Re s = -1.5e-5
#: to -1.4e-4 1/s beside unstable rates of order 1 1/s). The collocation and Newton resolve these
#: rates far better (to about 1e-13 1/s): the tolerance is one of meaning, not of round-off
MARGINAL_RTOL = 1e-4
#: relative accuracy of a root that Newton's method could not refine (the collocation estimate,
#: accepted by Newton only within this distance): its growth tolerance is at least this times |s|
UNREFINED_RTOL = 1e-3
#: classes of steady drilling by the rightmost root (`stability_classes`)
STABILITY_CLASSES = ("stable", "marginal", "unstable")


@dataclass(frozen=True)
class LinearSystem:
    """M x'' + C x' + K x + B x(t - delay) = 0 about the nominal motion (SI units), with the
    rank-one delayed term B = -b e^T of the cutting law: only the scalar e^T x is delayed."""

    M: np.ndarray  #: mass matrix
    C: np.ndarray  #: C_eff = viscous damping + disc damping C_disc
    K: np.ndarray  #: K_eff = stiffness + undelayed cutting stiffness b e^T
    b: np.ndarray  #: generalized cutting force per unit depth of cut [N/m, N m/m]
    e: np.ndarray  #: depth-of-cut perturbation d^ = e^T (x(t) - x(t - tau0)), eqs. (36)-(37)
    delay: float  #: tau0 = 2 pi / (n Omega0) [s]
    C_disc: np.ndarray  #: the viscous-like part of C due to the Coulomb discs

    @property
    def B(self) -> np.ndarray:
        """Delayed cutting stiffness -b e^T."""
        return -np.outer(self.b, self.e)

    @property
    def n_dof(self) -> int:
        return int(self.M.shape[0])

    @property
    def stiffest_frequency(self) -> float:
        """Highest undamped frequency sqrt(max |eig(M^-1 K_eff)|) [rad/s]."""
        return float(np.sqrt(np.max(np.abs(np.linalg.eigvals(np.linalg.solve(self.M, self.K))))))

    def default_nodes(self) -> int:
        """N resolving every mode up to the stiffest one over the delay interval."""
        return max(MIN_NODES, math.ceil(NODES_PER_RADIAN * self.stiffest_frequency * self.delay))

    def without_disc_damping(self) -> LinearSystem:
        """The same system with the disc linearisation dropped (discs kept only in the nominal
        solution): isolates the damping effect of spatial friction."""
        return replace(self, C=self.C - self.C_disc, C_disc=np.zeros_like(self.C_disc))

    def force(self, x: np.ndarray, xdot: np.ndarray, x_delayed: np.ndarray) -> np.ndarray:
        """Linear generalized force -(C x' + K x + B x(t - tau0)) = M x''."""
        force: np.ndarray = -(self.C @ xdot + self.K @ x + self.B @ x_delayed)
        return force

    def characteristic_matrix(self, s: complex) -> np.ndarray:
        """Delta(s) = s^2 M + s C + K + B exp(-s tau0)."""
        matrix: np.ndarray = s * s * self.M + s * self.C + self.K + self.B * np.exp(-s * self.delay)
        return matrix

    def characteristic_derivative(self, s: complex) -> np.ndarray:
        """d Delta / ds."""
        derivative: np.ndarray = (
            2.0 * s * self.M + self.C - self.delay * self.B * np.exp(-s * self.delay)
        )
        return derivative


def linearise(model: Model, nominal: NominalSolution | None = None) -> LinearSystem:
    """Linearisation of ``model`` about its nominal solution (module docstring, eqs. 36-37).

    An AST stop law (docs/rigs.md) is inactive for small perturbations of a nominal state away
    from the stops, and the linearisation ignores it then; a tool resting on a stop at the
    nominal state is a unilateral constraint that this linearisation does not cover, and is
    refused."""
    nominal = nominal if nominal is not None else nominal_solution(model)
    if model.stop is not None and nominal.lam[-1] != 0.0:
        raise InputError(
            f"model '{model.name}' is invalid for the linear stability analysis: its AST rests "
            f"on a stop at the nominal state (stop force {nominal.lam[-1]:.4g} N), a unilateral "
            "constraint the linearisation does not cover; simulate it instead"
        )
    p = model.params
    Omega0 = model.top_drive.speed(0.0)
    w_a, w_t = model.W[:, 0], model.W[:, 1]
    b, e = linear_directions(w_a, w_t, p.k_cut, p.k_torque, nominal.V0, Omega0)  # eqs. 36-37
    # the linear system is dense (n x n: the collocation matrix of `collocation_matrix` is a
    # dense 2 n + N eigenvalue problem, docs/rigs.md §6); each disc adds to its DOFs' entries
    M, C, K = (np.array(matrix, dtype=float) for matrix in (model.M, model.C, model.K))
    C_disc = np.zeros(C.shape)
    gamma0 = model.W.T @ nominal.velocity
    for law in model.laws:  # each law linearised about sliding (`drillstring.laws`)
        if not law.columns or (law.disc >= 0 and law.kinetic <= 0.0):
            continue
        local = law_module(law.kind).damping(law, gamma0[law.span], model.params)
        if local is None:
            continue
        Wd = dense(model.W[:, law.span])
        rows = np.flatnonzero(np.any(Wd != 0.0, axis=1))
        Wd = Wd[rows]
        C_disc[np.ix_(rows, rows)] += Wd @ local @ Wd.T
    return LinearSystem(
        M=M,
        C=C + C_disc,
        K=K + np.outer(b, e),
        b=b,
        e=e,
        delay=nominal.delay,
        C_disc=C_disc,
    )


def chebyshev_differentiation(N: int, delay: float) -> tuple[np.ndarray, np.ndarray]:
    """Nodes theta_j = delay/2 (cos(j pi/N) - 1), j = 0..N (theta_0 = 0, theta_N = -delay) and
    the differentiation matrix on them (Trefethen, Spectral Methods in MATLAB, cheb.m)."""
    x = np.cos(np.pi * np.arange(N + 1) / N)
    c = np.ones(N + 1)
    c[0] = c[-1] = 2.0
    c *= (-1.0) ** np.arange(N + 1)
    dx = x[:, None] - x[None, :]
    D = np.outer(c, 1.0 / c) / (dx + np.eye(N + 1))
    D -= np.diag(D.sum(axis=1))
    return 0.5 * delay * (x - 1.0), D * (2.0 / delay)


def collocation_matrix(system: LinearSystem, N: int) -> np.ndarray:
    """Chebyshev collocation A_N of the infinitesimal generator, size 2 n + N.

    The generator acts on histories (x, x') on [-tau0, 0]. Only the scalar z = e^T x is
    delayed, so the collocated history of x' and of the components of x other than z feeds no
    other equation: the full collocation matrix is block triangular and those blocks (Dirichlet
    differentiation matrices, spurious roots only) are dropped without changing the other
    eigenvalues. The unknowns are x(0), v = x'(0) and z(theta_1..theta_N); the rows impose
    x'(0) = v, M v' = -(K x(0) + C v - b z(-tau0)) and z'(theta_j) = lambda z(theta_j) with
    z(theta_0) = e^T x(0)."""
    n = system.n_dof
    _, D = chebyshev_differentiation(N, system.delay)
    Minv = np.linalg.inv(system.M)
    x, v, z = slice(0, n), slice(n, 2 * n), slice(2 * n, 2 * n + N)
    A = np.zeros((2 * n + N, 2 * n + N))
    A[x, v] = np.eye(n)
    A[v, x] = -Minv @ system.K
    A[v, v] = -Minv @ system.C
    A[v, 2 * n + N - 1] = Minv @ system.b  # -B x(-tau0) = b z(theta_N)
    A[z, x] = np.outer(D[1:, 0], system.e)
    A[z, z] = D[1:, 1:]
    return A


def collocation_roots(system: LinearSystem, N: int | None = None) -> np.ndarray:
    """Approximate characteristic roots (eigenvalues of A_N), rightmost first, with the trivial
    root s = 0 of the rigid axial translation removed. N = None: `LinearSystem.default_nodes`."""
    N = system.default_nodes() if N is None else N
    require(isinstance(N, int) and N >= 2, "nodes", N, "", "must be an integer >= 2")
    roots = np.linalg.eigvals(collocation_matrix(system, N))
    trivial = int(np.argmin(np.abs(roots)))
    if abs(roots[trivial]) < 1e-6 / system.delay:
        roots = np.delete(roots, trivial)
    return roots[np.argsort(-roots.real)]


@dataclass(frozen=True)
class Root:
    """A characteristic root s = growth rate + i frequency [1/s, rad/s]."""

    value: complex  #: Newton-refined root (the collocation estimate where Newton failed)
    estimate: complex  #: eigenvalue of the collocation matrix
    refined: bool  #: Newton converged next to the estimate (within 1e-3 relative)
    iterations: int

    @property
    def growth_rate(self) -> float:
        return float(self.value.real)

    @property
    def frequency(self) -> float:
        return float(abs(self.value.imag))

    @property
    def stability(self) -> str:
        """One of STABILITY_CLASSES (`stability_classes`: marginal within the growth rate's
        tolerance of zero)."""
        return str(stability_classes(self.growth_rate, self.frequency, self.refined))


def newton_root(
    system: LinearSystem, guess: complex, rtol: float = NEWTON_RTOL, max_iter: int = NEWTON_MAX_ITER
) -> tuple[complex, bool, int]:
    """Newton's method on f(s) = det Delta(s): s <- s - 1 / tr(Delta^-1 Delta').
    Returns (root, converged, iterations)."""
    s = complex(guess)
    scale = max(abs(s), 1.0 / system.delay)
    for iteration in range(1, max_iter + 1):
        try:
            ratio = np.trace(
                np.linalg.solve(
                    system.characteristic_matrix(s), system.characteristic_derivative(s)
                )
            )
        except np.linalg.LinAlgError:  # landed exactly on a root
            return s, True, iteration
        if ratio == 0 or not np.isfinite(ratio):
            return s, False, iteration
        step = 1.0 / ratio
        s -= step
        if abs(step) <= rtol * scale:
            return s, True, iteration
    return s, False, max_iter


def rightmost_roots(
    system: LinearSystem, N: int | None = None, count: int = CANDIDATES
) -> list[Root]:
    """The ``count`` rightmost roots with Im >= 0, Newton-refined, rightmost first.
    N = None: `LinearSystem.default_nodes`."""
    estimates = collocation_roots(system, N)
    estimates = estimates[estimates.imag >= -1e-9 * (1.0 + np.abs(estimates))]
    roots: list[Root] = []
    for estimate in estimates[:count]:
        value, converged, iterations = newton_root(system, estimate)
        # Newton must stay with the root it started from (else keep the estimate)
        near = bool(converged and abs(value - estimate) <= 1e-3 * max(abs(estimate), 1.0))
        value = complex(value.real, abs(value.imag)) if near else complex(estimate)
        if any(abs(value - r.value) <= 1e-8 * max(abs(value), 1.0) for r in roots):
            continue
        roots.append(
            Root(value=value, estimate=complex(estimate), refined=near, iterations=iterations)
        )
    return sorted(roots, key=lambda r: -r.value.real)


def rightmost_root(system: LinearSystem, N: int | None = None) -> Root:
    """The root with the largest real part (the trivial s = 0 excluded)."""
    return rightmost_roots(system, N)[0]


# Stability of one operating point and maps -----------------------------------------------------


@dataclass(frozen=True)
class StabilityCase:
    """Everything of a stability map except the (W0, Omega0) grid.

    With a ``rig`` (a `RigSetup`, docs/rigs.md) its multi-element model, the AST locked (model
    "benchmark") or free ("ast"), the parameters its lumped reduction (inclination and Delta
    keep their defaults: its survey and contacts set them).

    Parameters
    ----------
    model
        "benchmark" or "ast".
    inclination
        Borehole inclination Theta [deg], in [0, 90].
    Delta
        Share of the stabilizer friction above the AST [-], in [0, 1], eqs. (22)-(23).
    lead_angle
        AST lead angle beta [deg], in (0, 90); None: the parameter set's.
    K_b
        AST spring stiffness [N/m], > 0; None: the parameter set's.
    params
        The parameter set; None: the built-in set.
    nodes
        Collocation intervals N of the delay equation, an integer >= 1; None: automatic.
    rig
        A rig instead of the lumped models.
    """

    model: str = "benchmark"
    inclination: float = 0.0
    Delta: float = 1.0
    lead_angle: float | None = None
    K_b: float | None = None
    params: Parameters | None = None
    nodes: int | None = None  #: collocation intervals N (None: automatic)
    rig: RigSetup | None = None

    def __post_init__(self) -> None:
        for name in ("inclination", "Delta", "lead_angle", "K_b"):  # the scenario's fields
            if getattr(self, name) is not None:
                object.__setattr__(self, name, SCENARIO[name].check(getattr(self, name)))
        if self.nodes is not None:
            require(
                isinstance(self.nodes, int) and self.nodes >= 2,
                "nodes",
                self.nodes,
                "",
                "the number of collocation intervals must be an integer >= 2",
            )

    def build(self, W0: float, Omega0: float) -> Model:
        if self.rig is not None:
            scenario = Scenario(
                W0=W0,
                Omega0=Omega0,
                inclination=self.inclination,
                Delta=self.Delta,
                lead_angle=self.lead_angle,
                K_b=self.K_b,
            )
            return replace(self.rig, tool=self.model == "ast").build(scenario).model
        conditions = OperatingConditions(
            W0=W0, Omega0=Omega0, inclination=self.inclination, Delta=self.Delta
        )
        return build_model(self.model, conditions, self.params, self.lead_angle, self.K_b)


#: per-point outputs of `stability_point`, with units and meaning (NetCDF attributes)
POINT_FIELDS: dict[str, tuple[str, str]] = {
    "growth_rate": ("1/s", "real part of the rightmost characteristic root"),
    "frequency": ("rad/s", "imaginary part (>= 0) of the rightmost characteristic root"),
    "second_growth_rate": ("1/s", "real part of the next root (Im >= 0)"),
    "second_frequency": ("rad/s", "imaginary part of the next root (Im >= 0)"),
    "nominal_rop": ("m/s", "nominal rate of penetration V0, eq. (32)"),
    "delay": ("s", "nominal blade delay tau0 = 2 pi / (n Omega0)"),
    "refined": ("1", "1 if Newton's method on det Delta = 0 converged"),
}


def stability_point(case: StabilityCase, W0: float, Omega0: float) -> dict[str, float]:
    """Rightmost roots of steady drilling at (W0 [N], Omega0 [rad/s]): a pure function of its
    inputs (the per-point function of a map or study)."""
    model = case.build(W0, Omega0)
    nominal = nominal_solution(model)
    roots = rightmost_roots(linearise(model, nominal), case.nodes)
    second = roots[1] if len(roots) > 1 else None
    return {
        "growth_rate": roots[0].growth_rate,
        "frequency": roots[0].frequency,
        "second_growth_rate": second.growth_rate if second else math.nan,
        "second_frequency": second.frequency if second else math.nan,
        "nominal_rop": nominal.V0,
        "delay": nominal.delay,
        "refined": float(roots[0].refined),
    }


def growth_tolerance(growth_rate: Any, frequency: Any, refined: Any = True) -> np.ndarray:
    """Tolerance [1/s] within which a growth rate Re s [1/s] of a root with imaginary part
    ``frequency`` [rad/s] counts as zero: MARGINAL_RTOL |s|, or UNREFINED_RTOL |s| for a root
    Newton's method did not refine (``refined`` false; NaN counts as refined)."""
    modulus = np.hypot(np.asarray(growth_rate, dtype=float), np.asarray(frequency, dtype=float))
    unrefined = np.asarray(refined, dtype=float) == 0.0
    tolerance: np.ndarray = np.where(unrefined, UNREFINED_RTOL, MARGINAL_RTOL) * modulus
    return tolerance


def stability_classes(growth_rate: Any, frequency: Any, refined: Any = True) -> np.ndarray:
    """Class of steady drilling by its rightmost root, per point: "unstable" for a growth rate
    above `growth_tolerance`, "stable" below minus it, "marginal" within it, "" for a missing
    (NaN) rate. Arguments as for `growth_tolerance`, broadcast."""
    growth = np.asarray(growth_rate, dtype=float)
    tolerance = growth_tolerance(growth, frequency, refined)
    with np.errstate(invalid="ignore"):
        classes: np.ndarray = np.select(
            [growth > tolerance, growth < -tolerance, np.isfinite(growth)],
            ["unstable", "stable", "marginal"],
            "",
        )
    return classes


def map_classes(dataset: xr.Dataset) -> np.ndarray:
    """`stability_classes` of a stability map's points (variables growth_rate, frequency and
    refined of `stability_map`)."""
    refined = dataset["refined"].values if "refined" in dataset else True
    return stability_classes(dataset["growth_rate"].values, dataset["frequency"].values, refined)


def class_counts(classes: np.ndarray) -> dict[str, int]:
    """Points of each of STABILITY_CLASSES among ``classes`` (`stability_classes`)."""
    return {name: int(np.count_nonzero(classes == name)) for name in STABILITY_CLASSES}


@dataclass(frozen=True)
class Linearisation:
    """The study point function of stability maps: `stability_point` with ``nodes``
    collocation intervals (None: automatic). Status "ok", or "error" with the exception's
    message."""

    nodes: int | None = None
    rig: RigSetup | None = None  #: the rig of a rig's map (docs/rigs.md)

    name: ClassVar[str] = "stability"
    measures: ClassVar[dict[str, tuple[str, str]]] = POINT_FIELDS
    statuses: ClassVar[tuple[str, ...]] = ("ok", "error")
    #: ~1.5 ms a point: tasks of 100 points keep the per-task overhead of workers below ~5 %
    chunk: ClassVar[int] = 100

    def __call__(self, point: Point, params: Parameters) -> PointResult:
        case = StabilityCase(
            point.model,
            point.inclination,
            point.Delta,
            point.lead_angle,
            point.K_b,
            params,
            self.nodes,
            self.rig,
        )
        try:
            return PointResult("ok", stability_point(case, point.W0, point.Omega0))
        except Exception as error:  # a failing point is data, never the end of a map
            return PointResult(
                "error",
                {name: math.nan for name in POINT_FIELDS},
                message=("".join(traceback.format_exception_only(error)).strip()),
            )

    def provenance(self) -> dict[str, Any]:
        return {
            "method": "Chebyshev collocation of the infinitesimal generator "
            "(Breda-Maset-Vermiglio 2005), Newton on det Delta(s) = 0",
            "collocation_nodes": "automatic" if self.nodes is None else self.nodes,
        }


def stability_study(case: StabilityCase, W0: Sequence[float], Omega0: Sequence[float]) -> Study:
    """The study of a map: `Linearisation` on the grid W0 [N] x Omega0 [rad/s]. Invalid input
    raises `InputError` here, before any work."""
    W0s = np.asarray(W0, dtype=float)
    Omega0s = np.asarray(Omega0, dtype=float)
    require(
        W0s.ndim == 1 and W0s.size >= 1 and bool(np.all(np.isfinite(W0s))),
        "W0",
        W0s.tolist(),
        "N",
        "must be a non-empty 1-D grid of finite values",
    )
    require(
        Omega0s.ndim == 1 and Omega0s.size >= 1 and bool(np.all(np.isfinite(Omega0s))),
        "Omega0",
        Omega0s.tolist(),
        "rad/s",
        "must be a non-empty 1-D grid of finite values",
    )
    if case.rig is not None:
        require(case.params is None, "params", case.params, "", "must be None with a rig")
        require(
            case.model in RIG_CASES and (case.model == "benchmark" or case.rig.rig.ast is not None),
            "model",
            case.model,
            "",
            f"must be benchmark (AST locked) or, for a rig with an AST, ast (rig "
            f"'{case.rig.rig.name}')",
        )
        params = equivalent_parameters(case.rig.rig)
    else:
        params = case.params if case.params is not None else load_parameters()
    require_drilling(params, float(W0s.min()))
    model = replace(case, params=params).build(float(W0s[0]), float(Omega0s[0]))  # validates
    require_regular_mass(model)
    grid = Grid(
        (("W0", tuple(W0s.tolist())), ("Omega0", tuple(Omega0s.tolist()))),
        Point(
            model=case.model,
            inclination=case.inclination,
            Delta=case.Delta,
            lead_angle=case.lead_angle,
            K_b=case.K_b,
        ),
    )
    attrs = {
        "title": "linear stability of steady drilling: rightmost characteristic root",
        "model": case.model,
        "inclination_deg": case.inclination,
        "Delta": case.Delta,
        "lead_angle_deg": model.params.lead_angle,
        "spring_stiffness_N_per_m": model.params.K_b,
    }
    if case.rig is not None:
        attrs.update(rig=case.rig.rig.name, rig_hash=rig_hash(case.rig.rig))
    return Study(
        "stability", (grid,), params, Linearisation(case.nodes, case.rig), tuple(attrs.items())
    )


def stability_map(
    case: StabilityCase,
    W0: Sequence[float],
    Omega0: Sequence[float],
    *,
    store: Store | str | Path | None = None,
    jobs: int = 1,
    scheduler: str | None = None,
    on_point: OnPoint | None = None,
    on_start: Callable[[int, int], None] | None = None,
) -> xr.Dataset:
    """Growth rate of the rightmost root of the linearised delay equations about steady
    drilling on the grid W0 x Omega0.

    The points run through `drillstring.studies.run_studies`: in this process by default
    (``jobs = 1``; the points are fast), or on ``jobs`` local processes or a Dask
    ``scheduler``; with a ``store`` finished points are kept and reused on a rerun. Write the
    map with `drillstring.studies.save` (NetCDF, h5netcdf engine).

    Parameters
    ----------
    case
        Model, inclination, Delta, AST design, parameters and collocation intervals.
    W0
        Weights on bit of the grid [N], each > 0.
    Omega0
        Rotary speeds of the grid [rad/s], each > 0.
    store
        A `Store` or its SQLite file's path; None: nothing kept.
    jobs
        Local processes, >= 1 (default 1: in this process).
    scheduler
        Address of a Dask distributed scheduler to run on instead.
    on_point, on_start
        Progress callbacks, as for `drillstring.studies.run_studies`.

    Returns
    -------
    xarray.Dataset
        Dims W0, Omega0; variables `POINT_FIELDS` (growth rate Re s [1/s], frequency Im s
        [rad/s], ...) and status, with units and provenance attributes.
    """
    outcome = run_studies(
        [stability_study(case, W0, Omega0)],
        store=store,
        jobs=jobs,
        scheduler=scheduler,
        on_point=on_point,
        on_start=on_start,
    )
    dataset = outcome.datasets[0]
    dataset.attrs.update(
        wall_time_s=outcome.wall_time,
        computed=outcome.computed,
        reused=outcome.reused,
        created=wallclock.strftime("%Y-%m-%dT%H:%M:%S%z"),
    )
    return dataset


# Nonlinear reference and simulator comparison ---------------------------------------------------


def nonlinear_force(
    model: Model, t: float, q: Callable[[float], np.ndarray], qdot: np.ndarray
) -> np.ndarray:
    """Generalized force h + W lambda = M q'' of the nonlinear model at time t for the motion
    q(.) (a callable giving q at any past time) with velocity ``qdot`` at t, in steady drilling
    (bit advancing and turning: wearflat laws sliding, discs sliding, cutting, eqs. 6-26).

    The state-dependent delay t_n solves Phi_b(t) - Phi_b(t - t_n) = 2 pi / n (eq. 8) exactly;
    this is the reference for testing `LinearSystem.force`."""
    p = model.params
    require(
        bool(model.bit_axial(qdot) > 0 and model.bit_angle(qdot) > 0),
        "bit velocity",
        qdot.tolist(),
        "",
        "the reference force needs a bit that advances and turns",
    )
    phi_now = model.bit_angle(q(t))
    blade = 2.0 * math.pi / p.n
    tau0 = blade / model.conditions.Omega0
    t_n = brentq(
        lambda s: phi_now - model.bit_angle(q(t - s)) - blade,
        0.5 * tau0,
        2.0 * tau0,
        xtol=1e-15 * tau0,
        rtol=4 * np.finfo(float).eps,
    )
    depth = model.bit_axial(q(t)) - model.bit_axial(q(t - t_n))  # eq. (7)
    lam = sliding_law_forces(model, qdot)
    h = (
        model.f0
        + model.f1 * t
        - model.K @ q(t)
        - model.C @ qdot
        - (model.W[:, 0] * p.k_cut + model.W[:, 1] * p.k_torque) * depth
    )
    force: np.ndarray = h + model.W @ lam
    return force


@dataclass(frozen=True)
class OscillationFit:
    """y(t) ~ exp(sigma t) (a cos(omega t) + b sin(omega t)) + c fitted to a signal."""

    growth_rate: float  #: sigma [1/s]
    frequency: float  #: omega [rad/s]
    amplitude_start: float
    amplitude_end: float
    residual: float  #: rms misfit relative to the rms signal


def fit_oscillation(t: np.ndarray, y: np.ndarray) -> OscillationFit:
    """Least-squares fit of a growing/decaying sinusoid, started from data only: frequency from
    the mean spacing of zero crossings, growth rate from the log of the peak envelope."""
    require(
        t.size >= 16 and t.size == y.size,
        "samples",
        t.size,
        "",
        "need >= 16 samples of t and y of equal length",
    )
    t0 = t - t[0]
    y0 = y - np.mean(y)
    crossings = np.flatnonzero(np.signbit(y0[:-1]) != np.signbit(y0[1:]))
    require(
        crossings.size >= 4,
        "zero crossings",
        int(crossings.size),
        "",
        "the window must hold at least two oscillation periods",
    )
    omega = math.pi * (crossings.size - 1) / (t0[crossings[-1]] - t0[crossings[0]])
    peaks = [np.max(np.abs(y0[i : j + 1])) for i, j in itertools.pairwise(crossings)]
    centres = 0.5 * (t0[crossings[:-1]] + t0[crossings[1:]])
    sigma = float(np.polyfit(centres, np.log(peaks), 1)[0])
    scale = float(np.max(np.abs(y0))) or 1.0

    def model(x: np.ndarray) -> np.ndarray:
        s, w, a, b, c = x
        fitted: np.ndarray = np.exp(s * t0) * (a * np.cos(w * t0) + b * np.sin(w * t0)) + c
        return fitted

    basis = np.exp(sigma * t0)[:, None] * np.column_stack([np.cos(omega * t0), np.sin(omega * t0)])
    a, b = np.linalg.lstsq(basis, y0, rcond=None)[0]
    fit = least_squares(
        lambda x: (model(x) - y) / scale,
        np.array([sigma, omega, a, b, float(np.mean(y))]),
        x_scale="jac",
        xtol=1e-14,
        ftol=1e-14,
        gtol=1e-14,
    )
    s, w, a, b, _ = fit.x
    amplitude = math.hypot(a, b)
    rms = float(np.sqrt(np.mean((y - np.mean(y)) ** 2))) or 1.0
    return OscillationFit(
        growth_rate=float(s),
        frequency=abs(float(w)),
        amplitude_start=amplitude,
        amplitude_end=amplitude * math.exp(s * t0[-1]),
        residual=float(np.sqrt(np.mean(fit.fun**2))) * scale / rms,
    )


@dataclass(frozen=True)
class SimulationCheck:
    """Rightmost root against the simulated growth of a tiny perturbation of steady drilling."""

    root: Root
    axial: OscillationFit  #: fit of U_b' - V0 over the window
    torsional: OscillationFit  #: fit of Phi_b' - Omega0 over the window
    window: tuple[float, float]  #: [s]
    smooth: bool  #: up to the window's end: no bouncing, no backward rotation, U_b', Phi_b' > 0
    max_deviation: float  #: max |U_b' - V0| / V0 in the window [-]

    def relative_errors(self, fit: OscillationFit) -> tuple[float, float]:
        """(growth-rate error, frequency error) of ``fit`` relative to the root."""
        return (
            fit.growth_rate / self.root.growth_rate - 1.0,
            fit.frequency / self.root.frequency - 1.0,
        )


def check_against_simulation(
    case: StabilityCase,
    W0: float,
    Omega0: float,
    window: tuple[float, float],
    perturbation: float = 1e-9,
    record_interval: float = 2.5e-4,
) -> SimulationCheck:
    """Simulate from the nominal state plus ``perturbation`` (the paper's dimensionless initial
    perturbation, `drillstring.numerics.nominal.initial_state`) up to the end of ``window`` [s] and
    fit a growing (or decaying) sinusoid to the bit velocities over ``window``."""
    start, end = window
    require(0.0 <= start < end, "window", window, "s", "needs 0 <= start < end")
    result = simulate(
        case.model if case.rig is None else replace(case.rig, tool=case.model == "ast"),
        W0=W0,
        Omega0=Omega0,
        inclination=case.inclination,
        Delta=case.Delta,
        lead_angle=case.lead_angle,
        K_b=case.K_b,
        params=case.params,
        duration=end,
        perturbation=perturbation,
        settings=SolverSettings(record_interval=record_interval),
    )
    tr = result.trajectory
    axial = tr.bit_axial_speed - result.nominal.V0
    torsional = tr.bit_speed - Omega0
    inside = (tr.t >= start) & (tr.t <= end)
    c = result.counters
    smooth = (
        result.status != "diverged"
        and c["bouncing_steps"] == 0
        and c["backward_steps"] == 0
        and bool(np.all(tr.bit_axial_speed > 0))
        and bool(np.all(tr.bit_speed > 0))
        and bool(np.all(tr.depth_of_cut[1:] > 0))
    )
    return SimulationCheck(
        root=rightmost_root(linearise(result.model, result.nominal), case.nodes),
        axial=fit_oscillation(tr.t[inside], axial[inside]),
        torsional=fit_oscillation(tr.t[inside], torsional[inside]),
        window=(start, end),
        smooth=smooth,
        max_deviation=float(np.max(np.abs(axial[inside])) / result.nominal.V0),
    )
