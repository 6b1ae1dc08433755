"""Force laws in proximal form and the per-step solver (docs/theory.md §2)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings, strategies as st

from drillstring.numerics import kernel

finite = st.floats(-1e6, 1e6, allow_nan=False)


@given(x=finite, a=finite, width=st.floats(0, 1e6), y=st.floats(0, 1))
def test_prox_interval_is_the_projection(x: float, a: float, width: float, y: float) -> None:
    lower, upper = a, a + width
    p = kernel.prox_interval(x, lower, upper)
    assert lower <= p <= upper
    assert kernel.prox_interval(p, lower, upper) == p  # idempotent
    z = lower + y * width  # any point of the set: variational inequality of the projection
    assert (x - p) * (z - p) <= 1e-9 * (1 + abs(x) + abs(z)) ** 2


@given(x=finite, y=finite, bound=st.floats(0, 1e6), angle=st.floats(0, 2 * math.pi),
       radius=st.floats(0, 1))
def test_prox_disc_is_the_projection(x: float, y: float, bound: float, angle: float,
                                     radius: float) -> None:
    px, py = kernel.prox_disc(x, y, bound)
    assert math.hypot(px, py) <= bound * (1 + 1e-12) + 1e-300
    qx, qy = kernel.prox_disc(px, py, bound)
    assert math.isclose(qx, px, rel_tol=1e-12, abs_tol=1e-9)
    assert math.isclose(qy, py, rel_tol=1e-12, abs_tol=1e-9)
    zx, zy = bound * radius * math.cos(angle), bound * radius * math.sin(angle)
    assert (x - px) * (zx - px) + (y - py) * (zy - py) <= 1e-6 * (1 + abs(x) + abs(y) + bound) ** 2


@given(x1=finite, y1=finite, x2=finite, y2=finite, bound=st.floats(0, 1e6))
def test_prox_disc_is_nonexpansive(x1, y1, x2, y2, bound) -> None:
    a = kernel.prox_disc(x1, y1, bound)
    b = kernel.prox_disc(x2, y2, bound)
    assert math.dist(a, b) <= math.dist((x1, y1), (x2, y2)) * (1 + 1e-12) + 1e-9


def _problem(seed: int, n_dof: int, n_discs: int, coupling: float):
    """A random per-step problem shaped like the models': SPD mass matrix, wearflat columns on
    the bit coordinates, discs with mixed columns; ``coupling`` mimics 1/alpha of the AST."""
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n_dof, n_dof))
    M = A @ A.T + n_dof * np.eye(n_dof)
    W = np.zeros((n_dof, 2 + 2 * n_discs))
    W[-2, 0] = 1.0  # bit axial
    W[-1, 1] = 1.0  # bit angle
    W[0, 1] = coupling  # torque column coupled to another coordinate
    W[:, 2:] = rng.normal(size=(n_dof, 2 * n_discs))
    G = W.T @ np.linalg.solve(M, W)
    gamma_free = rng.normal(size=W.shape[1]) * 3.0
    bounds = np.abs(rng.normal(size=n_discs)) * 2.0
    return G, gamma_free, bounds


def _check_inclusions(lam, gamma, B, arm, bounds, tol) -> None:
    """Every law of docs/theory.md §2 holds for impulses ``lam`` and velocities ``gamma``."""
    scale = max(B, 1.0)
    ftol = tol * scale
    assert -B - ftol <= lam[0] <= ftol  # C_a
    vtol = 1e-7 * (1 + np.max(np.abs(gamma)))
    if B > 2 * ftol:  # a degenerate interval [0, 0] admits any velocity
        if lam[0] >= -ftol:
            assert gamma[0] <= vtol  # no contact force: the bit moves up or rests
        elif lam[0] <= -B + ftol:
            assert gamma[0] >= -vtol  # full wearflat force: the bit moves down or rests
        else:
            assert abs(gamma[0]) <= vtol  # interior: U_b' = 0
    limit = -arm * lam[0]
    assert abs(lam[1]) <= limit + ftol  # C_t(lambda_ba)
    if limit > 2 * ftol:
        if abs(lam[1]) < limit - ftol:
            assert abs(gamma[1]) <= vtol  # stick
        else:
            assert gamma[1] * np.sign(-lam[1]) >= -vtol  # the torque opposes the rotation
    for d, bound in enumerate(bounds):
        lx, ly = lam[2 + 2 * d], lam[3 + 2 * d]
        gx, gy = gamma[2 + 2 * d], gamma[3 + 2 * d]
        norm = math.hypot(lx, ly)
        assert norm <= bound * (1 + 1e-9) + 1e-12
        if norm < bound * (1 - 1e-7):
            assert math.hypot(gx, gy) <= vtol  # stick
        else:  # slip: the force opposes the sliding velocity, -gamma in N_C(lambda)
            assert gx * ly - gy * lx == pytest.approx(0.0, abs=1e-6 * (1 + norm * math.hypot(gx, gy)))
            assert gx * lx + gy * ly <= vtol * norm


@settings(max_examples=300, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n_dof=st.sampled_from([2, 3]), n_discs=st.integers(0, 2),
       coupling=st.sampled_from([0.0, 1.0, 5.0, 30.0]), B=st.floats(0.0, 5.0),
       arm=st.floats(0.01, 3.0))
def test_step_solver_satisfies_every_inclusion(seed, n_dof, n_discs, coupling, B, arm) -> None:
    G, gamma_free, bounds = _problem(seed, n_dof, n_discs, coupling)
    assume(np.linalg.cond(G[:2, :2]) < 1e8)
    lam = np.zeros(G.shape[0])
    gamma = np.empty(G.shape[0])
    state = np.zeros(kernel.N_INT_STATE, dtype=np.int64)
    tol = 1e-10
    shifts = np.zeros(bounds.shape[0])
    converged, _ = kernel.solve_laws(gamma_free, G, lam, gamma, B, arm, bounds, tol, 500, state,
                                     shifts)
    if not converged:
        # a non-associated wearflat pair can lack a solution (Painleve-like); then the solver
        # must say so rather than return a wrong answer
        return
    np.testing.assert_allclose(gamma, gamma_free + G @ lam, rtol=1e-9, atol=1e-9)
    assert kernel.law_residual(lam, gamma, G, B, arm, bounds) <= 1e-7 * max(B, 1.0)
    _check_inclusions(lam, gamma, B, arm, bounds, 1e-9)


def test_step_solver_converges_across_the_ast_design_range() -> None:
    """The per-step problems of the AST model at lead angles 10-70 deg and the stiffness range
    are solved to tolerance (a scalar fixed-point iteration fails below ~40 deg)."""
    import drillstring as ds
    from drillstring.physics.nominal import initial_state, nominal_solution
    from drillstring.numerics.integrator import Integrator

    for lead in (10.0, 25.0, 45.0, 70.0):
        for K_b in (50e3, 11133e3):
            model = ds.build_model("ast", ds.OperatingConditions(inclination=90.0, Delta=0.5),
                                   lead_angle=lead, K_b=K_b)
            nominal = nominal_solution(model)
            q0, u0 = initial_state(model, nominal, perturbation=0.5)
            integrator = Integrator(model, nominal, q0, u0)
            integrator.advance(20.0)
            assert integrator.counters["nonconverged_steps"] == 0, (lead, K_b)


def test_disc_slip_force_opposes_velocity_exactly() -> None:
    G = np.array([[2.0, 0.3], [0.3, 1.0]])
    g = np.array([5.0, -2.0])
    for warm_start in (0.0, 0.1, 50.0):  # cold, from the left and from far right of the root
        lx, ly, shift = kernel.solve_disc(g[0], g[1], G[0, 0], G[0, 1], G[1, 0], G[1, 1], 0.5,
                                          warm_start)
        v = g + G @ np.array([lx, ly])
        assert math.hypot(lx, ly) == pytest.approx(0.5, rel=1e-14)
        s = -v[0] / lx
        assert s > 0 and v[1] == pytest.approx(-s * ly, rel=1e-10)
        assert shift == pytest.approx(s, rel=1e-10)
