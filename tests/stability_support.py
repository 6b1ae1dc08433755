"""Test helpers of the linear stability analysis: the nonlinear model's force, the reference that
`drillstring.stability.linearise.LinearSystem.force` is tested against.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

import numpy as np
from scipy.optimize import brentq

from drillstring.errors import require
from drillstring.numerics.nominal import sliding_law_forces
from drillstring.physics.models import Model
from drillstring.stability.linearise import LinearSystem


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


def without_disc_damping(system: LinearSystem) -> LinearSystem:
    """The same system with the disc linearisation dropped (discs kept only in the nominal
    solution): isolates the damping effect of spatial friction."""
    return replace(system, C=system.C - system.C_disc, C_disc=np.zeros_like(system.C_disc))
