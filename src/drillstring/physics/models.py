"""Mechanical models as data: mass matrix, linear smooth forces and force-law directions.

Every model in drillstring has the form of eq. (2) with a smooth part that is linear,

    h(t, q, q') = f0 + K v_d t - K q - C q' - w_a W^c - w_t T^c,

where v_d is the velocity pattern imposed by the top drive (the pipe spring is stretched by
Omega0 t), and W^c, T^c are the delayed cutting laws acting along the first two columns of W
(the same directions as the wearflat laws). The columns of W are, in this order: wearflat axial
lambda_ba, wearflat torque lambda_bt, then (axial, tangential) pairs of isotropic Coulomb discs,
and last, where the model has one (`StopLaw`, only rigs whose AST has a finite stroke), the AST's
stop law lambda_s along the tool's travel.
Adding a model means writing one small builder like `benchmark` or `ast` below.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np
from scipy.sparse import csr_array, issparse

from drillstring.errors import InputError, require
from drillstring.physics.conditions import Scenario
from drillstring.physics.controllers import PIDrive
from drillstring.physics.drive import Drive, IdealDrive, check_drive
from drillstring.physics.formations import Formations
from drillstring.physics.hoisting import AxialLoad
from drillstring.physics.matrices import (
    Matrix,
    condition_number,
    dense,
    largest_eigenvalue,
    quadratic_form,
    sparse,
)
from drillstring.physics.parameters import Parameters


@dataclass(frozen=True)
class StopLaw:
    """The AST's stroke limits (docs/rigs.md, docs/theory.md §4): the travel x = w_s^T q (the
    last column of W; x = U_u - U_l, positive when the load compresses the spring) is bounded by
    the closed stop x >= ``closed`` and the open stop x <= ``open`` [m] (-inf, inf: none), with
    Newton's impact law of ``restitution`` e in [0, 1]. ``preload`` [N] is the spring force at
    x = 0 (it is in the model's f0), kept here for the nominal solution and the solver's scale."""

    closed: float  #: x at the closed stop, -stroke_closed [m]
    open: float  #: x at the open stop, stroke_open [m]
    restitution: float  #: Newton's coefficient e [-]
    preload: float  #: spring preload F_p [N]


@dataclass(frozen=True)
class LawInstance:
    """One force law of a model: its kind (a key of `drillstring.laws.LAW_KINDS`), its columns
    of W (``first`` .. ``first + columns - 1``), their names, and for a disc its kinetic and
    static bounds [N] and its index among the discs."""

    kind: str
    first: int
    columns: int
    names: tuple[str, ...]
    kinetic: float = 0.0
    static: float = 0.0
    disc: int = -1

    @property
    def span(self) -> slice:
        """Its columns of W."""
        return slice(self.first, self.first + self.columns)

    @property
    def carries_force(self) -> bool:
        """Whether it has columns of its own and can carry a force (a disc of radius 0 carries
        none at any velocity)."""
        return self.columns > 0 and not (self.disc >= 0 and self.kinetic <= 0.0)


@dataclass(frozen=True)
class Model:
    """A linear drilling model with set-valued laws (all SI), of the form of eq. (2) with the
    linear smooth part h(t, q, q') = f0 + K v_d t - K q - C q' - w_a W^c - w_t T^c and the
    force laws along the columns of W (wearflat, stabilizer Coulomb discs, the AST's stop).
    Built by `build_model` or `MODELS`. M, K, C and W are a `drillstring.physics.matrices.
    Matrix`: dense arrays for the paper's lumped models, sparse (`drillstring.physics.matrices.
    SparseMatrix`, O(n) entries) for the rigs' multi-element ones; the code treats both alike.

    Attributes
    ----------
    name
        "benchmark" or "ast".
    dof_names
        Names of the generalized coordinates q.
    M
        Mass matrix [kg, kg m, kg m^2], shape (n_dof, n_dof).
    K
        Stiffness matrix [N/m, N, N m/rad].
    C
        Viscous damping matrix [N s/m, N s, N m s/rad].
    f0
        Constant generalized force (weight minus hook-load) [N, N m].
    drive_velocity
        v_d: velocity imposed through the pipe spring (K v_d t in the forces) [m/s, rad/s].
    axial_pattern
        Rigid axial translation (K p = 0), unit bit displacement [-].
    W
        Generalized force directions of the laws, shape (n_dof, n_laws).
    law_names
        Names of the force laws (the columns of W).
    disc_bounds
        Radius of each Coulomb disc [N].
    params
        The parameter set.
    conditions
        The operating conditions.
    stop
        The AST's stop law (last column of W); None for none.
    static_bounds
        Static friction bound of each disc [N] (``mu_s F_n``, the stiction law of
        `drillstring.laws.stiction`), at least its kinetic bound ``disc_bounds``; None: equal to
        it (Coulomb discs).
    drive
        The top drive's set-point (`drillstring.physics.drive`); None: the constant speed
        ``conditions.Omega0``. It must start at ``conditions.Omega0``.
    controller
        The controlled top drive (`drillstring.physics.top_drive.PIDrive`) whose angle Phi_td is
        the last coordinate of q (`drillstring.physics.top_drive.attach`); None: the top turns
        exactly at the set-point (the ideal drive, the paper's).
    top_damping
        c: the damping force on q per unit of the top's speed [N s, N m s/rad] through the dampers
        at the top (a rig's top Kelvin-Voigt element); its ideal-drive force c Omega0 is in f0.
        None: none.
    f_rate
        The force of the drive's damping to its set-point per unit of s'(t) [N, N m] (a kernel
        channel of amplitude s'(t); `drillstring.physics.top_drive`); None: none.
    on_bottom
        False for the bit lifted off bottom: no bit-rock interaction at all (the cutting and
        wearflat laws are replaced by the ``lifted`` law, which carries no force).
    formations
        The rock by depth (`drillstring.physics.formations.Formations`): the bit law's constants
        of ``params`` are those of the layer that holds the bit at t = 0, and the time-stepper
        switches them where the bit crosses an interface; None: one rock, ``params``'.
    axial
        The axial set-point's force channel (`drillstring.physics.hoisting.AxialLoad`, attached
        by `drillstring.physics.axial.attach_axial`): a weight on bit, hook load or block speed
        over time; None: f0's constant weight (today's single operating point).
    tag_height
        The bit's height above the uncut rock at t = 0 [m] of a run that tags bottom
        (`tagging`: on bottom, the bit-rock laws over a rock whose top lies that far below the
        bit's start, f0 and the steady state the lifted model's); None: the bit on the rock (or
        lifted, ``on_bottom`` False).
    buoyed_weight
        W_s, the string's buoyed weight along the well [N] (a rig's: eq. 53, its hook load is
        H0 = W_s - W0 on bottom, W_s off bottom); None for the lumped models (no string weight).
    """

    name: str
    dof_names: tuple[str, ...]  #: generalized coordinates q
    M: Matrix  #: mass matrix [kg, kg m, kg m^2]
    K: Matrix  #: stiffness matrix [N/m, N, N m/rad]
    C: Matrix  #: viscous damping matrix [N s/m, N s, N m s/rad]
    f0: np.ndarray  #: constant generalized force (weight minus hook-load) [N, N m]
    drive_velocity: np.ndarray  #: v_d: velocity imposed through the pipe spring, K v_d t in h
    axial_pattern: np.ndarray  #: rigid axial translation (K p = 0), unit bit displacement
    W: Matrix  #: generalized force directions of the laws, shape (n_dof, n_laws)
    law_names: tuple[str, ...]
    disc_bounds: np.ndarray  #: radius of each Coulomb disc [N]
    params: Parameters
    conditions: Scenario
    stop: StopLaw | None = None  #: the AST's stop law (last column of W), None for none
    static_bounds: np.ndarray | None = None  #: static bound of each disc [N] (None: kinetic)
    drive: Drive | None = None  #: the top drive's set-point (None: constant at Omega0)
    controller: PIDrive | None = None  #: the controlled drive (Phi_td last in q), None: ideal
    top_damping: np.ndarray | None = None  #: c, the top dampers' force per top speed
    f_rate: np.ndarray | None = None  #: the drive's damping force per unit of s'(t)
    on_bottom: bool = True  #: False: the bit lifted off bottom
    formations: Formations | None = None  #: the rock by depth (None: one rock, ``params``')
    axial: AxialLoad | None = None  #: the axial set-point's channel (None: f0's weight alone)
    buoyed_weight: float | None = None  #: W_s [N] of a rig (None: a lumped model)
    tag_height: float | None = None  #: the bit's start above the rock [m] (None: on it)

    def __post_init__(self) -> None:
        """Drop negligible Coulomb discs (`negligible_bounds`); the static bounds and the drive
        resolved and checked."""
        bounds = np.asarray(self.disc_bounds, dtype=float)
        kept = negligible_bounds(bounds, self.f0)
        object.__setattr__(self, "disc_bounds", kept)
        static = (
            kept.copy() if self.static_bounds is None else np.asarray(self.static_bounds, float)
        )
        if static.shape != kept.shape or not np.all(np.isfinite(static)):
            raise InputError(
                f"static_bounds {static.tolist()} N are invalid: one finite bound per disc "
                f"({kept.size}) is needed"
            )
        static = np.where(kept > 0.0, static, 0.0)  # (a dropped disc carries no force at all)
        low = static < kept
        if np.any(low):
            d = int(np.flatnonzero(low)[0])
            raise InputError(
                f"static_bounds[{d}] = {static[d]:.6g} N is below the disc's kinetic bound "
                f"{kept[d]:.6g} N; the static friction must be at least the kinetic one"
            )
        object.__setattr__(self, "static_bounds", static)
        drive = IdealDrive(self.conditions.Omega0) if self.drive is None else self.drive
        check_drive(drive, self.conditions.Omega0)
        object.__setattr__(self, "drive", drive)

    @property
    def n_dof(self) -> int:
        """Number of degrees of freedom (length of q)."""
        return int(self.M.shape[0])

    @property
    def n_laws(self) -> int:
        """Number of set-valued law components (columns of W)."""
        return int(self.W.shape[1])

    @cached_property
    def omega_max(self) -> float:
        """The highest undamped natural frequency [rad/s] with the cutting stiffness
        (`stiffest_frequency`'s eigenvalue problem, solved once per model)."""
        return _stiffest_frequency(self)

    @property
    def top_drive(self) -> Drive:
        """The top drive (resolved: never None)."""
        assert self.drive is not None  # (set by __post_init__)
        return self.drive

    @property
    def laws(self) -> tuple[LawInstance, ...]:
        """The model's force laws with their columns of W (`LawInstance`; the kinds of
        `drillstring.laws.LAW_KINDS`): the cutting and wearflat laws on columns 0, 1, one disc
        per pair of columns after them (``stiction`` where its static bound exceeds the kinetic
        one, else ``coulomb``), and the stop, last, where the model has one. Off bottom the bit's
        columns carry the ``lifted`` law instead of cutting and wearflat."""
        assert self.static_bounds is not None  # (set by __post_init__)
        laws = (
            [
                LawInstance("cutting", 0, 0, ()),  # (along the wearflat's columns, none of its own)
                LawInstance("wearflat", 0, 2, self.law_names[0:2]),
            ]
            if self.on_bottom
            else [LawInstance("lifted", 0, 2, self.law_names[0:2])]
        )
        for d, (kinetic, static) in enumerate(
            zip(self.disc_bounds, self.static_bounds, strict=True)
        ):
            kind = "stiction" if static > kinetic else "coulomb"
            first = 2 + 2 * d
            names = self.law_names[first : first + 2]
            laws.append(LawInstance(kind, first, 2, names, float(kinetic), float(static), d))
        if self.controller is not None and self.controller.limited:  # after the discs
            first = 2 + 2 * len(self.disc_bounds)
            limit = self.controller.torque_limit
            names = self.law_names[first : first + 2]  # (the limit's column, an unused one)
            laws.append(LawInstance("motor", first, 2, names, kinetic=limit))
        if self.stop is not None:
            laws.append(LawInstance("stop", self.n_laws - 1, 1, self.law_names[-1:]))
        return tuple(laws)

    @property
    def K_string(self) -> Matrix:
        """K without a drill line's spring (`drillstring.physics.hoisting.AxialLoad`): the
        string's own stiffness, singular along the rigid axial translation ``axial_pattern``
        (the static and steady states are solved with it: the line carries H0 there)."""
        line = self.axial
        if line is None or line.k_line == 0.0:
            return self.K
        return line_stiffness(self.K, line.top, -line.k_line)

    @property
    def C_string(self) -> Matrix:
        """C without a drill line's dashpot (`K_string`): in the steady state the block moves
        with the string and the dashpot carries nothing."""
        line = self.axial
        if line is None or line.c_line == 0.0:
            return self.C
        return line_stiffness(self.C, line.top, -line.c_line)

    @property
    def hook_load(self) -> float | None:
        """H0 [N], the hook load of f0 (a rig's W_s - W0 on bottom, W_s off bottom); None for
        a lumped model."""
        if self.buoyed_weight is None:
            return None
        return self.buoyed_weight - self.held_wob

    @property
    def held_wob(self) -> float:
        """The weight on bit that f0 holds [N]: W0 on bottom, 0 lifted or before tagging bottom
        (the hook carries the whole string)."""
        return self.conditions.W0 if self.on_bottom and self.tag_height is None else 0.0

    @property
    def hanging(self) -> Model:
        """The lifted model of a model that tags bottom (its steady state and state at rest:
        the bit above the rock), else the model itself."""
        return self if self.tag_height is None else replace(self, on_bottom=False, tag_height=None)

    @property
    def motor_limit(self) -> LawInstance | None:
        """The law of the drive's motor torque limit (`drillstring.laws.motor`), None without
        one."""
        return next((law for law in self.laws if law.kind == "motor"), None)

    @property
    def f1(self) -> np.ndarray:
        """Force of the drive's winding per unit of s(t) (`drillstring.physics.drive`): the top
        drive winds the pipe spring by v_d s(t), K v_d s(t) in h (s(t) = t for the ideal drive)."""
        f1: np.ndarray = self.K @ self.drive_velocity
        return f1

    def bit_axial(self, q: np.ndarray) -> np.ndarray:
        """U_b from coordinates (last axis)."""
        U_b: np.ndarray = q @ self.W[:, 0]  # (a NumPy scalar for a single state)
        return U_b

    def bit_angle(self, q: np.ndarray) -> np.ndarray:
        """Phi_b from coordinates (last axis)."""
        Phi_b: np.ndarray = q @ self.W[:, 1]  # (a NumPy scalar for a single state)
        return Phi_b

    def elastic_energy(self, t: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Energy of the pipe spring (and AST spring) [J]: 1/2 (q - v_d s)^T K (q - v_d s), s =
        the drive's winding s(t) (t for the ideal drive)."""
        x = q - np.multiply.outer(self.top_drive.winding_at(t), self.drive_velocity)
        energy: np.ndarray = 0.5 * quadratic_form(self.K, x, x)
        return energy

    def kinetic_energy(self, u: np.ndarray) -> np.ndarray:
        """Kinetic energy u^T M u / 2 [J] of velocities ``u`` (any leading shape)."""
        energy: np.ndarray = 0.5 * quadratic_form(self.M, u, u)
        return energy

    def drive_power(self, t: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Power of the top drive [W]: s' v_d . K (v_d s - q), s = the drive's winding s(t)."""
        drive = self.top_drive
        x = np.multiply.outer(drive.winding_at(t), self.drive_velocity) - q
        power: np.ndarray = drive.winding_rate(t) * (x @ (self.K @ self.drive_velocity))
        return power


def line_stiffness(K: Matrix, top: int, k_line: float) -> Matrix:
    """K with a spring ``k_line`` [N/m] from DOF ``top`` to the ground added (dense or sparse
    as K; a damping matrix C with a dashpot [N s/m] alike)."""
    n = K.shape[0]
    line = csr_array(([k_line], ([top], [top])), shape=(n, n))
    return sparse(K + line) if issparse(K) else dense(K + line.toarray())


#: a Coulomb disc whose bound is below this fraction of the model's largest constant force is
#: dropped (bound 0): the machine epsilon, below which it changes no force sum by more than
#: round-off, while the solver's scaling by 1 / bound would overflow for bounds near the
#: smallest floats (a 1e-300 deg inclination)
NEGLIGIBLE_BOUND = float(np.finfo(float).eps)


def negligible_bounds(bounds: np.ndarray, f0: np.ndarray) -> np.ndarray:
    """``bounds`` [N] with those below `NEGLIGIBLE_BOUND` times the largest of |f0| [N] and the
    bounds set to 0 (the disc then transmits no force, as in a vertical well)."""
    scale = max(float(np.max(np.abs(f0), initial=0.0)), float(np.max(bounds, initial=0.0)))
    kept: np.ndarray = np.where(bounds < NEGLIGIBLE_BOUND * scale, 0.0, bounds)
    return kept


def _disc_bound(params: Parameters, conditions: Scenario) -> float:
    """mu_w F_N, the full stabilizer friction, eqs. (18)-(19)."""
    return params.mu_w * params.normal_force(conditions.inclination)


def benchmark(params: Parameters, conditions: Scenario) -> Model:
    """The 2-DOF benchmark model, q = [U_b, Phi_b], eq. (3)."""
    M = np.diag([params.M_tot, params.I_tot])
    K = np.diag([0.0, params.C_p])
    C = np.diag([params.D, params.D_Phi])
    W = np.array([[1.0, 0.0, 1.0, 0.0], [0.0, 1.0, 0.0, params.R]])
    return Model(
        name="benchmark",
        dof_names=("U_b", "Phi_b"),
        M=M,
        K=K,
        C=C,
        f0=np.array([conditions.W0, 0.0]),
        drive_velocity=np.array([0.0, conditions.Omega0]),
        axial_pattern=np.array([1.0, 0.0]),
        W=W,
        law_names=("lambda_ba", "lambda_bt", "lambda_Ta", "lambda_Tt"),
        disc_bounds=np.array([_disc_bound(params, conditions)]),
        params=params,
        conditions=conditions,
        static_bounds=np.array([_disc_bound(params, conditions)]) * params.static_friction_ratio,
    )


def ast(params: Parameters, conditions: Scenario) -> Model:
    """The 3-DOF model with the anti-stall tool, q = [U, U_b, Phi_b], eq. (5).

    The spline constraint (4) U - U_b = alpha (Phi - Phi_b) is eliminated (Appendix A): the angle
    above the tool is Y = Phi = e . q with e = [1/alpha, -1/alpha, 1]. The submerged weight is
    lumped above the tool (W_bs = 0): only W0 enters the dynamics, the split would only shift the
    static spring deflection (docs/theory.md §1).
    """
    alpha = params.alpha
    I_a, I_b, M_a, M_b = params.I_a, params.I_b, params.M_a, params.M_b
    e = np.array([1.0 / alpha, -1.0 / alpha, 1.0])  # Y = Phi_b + (U - U_b) / alpha
    s = np.array([1.0, -1.0, 0.0])  # spring stroke U - U_b
    e_U = np.array([1.0, 0.0, 0.0])
    e_Phib = np.array([0.0, 0.0, 1.0])
    M = np.diag([M_a, M_b, I_b]) + I_a * np.outer(e, e)  # = eq. (5)
    K = params.K_b * np.outer(s, s) + params.C_p * np.outer(e, e)
    C = (
        params.D_b * np.outer(s, s)
        + params.D_Phi * np.outer(e, e)
        + params.D * np.outer(e_U, e_U)
        + params.D_Phib * np.outer(e_Phib, e_Phib)
    )
    R = params.R
    W = np.array(
        [
            [0.0, 0.0, 1.0, R / alpha, 0.0, 0.0],
            [1.0, 0.0, 0.0, -R / alpha, 1.0, 0.0],
            [0.0, 1.0, 0.0, R, 0.0, R],
        ]
    )
    bound = _disc_bound(params, conditions)
    return Model(
        name="ast",
        dof_names=("U", "U_b", "Phi_b"),
        M=M,
        K=K,
        C=C,
        f0=np.array([conditions.W0, 0.0, 0.0]),
        drive_velocity=np.array([0.0, 0.0, conditions.Omega0]),
        axial_pattern=np.array([1.0, 1.0, 0.0]),
        W=W,
        law_names=("lambda_ba", "lambda_bt", "lambda_Ta", "lambda_Tt", "lambda_Tba", "lambda_Tbt"),
        disc_bounds=np.array([conditions.Delta * bound, (1.0 - conditions.Delta) * bound]),
        params=params,
        conditions=conditions,
        static_bounds=np.array([conditions.Delta * bound, (1.0 - conditions.Delta) * bound])
        * params.static_friction_ratio,
    )


def lifted(model: Model) -> Model:
    """A lumped model with the bit lifted off bottom: the hook carries W0 too (f0 without it:
    no weight on bit) and no bit-rock law (`Model.on_bottom`); the scenario keeps the W0 it
    drills with on bottom. (A rig is built off bottom by `drillstring.physics.string_model.
    build`, its contacts from the string's tension then.)"""
    f0 = np.array(model.f0, dtype=float)
    f0[0] -= model.conditions.W0  # (the lumped models' W0 acts on their first, axial DOF)
    return replace(model, f0=f0, on_bottom=False)


def require_tag_height(height: object) -> None:
    """`InputError` unless ``height`` (the bit's height above the rock, `tagging`) is a finite
    number >= 0 [m]."""
    if not (isinstance(height, (int, float)) and math.isfinite(height) and height >= 0.0):
        raise InputError(
            f"tag_height = {height!r} m is invalid: the bit's height above the rock must be a "
            "finite number >= 0"
        )


def tagging(model: Model, height: float) -> Model:
    """A lifted model (`lifted`, or a rig built off bottom) whose bit starts ``height`` [m, >= 0,
    finite] above the rock and drills once it reaches it (docs/theory.md §4.8): on bottom for
    the bit-rock laws, over a rock whose uncut top lies that far below the bit's start
    (`Model.tag_height`); f0 (the hook carries the string) and the steady state stay the
    lifted model's. `InputError` for a height that is not finite and >= 0 or a model on bottom."""
    require_tag_height(height)
    if model.on_bottom:
        raise InputError(
            f"tag_height: the '{model.name}' model has the bit on bottom; a run that tags bottom "
            "starts from the lifted model"
        )
    return replace(model, on_bottom=True, tag_height=float(height))


#: largest condition number of a model's mass matrix: beyond it the matrix is singular to working
#: precision (a lead angle near 0 makes the AST's coupling I_a / alpha^2 overwhelm the masses)
MAX_MASS_CONDITION = 1e12


def require_regular_mass(model: Model) -> None:
    """`InputError` unless the mass matrix of ``model`` is finite and its condition number below
    `MAX_MASS_CONDITION` (the one check of the simulations and the stability maps, lumped models
    and rigs alike), naming the lead angle that usually causes it."""
    M = model.M
    entries = csr_array(M).data if issparse(M) else np.asarray(M)  # (a sparse one's stored ones)
    finite = bool(np.all(np.isfinite(entries)))
    condition = condition_number(model.M) if finite else math.inf
    require(
        condition < MAX_MASS_CONDITION,
        "mass matrix",
        f"cond = {condition:.2g}",
        "",
        f"the mass matrix of the '{model.name}' model is singular to working precision; "
        f"check the masses, inertias and the lead angle (now {model.params.lead_angle} deg)",
    )


MODELS: dict[str, Callable[[Parameters, Scenario], Model]] = {
    "benchmark": benchmark,
    "ast": ast,
}
"""The two lumped models by name: "benchmark" (the conventional BHA) and "ast" (with the
anti-stall tool); each builds a `Model` from a `Parameters` and the `Scenario`."""


def stiffest_frequency(model: Model) -> float:
    """`Model.omega_max`: computed once per model (module function kept for its callers)."""
    return model.omega_max


def _stiffest_frequency(model: Model) -> float:
    """Highest undamped natural frequency [rad/s] of the model with the cutting stiffness
    n a eps zeta on the bit axial coordinate (and its torque coupling) included: the square root
    of the largest |lambda| of M^-1 (K + k_cut w_a w_a^T + k_torque w_t w_a^T)
    (`drillstring.physics.matrices.largest_eigenvalue`: dense up to its `DENSE_LIMIT` DOFs, an
    Arnoldi iteration on the sparse matrices above, equal to round-off); with formations the
    highest over their layers (the step must resolve the stiffest rock)."""
    layers = (model.params,) if model.formations is None else model.formations.parameters
    rocks = sorted({(p.k_cut, p.k_torque) for p in layers})
    return max(
        math.sqrt(largest_eigenvalue(cutting_stiffness(model, k_cut, k_torque), model.M))
        for k_cut, k_torque in rocks
    )


def cutting_stiffness(model: Model, k_cut: float, k_torque: float) -> Matrix:
    """K + k_cut w_a w_a^T + k_torque w_t w_a^T (the rock's stiffness [N/m] and its torque
    coupling [N] on the bit's axial coordinate): dense outer products for a dense K, sparse
    ones (the bit's few entries) for a rig's. Either gives every entry the same floats: a
    product w_i w_j (one term) times k, the two terms' sum, then K's entry plus it."""
    w_a, w_t = model.W[:, 0], model.W[:, 1]
    if not issparse(model.K):
        dense_sum: np.ndarray = model.K + (
            k_cut * np.outer(w_a, w_a) + k_torque * np.outer(w_t, w_a)
        )
        return dense_sum
    a, t = csr_array(w_a[:, None]), csr_array(w_t[:, None])
    sparse_sum: Matrix = model.K + (k_cut * (a @ a.T) + k_torque * (t @ a.T))
    return sparse_sum
