"""The kernel's sparse step (`drillstring.numerics.operators.StepOperators`, docs/theory.md §4):
the step's products run over the stored entries only, in the order of a dense product, so the
records equal those of the dense computation, and the stored entries grow linearly with the
string's elements."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import drillstring as ds
import kernel_support
from drillstring.numerics.factor import LaneFactor
from drillstring.numerics.integrator import Integrator, SolverSettings, bit_disc, default_dt
from drillstring.numerics.nominal import initial_state, nominal_solution
from drillstring.numerics.operators import G_DROP, step_operators
from drillstring.numerics.sparse_rows import SparseRows
from drillstring.physics import string_model as sm
from drillstring.physics.conditions import RPM
from drillstring.physics.discretisation import Discretisation
from drillstring.physics.matrices import SparseMatrix, dense
from drillstring.physics.models import Model
from drillstring.physics.rig import load_rig


def _rig_model(name: str, elements: int, beta: float | None = None, **tool: float) -> Model:
    """The example ``name`` at ``elements`` per section; ``beta``: its Kelvin-Voigt time [s]
    instead of the file's (0: a B of small blocks, the block path)."""
    rig = load_rig(name)
    if beta is not None:
        rig = dataclasses.replace(rig, stiffness_damping=beta)
    if tool:
        assert rig.ast is not None
        rig = dataclasses.replace(rig, ast=dataclasses.replace(rig.ast, **tool))
    return sm.build(rig, Discretisation(elements_per_section=elements)).model


def _dense(rows: SparseRows, columns: int) -> np.ndarray:
    """The matrix (or matrices, last axis) that ``rows`` stores."""
    n = rows.start.size - 1
    values = rows.values.reshape(rows.index.size, -1)
    out = np.zeros((n, columns, values.shape[1]))
    row = np.repeat(np.arange(n), np.diff(rows.start.astype(np.int64)))
    out[row, rows.index.astype(np.int64)] = values
    return out


#: models whose steps take every path of the kernel: the benchmark (bit block alone), the AST
#: with both friction discs sliding (block Gauss-Seidel), and the deviated rig with its AST's
#: stops and preload (impacts, the tool resting on its stop, contact discs along the well)
MODELS = {
    "benchmark": lambda: ds.build_model("benchmark"),
    "vertical rig, factorised": lambda: _rig_model("vertical_3000m", 4),
    "ast, both discs": lambda: ds.Problem(
        "ast",
        ds.Scenario(W0=201e3, Omega0=50 * RPM, inclination=90.0, Delta=0.5, lead_angle=10.0),
    ).build(),
    "deviated rig, stops": lambda: _rig_model(
        "deviated_ast", 2, 0.0, stroke_closed=0.01, stroke_open=0.1, preload=300e3, restitution=0.5
    ),
}


@pytest.mark.parametrize("name", sorted(MODELS))
def test_sparse_step_gives_the_records_of_the_dense_step(name: str) -> None:
    """The stored pattern against every entry stored (``keep_zeros``: the kernel's sums then
    run over every column, the dense products it replaced): the same records, bit for bit,
    work integrals and counters included."""
    model = MODELS[name]()
    nominal = nominal_solution(model)
    settings = SolverSettings(work_integrals=True)
    sparse = Integrator(model, nominal, *initial_state(model, nominal), settings)
    dense = Integrator(
        model,
        nominal,
        *initial_state(model, nominal),
        settings,
        step_operators(model, sparse.dt, keep_zeros=True),
    )
    n, m = model.n_dof, model.n_laws
    if sparse.operators.factor is None:  # (the factorised path's band is dense either way)
        assert dense.operators.step_rows.index.size == n * n
        assert sparse.operators.step_rows.index.size < n * n or n <= 3
    steps = round(1.0 / sparse.dt)
    records = sparse.advance(steps * sparse.dt, record_every=1)
    assert np.array_equal(records, dense.advance(steps * dense.dt, record_every=1))
    assert sparse.counters == dense.counters
    assert records.shape[0] == steps and np.all(np.isfinite(records))
    if model.stop is not None:  # the stop acted
        assert np.count_nonzero(records[:, sparse.channels.lam + m - 1]) > 0


