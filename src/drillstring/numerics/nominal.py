"""Nominal (steady drilling) solution, docs/theory.md §3 / eqs. (32)-(50), and the initial state.

In steady drilling every axial coordinate moves at V0 and the bit turns at Omega0,
q0(t) = q_off + (V0 p + v_d) t. The wearflat laws slide (lambda_ba = -W_f, lambda_bt = -c W_f)
and each disc force opposes the sliding velocity [V0, R Omega0]. Projecting h + W lambda = 0 on
the rigid axial translation p gives the corrected scalar eq. (32)

    D V0 + (2 pi a eps zeta / Omega0) V0 + W_f + mu_w F_N x / sqrt(1 + x^2) = W0, x = V0/(Omega0 R),

and the remaining components give the static offsets q_off (wind-up, spring deflection).

With the AST's stop law (`drillstring.physics.models.StopLaw`) the tool's travel x = w_s^T q_off
is checked against the stops (`_stop_offset`): a tool whose free equilibrium travel lies beyond a
stop rests on it (x at the stop, the stop force lambda_s carrying the difference between the load
across the tool and the spring force F_p + K_b x there), otherwise it is open at its free
equilibrium with lambda_s = 0; at exactly the stop both descriptions coincide (lambda_s = 0).
The travel is constant along the nominal motion (all axial coordinates move at V0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from drillstring.errors import InputError
from drillstring.laws import law_module
from drillstring.laws.cutting import nominal_depth
from drillstring.physics.matrices import singular_solve
from drillstring.physics.models import Model
from drillstring.physics.parameters import Parameters

#: default perturbation of the initial state in the dimensionless coordinates (28) [-] (every
#: method's and study's default, `initial_state`; the value of Wildemans et al. 2019, section 3)
INITIAL_PERTURBATION = 1e-4


@dataclass(frozen=True)
class NominalSolution:
    """Steady drilling q0(t) = q_offset + velocity t (eqs. 32-50, docs/theory.md §3)."""

    V0: float  #: nominal rate of penetration [m/s]
    depth_of_cut: float  #: d0 = 2 pi V0 / (n Omega0) [m]
    delay: float  #: t_n0 = 2 pi / (n Omega0) [s]
    lam: np.ndarray  #: nominal law forces lambda0 [N, N m]
    q_offset: np.ndarray  #: q0(0)
    velocity: np.ndarray  #: q0'
    W_c: float  #: nominal cutting force [N]
    T_c: float  #: nominal cutting torque [N m]

    def position(self, t: np.ndarray | float) -> np.ndarray:
        q0: np.ndarray = self.q_offset + np.multiply.outer(t, self.velocity)
        return q0


def require_drilling(params: Parameters, W0: float) -> None:
    """Raise `InputError` when W0 <= W_f: the bit does not drill (docs/theory.md §3)."""
    if W0 <= params.W_f:
        raise InputError(
            f"W0 = {W0 / 1e3:.6g} kN is at or below the full wearflat force W_f = "
            f"{params.W_f / 1e3:.6g} kN: the bit does not drill; W0 must exceed "
            f"{params.W_f / 1e3:.6g} kN"
        )


def sliding_law_forces(model: Model, velocity: np.ndarray) -> np.ndarray:
    """Forces of the laws while everything slides at ``velocity``, each law's `sliding`
    (`drillstring.laws.law_module`): the wearflat laws at their bounds (eqs. 9-12), each disc
    opposing its sliding velocity W^T q' (eq. 25), a stop without force."""
    lam = np.zeros(model.n_laws)
    gamma = model.W.T @ velocity
    for law in model.laws:
        if law.columns:
            lam[law.span] = law_module(law.kind).sliding(law, gamma[law.span], model.params)
    return lam


