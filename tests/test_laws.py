"""Force laws in proximal form and the per-step solver (docs/theory.md §2)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import kernel_support
from drillstring.laws import coulomb, projections
from drillstring.numerics import kernel

finite = st.floats(-1e6, 1e6, allow_nan=False)


@given(x=finite, a=finite, width=st.floats(0, 1e6), y=st.floats(0, 1))
def test_prox_interval_is_the_projection(x: float, a: float, width: float, y: float) -> None:
    lower, upper = a, a + width
    p = projections.prox_interval(x, lower, upper)
    assert lower <= p <= upper
    assert projections.prox_interval(p, lower, upper) == p  # idempotent
    z = lower + y * width  # any point of the set: variational inequality of the projection
    assert (x - p) * (z - p) <= 1e-9 * (1 + abs(x) + abs(z)) ** 2


@given(
    x=finite,
    y=finite,
    bound=st.floats(0, 1e6),
    angle=st.floats(0, 2 * math.pi),
    radius=st.floats(0, 1),
)
def test_prox_disc_is_the_projection(
    x: float, y: float, bound: float, angle: float, radius: float
) -> None:
    px, py = projections.prox_disc(x, y, bound)
    assert math.hypot(px, py) <= bound * (1 + 1e-12) + 1e-300
    qx, qy = projections.prox_disc(px, py, bound)
    assert math.isclose(qx, px, rel_tol=1e-12, abs_tol=1e-9)
    assert math.isclose(qy, py, rel_tol=1e-12, abs_tol=1e-9)
    zx, zy = bound * radius * math.cos(angle), bound * radius * math.sin(angle)
    assert (x - px) * (zx - px) + (y - py) * (zy - py) <= 1e-6 * (1 + abs(x) + abs(y) + bound) ** 2


@given(x1=finite, y1=finite, x2=finite, y2=finite, bound=st.floats(0, 1e6))
def test_prox_disc_is_nonexpansive(x1, y1, x2, y2, bound) -> None:
    a = projections.prox_disc(x1, y1, bound)
    b = projections.prox_disc(x2, y2, bound)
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


def check_inclusions(lam, gamma, G, B, scale, arm, bounds, tol) -> None:
    """Every law of docs/theory.md §2 holds for impulses ``lam`` and velocities ``gamma``, each
    to ``tol`` in its own units: impulses against the law's scale (W_f dt = ``scale``,
    arm ``scale``, the disc bound), velocities as the impulse G_ii^-1 gamma_i that cancels them.
    Independent of `kernel.law_residual` (which the kernel uses as its certificate)."""
    fa, ft = tol * scale, tol * arm * scale
    va, vt = gamma[0] / G[0, 0], gamma[1] / G[1, 1]  # velocities as impulses
    assert -B - fa <= lam[0] <= fa  # C_a
    if B > 2 * fa:  # a degenerate interval [0, 0] admits any velocity
        if lam[0] >= -fa:
            assert va <= fa  # no contact force: the bit moves up or rests
        elif lam[0] <= -B + fa:
            assert va >= -fa  # full wearflat force: the bit moves down or rests
        else:
            assert abs(va) <= fa  # interior: U_b' = 0
    limit = -arm * lam[0]
    assert abs(lam[1]) <= limit + ft  # C_t(lambda_ba)
    if limit > 2 * ft:
        if abs(lam[1]) < limit - ft:
            assert abs(vt) <= ft  # stick
        else:
            assert vt * np.sign(-lam[1]) >= -ft  # the torque opposes the rotation
    for d, bound in enumerate(bounds):
        i = 2 + 2 * d
        lx, ly = lam[i], lam[i + 1]
        if bound <= 0.0:
            assert lx == ly == 0.0
            continue
        fd = tol * bound
        r = 1.0 / max(G[i, i], G[i + 1, i + 1])
        gx, gy = r * gamma[i], r * gamma[i + 1]
        norm = math.hypot(lx, ly)
        assert norm <= bound + fd
        if norm < bound - fd:
            assert math.hypot(gx, gy) <= fd  # stick
        else:  # slip: the force opposes the sliding velocity, -gamma in N_C(lambda)
            assert abs(gx * ly - gy * lx) <= fd * (bound + math.hypot(gx, gy))
            assert gx * lx + gy * ly <= fd * bound


def solve(
    G, gamma_free, B, scale, arm, bounds, bit_disc=-1, ratios=(1.0, 1.0), lam=None, max_iter=500
):
    """One call of the kernel's per-step solver from a cold start of the bit block's state;
    returns (lam, gamma, sweeps, capped, certificate residual, int_state with the bit block's
    state and the Newton-cap count)."""
    (sweeps, capped, state_a, state_t, caps), lam, gamma, _ = kernel_support.solve_laws(
        G, gamma_free, B, scale, arm, bounds, bit_disc, ratios, lam, max_iter=max_iter
    )
    state = np.zeros(kernel.N_COUNTERS, dtype=np.int64)
    state[kernel.I_AXIAL], state[kernel.I_TORQUE], state[kernel.I_NEWTON_CAP] = (
        state_a,
        state_t,
        caps,
    )
    residual = kernel_support.certificate(G, lam, gamma, B, scale, arm, bounds)
    return lam, gamma, sweeps, capped, residual, state


CERTIFICATE_TOL = 1e-8


@settings(max_examples=300, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n_dof=st.sampled_from([2, 3]),
    n_discs=st.integers(0, 2),
    coupling=st.sampled_from([0.0, 1.0, 5.0, 30.0]),
    B=st.floats(0.0, 5.0),
    arm=st.floats(0.01, 3.0),
)
def test_step_solver_certificate_implies_every_inclusion(
    seed, n_dof, n_discs, coupling, B, arm
) -> None:
    """Whenever the certificate passes, every inclusion holds (checked independently), and
    gamma is the velocity of the returned impulses."""
    G, gamma_free, bounds = _problem(seed, n_dof, n_discs, coupling)
    scale = max(B, 1.0)
    lam, gamma, sweeps, capped, residual, _ = solve(G, gamma_free, B, scale, arm, bounds)
    assert 1 <= sweeps <= 500 and capped == (sweeps == 500)
    if n_discs == 0:
        assert sweeps == 1  # the exact wearflat block is the whole problem
    np.testing.assert_allclose(gamma, gamma_free + G @ lam, rtol=1e-9, atol=1e-9)
    if residual <= CERTIFICATE_TOL:
        check_inclusions(lam, gamma, G, B, scale, arm, bounds, 1e-7)


def test_step_solver_converges_on_most_random_problems() -> None:
    """The share of random problems (including strongly coupled, non-associated wearflat pairs
    that may have no solution) that the solver certifies stays above 99 % (600 of 600 when
    written); every certified one satisfies every inclusion."""
    rng = np.random.default_rng(7)
    certified = 0
    trials = 600
    for _ in range(trials):
        G, gamma_free, bounds = _problem(
            int(rng.integers(2**32)),
            int(rng.integers(2, 4)),
            int(rng.integers(0, 3)),
            float(rng.choice([0.0, 1.0, 5.0, 30.0])),
        )
        B, arm = float(rng.uniform(0.0, 5.0)), float(rng.uniform(0.01, 3.0))
        lam, gamma, _, _, residual, _ = solve(G, gamma_free, B, max(B, 1.0), arm, bounds)
        if residual <= CERTIFICATE_TOL:
            certified += 1
            check_inclusions(lam, gamma, G, B, max(B, 1.0), arm, bounds, 1e-7)
    assert certified >= 0.99 * trials


def test_disc_slip_force_opposes_velocity_exactly() -> None:
    G = np.array([[2.0, 0.3], [0.3, 1.0]])
    g = np.array([5.0, -2.0])
    for warm_start in (0.0, 0.1, 50.0):  # cold, from the left and from far right of the root
        lx, ly, shift, capped = coulomb.solve_disc(
            g[0], g[1], G[0, 0], G[0, 1], G[1, 0], G[1, 1], 0.5, warm_start
        )
        assert not capped
        v = g + G @ np.array([lx, ly])
        assert math.hypot(lx, ly) == pytest.approx(0.5, rel=1e-14)
        s = -v[0] / lx
        assert s > 0 and v[1] == pytest.approx(-s * ly, rel=1e-10)
        assert shift == pytest.approx(s, rel=1e-10)