@pytest.mark.parametrize("name", ["benchmark", "ast", "ast, both discs", "deviated rig, stops"])
def test_laws_without_an_impulse_are_skipped_exactly(name: str) -> None:
    """Without work integrals a step computes only the laws that can carry an impulse (`Laws`.
    local: not the discs of bound 0, the bit disc of the headline models and the AST's
    stabilizers) and B^-1 W Lambda over their columns only; with them, every law. The records
    are the same bit for bit but for the work columns (zero without)."""
    model = MODELS[name]() if name in MODELS else ds.build_model(name)
    nominal = nominal_solution(model)
    skipping = Integrator(model, nominal, *initial_state(model, nominal))
    every = Integrator(
        model, nominal, *initial_state(model, nominal), SolverSettings(work_integrals=True)
    )
    carrying = 2 + 2 * int(np.count_nonzero(model.disc_bounds))
    assert skipping.laws.local.size == carrying + (model.n_laws - 2 - 2 * model.disc_bounds.size)
    assert every.laws.local.size == model.n_laws
    if name in ("benchmark", "ast"):  # (the headline models have discs of bound 0)
        assert skipping.laws.local.size < model.n_laws
    records = skipping.advance(2.0, record_every=1)
    full = every.advance(2.0, record_every=1)
    work = list(skipping.channels.cum_work.values())
    kept = np.setdiff1d(np.arange(records.shape[1]), work)
    assert np.array_equal(records[:, kept], full[:, kept])
    assert np.all(records[:, work] == 0.0) and np.any(full[:, work] != 0.0)
    assert skipping.counters == every.counters


def test_block_preparation_equals_the_dense_products() -> None:
    """B = M + dt/2 C inverted block by block (its connected components) gives the products of
    the dense inverse to round-off, on a rig with an AST (its 3 x 3 block) and contact discs."""
    model = _rig_model("deviated_ast", 3, 0.0)
    dt = default_dt(model)
    ops = step_operators(model, dt)
    assert ops.factor is None
    M, C, K, W = model.M, model.C, model.K, model.W
    B_inv = np.linalg.inv(M + 0.5 * dt * C)
    n, m = W.shape
    step = _dense(ops.step_rows, n)
    expected = {
        "A_u": (step[:, :, 0], B_inv @ (M - 0.5 * dt * C)),
        "A_f K": (step[:, :, 1], dt * B_inv @ K),
        "B^-1 W": (_dense(ops.AW_rows, m)[:, :, 0], B_inv @ W),
        "W": (_dense(ops.W_columns, n)[:, :, 0].T, W),
        "C": (_dense(ops.C_rows, n)[:, :, 0], C),
        "G": (ops.G, W.T @ B_inv @ W),
        "A_f forces": (
            ops.free_forces,
            dt * B_inv @ np.column_stack((model.f0, model.f1, W[:, 0], W[:, 1])),
        ),
    }
    for name, (got, want) in expected.items():
        scale = np.max(np.abs(want), axis=0, keepdims=True)
        assert np.all(np.abs(got - want) <= 1e-12 * np.where(scale > 0, scale, 1.0)), name


@pytest.mark.parametrize("name", ["vertical_3000m", "deviated_ast"])
def test_stored_entries_grow_linearly_with_the_elements(name: str) -> None:
    """What a step costs: at most 3 entries per degree of freedom in the step's matrix (a
    tridiagonal chain per axis) plus a fixed number for the AST's block, and B^-1 W at most 3
    entries per law, whatever N."""
    for elements in (2, 8, 32):
        model = _rig_model(name, elements, 0.0)
        ops = step_operators(model, 1e-5)  # (the pattern does not depend on the step)
        n, m = model.n_dof, model.n_laws
        assert ops.factor is None
        assert ops.step_rows.index.size <= 3 * n + 12, elements
        assert ops.W_columns.index.size <= 3 * m  # unit-like columns (the AST couples 3)
        assert ops.AW_rows.index.size <= 3 * m


