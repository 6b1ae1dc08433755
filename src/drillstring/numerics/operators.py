"""The step's operators in compressed sparse rows for the kernel (docs/theory.md §4 "sparse step"):
B^-1 by blocks or by its factor (`drillstring.numerics.factor`), W, G = W^T B^-1 W, C.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, cast

import numpy as np
from scipy.sparse import coo_array, csc_array, csr_array, csr_matrix
from scipy.sparse.csgraph import connected_components

from drillstring.numerics import kernel
from drillstring.numerics.factor import FACTOR_TAIL, LaneFactor
from drillstring.numerics.sparse_rows import SparseRows, _canonical, _dense_block, _row_columns
from drillstring.physics.matrices import Matrix, SparseMatrix, dense, sparse
from drillstring.physics.models import Model

#: B = M + dt/2 C is factorised (`LaneFactor`) instead of inverted block by block when its largest
#: connected component has more DOFs than this: a block of b DOFs costs b entries per row of the
#: step's products, the factor about 3 per row whatever the block (`step_operators`)
FACTOR_MIN_BLOCK = 8


#: on the factorised path G's entries with |G_ij| <= G_DROP sqrt(G_ii G_jj) are dropped (below
#: the round-off of the coupling's own bound, docs/theory.md §4 "sparse step")
G_DROP = 2.0**-53


@dataclass(frozen=True)
class StepOperators:
    """The matrices of one step of the scheme (docs/theory.md §4) with B = M + dt/2 C and
    X = M - dt/2 C, on one of two paths (`step_operators`).

    Block path (``factor`` None): step_rows: A_u = B^-1 X and A_f K (A_f = dt B^-1) on their
    union pattern, the values (A_u, A_f K) per entry, for u_free = A_u u_k + A_f (... - K q_M)
    (`kernel.advance`); free_forces: the columns A_f f_c of the force channels, A_f w_a and
    A_f w_t (w_a, w_t = W's columns 0 and 1, the directions of W^c and T^c); AW_rows: B^-1 W by
    rows.

    Factorised path (``factor`` a `LaneFactor` of B): the kernel works in the factor's order
    of the DOFs (`to_kernel`, `from_kernel`; W_columns, C_rows and the force vectors given to
    the kernel are in that order too): the right-hand side from the factor's stencil of X and
    dt K and its forces dt f0, dt f1, dt w_a, dt w_t, substituted through the factor (u_free =
    B^-1 rhs); step_rows, free_forces and AW_rows are empty (zero): B^-1 W Lambda is a second
    substitution of W Lambda, or with the factor's tail only its tail's.

    Both: W_columns: W by columns; G = W^T B^-1 W (m x m, the Delassus matrix of
    `kernel.solve_laws`, which `kernel.compress_delassus` stores by pairs of rows; on the
    factorised path without its entries below G_DROP sqrt(G_ii G_jj)): a `SparseMatrix` for a
    rig (sparse W: its entries only, no m x m array), a dense array for the lumped models;
    C_rows: C by rows (work of the damping).

    Sparse because the models are: M and C are diagonal in a rig's physical coordinates but for
    the AST's D_b and its spline reduction x = T q, which couple only U_u, U_l and Phi_l, and the
    Kelvin-Voigt damping beta K (`stiffness_damping`), tridiagonal per chain like K. Without the
    latter B is block diagonal after a permutation: its diagonal blocks are the connected
    components of its pattern (a 3 x 3 block and single entries for a rig with an AST; the
    built-in models: 2 single entries for the benchmark, one 3 x 3 block for the AST). Each block
    is inverted on its own, and the rows of every product with B^-1 are those of the block times
    the same rows of the other factor, so that the preparation costs O(n) products of block size,
    and a model of one block (the AST) gets the very products of a dense computation. With it, B
    is one banded block whose inverse is dense, and B is factorised instead."""

    step_rows: SparseRows
    free_forces: np.ndarray
    W_columns: SparseRows
    AW_rows: SparseRows
    G: Matrix
    C_rows: SparseRows
    factor: LaneFactor | None = None

    @property
    def factor_arrays(self) -> tuple[Any, ...] | None:
        """The factor as `kernel.advance` takes it (None on the block path)."""
        return None if self.factor is None else self.factor.arrays

    def to_kernel(self, vector: np.ndarray) -> np.ndarray:
        """A per-DOF vector in the kernel's order (a copy; the DOF order on the block path)."""
        if self.factor is None:
            return np.array(vector, dtype=float)
        return self.factor.to_kernel(np.asarray(vector, dtype=float))

    def from_kernel(self, vector: np.ndarray) -> np.ndarray:
        """The per-DOF values of a vector in the kernel's order."""
        return vector.copy() if self.factor is None else self.factor.from_kernel(vector)


def force_channels(model: Model) -> tuple[np.ndarray, ...]:
    """The per-DOF force vectors of the kernel's force channels (`kernel.Forcing`), in their
    order: the constant forces f0 (applied, amplitude 1), the drive's winding force f1 = K v_d
    (amplitude s(t)) and, for a controlled drive, its damping to the set-point f_rate (amplitude
    s'(t)) and, with a motor limit, a unit force on Phi_td (amplitude: the integrator's offset,
    set by the kernel, `drillstring.laws.motor`); the columns of ``free_forces`` before those of
    W^c and T^c; last, where the model has an axial set-point, its channel (applied, amplitude
    a(t) of `drillstring.physics.hoisting.AxialLoad`)."""
    axial = () if model.axial is None else (model.axial.vector,)
    if model.f_rate is None:
        return model.f0, model.f1, *axial
    if model.controller is None or not model.controller.limited:
        return model.f0, model.f1, model.f_rate, *axial
    offset = np.zeros(model.n_dof)  # the motor limit's integrator offset on Phi_td
    offset[-1] = 1.0
    return model.f0, model.f1, model.f_rate, offset, *axial


def rock_top(model: Model, q0: np.ndarray) -> float:
    """The uncut rock's top [m] (`kernel.Settings.rock_top`): ``model.tag_height`` below the
    bit's position in ``q0`` for a run that tags bottom, -inf otherwise (the rock below the bit
    is the previous blade's cut alone)."""
    if model.tag_height is None:
        return -math.inf
    return float(model.bit_axial(np.asarray(q0, dtype=float))) + model.tag_height


def channel_schedule(
    model: Model, q0: np.ndarray
) -> tuple[tuple[int, ...], np.ndarray, np.ndarray]:
    """The roles of the kernel's force channels (`force_channels`) and their amplitudes'
    schedule (`kernel.Forcing`: breakpoints, segments x channels x (a, a', a'')): f0 amplitude
    1, the drive's winding s(t), a controlled drive's s'(t) and motor offset (set by the
    kernel), then an axial set-point's a(t) (its block's start from ``q0``). The breakpoints
    are the drive's and the set-point's together, each channel's polynomial re-based at every
    one (at its own, its very coefficients)."""
    times, winding = model.top_drive.winding()
    roles = [kernel.APPLIED, kernel.DRIVE]
    if model.f_rate is not None:  # the controlled drive's damping to its set-point: s'(t)
        roles.append(kernel.DRIVE_RATE)
        if model.controller is not None and model.controller.limited:
            roles.append(kernel.DRIVE_RATE)  # its motor limit's offset (set by the kernel)
    channels = [(1, times, winding)]  # (f0 and the motor's offset hold their constants)
    if model.axial is not None:
        channels.append((len(roles), model.axial.times, model.axial.with_start(q0)))
        roles.append(kernel.APPLIED)
        times = np.union1d(times, model.axial.times)
    coefficients = np.zeros((times.size, len(roles), 3))
    coefficients[:, 0, 0] = 1.0  # the constant forces f0: amplitude 1
    for c, own, polynomial in channels:
        coefficients[:, c, :] = rebased(own, polynomial, times)
    if model.f_rate is not None:
        coefficients[:, 2, :2] = coefficients[:, 1, 1:]  # s'(t): the winding's rate
    return tuple(roles), times, coefficients


def rebased(times: np.ndarray, coefficients: np.ndarray, at: np.ndarray) -> np.ndarray:
    """A schedule's (a, a', a'') (``times``, ``coefficients``: `kernel.Forcing`'s form) at the
    breakpoints ``at`` (a superset of ``times``): at one of its own its very coefficients."""
    k = np.clip(np.searchsorted(times, at, side="right") - 1, 0, None)
    own = times[k] == at
    x = at - times[k]
    c = coefficients[k]
    out = np.array(c)
    out[:, 0] = np.where(own, c[:, 0], c[:, 0] + x * (c[:, 1] + 0.5 * c[:, 2] * x))
    out[:, 1] = np.where(own, c[:, 1], c[:, 1] + c[:, 2] * x)
    return out


def bit_disc(model: Model) -> tuple[int, float, float]:
    """The disc acting along the wearflat's directions, if any: (index, ratio_a, ratio_t) with the
    disc's columns equal to ratio_a > 0 and ratio_t > 0 times the wearflat's, else (-1, 1, 1).

    Such a disc makes the Delassus matrix singular while the bit sticks; the kernel solves it
    together with the wearflat in one exact block (`kernel.solve_bit`)."""
    W = model.W
    # only a disc whose columns share entries with the wearflat's can be parallel to them (the
    # same sums of the same products for a dense W and a sparse one's stored entries)
    magnitude = np.abs(W) if isinstance(W, np.ndarray) else abs(_canonical(W))
    shared = [magnitude.T @ abs(W[:, k]) > 0.0 for k in (0, 1)]
    for d in range(len(model.disc_bounds)):
        if not (shared[0][2 + 2 * d] and shared[1][3 + 2 * d]):
            continue
        ratios = []
        for wearflat, column in ((W[:, 0], W[:, 2 + 2 * d]), (W[:, 1], W[:, 3 + 2 * d])):
            ratio = float(column @ wearflat / (wearflat @ wearflat))
            parallel = np.allclose(
                column, ratio * wearflat, rtol=0.0, atol=1e-14 * float(np.max(np.abs(column)))
            )
            ratios.append(ratio if parallel and ratio > 0.0 else math.nan)
        if all(math.isfinite(r) for r in ratios):
            return d, ratios[0], ratios[1]
    return -1, 1.0, 1.0


def motor_group(model: Model, operators: StepOperators, dt: float) -> Any:
    """The kernel's `kernel.Motor` of a model whose drive has a motor torque limit (its law, the
    drive's coordinate in the kernel's order, the offset's channel of `force_channels`, the gains
    times ``dt`` [s]); None without one."""
    limit = model.motor_limit
    drive = model.controller
    if limit is None or drive is None:
        return None
    unit = np.zeros(model.n_dof)
    unit[-1] = 1.0  # Phi_td, the last coordinate
    return kernel.Motor(
        column=limit.first,
        drive=int(np.flatnonzero(operators.to_kernel(unit))[0]),
        offset=3,  # (the fourth channel of `force_channels`)
        beta=0.5 * dt * drive.k_p,
        limit=dt * drive.torque_limit,
        k_i_dt=dt * drive.k_i,
        k_p_dt=dt * drive.k_p,
        Omega0=float(model.conditions.Omega0),
    )


def step_operators(
    model: Model, dt: float, keep_zeros: bool = False, factorise: bool | None = None
) -> StepOperators:
    """`StepOperators` of ``model`` at the step ``dt`` [s]; ``keep_zeros`` stores every entry
    (the dense pattern: the kernel then computes what its dense products did, the check of the
    sparse one in tests/test_kernel_sparse.py). ``factorise``: the path, by default the
    structural rule: factorised when B's largest connected component has more than
    FACTOR_MIN_BLOCK DOFs."""
    M, C, K, W = model.M, model.C, model.K, model.W
    n, m = W.shape
    B = cast(Matrix, M + 0.5 * dt * C)  # (dense for the lumped models, sparse for rigs)
    X = cast(Matrix, M - 0.5 * dt * C)
    dtK = cast(Matrix, dt * K)
    forces = [
        np.ascontiguousarray(v, dtype=float) for v in (*force_channels(model), W[:, 0], W[:, 1])
    ]
    dense_model = all(isinstance(a, np.ndarray) for a in (M, C, K, W))
    if dense_model:
        n_blocks, block = _components(cast(np.ndarray, B))
    else:
        n_blocks, block = connected_components(csr_matrix(_canonical(B) != 0.0), directed=False)
    if factorise is None:
        factorise = int(np.max(np.bincount(block))) > FACTOR_MIN_BLOCK
    if dense_model and not factorise:
        return _dense_operators(model, dt, n_blocks, block, forces, keep_zeros)
    W_rows = _canonical(W)
    touched = np.flatnonzero(np.diff(W_rows.indptr))  # G = W^T B^-1 W over the rows of W
    if factorise:
        factor = LaneFactor.of(
            B,
            X,
            dtK,
            dt * np.column_stack(forces),
            touched if touched.size <= FACTOR_TAIL else None,
        )
        G = _delassus(factor, B, W)
        return StepOperators(
            step_rows=SparseRows.empty(n, 2),
            free_forces=np.zeros((n, len(forces))),
            W_columns=SparseRows.of(factor.matrix_to_kernel(W).T, keep_zeros=keep_zeros),
            AW_rows=SparseRows.empty(n),
            G=G,
            C_rows=SparseRows.of(factor.matrix_to_kernel(C, columns=True), keep_zeros=keep_zeros),
            factor=factor,
        )
    W_columns = SparseRows.of(W.T, keep_zeros=keep_zeros)
    C_rows = SparseRows.of(C, keep_zeros=keep_zeros)
    X_rows, K_rows = _canonical(X), _canonical(K)
    # the products of each block's B^-1 with the block's rows, on the columns where those rows
    # have entries (all of them for the built-in models: the very products of a dense
    # computation), as (row, column, value) entries: O(n) memory for blocks of bounded size
    parts: dict[str, list[tuple[np.ndarray, np.ndarray, np.ndarray]]] = {
        "A_u": [],
        "A_fK": [],
        "AW": [],
    }
    free_forces = np.zeros((n, len(forces)))
    delassus: list[tuple[np.ndarray, np.ndarray]] = []  # G's (columns, values) of each block
    order = np.argsort(block, kind="stable")
    bounds = np.searchsorted(block[order], np.arange(n_blocks + 1))
    for b in range(n_blocks):
        rows = order[bounds[b] : bounds[b + 1]]  # ascending
        B_inv = np.linalg.inv(_dense_block(B, rows, rows))
        A_f = dt * B_inv
        for name, matrix, rows_of, factor_of in (
            ("A_u", X, X_rows, B_inv),
            ("A_fK", K, K_rows, A_f),
            ("AW", W, W_rows, B_inv),
        ):
            columns = _row_columns(rows_of, rows)
            if columns.size == 0:
                continue
            product = factor_of @ _dense_block(matrix, rows, columns)
            parts[name].append((rows, columns, product))
            if name == "AW":  # G = W^T B^-1 W: the block's rows of W^T times its AW rows
                delassus.append((columns, _dense_block(W, rows, columns).T @ product))
        for c, force in enumerate(forces):
            free_forces[rows, c] = A_f @ force[rows]
    A_u, A_fK, AW = (
        _assembled(parts[name], (n, width)) for name, width in (("A_u", n), ("A_fK", n), ("AW", m))
    )
    return StepOperators(
        step_rows=SparseRows.of(A_u, A_fK, keep_zeros=keep_zeros),
        free_forces=free_forces,
        W_columns=W_columns,
        AW_rows=SparseRows.of(AW, keep_zeros=keep_zeros),
        G=_block_delassus(delassus, m, sparse_output=not isinstance(W, np.ndarray)),
        C_rows=C_rows,
    )


def _components(B: np.ndarray) -> tuple[int, np.ndarray]:
    """The connected components of the pattern of the dense ``B`` (undirected), labelled in the
    order of their smallest DOF, as scipy's ``connected_components`` labels them."""
    linked = (B != 0.0) | (B != 0.0).T
    label = np.full(B.shape[0], -1)
    count = 0
    for seed in range(B.shape[0]):
        if label[seed] >= 0:
            continue
        label[seed] = count
        front = np.array([seed])
        while front.size:
            front = np.flatnonzero(linked[front].any(axis=0) & (label < 0))
            label[front] = count
        count += 1
    return count, label


def _dense_operators(
    model: Model,
    dt: float,
    n_blocks: int,
    block: np.ndarray,
    forces: list[np.ndarray],
    keep_zeros: bool,
) -> StepOperators:
    """The block path of `step_operators` for a model of dense matrices (the lumped models) in
    plain NumPy: the same products of each block's B^-1 with the block's rows on the columns
    where those rows have entries, G accumulated block by block from 0.0, the same entries
    kept (the nonzero ones), without the sparse bookkeeping (milliseconds at 2 or 3 DOFs)."""
    M, C, K, W = (cast(np.ndarray, a) for a in (model.M, model.C, model.K, model.W))
    n, m = W.shape
    B = M + 0.5 * dt * C
    X = M - 0.5 * dt * C
    A_u, A_fK, AW = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, m))
    G = np.zeros((m, m))
    free_forces = np.zeros((n, len(forces)))
    for b in range(n_blocks):
        rows = np.flatnonzero(block == b)
        B_inv = np.linalg.inv(B[np.ix_(rows, rows)])
        A_f = dt * B_inv
        for out, matrix, factor_of in ((A_u, X, B_inv), (A_fK, K, A_f), (AW, W, B_inv)):
            columns = np.flatnonzero((matrix[rows] != 0.0).any(axis=0))
            if columns.size == 0:
                continue
            product = factor_of @ matrix[np.ix_(rows, columns)]
            out[np.ix_(rows, columns)] = product
            if out is AW:  # G = W^T B^-1 W: the block's rows of W^T times its AW rows
                G[np.ix_(columns, columns)] += W[np.ix_(rows, columns)].T @ product
        for c, force in enumerate(forces):
            free_forces[rows, c] = A_f @ force[rows]
    return StepOperators(
        step_rows=SparseRows.of(A_u, A_fK, keep_zeros=keep_zeros),
        free_forces=free_forces,
        W_columns=SparseRows.of(np.ascontiguousarray(W.T), keep_zeros=keep_zeros),
        AW_rows=SparseRows.of(AW, keep_zeros=keep_zeros),
        G=G + 0.0,  # (-0.0 entries as the sparse path's: none stored)
        C_rows=SparseRows.of(C, keep_zeros=keep_zeros),
    )


