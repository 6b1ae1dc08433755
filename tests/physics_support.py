"""Test helpers of the physics layer: the nominal solution's residual and the Johancsik side force
(hand checks the tests compare the package's results with).
"""

from __future__ import annotations

import math

import numpy as np

from drillstring.numerics.nominal import NominalSolution
from drillstring.physics.models import Model


def nominal_residual(model: Model, nominal: NominalSolution, t: float = 0.0) -> np.ndarray:
    """h(t, q0, q0') + W lambda0 along the nominal motion; zero for a correct nominal solution."""
    q = nominal.position(t)
    cut = model.W[:, 0] * nominal.W_c + model.W[:, 1] * nominal.T_c
    h = model.f0 + model.f1 * t - model.K @ q - model.C @ nominal.velocity - cut
    residual: np.ndarray = h + model.W @ nominal.lam
    return residual


def johancsik_normal_force(
    T: float, w: float, ds: float, theta_upper: float, theta_lower: float, dphi: float = 0.0
) -> float:
    """Johancsik et al. (1984) element side force [N] (angles in rad), Delta_theta =
    theta_lower - theta_upper; for hand checks."""
    bar = 0.5 * (theta_upper + theta_lower)
    return math.hypot(
        T * dphi * math.sin(bar), T * (theta_lower - theta_upper) - w * ds * math.sin(bar)
    )