def test_law_sums_over_the_pattern_of_G_equal_the_dense_sums() -> None:
    """The block Gauss-Seidel and the end-of-step local velocities sum over G's stored entries
    (`kernel.compress_delassus`: per pair of rows the columns where either row is nonzero); with
    every entry stored (the dense sums: a G without zeros that differs from the real one by
    exact zeros added as 0.0 entries, i.e. the pattern made full) they give the same impulses
    and velocities, bit for bit, on the steps of the deviated rig, whose contact discs along the
    well slide (a G with few nonzeros per row)."""
    model = _rig_model("deviated_ast", 3, 0.0)
    nominal = nominal_solution(model)
    integrator = Integrator(model, nominal, *initial_state(model, nominal))
    integrator.advance(0.2)
    dt, m = integrator.dt, model.n_laws
    records = integrator.advance(0.05, record_every=1)
    ch, G = integrator.channels, integrator.G.toarray()  # (3 per section: 25 laws)
    impulses = records[:, ch.lam : ch.lam + m] * dt
    gamma_free = records[:, ch.u : ch.u + model.n_dof] @ model.W - impulses @ G.T
    sparse = integrator.laws
    assert np.count_nonzero(G) < m * m / 4
    assert sparse.G_column.size == np.count_nonzero(
        (G[0::2] != 0.0) | (np.vstack([G[1::2], np.zeros((m % 2, m))]) != 0.0)
    )  # each pair's union pattern, nothing more
    starts = np.arange(0, m * ((m + 1) // 2) + 1, m, dtype=np.uint64)  # (`compress_delassus`)
    columns = np.tile(np.arange(m, dtype=np.uint64), (m + 1) // 2)
    values = np.zeros((columns.size, 2))
    for k in range((m + 1) // 2):  # every column of both rows of each pair: the dense sums
        values[k * m : (k + 1) * m, 0] = G[2 * k]
        if 2 * k + 1 < m:
            values[k * m : (k + 1) * m, 1] = G[2 * k + 1]
    dense = sparse._replace(G_start=starts, G_column=columns, G_values=values)
    disc, ratio_a, ratio_t = bit_disc(model)
    scale = model.params.W_f * dt
    sliding = 0
    for k in range(1, records.shape[0]):
        out = [
            kernel_support.solve_laws(
                G,
                gamma_free[k],
                scale,
                scale,
                model.params.wearflat_arm,
                model.disc_bounds * dt,
                disc,
                (ratio_a, ratio_t),
                lam=impulses[k - 1],
                tol=1e-9,
                max_iter=5000,
                laws=laws,
            )
            for laws in (sparse, dense)
        ]
        (result_s, lam_s, gamma_s, _), (result_d, lam_d, gamma_d, _) = out
        assert result_s == result_d
        assert np.array_equal(lam_s, lam_d) and np.array_equal(gamma_s, gamma_d)
        sliding += result_s[0] > 1
    assert sliding > 0  # block Gauss-Seidel sweeps with the other discs' impulses


def test_the_path_follows_the_largest_block_of_B() -> None:
    """The structural rule: the paper's models and rigs without Kelvin-Voigt damping (B of
    blocks of at most 3 DOFs) take the block path, the examples with it (B one chain per axis,
    joined at the AST) the factorised one."""
    for model in (ds.build_model("benchmark"), ds.build_model("ast")):
        assert step_operators(model, 1e-4).factor is None
    for name in ("vertical_3000m", "deviated_ast"):
        assert step_operators(_rig_model(name, 4, 0.0), 1e-5).factor is None
        assert step_operators(_rig_model(name, 4), 1e-5).factor is not None


def test_factor_solves_B_and_G_keeps_every_entry_above_round_off() -> None:
    """The factor's substitutions (`LaneFactor.solve`, the kernel's `substitute`) give B^-1 b to
    round-off on the deviated rig (its AST joins the chains: separators and spikes); its lane
    rows hold L and U only next to them in their lane; the factorised path's G equals W^T B^-1
    W of the dense inverse to round-off of its own bound sqrt(G_ii G_jj) and drops only
    entries below G_DROP of it; its right-hand side, the stencil down the lanes and the
    couplings at the separators, holds every entry of X and dt K in the kernel's order and
    nothing else, and its forces are dt times the model's."""
    model = _rig_model("deviated_ast", 8)
    dt = default_dt(model)
    ops = step_operators(model, dt)
    factor = ops.factor
    assert factor is not None
    M, C, K, W = model.M, model.C, model.K, model.W
    B = M + 0.5 * dt * C
    b = np.random.default_rng(1).standard_normal((model.n_dof, 3))
    x = factor.solve(b)
    assert np.max(np.abs(B @ x - b)) <= 1e-14 * np.max(np.abs(b))
    index = factor.index.astype(np.int64)
    assert np.array_equal(np.sort(index), np.unique(index))  # one slot per DOF
    assert np.all((index >= 2) & (index < factor.size - 2))
    lanes = index[index < factor.lanes_end]
    assert lanes.size >= model.n_dof - 8  # all but the AST's joints run in the lanes
    padding = np.setdiff1d(np.arange(factor.size), index)
    for part in (factor.lower, factor.upper, factor.inverse_diagonal):
        assert not np.any(part[padding])
    G = W.T @ np.linalg.solve(B, W)
    bound = np.sqrt(np.outer(np.diag(G), np.diag(G)))
    assert isinstance(ops.G, SparseMatrix)  # (a rig's G: its entries only, no m x m array)
    got_G = dense(ops.G)
    assert np.all(np.abs(got_G - G) <= 1e-13 * bound)
    dropped = (got_G == 0.0) & (G != 0.0)
    assert np.all(np.abs(G[dropped]) <= 2 * G_DROP * bound[dropped])
    size = factor.size
    got = np.zeros((size, size, 2))  # the right-hand side's matrices back from their parts
    rows = np.arange(2, size - 2)
    for s, offset in enumerate((-2, 0, 2)):
        got[rows, rows + offset] += factor.stencil[s, :, rows]
    row, column, values = factor.couplings
    np.add.at(got, (row.astype(np.int64), column.astype(np.int64)), values)
    for part, matrix in enumerate((M - 0.5 * dt * C, dt * K)):
        want = np.zeros((size, size))
        want[np.ix_(index, index)] = matrix
        assert np.array_equal(got[:, :, part], want)
    forces = np.column_stack((model.f0, model.f1, W[:, 0], W[:, 1]))
    assert np.array_equal(factor.forces[:, index], dt * forces.T)
    assert not np.any(factor.forces[:, padding])
    assert np.array_equal(ops.from_kernel(ops.to_kernel(b[:, 0])), b[:, 0])
    assert ops.AW_rows.index.size == 0


@pytest.mark.parametrize("name", ["vertical_3000m", "deviated_ast"])
def test_factorised_step_costs_grow_linearly(name: str) -> None:
    """With Kelvin-Voigt damping B^-1 is dense, but what a step reads grows linearly: the
    factor's entries (the two substitutions' length) at most 3 per DOF plus a fixed number for
    the separators, the couplings of the right-hand side at the separators and the spikes of
    the lanes a fixed number whatever N (the bit's 2 DOFs for the vertical example, the AST's
    4 joints for the deviated one), and G at most 40 entries per law after dropping those below
    round-off (its width grows only like the log of B's off-diagonal ratio, docs/theory.md
    §4)."""
    counts = []
    for elements in (4, 16, 64):
        model = _rig_model(name, elements)
        ops = step_operators(model, 1e-5)
        n, m = model.n_dof, model.n_laws
        factor = ops.factor
        assert factor is not None
        assert factor.entries <= 3 * n + 30, elements
        assert factor.size <= n + 6, elements  # (the lanes are padded by at most a few rows)
        assert isinstance(ops.G, SparseMatrix) and ops.G.nnz <= 40 * m, elements  # (stored)
        counts.append((factor.couplings[0].size, factor.spikes[0].size))
    assert counts[0] == counts[1] == counts[2]


#: operations a step's records pass through, each with a forward error of at most eps kappa(G)
#: of its quantity's scale: the free velocity (B^-1 of the right-hand side), the law solve with
#: G = W^T B^-1 W (one exact block per law, or the Gauss-Seidel sweeps over them), the update of
#: u by B^-1 W lambda and of q by u; a generous count of them, as a round-off bound's constant
ROUNDOFF_OPERATIONS = 10


def _quantities(model: Model, channels: object) -> dict[str, tuple[str, np.ndarray]]:
    """The record's columns grouped by physical quantity, each with its unit: the axial
    positions [m] and velocities [m/s] (DOFs ``U_*``), the angles [rad] and angular velocities
    [rad/s] (``Phi_*``), each kind of law's impulses (the bit's, the contacts' axial and
    torsional, the stop's; [N s] or [N m s]) and each running integral (its own unit)."""
    ch = channels
    n, m = model.n_dof, model.n_laws
    axial = np.array([i for i, name in enumerate(model.dof_names) if name.startswith("U")])
    angle = np.array([i for i, name in enumerate(model.dof_names) if name.startswith("Phi")])
    assert axial.size + angle.size == n  # (every DOF is one of the two)
    groups: dict[str, tuple[str, np.ndarray]] = {
        "axial position": ("m", ch.q + axial),
        "angle": ("rad", ch.q + angle),
        "axial velocity": ("m/s", ch.u + axial),
        "angular velocity": ("rad/s", ch.u + angle),
    }
    for j, name in enumerate(model.law_names):
        kind = "law " + "".join(c for c in name if not c.isdigit())  # lambda_T12a -> lambda_Ta
        unit, columns = groups.get(kind, ("N s or N m s", np.array([], dtype=int)))
        groups[kind] = (unit, np.append(columns, ch.lam + j))
    for k in range(ch.width - ch.cum):
        groups[f"running integral {k}"] = ("its own", np.array([ch.cum + k]))
    assert sorted(np.concatenate([c for _, c in groups.values()])) == list(
        range(ch.q, ch.q + 2 * n)
    ) + list(range(ch.lam, ch.lam + m)) + list(range(ch.cum, ch.width))
    return groups


@pytest.mark.parametrize(("name", "tail"), [("vertical_3000m", 2), ("deviated_ast", 0)])
def test_factorised_step_gives_the_trajectory_of_the_block_inverse(name: str, tail: int) -> None:
    """The examples with their Kelvin-Voigt damping (one chain per axis: B^-1 dense) on the
    factorised path against the block path (B inverted as one block, the products of a dense
    computation): the same positions, velocities, impulses and running integrals (work
    included) to round-off over a short run, and the same counters. The vertical example's W
    acts on the bit's 2 DOFs only, which the factor orders last (`LaneFactor.tail`: one forward
    and one back substitution per step), the deviated one's on every contact node (two of each).

    Round-off is bounded per physical quantity, in its own units: each quantity's difference is
    at most ``ROUNDOFF_OPERATIONS`` x steps x eps x kappa(G) of that quantity's largest value
    over the run (kappa(G): the condition number of the Delassus matrix, which amplifies the
    round-off of the free velocities in the law solve: 173 for the vertical example, 4.7e3 for
    the deviated one). One scale for quantities of different units (m/s beside rad/s) would
    let the small ones differ by any amount, and a bound below eps kappa(G) depends on the
    round-off of the installed BLAS."""
    model = _rig_model(name, 10 if tail else 4)
    nominal = nominal_solution(model)
    settings = SolverSettings(work_integrals=True)
    factorised = Integrator(model, nominal, *initial_state(model, nominal), settings)
    block = Integrator(
        model,
        nominal,
        *initial_state(model, nominal),
        settings,
        step_operators(model, factorised.dt, factorise=False),
    )
    assert factorised.operators.factor is not None and block.operators.factor is None
    assert factorised.operators.factor.tail == tail
    ch = factorised.channels
    steps = 20
    got = factorised.advance(steps * factorised.dt, record_every=1)
    want = block.advance(steps * block.dt, record_every=1)
    assert got.shape == want.shape == (steps, ch.width)
    B = model.M + 0.5 * block.dt * model.C
    kappa_G = np.linalg.cond(model.W.T @ np.linalg.solve(B, model.W))
    bound = ROUNDOFF_OPERATIONS * steps * np.finfo(float).eps * kappa_G
    for quantity, (unit, columns) in _quantities(model, ch).items():
        scale = np.max(np.abs(want[:, columns]))
        difference = np.max(np.abs(got[:, columns] - want[:, columns]))
        assert difference <= bound * scale, f"{quantity}: {difference:.3g} {unit}"
    assert factorised.counters.uncertified_steps == 0
    assert factorised.counters == dataclasses.replace(
        block.counters, max_residual=factorised.counters.max_residual
    )


def _spd_of_pattern(n: int, edges: list[tuple[int, int]], seed: int) -> np.ndarray:
    """A symmetric positive definite matrix with the given off-diagonal pattern (random values,
    diagonally dominant)."""
    rng = np.random.default_rng(seed)
    A = np.zeros((n, n))
    for i, j in edges:
        A[i, j] = A[j, i] = rng.uniform(-1.0, 1.0)
    A[np.arange(n), np.arange(n)] = np.abs(A).sum(axis=1) + rng.uniform(0.1, 1.0, n)
    return A


@pytest.mark.parametrize("tail", [False, True])
def test_lane_factor_solves_any_pattern(tail: bool) -> None:
    """`LaneFactor` is not bound to a rig's two chains: on a pattern with a long chain, a
    chain with a branch (a DOF of three neighbours: a separator), a cycle (one of its DOFs
    becomes a separator), a chain whose both ends touch separators (spikes along it), single
    DOFs and, optionally, a tail of DOFs spread over all of them, its substitutions give
    B^-1 b to round-off and its stencil and couplings hold X and dt K (also where they couple
    DOFs that B does not)."""
    edges = [(i, i + 1) for i in range(0, 11)]  # chain 0..11
    edges += [(12, 13), (13, 14), (14, 15), (15, 16), (14, 17), (17, 18)]  # branch at 14
    edges += [(19, 20), (20, 21), (21, 22), (22, 19)]  # cycle
    edges += [(5, 23), (23, 24), (24, 25), (25, 14)]  # a chain between two separators
    n = 28  # 26, 27: single DOFs
    B = _spd_of_pattern(n, edges, 1)
    X = _spd_of_pattern(n, edges, 2)
    dtK = 1e-3 * _spd_of_pattern(n, [*edges, (0, 9), (3, 20)], 3)  # two entries outside B's
    forces = np.random.default_rng(4).standard_normal((n, 4))
    last = np.array([0, 11, 16, 20, 27]) if tail else None
    factor = LaneFactor.of(B, X, dtK, forces, last)
    assert factor.tail == (5 if tail else 0)
    separators = factor.size - 2 - factor.lanes_end
    assert separators >= 2 + factor.tail  # the branch and the cycle at least
    b = np.random.default_rng(5).standard_normal((n, 4))
    assert np.max(np.abs(B @ factor.solve(b) - b)) <= 1e-13 * np.max(np.abs(b))
    if tail:  # W's DOFs are the last rows
        assert np.array_equal(
            np.sort(factor.index[last].astype(np.int64)),
            np.arange(factor.size - 2 - factor.tail, factor.size - 2),
        )
    index = factor.index.astype(np.int64)
    got = np.zeros((factor.size, factor.size, 2))
    rows = np.arange(2, factor.size - 2)
    for s, offset in enumerate((-2, 0, 2)):
        got[rows, rows + offset] += factor.stencil[s, :, rows]
    row, column, values = factor.couplings
    np.add.at(got, (row.astype(np.int64), column.astype(np.int64)), values)
    for part, matrix in enumerate((X, dtK)):
        assert np.array_equal(got[np.ix_(index, index)][:, :, part], matrix)