def _assembled(
    parts: list[tuple[np.ndarray, np.ndarray, np.ndarray]], shape: tuple[int, int]
) -> csr_array:
    """The sparse matrix of ``shape`` with the dense blocks (rows, columns, values) of
    ``parts`` (disjoint)."""
    if not parts:
        return csr_array(shape)
    rows = np.concatenate([np.repeat(r, c.size) for r, c, _ in parts])
    columns = np.concatenate([np.tile(c, r.size) for r, c, _ in parts])
    values = np.concatenate([v.ravel() for _, _, v in parts])
    return _canonical(coo_array((values, (rows, columns)), shape=shape))


def _block_delassus(
    blocks: list[tuple[np.ndarray, np.ndarray]], m: int, sparse_output: bool
) -> Matrix:
    """G = W^T B^-1 W (m x m) from each block's dense part (its ``columns``, its values), summed
    entry by entry in the order of the blocks from 0.0, the sums of the dense accumulation
    ``G[np.ix_(columns, columns)] += part`` to the last bit; a `SparseMatrix` (O(entries)
    memory) for a rig (``sparse_output``), the dense array for the lumped models."""
    if not blocks:
        rows = columns = np.zeros(0, dtype=np.int64)
        values = np.zeros(0)
    else:
        rows = np.concatenate([np.repeat(c, c.size) for c, _ in blocks])
        columns = np.concatenate([np.tile(c, c.size) for c, _ in blocks])
        values = np.concatenate([part.ravel() for _, part in blocks])
    keys = rows * m + columns
    order = np.argsort(keys, kind="stable")  # (each entry's parts in the order of the blocks)
    keys, values = keys[order], values[order]
    unique, first, counts = np.unique(keys, return_index=True, return_counts=True)
    group = np.repeat(np.arange(unique.size), counts)
    rank = np.arange(keys.size) - np.repeat(first, counts)
    total = np.zeros(unique.size)
    for r in range(int(counts.max(initial=0))):  # (the r-th part of every entry at once)
        at = rank == r
        total[group[at]] += values[at]
    G = sparse(coo_array((total, np.divmod(unique, m)), shape=(m, m)))
    return G if sparse_output else dense(G)


