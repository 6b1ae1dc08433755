"""The isotropic Coulomb disc of a stabilizer or a string contact (eqs. 18-26, docs/theory.md §1):
the friction impulse Lambda of a contact lies in the disc |Lambda| <= bound = mu F_n dt and opposes
the sliding velocity gamma = W_d^T u (both components, axial and tangential, eq. 25).

Columns of W: a pair per contact (axial, tangential = R times the angular one).

What the code needs of it, all here: the exact block solve (`solve_disc`, compiled, by Newton on
the secular equation) and its certificate residual (`disc_residual`, the natural map, eq. 26) for
the kernel; the force while sliding at a velocity (`sliding_force`: the steady state); the
smoothed force (`smoothed_force`: the regularised method); and its linearisation about sliding
(`sliding_damping`: a viscous damping across the sliding direction, the stability analysis).
A contact whose static bound exceeds the sliding one is `drillstring.laws.stiction`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from drillstring.laws.projections import prox_disc
from drillstring.laws.scales import Scales
from drillstring.physics.models import LawInstance
from drillstring.physics.parameters import Parameters

#: Newton iterations of one disc solve before it counts as capped (quadratic convergence needs < 10)
DISC_NEWTON_CAP = 60


@njit(cache=True, error_model="numpy")
def disc_residual(lam_x, lam_y, gamma_x, gamma_y, r, inv, bound):
    """Natural-map residual of one isotropic Coulomb disc (eq. 26) of radius ``bound`` > 0 in
    its own units (``inv`` = 1 / bound); see `law_residual`."""
    px, py = prox_disc(lam_x - r * gamma_x, lam_y - r * gamma_y, bound)
    dx = lam_x - px
    dy = lam_y - py
    return math.sqrt(dx * dx + dy * dy) * inv


@njit(cache=True, error_model="numpy")
def solve_disc(gx, gy, Gxx, Gxy, Gyx, Gyy, bound, shift):
    """Exact solution of an isotropic Coulomb disc (25) for v = g + G Lambda, |Lambda| <= bound.

    Stick if the sticking impulse fits in the disc; otherwise Lambda = -(G + s I)^-1 g on the
    circle, with s > 0 found by Newton's method on phi(s) = 1/|mu(s)| - 1, mu = Lambda / bound
    (scaled so that tiny or huge bounds neither underflow nor overflow). phi is convex and
    increasing, as in the trust-region subproblem, so Newton converges from any s >= 0: it steps
    over the root at most once and then decreases monotonically. ``shift`` is the s of the
    previous solve (warm start; <= 0 for none). Returns (Lambda_x, Lambda_y, s, capped), and then
    v = -s Lambda: the force opposes the sliding velocity; ``capped`` is True when Newton used all
    DISC_NEWTON_CAP iterations (the certificate then judges the result)."""
    if bound <= 0.0:
        return 0.0, 0.0, 0.0, False
    # everything below is scaled by the bound (mu = Lambda / bound): no underflow or overflow
    hx0 = gx / bound
    hy0 = gy / bound
    det = Gxx * Gyy - Gxy * Gyx
    inv = 1.0 / det
    mx = -(Gyy * hx0 - Gxy * hy0) * inv
    my = -(-Gyx * hx0 + Gxx * hy0) * inv
    if mx * mx + my * my <= 1.0:
        return mx * bound, my * bound, 0.0, False
    if shift > 0.0:
        s = shift
    else:  # left of the root: |mu(s)| >= |h| / (lambda_max(G) + s) >= 1 there
        trace = Gxx + Gyy
        lambda_max = 0.5 * (trace + math.sqrt(max(trace * trace - 4.0 * det, 0.0)))
        s = max(0.0, math.sqrt(hx0 * hx0 + hy0 * hy0) - lambda_max)
    # Newton on phi with mu = n / det, n = -adj(H) h, det = det H > 0 (H = G + s I positive
    # definite): |mu|^2 = N / det^2 (N = |n|^2) and mu . H^-1 mu = Q / det^3 (Q = n . adj(H) n),
    # so the step (1 - |mu|) |mu|^2 / (mu . H^-1 mu) is (det - sqrt(N)) N / Q: one division
    capped = True
    for _ in range(DISC_NEWTON_CAP):
        a, b, c, d = Gxx + s, Gxy, Gyx, Gyy + s
        nx = b * hy0 - d * hx0
        ny = c * hx0 - a * hy0
        norm2 = nx * nx + ny * ny
        step = (
            (a * d - b * c - math.sqrt(norm2))
            * norm2
            / (nx * (d * nx - b * ny) + ny * (a * ny - c * nx))
        )
        s = max(s - step, 0.5 * s)  # H = G + s I stays positive definite
        if not abs(step) > 1e-8 * s:  # quadratic convergence: s is now exact to ~1e-16
            capped = False  # (also stops on a non-finite step, which the certificate catches)
            break
    nx = Gxy * hy0 - (Gyy + s) * hx0
    ny = Gyx * hx0 - (Gxx + s) * hy0
    scale = bound / math.sqrt(nx * nx + ny * ny)  # on the circle: Lambda = bound n / |n|
    return nx * scale, ny * scale, s, capped


def sliding_force(bound: float, gamma: np.ndarray) -> np.ndarray:
    """Force [N] of a disc of radius ``bound`` [N] sliding at the local velocity ``gamma``
    [m/s] (eq. 25): -bound gamma / |gamma|."""
    force: np.ndarray = -bound * gamma / np.linalg.norm(gamma)
    return force


def smoothed_force(bound: float, gamma: np.ndarray, eps: float) -> np.ndarray:
    """The disc's force with its set-valued sign smoothed over the velocity ``eps`` [m/s]:
    -bound gamma / sqrt(|gamma|^2 + eps^2) [N], the law of the regularised method."""
    force: np.ndarray = -bound * gamma / math.sqrt(float(gamma @ gamma) + eps**2)
    return force


def sliding_damping(bound: float, gamma: np.ndarray) -> np.ndarray:
    """The disc linearised about sliding at ``gamma`` [m/s]: the 2 x 2 damping matrix
    (bound / |gamma|) (I - g g^T), g = gamma / |gamma| [N s/m], in the disc's local coordinates
    (a perturbation along the sliding direction leaves the force unchanged, one across it turns
    the force)."""
    norm = float(np.linalg.norm(gamma))
    g = gamma / norm
    damping: np.ndarray = (bound / norm) * (np.eye(2) - np.outer(g, g))
    return damping


# The law's uniform interface (`drillstring.laws.law_module`): a `LawInstance` of this kind, its
# local velocities gamma = W^T q' [m/s] on its columns, the parameter set


def sliding(law: LawInstance, gamma: np.ndarray, params: Parameters) -> np.ndarray:
    """Its force while sliding at ``gamma`` (`sliding_force` with its bound)."""
    return sliding_force(law.kinetic, gamma)


def smoothed(
    law: LawInstance, gamma: np.ndarray, params: Parameters, scales: Scales, contact: bool
) -> np.ndarray:
    """Its smoothed force over the velocity scales.disc (`smoothed_force`)."""
    return smoothed_force(law.kinetic, gamma, scales.disc)


def damping(law: LawInstance, gamma: np.ndarray, params: Parameters) -> np.ndarray:
    """Its linearisation about sliding at ``gamma`` (`sliding_damping`)."""
    return sliding_damping(law.kinetic, gamma)