def _residual(model: Model, V0: float) -> tuple[np.ndarray, np.ndarray, float, float, np.ndarray]:
    """Constant part of h + W lambda0 along the nominal motion (its K q_off part excluded)."""
    p = model.params
    velocity = V0 * model.axial_pattern + model.drive_velocity
    depth = nominal_depth(V0, p.blade_delay(model.top_drive.speed(0.0)))
    W_c = p.k_cut * depth
    T_c = p.k_torque * depth
    lam = sliding_law_forces(model, velocity)
    rhs = model.f0 - model.C @ velocity - model.W[:, 0] * W_c - model.W[:, 1] * T_c + model.W @ lam
    if model.f_rate is not None:  # the controlled drive's damping to its set-point, s' = 1
        rhs = rhs + model.f_rate
    return rhs, velocity, W_c, T_c, lam


def nominal_solution(model: Model) -> NominalSolution:
    """Solve the corrected eq. (32) for V0 and the static offsets. Raises `InputError` when
    W0 <= W_f (the bit does not drill)."""
    if not model.hanging.on_bottom:  # (lifted, or before tagging bottom)
        return _lifted_solution(model.hanging)
    p = model.params
    W0 = model.conditions.W0
    require_drilling(p, W0)
    axial = model.axial_pattern

    def balance(V0: float) -> float:
        return float(axial @ _residual(model, V0)[0])

    # viscous and cutting forces alone reach 2 (W0 - W_f) at this V0 (also with D = 0)
    upper = (
        2.0
        * (W0 - p.W_f)
        / (axial @ model.C @ axial + 2.0 * math.pi * p.a_eps_zeta / model.top_drive.speed(0.0))
    )
    # balance(0) = W0 - W_f > 0 and balance(upper) < 0: a bracket for every valid input
    if not math.isfinite(upper) or not math.isfinite(balance(upper)):
        raise InputError(
            f"W0 = {W0:.6g} N with Omega0 = {model.conditions.Omega0:.6g} rad/s "
            "has no finite nominal solution (eq. 32); use realistic values"
        )
    V0 = brentq(balance, 0.0, upper, xtol=1e-18, rtol=1e-15, maxiter=500)
    rhs, velocity, W_c, T_c, lam = _residual(model, V0)
    # K q_off = rhs; K is singular along the rigid axial translation: fix U_b(0) = 0.
    q_offset = singular_solve(model.K_string, axial, rhs)
    q_offset -= (model.W[:, 0] @ q_offset) / (model.W[:, 0] @ axial) * axial
    if model.stop is not None:
        q_offset, lam[-1] = _stop_offset(model, q_offset)
    require_inside_motor_limit(model, q_offset)
    delay = p.blade_delay(model.top_drive.speed(0.0))
    return NominalSolution(
        V0=V0,
        depth_of_cut=nominal_depth(V0, delay),
        delay=delay,
        lam=lam,
        q_offset=q_offset,
        velocity=velocity,
        W_c=W_c,
        T_c=T_c,
    )


def require_inside_motor_limit(model: Model, q_offset: np.ndarray) -> None:
    """`InputError` when a limited motor cannot deliver the steady torque k_i (Phi_sp - Phi_td)
    of the nominal motion (`drillstring.laws.motor`): the drive would stall below its set-point."""
    drive = model.controller
    if drive is None or not drive.limited:
        return
    torque = -drive.k_i * float(q_offset[-1])  # (Phi_sp(0) = 0; Phi_td is the last coordinate)
    if abs(torque) >= drive.torque_limit:
        raise InputError(
            f"torque_limit = {drive.torque_limit:.6g} N m is invalid: the steady motion needs a "
            f"motor torque of {torque:.6g} N m; the limit must exceed it"
        )


def _lifted_solution(model: Model) -> NominalSolution:
    """The steady state with the bit lifted off bottom: everything turns at the drive's speed,
    nothing moves axially (V0 = 0, the hook carries the string), the discs slide at [0, R
    Omega0] and hold the string's wind-up; the delay is the blade delay at that speed."""
    rhs, velocity, W_c, T_c, lam = _residual(model, 0.0)
    axial = model.axial_pattern
    q_offset = singular_solve(model.K_string, axial, rhs)
    q_offset -= (model.W[:, 0] @ q_offset) / (model.W[:, 0] @ axial) * axial
    if model.stop is not None:
        q_offset, lam[-1] = _stop_offset(model, q_offset)
    require_inside_motor_limit(model, q_offset)
    return NominalSolution(
        V0=0.0,
        depth_of_cut=0.0,
        delay=model.params.blade_delay(model.top_drive.speed(0.0)),
        lam=lam,
        q_offset=q_offset,
        velocity=velocity,
        W_c=W_c,
        T_c=T_c,
    )