#: the Cauchy-Schwarz bound of `_delassus` taken this much lower (its round-off, generously)
BOUND_SLACK = 0.5


def _delassus(factor: LaneFactor, B: Matrix, W: Matrix) -> SparseMatrix:
    """G = W^T B^-1 W (m x m) without its entries with |G_ij| <= G_DROP sqrt(|G_ii G_jj|), as a
    `SparseMatrix`: column j from B^-1 w_j by the factor's substitutions (`LaneFactor.solve`),
    then W^T of it (W sparse). Memory O(n + m + G's entries): no m x m, n x m or n x n array
    (time O(n m): m substitutions). The drop needs every G_ii, known only once its column is
    done: column j keeps first the entries above G_DROP s_i sqrt(G_jj), s_i <= sqrt(G_ii) the
    Cauchy-Schwarz bound |w_i|^2 / sqrt(w_i^T B w_i) (B symmetric positive definite), a superset
    of the kept ones of a few entries a column, and the exact rule is applied to those at the
    end: the very entries, and values, of the dense computation."""
    n, m = W.shape
    columns = csc_array(W, dtype=float)
    transpose = csr_array(columns.T)
    norm2 = np.asarray(columns.multiply(columns).sum(axis=0)).ravel()
    energy = np.asarray(columns.multiply(csr_array(B) @ columns).sum(axis=0)).ravel()
    with np.errstate(divide="ignore", invalid="ignore"):
        low = np.where(energy > 0.0, BOUND_SLACK * norm2 / np.sqrt(energy), 0.0)
    kept_rows: list[np.ndarray] = []
    kept_values: list[np.ndarray] = []
    diagonal = np.zeros(m)
    for j in range(m):
        column = np.zeros(n)
        entries = slice(columns.indptr[j], columns.indptr[j + 1])
        column[columns.indices[entries]] = columns.data[entries]
        values = transpose @ factor.solve(column)
        diagonal[j] = values[j]
        scale_j = np.sqrt(np.abs(values[j]))
        rows = np.flatnonzero(~(np.abs(values) <= G_DROP * (low * scale_j)))
        kept_rows.append(rows)
        kept_values.append(values[rows])
    rows = np.concatenate(kept_rows) if kept_rows else np.zeros(0, dtype=np.int64)
    counts = [r.size for r in kept_rows]
    cols = np.repeat(np.arange(m), counts)
    values = np.concatenate(kept_values) if kept_values else np.zeros(0)
    scale = np.sqrt(np.abs(diagonal))
    keep = ~(np.abs(values) <= G_DROP * (scale[rows] * scale[cols]))
    return sparse(coo_array((values[keep], (rows[keep], cols[keep])), shape=(m, m)))
