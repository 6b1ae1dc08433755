"""The rigs' contact solve (`kernel.solve_laws` with ``jacobi_first``: a Jacobi sweep, then
Gauss-Seidel sweeps over the changed blocks only, `kernel.flagged_sweep`; docs/theory.md §4.1)
against the plain block Gauss-Seidel of the lumped models: the same solutions, to the
certificate's tolerance, on random contact sets of 10, 50 and 200 contacts with regular and
singular Delassus matrices, in a number of sweeps that the coupling of the contacts bounds,
whatever their number; and the same trajectories of a rig with 10, 50 and 200 contacts."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import kernel_support
from drillstring.numerics import kernel
from drillstring.numerics.integrator import Integrator
from drillstring.numerics.nominal import initial_state, nominal_solution
from drillstring.physics import string_model as sm
from drillstring.physics.discretisation import Discretisation
from drillstring.physics.rig import load_rig

#: the sweeps' change tolerance of the random sets (tighter than a run's 1e-9: the two solves'
#: difference is then well inside the certificate's tolerance)
TOL = 1e-12
#: the certificate's tolerance (`SolverSettings.certificate_tol`)
CERTIFICATE_TOL = 1e-8
#: contacts of the random sets and of the rig meshes
CONTACTS = (10, 50, 200)
#: the largest block dominance of `_string_delassus` (`_dominance`): its elements' implicit
#: coupling h k / m is at most 0.3 and its contacts sit on distinct nodes
RHO_MAX = 0.5


def _chain_inverse(rng: np.random.Generator, n: int) -> np.ndarray:
    """B^-1 of a chain of n nodes: B = M + h K, random masses in [0.5, 2] and each element's
    h k / m in [0.02, 0.3] (the implicit step's coupling of neighbouring nodes)."""
    mass = rng.uniform(0.5, 2.0, n)
    B = np.diag(mass)
    for e, alpha in enumerate(rng.uniform(0.02, 0.3, n - 1)):
        k = alpha * min(mass[e], mass[e + 1])
        B[e : e + 2, e : e + 2] += k * np.array([[1.0, -1.0], [-1.0, 1.0]])
    return np.linalg.inv(B)


def _string_delassus(
    contacts: int, seed: int, kind: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, int, tuple[float, float]]:
    """A random contact set on a string: an axial and a torsional chain of 2 contacts + 1
    nodes, the wearflat pair at the last node (the bit) and ``contacts`` discs (axial, R times
    torsional) at random nodes; G = W^T B^-1 W. ``kind``: "regular" (distinct nodes above the
    bit), "bit disc" (the first disc at the bit, its columns parallel to the wearflat's: G
    singular, the bit block solves both), "shared nodes" (a quarter of the discs on the nodes
    of others: G singular, their impulses not unique). Returns (G, W (axial rows, then
    torsional), the free velocities' scales per DOF (`_free`: some discs stick, others slide),
    the bounds, the bit disc or -1, its ratios)."""
    rng = np.random.default_rng(seed)
    n = 2 * contacts + 1
    axial, torsion = _chain_inverse(rng, n), _chain_inverse(rng, n)
    if kind == "shared nodes":
        own = rng.choice(n - 1, contacts - contacts // 4, replace=False)
        nodes = np.concatenate([own, rng.choice(own, contacts // 4)])
    else:
        nodes = rng.choice(n - 1, contacts, replace=False)
    bit_disc, R_bit = (0, 0.15) if kind == "bit disc" else (-1, 1.0)
    if bit_disc == 0:
        nodes[0] = n - 1
    R = rng.uniform(0.05, 0.2)
    m = 2 + 2 * contacts
    W_a, W_t = np.zeros((n, m)), np.zeros((n, m))
    W_a[n - 1, 0] = W_t[n - 1, 1] = 1.0
    for d, node in enumerate(nodes):
        W_a[node, 2 + 2 * d] = 1.0
        W_t[node, 3 + 2 * d] = R_bit if d == bit_disc else R
    G = W_a.T @ axial @ W_a + W_t.T @ torsion @ W_t
    bounds = rng.uniform(0.1, 1.0, contacts)
    # free velocities: axial, and angular of R times those (both components of a disc's
    # sticking impulse comparable with its bound)
    speeds = np.concatenate([np.full(n, 0.75), np.full(n, 0.75 * R)])
    return G, np.vstack([W_a, W_t]), speeds, bounds, bit_disc, (1.0, R_bit)


def _free(W: np.ndarray, speeds: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """gamma_free = W^T u_free of random free velocities u_free of the scales ``speeds`` (in
    the range of W^T, as the kernel's: parallel columns get parallel velocities)."""
    return W.T @ (speeds * rng.normal(0.0, 1.0, speeds.size))


def _solve(G, gamma_free, bounds, bit_disc, ratios, jacobi_first, warm=None):
    """`kernel.solve_laws` of the set (wearflat bound and scale 1, arm 1) from the warm start
    ``warm`` (impulses, shifts; None: zeros); returns (sweeps, capped, residual, impulses,
    gamma, shifts)."""
    m = G.shape[0]
    laws = kernel.law_data(G, bit_disc, bounds, bounds, 1.0, 1.0, 1.0)
    settings = kernel_support.kernel_settings(
        1.0, 1.0, bit_disc, ratios, TOL, 5000, jacobi_first=jacobi_first
    )
    impulse = np.zeros(m) if warm is None else warm[0].copy()
    shifts = np.zeros(bounds.size) if warm is None else warm[1].copy()
    gamma = np.empty(m)
    sweeps, capped, _, _, _, residual = kernel.solve_laws(
        laws,
        gamma_free.copy(),
        impulse,
        gamma,
        np.zeros((m + 1) // 2),
        bounds.copy(),
        shifts,
        settings,
        1.0,
        0,
        0,
    )
    return sweeps, capped, residual, impulse, gamma, shifts


def _dominance(G: np.ndarray, bit_disc: int) -> tuple[float, float]:
    """(rho, spread) of the discs off the bit: rho = max_i sum_{j != i} |G_ii^-1/2 G_ij
    G_jj^-1/2|_2, the contraction of a Jacobi or Gauss-Seidel sweep of the discs' exact solves in
    the norm max_i |Lambda_i|_{G_ii} (each exact solve is a projection in its G_ii norm, so its
    impulse moves at most as far in that norm as its free velocity in the G_ii^-1 norm), and
    spread = max_i sqrt(lambda_max(G_ii)) / min_i sqrt(lambda_min(G_ii)), the factor between
    that norm and the impulses' change in units of their bounds (`_sweep_bound`)."""
    discs = [slice(i, i + 2) for i in range(2, G.shape[0], 2) if (i - 2) // 2 != bit_disc]
    roots, low, high = [], [], []
    for b in discs:
        w, V = np.linalg.eigh(G[b, b])
        roots.append(V @ np.diag(w**-0.5) @ V.T)
        low.append(math.sqrt(w.min()))
        high.append(math.sqrt(w.max()))
    rho = max(
        sum(
            np.linalg.norm(roots[i] @ G[bi, bj] @ roots[j], 2)
            for j, bj in enumerate(discs)
            if j != i
        )
        for i, bi in enumerate(discs)
    )
    return float(rho), max(high) / min(low)


def _sweep_bound(rho: float, spread: float, bounds: np.ndarray) -> int:
    """Sweeps within which the discs' changes fall to TOL of their bounds from a start at most
    2 bounds off (a cold start inside the discs): rho^k 2 max(bound) spread <= TOL min(bound),
    plus the sweep that verifies and the bit block's first."""
    ratio = 2.0 * spread * bounds.max() / (TOL * bounds.min())
    return math.ceil(math.log(ratio) / -math.log(rho)) + 2


@pytest.mark.parametrize(
    ("contacts", "kind"),
    [(c, k) for c in CONTACTS for k in ("regular", "bit disc")] + [(10, "shared nodes")],
)
def test_contact_solve_equals_block_gauss_seidel(contacts: int, kind: str) -> None:
    """Cold and warm (the next step: gamma_free moved by 1e-6, the last solution and shifts as
    the start) solves of random sets: both methods certified, the same local velocities and,
    where G is regular on the blocks (no shared node), the same impulses, to the certificate's
    tolerance; with a shared node the impulses of the discs there are not unique, their
    velocities are. (Shared nodes on 50 or 200 contacts: block Gauss-Seidel itself may reach its
    sweep cap, its stopping rule on the impulses' changes waiting for impulses that drift along
    the null space of G; the rigs have one contact per node.)"""
    for seed in range(3):
        G, W, speeds, bounds, bit_disc, ratios = _string_delassus(contacts, seed, kind)
        rng = np.random.default_rng(seed)
        gamma_free = _free(W, speeds, rng)
        scale = np.concatenate([[1.0, 1.0], np.repeat(bounds, 2)])
        speed = np.max(np.abs(gamma_free))
        nudge = _free(W, 1e-6 * speeds, rng)
        warm = None
        for free in (gamma_free, gamma_free + nudge):
            gs = _solve(G, free, bounds, bit_disc, ratios, False, warm)
            new = _solve(G, free, bounds, bit_disc, ratios, True, warm)
            warm = (gs[3], gs[5])
            for _, capped, residual, impulse, gamma, _ in (gs, new):
                assert not capped and residual <= CERTIFICATE_TOL
                assert residual == kernel_support.certificate(
                    G, impulse, gamma, 1.0, 1.0, 1.0, bounds
                )
                np.testing.assert_allclose(gamma, free + G @ impulse, rtol=0, atol=1e-12 * speed)
            assert np.max(np.abs(new[4] - gs[4])) <= CERTIFICATE_TOL * speed
            if kind != "shared nodes":
                assert np.max(np.abs(new[3] - gs[3]) / scale) <= CERTIFICATE_TOL


@pytest.mark.parametrize("kind", ["regular", "bit disc"])
def test_contact_sweeps_are_bounded_by_the_coupling_not_the_contacts(kind: str) -> None:
    """On 10, 50 and 200 contacts the cold solves take at most the sweeps of the contraction
    bound of their coupling (`_sweep_bound`), and that bound, set by the block dominance rho of
    G (at most RHO_MAX for these strings, whatever their length), does not grow with the
    contacts: a method whose sweeps grow with them (as Gauss-Seidel's on a weakly coupled chain,
    O(m^2)) fails at 200."""
    limits = []
    for contacts in CONTACTS:
        for seed in range(3):
            G, W, speeds, bounds, bit_disc, ratios = _string_delassus(contacts, seed, kind)
            gamma_free = _free(W, speeds, np.random.default_rng(seed))
            rho, spread = _dominance(G, bit_disc)
            assert rho <= RHO_MAX
            limit = _sweep_bound(rho, spread, bounds)
            sweeps, capped, residual, *_ = _solve(G, gamma_free, bounds, bit_disc, ratios, True)
            assert not capped and residual <= CERTIFICATE_TOL
            assert sweeps <= limit
            limits.append(_sweep_bound(RHO_MAX, spread, bounds))
    assert max(limits) <= 2 * min(limits)  # (the spread of the blocks' scales: not m)


def _rig(contacts: int):
    """The deviated example meshed to ``contacts`` contact discs (elements of 400, 46 and 11 m:
    10, 51 and 200 discs) and its integrator."""
    length = {10: 400.0, 50: 46.0, 200: 11.0}[contacts]
    model = sm.build(load_rig("deviated_ast"), Discretisation(element_length=length)).model
    assert abs(model.disc_bounds.size - contacts) <= 1 and np.all(model.disc_bounds > 0.0)
    nominal = nominal_solution(model)
    return model, Integrator(model, nominal, *initial_state(model, nominal))


@pytest.mark.parametrize("contacts", CONTACTS)
def test_rig_trajectory_equals_block_gauss_seidel(contacts: int) -> None:
    """The deviated rig at 10, 50 and 200 contacts over its first 0.1 s (the contacts breaking
    loose and sliding): the rig's solve (`jacobi_first`) against the block Gauss-Seidel of the
    lumped models on the same integrator: the same positions, velocities and impulses to the
    certificate's tolerance of each quantity's scale, every step certified, and no more sweeps
    per step."""
    model, rig = _rig(contacts)
    assert rig.settings_kernel.jacobi_first
    _, plain = _rig(contacts)
    plain.settings_kernel = plain.settings_kernel._replace(jacobi_first=False)
    got = rig.advance(0.1, record_every=1)
    want = plain.advance(0.1, record_every=1)
    ch, n, m = rig.channels, model.n_dof, model.n_laws
    for name, columns in (
        ("q", slice(ch.q, ch.q + n)),
        ("u", slice(ch.u, ch.u + n)),
        ("lambda", slice(ch.lam, ch.lam + m)),
    ):
        scale = np.max(np.abs(want[:, columns]), axis=0)
        difference = np.max(np.abs(got[:, columns] - want[:, columns]), axis=0)
        assert np.all(difference <= CERTIFICATE_TOL * np.maximum(scale, scale.max() * 1e-6)), name
    for integrator in (rig, plain):
        assert integrator.counters.uncertified_steps == 0
        assert integrator.counters.sweep_cap_steps == 0
    assert rig.counters.solver_iterations_max <= plain.counters.solver_iterations_max
    assert rig.counters.solver_iterations_mean <= plain.counters.solver_iterations_mean


def test_a_rig_without_contacts_solves_as_before() -> None:
    """A rig without contact discs (the vertical paper-equivalent string, its AST given stroke
    limits so that the stop law takes part in the steps' solves) takes block Gauss-Seidel:
    the very records with the rigs' contact solve as without it."""
    rig = load_rig("paper_equivalent")
    assert rig.ast is not None
    tool = dict(stroke_closed=1e-3, stroke_open=1e-3, restitution=0.5)  # (on a stop throughout)
    rig = dataclasses.replace(rig, ast=dataclasses.replace(rig.ast, **tool))
    model = sm.build(rig, Discretisation(elements_per_section=2)).model
    assert model.stop is not None and not np.any(model.disc_bounds > 0.0)
    nominal = nominal_solution(model)
    records = []
    for jacobi_first in (True, False):
        integrator = Integrator(model, nominal, *initial_state(model, nominal))
        assert integrator.settings_kernel.jacobi_first
        integrator.settings_kernel = integrator.settings_kernel._replace(jacobi_first=jacobi_first)
        records.append(integrator.advance(1.0, record_every=1))
        assert integrator.counters.stop_steps > 0
    assert np.array_equal(records[0], records[1])