def _stop_offset(model: Model, q_offset: np.ndarray) -> tuple[np.ndarray, float]:
    """The static offsets with the AST's stops: (q_off, lambda_s). A free travel beyond a stop
    is moved onto it by the stop force lambda_s along w_s (K q = w_s lambda_s changes the travel
    by lambda_s w_s^T K^+ w_s; w_s is internal to the string, orthogonal to the axial
    translation)."""
    assert model.stop is not None
    w_s = model.W[:, -1]
    travel = float(w_s @ q_offset)
    limit = min(max(travel, model.stop.closed), model.stop.open)
    if limit == travel:
        return q_offset, 0.0
    response = singular_solve(model.K_string, model.axial_pattern, w_s)
    force = (limit - travel) / float(w_s @ response)
    shifted = q_offset + force * response
    axial = model.axial_pattern
    shifted -= (model.W[:, 0] @ shifted) / (model.W[:, 0] @ axial) * axial
    return shifted, force


def initial_state(
    model: Model, nominal: NominalSolution, perturbation: float = INITIAL_PERTURBATION
) -> tuple[np.ndarray, np.ndarray]:
    """(q(0), q'(0)): nominal state plus the paper's perturbation u_b = phi_b (= u) = 1e-4 in the
    dimensionless coordinates (28), i.e. 1e-4 L* on axial coordinates and 1e-4 rad on Phi_b."""
    rotation = model.drive_velocity / model.top_drive.speed(0.0)
    q0 = nominal.q_offset + perturbation * (model.params.L_star * model.axial_pattern + rotation)
    return q0, nominal.velocity.copy()


def rest_state(model: Model) -> tuple[np.ndarray, np.ndarray]:
    """(q(0), q'(0)) of a string at rest with the bit off bottom (docs/theory.md §4.7): the
    static equilibrium K q = f_s under the axial loads alone (weights, hook load, an AST's
    preload; not the constant torque of a rig's top damper, which only acts while the top
    turns), nothing turning or moving, the bit at U_b = 0 (the gauge of the axial translation,
    as in `nominal_solution`), the AST on a stop where its free travel would pass it. Without an
    AST the angles are all zero: no twist.

    Raises `InputError` for a model on bottom: there the rock carries W0 and the state at rest
    depends on the wearflat's history, which this start does not describe (a model that tags
    bottom, `drillstring.physics.models.tagging`, starts above the rock: its lifted model's)."""
    model = model.hanging
    if model.hanging.on_bottom:
        raise InputError(
            f"rest_state: the '{model.name}' model has the bit on bottom; a start from rest "
            "needs the bit off bottom (Problem(off_bottom=True))"
        )
    load = np.where(model.drive_velocity != 0.0, 0.0, model.f0)  # (no torque at rest)
    axial = model.axial_pattern
    q0 = singular_solve(model.K_string, axial, load)
    q0 -= (model.W[:, 0] @ q0) / (model.W[:, 0] @ axial) * axial
    if model.stop is not None:
        q0, _ = _stop_offset(model, q0)
    return q0, np.zeros(model.n_dof)


def nominal_along(nominal: NominalSolution, w: np.ndarray, t: np.ndarray) -> np.ndarray:
    """w^T q(t) along the nominal motion q(t) = q_offset + t v at the times ``t`` (e.g. U_b or
    Phi_b: ``w`` a column of W) from ``w``'s nonzero entries only: memory and time O(len(t)),
    where the whole motion is len(t) x n (the delay history's 1.5 delays hold a number of steps
    that grows like n: that array grew like n^2, 2 GB at 300 elements per section). For a ``w``
    of one entry (the bit's columns of every model) the numbers of the whole product
    ``nominal.position(t) @ w`` to the last bit: its other terms are exact zeros."""
    where = np.flatnonzero(w)
    motion = nominal.q_offset[where] + np.multiply.outer(t, nominal.velocity[where])
    along: np.ndarray = motion @ w[where]
    return along
