"""Time-stepper driver: prepares the kernel's matrices and state and runs it in chunks.

This is plain Python around `drillstring.numerics.kernel.advance`. An `Integrator` can be advanced
repeatedly (the analysis layer uses that to stop once the limit cycle has settled); all state the
kernel carries from step to step (impulses, active set of the bit block, disc Newton shifts, delay
history, counters) lives in the integrator, so a trajectory is bit-identical however it is cut
into `advance` calls. Each call runs the kernel in pieces of bounded work (`kernel_piece`) and
calls `drillstring.interrupt.check` and `drillstring.reporting.report` between them, so that
Ctrl-C or SIGTERM stops a run within a fraction of a second and a long run shows its progress.
Memory: the delay history (grown only as far as the delay needs) plus the records asked for.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np
from scipy.sparse import coo_array, csc_array, csc_matrix, csr_array, csr_matrix, diags, tril, triu
from scipy.sparse.csgraph import breadth_first_order, connected_components
from scipy.sparse.linalg import splu

from drillstring import interrupt, reporting
from drillstring.errors import require, require_number
from drillstring.laws.cutting import RING_HEAD, RING_SIZE
from drillstring.laws.wearflat import AXIAL_FULL, TORQUE_SLIP_FORWARD
from drillstring.numerics import kernel
from drillstring.numerics.nominal import NominalSolution
from drillstring.physics.matrices import Matrix
from drillstring.physics.models import Model, stiffest_frequency

#: a step must resolve the natural time scale (`natural_time_scale`: the shortest natural period
#: and the time between two blades) with at least this many steps (`accurate_dt`, docs/theory.md
#: §8: a coarser user step is refused unless allowed)
MIN_STEPS_PER_PERIOD = 20
#: default accuracy target of the step: ROP and efficiency within this relative error of their
#: converged values (`default_dt`)
STEP_RTOL = 1e-3
#: order p of the step error of ROP and efficiency: the midpoint rule's 2, observed 1.5-2.6 at
#: the periodic corners of the design range (benchmarks/step_accuracy.py, docs/theory.md §4)
STEP_ORDER = 2
#: error constant C of |m(dt)/m - 1| = C (dt/tau)^p, tau = `natural_time_scale`: the worst
#: measured over the table of benchmarks/step_accuracy.py (2.30, efficiency at the AST corner
#: 70 deg, 50 kN/m, Theta 0, 150 RPM) rounded up
STEP_ERROR_CONSTANT = 2.5
#: safety factor on the predicted error: the default step aims at step_rtol / STEP_SAFETY
STEP_SAFETY = 2.0
#: the default step stays below this fraction of the explicit stability limit
STABILITY_MARGIN = 0.5
#: longest piece of one kernel call [steps]: an interrupt is seen within about 0.1-0.3 s
MAX_KERNEL_STEPS = 1 << 18
#: work of one kernel piece [steps x (DOFs + laws)]: a large rig's pieces are shorter (deviated
#: example: 1.9e4 steps of 224 DOFs and laws, about 0.2 s), so that interrupts and progress
#: reports come about as often as for the paper's models (at most 16 DOFs and laws: their
#: pieces stay `MAX_KERNEL_STEPS`)
KERNEL_PIECE_WORK = 16 * MAX_KERNEL_STEPS
#: shortest piece of one kernel call [steps]
MIN_KERNEL_STEPS = 1 << 10


def kernel_piece(n_dof: int, n_laws: int) -> int:
    """Steps of one kernel piece of a model of ``n_dof`` DOFs and ``n_laws`` law components:
    `KERNEL_PIECE_WORK` / (n_dof + n_laws), within [`MIN_KERNEL_STEPS`, `MAX_KERNEL_STEPS`]."""
    return max(MIN_KERNEL_STEPS, min(MAX_KERNEL_STEPS, KERNEL_PIECE_WORK // (n_dof + n_laws)))


#: B = M + dt/2 C is factorised (`LaneFactor`) instead of inverted block by block when its largest
#: connected component has more DOFs than this: a block of b DOFs costs b entries per row of the
#: step's products, the factor about 3 per row whatever the block (`step_operators`)
FACTOR_MIN_BLOCK = 8
#: the factor orders W's DOFs last when they are at most this many (`LaneFactor.tail`)
FACTOR_TAIL = 8
#: on the factorised path G's entries with |G_ij| <= G_DROP sqrt(G_ii G_jj) are dropped (below
#: the round-off of the coupling's own bound, docs/theory.md §4 "sparse step")
G_DROP = 2.0**-53
#: smallest delay-history ring [samples] (it doubles whenever a long stick needs more)
MIN_HISTORY = 1 << 10
#: a stop is active when its gap at the step's midpoint is at most this [m]: far above the
#: round-off of the travel (1e-16 of the positions), so that a tool resting on its stop does not
#: leave it on round-off and fall back in by a step's worth of travel; far below any stroke
STOP_GAP_SLACK = 1e-12


@dataclass(frozen=True)
class SolverSettings:
    """Numerical settings of the time-stepper.

    Every value is checked on creation (`InputError` names it and its valid range).

    Parameters
    ----------
    dt
        Step size [s], > 0; None chooses `default_dt` for the model and ``step_rtol``.
    tol
        Stopping tolerance of the block Gauss-Seidel iteration between the exact blocks, in
        each law's own units (`kernel.solve_laws`) [-], in (0, 1); the former 1e-10 of W_f dt
        was 1.4e-9 of the torque impulse's own scale c W_f dt, which 1e-9 keeps for every law.
    max_iter
        Most block Gauss-Seidel sweeps per step (counted when reached), an integer >= 1.
    certificate_tol
        A step is certified when the natural-map residual of every law, divided by that law's
        own impulse scale, is at most this (`kernel.law_residual`) [-], in (0, 1); uncertified
        steps give the status `nonconverged`.
    work_integrals
        Accumulate the exact discrete work of each force term (docs/theory.md §4.2,
        `Channels.cum_work`; zero when off, which saves a few ns per step).
    record_interval
        Spacing of the stored time series [s], > 0 (averages use exact running integrals, so
        this only affects plots, the cycle markers and min/max speeds).
    stick_speed
        |Phi_b'| below which the bit counts as stuck [rad/s], > 0.
    backward_speed
        Phi_b' below minus this counts as backward rotation [rad/s], > 0.
    step_rtol
        Accuracy target of the default step [-], in [1e-6, 0.1]: ROP and efficiency within
        this relative error of their converged values (`default_dt`; unused when ``dt`` is
        given).
    """

    dt: float | None = None
    tol: float = 1e-9
    max_iter: int = 5000
    certificate_tol: float = 1e-8
    work_integrals: bool = False
    record_interval: float = 5e-3
    stick_speed: float = 1e-4
    backward_speed: float = 1e-4
    step_rtol: float = STEP_RTOL

    def __post_init__(self) -> None:
        for name in ("tol", "certificate_tol", "record_interval", "stick_speed", "backward_speed"):
            require_number(name, getattr(self, name))
        if self.dt is not None:
            require_number("dt", self.dt, "s")
            require(
                math.isfinite(self.dt) and self.dt > 0,
                "dt",
                self.dt,
                "s",
                "the step size must be a finite number > 0",
            )
        require_number("step_rtol", self.step_rtol)
        require(
            math.isfinite(self.step_rtol) and 1e-6 <= self.step_rtol <= 0.1,
            "step_rtol",
            self.step_rtol,
            "",
            "the accuracy target of the default step must lie in [1e-6, 0.1]",
        )
        for name in ("tol", "certificate_tol"):
            value = getattr(self, name)
            require(math.isfinite(value) and 0 < value < 1, name, value, "", "must lie in (0, 1)")
        require(
            isinstance(self.work_integrals, bool),
            "work_integrals",
            self.work_integrals,
            "",
            "must be True or False",
        )
        require(
            isinstance(self.max_iter, int)
            and not isinstance(self.max_iter, bool)
            and self.max_iter >= 1,
            "max_iter",
            self.max_iter,
            "",
            "must be an integer >= 1",
        )
        require(
            math.isfinite(self.record_interval) and self.record_interval > 0,
            "record_interval",
            self.record_interval,
            "s",
            "must be a finite number > 0",
        )
        for name in ("stick_speed", "backward_speed"):
            value = getattr(self, name)
            require(
                math.isfinite(value) and value > 0,
                name,
                value,
                "rad/s",
                "must be a finite number > 0",
            )


def natural_time_scale(model: Model, omega_max: float | None = None) -> float:
    """Natural time scale tau [s] of the step error: the smaller of the shortest natural period
    2 pi/omega_max (`stiffest_frequency`, or ``omega_max`` [rad/s] where the caller has it) and
    the time between two blades 2 pi/(n Omega0), the nominal delay of the depth of cut, eq. (8),
    that the history lookup interpolates."""
    period = 2.0 * math.pi / (stiffest_frequency(model) if omega_max is None else omega_max)
    return min(period, model.params.blade_delay(model.top_drive.speed(0.0)))


def accurate_dt(model: Model, omega_max: float | None = None) -> float:
    """Largest accurate step [s]: MIN_STEPS_PER_PERIOD steps per shortest natural period and
    per time between two blades (`natural_time_scale`)."""
    return natural_time_scale(model, omega_max) / MIN_STEPS_PER_PERIOD


def default_dt(model: Model, step_rtol: float = STEP_RTOL) -> float:
    """Default step [s] for the accuracy target ``step_rtol`` (docs/theory.md §4): the step
    error of ROP and efficiency is C (dt/tau)^p with the measured order p = STEP_ORDER and the
    worst constant C = STEP_ERROR_CONSTANT of the corners of the design range, tau =
    `natural_time_scale`; the step aims at step_rtol / STEP_SAFETY,

        dt = tau (step_rtol / (STEP_SAFETY C))^(1/p),

    bounded by `accurate_dt` (MIN_STEPS_PER_PERIOD steps per tau) and by STABILITY_MARGIN
    times the explicit stability limit (`stability_limit`). The model's `stiffest_frequency`
    (an n x n eigenvalue problem) is computed once for all three."""
    omega_max = stiffest_frequency(model)
    tau = natural_time_scale(model, omega_max)
    target = tau * math.pow(step_rtol / (STEP_SAFETY * STEP_ERROR_CONSTANT), 1.0 / STEP_ORDER)
    return min(
        target,
        accurate_dt(model, omega_max),
        STABILITY_MARGIN * stability_limit(model, omega_max),
    )


def stability_limit(model: Model, omega_max: float | None = None) -> float:
    """Explicit stability limit 2 / omega_max of the midpoint scheme [s] (``omega_max``: the
    model's `stiffest_frequency` [rad/s] where the caller has it)."""
    return 2.0 / (stiffest_frequency(model) if omega_max is None else omega_max)


def bit_disc(model: Model) -> tuple[int, float, float]:
    """The disc acting along the wearflat's directions, if any: (index, ratio_a, ratio_t) with the
    disc's columns equal to ratio_a > 0 and ratio_t > 0 times the wearflat's, else (-1, 1, 1).

    Such a disc makes the Delassus matrix singular while the bit sticks; the kernel solves it
    together with the wearflat in one exact block (`kernel.solve_bit`)."""
    W = model.W
    # only a disc whose columns share entries with the wearflat's can be parallel to them
    magnitude = abs(_canonical(W))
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


@dataclass(frozen=True)
class SparseRows:
    """A matrix (or several of one shape and one pattern) in compressed sparse row form, as the
    kernel takes it: row i holds the entries p = start[i] .. start[i+1] - 1 in the columns
    index[p], ascending, with the values values[p] (values[p, c] of matrix c of several). The
    columns of a matrix are the rows of its transpose."""

    start: np.ndarray  #: uint64, rows + 1 (unsigned: the kernel's indexing then skips numba's
    #: wraparound test for negative indices, a third of a small product's time)
    index: np.ndarray  #: uint64, one per entry
    values: np.ndarray  #: float, one (or one row of several) per entry

    @classmethod
    def of(cls, *matrices: Matrix, keep_zeros: bool = False) -> SparseRows:
        """The union of the nonzero patterns of ``matrices`` (one shape; dense or sparse: the
        entries are picked, not computed); ``keep_zeros`` keeps every entry (the dense pattern:
        the kernel's sums then run over every column, as a dense product does; rows x columns
        memory, for the small models of the tests)."""
        shape = matrices[0].shape
        canonical = [_canonical(matrix) for matrix in matrices]
        if keep_zeros:
            rows, columns = np.divmod(np.arange(shape[0] * shape[1]), shape[1])
        else:  # row by row, columns ascending
            keys = np.unique(np.concatenate([_keys(matrix) for matrix in canonical]))
            rows, columns = np.divmod(keys, shape[1])
        start = np.zeros(shape[0] + 1, dtype=np.uint64)
        start[1:] = np.cumsum(np.bincount(rows, minlength=shape[0]))
        values = [_entries(matrix, rows, columns) for matrix in canonical]
        return cls(
            start,
            columns.astype(np.uint64),
            values[0] if len(values) == 1 else np.ascontiguousarray(np.stack(values, axis=1)),
        )

    @classmethod
    def empty(cls, rows: int, matrices: int = 1) -> SparseRows:
        """``matrices`` matrices of ``rows`` rows without an entry (what `of` gives for zero
        matrices, without building them: no memory of rows x columns)."""
        values = np.zeros(0) if matrices == 1 else np.zeros((0, matrices))
        return cls(np.zeros(rows + 1, dtype=np.uint64), np.zeros(0, dtype=np.uint64), values)

    @property
    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.start, self.index, self.values


def _canonical(matrix: Matrix) -> csr_array:
    """``matrix`` (dense or sparse) in canonical CSR form: sorted indices, no duplicates, no
    stored zeros (its values picked, not computed)."""
    out = csr_array(matrix, dtype=float)
    out.sum_duplicates()
    out.eliminate_zeros()
    return out


def _keys(matrix: csr_array) -> np.ndarray:
    """row x columns + column of each stored entry of the canonical ``matrix`` (ascending)."""
    rows = np.repeat(np.arange(matrix.shape[0]), np.diff(matrix.indptr))
    keys: np.ndarray = rows * matrix.shape[1] + matrix.indices.astype(np.int64)
    return keys


def _entries(matrix: csr_array, rows: np.ndarray, columns: np.ndarray) -> np.ndarray:
    """The entries (``rows``, ``columns``) of the canonical ``matrix`` (0 where none is
    stored), without a dense array: O(entries log entries)."""
    keys = _keys(matrix)
    wanted = rows.astype(np.int64) * matrix.shape[1] + columns.astype(np.int64)
    at = np.minimum(np.searchsorted(keys, wanted), max(keys.size - 1, 0))
    found = keys[at] == wanted if keys.size else np.zeros(wanted.size, dtype=bool)
    return np.ascontiguousarray(np.where(found, matrix.data[at] if keys.size else 0.0, 0.0))


def _dense_block(matrix: Matrix, rows: np.ndarray, columns: np.ndarray) -> np.ndarray:
    """The dense block ``matrix[rows][:, columns]`` (of a dense or a sparse ``matrix``)."""
    block = matrix[np.ix_(rows, columns)]
    return block.toarray() if hasattr(block, "toarray") else np.asarray(block, dtype=float)


def _row_columns(matrix: csr_array, rows: np.ndarray) -> np.ndarray:
    """The columns (ascending) where the canonical ``matrix`` has an entry in ``rows``."""
    parts = [matrix.indices[matrix.indptr[r] : matrix.indptr[r + 1]] for r in rows]
    return np.unique(np.concatenate(parts)).astype(np.int64) if parts else np.zeros(0, np.int64)


@dataclass(frozen=True)
class LaneFactor:
    """B = M + dt/2 C of a rig factorised for the kernel's substitutions (`kernel.substitute`),
    with the right-hand side of the step, both in the kernel's own order of the DOFs.

    Structure (docs/theory.md §4 "sparse step"): a string's B is one tridiagonal chain per axis,
    joined where the AST couples them. The *separators* are the DOFs with more than two
    neighbours in B's pattern (the AST's joints) and, ordered last, the DOFs that W acts on when
    they are at most FACTOR_TAIL (the `tail`: the vertical example's bit); without them the
    pattern is a set of disjoint chains (a cycle loses one DOF to the separators). The chains are
    packed end to end into two *lanes* of equal length (padded), and the kernel's order
    interleaves them: index 2 + 2 i + c holds row i of lane c, then come the separators, with two
    zero slots at either end. Eliminated in this order without pivoting (SuperLU, natural order),
    a lane row's L holds only the row before it in its lane (index - 2), its U the row after it
    and, where the row's chain runs into a separator, the fill towards that separator (the
    *spikes*); the separators' rows hold the rest. So a substitution is two first-order
    recursions, one per lane, which the processor runs side by side with their carries in
    registers, plus the separators' few rows: no index loads in the recursions, 2 entries per row.
    The right-hand side X u_k - dt K q_M of the same order is a 3-point stencil down the lanes
    (offsets -2, 0, +2) plus the entries that touch a separator (``couplings``), and the kernel
    keeps q, u in this order too (`to_kernel`, `from_kernel`), so no step gathers or scatters."""

    index: np.ndarray  #: uint64, the kernel index of each DOF
    lanes_end: int  #: first separator index (2 + 2 x lane length)
    tail: int  #: separators (the last ones) that hold every DOF of W, 0: W has more DOFs
    lower: np.ndarray  #: L of each lane row to the row before it in its lane (index - 2)
    upper: np.ndarray  #: D^-1 U of each lane row to the row after it in its lane (index + 2)
    inverse_diagonal: np.ndarray  #: D^-1 at every index (0 in the padding)
    spikes: tuple[np.ndarray, np.ndarray, np.ndarray]  #: (lane index, separator index, D^-1 U)
    separator_lower: SparseRows  #: L of the separators' rows (columns: any index before)
    separator_upper: SparseRows  #: D^-1 U of the separators' rows (separator columns after)
    forces: np.ndarray  #: 4 x size: dt f0, dt f1, dt w_a, dt w_t
    stencil: np.ndarray  #: 3 x 2 x size: [s, 0, i] = X_{i, i + 2 s - 2}, [s, 1, i] dt K likewise
    couplings: tuple[np.ndarray, np.ndarray, np.ndarray]  #: (row, column, [X, dt K]) the rest

    @property
    def size(self) -> int:
        """The kernel's vectors' length: the lanes, the separators and 4 zero slots."""
        return int(self.inverse_diagonal.size)

    @classmethod
    def of(
        cls,
        B: Matrix,
        X: Matrix,
        dtK: Matrix,
        forces: np.ndarray,
        last: np.ndarray | None = None,
    ) -> LaneFactor:
        """The factor of the symmetric positive definite ``B`` and the stencil of X and dt K
        (dense or sparse; entries outside B's pattern go with the couplings), ``forces`` n x 4
        (dt f0, dt f1, dt w_a, dt w_t); ``last``: DOFs to order last (the `tail`), None for
        none. Memory and time O(n): no n x n array."""
        n = B.shape[0]
        B, X, dtK = _canonical(B), _canonical(X), _canonical(dtK)
        pattern = csr_matrix(B != 0.0)
        tail = np.sort(last) if last is not None else np.zeros(0, dtype=np.int64)
        separators, chains = _chains(pattern, tail)
        lanes: list[list[int]] = [[], []]
        for chain in sorted(chains, key=len, reverse=True):  # longest first, to the shorter
            min(lanes, key=len).extend(chain)
        length = max(len(lane) for lane in lanes)
        lanes_end = 2 + 2 * length
        size = lanes_end + separators.size + 2
        index = np.empty(n, dtype=np.int64)
        for c, lane in enumerate(lanes):
            index[lane] = 2 + 2 * np.arange(len(lane)) + c
        index[separators] = lanes_end + np.arange(separators.size)
        order = np.argsort(index)  # the DOFs in the kernel's order (the elimination order)
        lu = splu(
            csc_matrix(B[order][:, order]),
            permc_spec="NATURAL",
            diag_pivot_thresh=0.0,
            options={"SymmetricMode": True},
        )
        identity_order = np.arange(n)
        if not (
            np.array_equal(lu.perm_r, identity_order) and np.array_equal(lu.perm_c, identity_order)
        ):
            raise ArithmeticError("B = M + dt/2 C needed pivoting: it is not positive definite")
        at = index[order]  # kernel index of factor row k
        U = lu.U.tocsr()
        inverse_diagonal = np.zeros(size)
        inverse_diagonal[at] = 1.0 / U.diagonal()
        L = tril(lu.L, k=-1).tocoo()
        scaled_U = (diags(1.0 / U.diagonal()) @ triu(U, k=1)).tocoo()
        lower, upper = np.zeros(size), np.zeros(size)
        rows, columns = at[L.row], at[L.col]
        in_lanes = rows < lanes_end
        if np.any(columns[in_lanes] != rows[in_lanes] - 2):  # (the chains eliminated in order)
            raise ArithmeticError("a lane row of L couples to more than the row before it")
        lower[rows[in_lanes]] = L.data[in_lanes]
        separator_lower = _separator_rows(
            rows[~in_lanes], columns[~in_lanes], L.data[~in_lanes], lanes_end, separators.size
        )
        rows, columns = at[scaled_U.row], at[scaled_U.col]
        in_lanes = rows < lanes_end
        chain = in_lanes & (columns < lanes_end)
        if np.any(columns[chain] != rows[chain] + 2):
            raise ArithmeticError("a lane row of U couples to more than the row after it")
        upper[rows[chain]] = scaled_U.data[chain]
        spike = in_lanes & ~chain
        spikes = (
            rows[spike].astype(np.uint64),
            columns[spike].astype(np.uint64),
            np.ascontiguousarray(scaled_U.data[spike]),
        )
        separator_upper = _separator_rows(
            rows[~in_lanes],
            columns[~in_lanes],
            scaled_U.data[~in_lanes],
            lanes_end,
            separators.size,
        )
        # the right-hand side's stencil and couplings
        keys = np.unique(np.concatenate([_keys(X), _keys(dtK)]))  # (row by row, as CSR)
        entry_rows, entry_columns = np.divmod(keys, n)
        rows, columns = index[entry_rows], index[entry_columns]
        values = np.stack(
            (_entries(X, entry_rows, entry_columns), _entries(dtK, entry_rows, entry_columns)),
            axis=1,
        )
        offset = columns - rows
        # down the lanes (B's pattern; an entry of X or dt K elsewhere goes with the couplings)
        lane_entry = (rows < lanes_end) & (columns < lanes_end) & np.isin(offset, (-2, 0, 2))
        stencil = np.zeros((3, 2, size))
        stencil[offset[lane_entry] // 2 + 1, :, rows[lane_entry]] = values[lane_entry]
        off = ~lane_entry
        couplings = (
            rows[off].astype(np.uint64),
            columns[off].astype(np.uint64),
            np.ascontiguousarray(values[off]),
        )
        kernel_forces = np.zeros((4, size))
        kernel_forces[:, index] = forces.T
        return cls(
            index.astype(np.uint64),
            lanes_end,
            tail.size,
            lower,
            upper,
            inverse_diagonal,
            spikes,
            separator_lower,
            separator_upper,
            kernel_forces,
            stencil,
            couplings,
        )

    def to_kernel(self, vector: np.ndarray) -> np.ndarray:
        """``vector`` (per DOF, or per DOF x columns) in the kernel's order, zero padding."""
        out = np.zeros((self.size, *vector.shape[1:]))
        out[self.index.astype(np.int64)] = vector
        return out

    def from_kernel(self, vector: np.ndarray) -> np.ndarray:
        """The per-DOF values of a vector in the kernel's order."""
        out: np.ndarray = vector[self.index.astype(np.int64)]
        return out

    def matrix_to_kernel(self, matrix: Matrix, columns: bool = False) -> csr_array:
        """``matrix``'s rows (and with ``columns`` its columns too) in the kernel's order, zero
        padding, as a sparse matrix (its entries moved, not computed: no dense array)."""
        entries = _canonical(matrix).tocoo()
        index = self.index.astype(np.int64)
        width = self.size if columns else matrix.shape[1]
        column = index[entries.col] if columns else entries.col
        return csr_array((entries.data, (index[entries.row], column)), shape=(self.size, width))

    def solve(self, b: np.ndarray) -> np.ndarray:
        """B^-1 b for the columns of ``b`` (n or n x k) by the kernel's substitutions."""
        columns = np.asarray(b, dtype=float).reshape(b.shape[0], -1)
        out = np.empty_like(columns)
        work = np.empty(self.size)
        for c in range(columns.shape[1]):
            x = self.to_kernel(columns[:, c])
            kernel.substitute(self.arrays, x, work)
            out[:, c] = self.from_kernel(x)
        return out.reshape(b.shape)

    @property
    def lower_arrays(self) -> tuple[np.ndarray, ...]:
        """L: the lanes' entries, the separators' rows (`kernel._forward`)."""
        return (self.lower, *self.separator_lower.arrays)

    @property
    def upper_arrays(self) -> tuple[np.ndarray, ...]:
        """D^-1 and D^-1 U: the lanes' entries, the spikes, the separators' rows
        (`kernel._backward`)."""
        return (self.upper, self.inverse_diagonal, *self.spikes, *self.separator_upper.arrays)

    @property
    def arrays(self) -> tuple[Any, ...]:
        """The factor as `kernel.advance` and `kernel.substitute` take it: the DOFs' indices,
        the lanes' end, the tail, `lower_arrays`, `upper_arrays` and the right-hand side's
        forces, stencil and couplings."""
        return (
            self.index,
            self.lanes_end,
            self.tail,
            self.lower_arrays,
            self.upper_arrays,
            (self.forces, self.stencil, *self.couplings),
        )

    @property
    def entries(self) -> int:
        """Stored entries of L and U: the substitutions' length (2 per stored entry per solve)."""
        lanes = int(np.count_nonzero(self.lower) + np.count_nonzero(self.upper))
        return (
            lanes
            + self.spikes[0].size
            + self.separator_lower.index.size
            + self.separator_upper.index.size
            + int(np.count_nonzero(self.inverse_diagonal))
        )


def _chains(pattern: csr_matrix, tail: np.ndarray) -> tuple[np.ndarray, list[list[int]]]:
    """The separators of `LaneFactor` (DOFs of more than two neighbours, one DOF of each cycle,
    then ``tail``) and the chains that are left, each as its DOFs from one end to the other,
    starting at an end that no separator touches where there is one (then the chain's fill
    towards a separator stays in its last row)."""
    n = pattern.shape[0]
    degree = np.diff(pattern.indptr) - 1  # (B's diagonal is positive)
    junctions = set(np.flatnonzero(degree > 2).tolist()) - set(tail.tolist())
    while True:
        separated = np.zeros(n, dtype=bool)
        separated[list(junctions)] = True
        separated[tail] = True
        keep = np.flatnonzero(~separated)
        rest = pattern[keep][:, keep]
        count, label = connected_components(rest, directed=False)
        sizes = np.bincount(label, minlength=count)
        diagonal_and_edges = np.bincount(label[rest.tocoo().row], minlength=count)
        cycles = np.flatnonzero((diagonal_and_edges - sizes) // 2 >= sizes)  # edges >= DOFs
        if cycles.size == 0:
            break
        junctions |= {int(keep[np.flatnonzero(label == c)[0]]) for c in cycles}  # (cut open)
    touches = np.asarray(pattern[:, separated].sum(axis=1)).ravel() > 0
    rest_degree = np.diff(rest.indptr) - 1
    chains = []
    for c in range(count):
        members = np.flatnonzero(label == c)
        ends = members[rest_degree[members] <= 1]
        free = [e for e in ends if not touches[keep[e]]]
        start = free[0] if free else ends[0]
        chain = breadth_first_order(rest, start, directed=False, return_predecessors=False)
        chains.append(keep[chain].tolist())
    separators = np.concatenate((np.array(sorted(junctions), dtype=np.int64), tail))
    return separators, chains


def _separator_rows(
    rows: np.ndarray, columns: np.ndarray, values: np.ndarray, lanes_end: int, count: int
) -> SparseRows:
    """The entries (kernel indices) of the separators' rows as `SparseRows` of ``count`` rows."""
    matrix = csr_matrix((values, (rows - lanes_end, columns)), shape=(count, lanes_end + count))
    matrix.sort_indices()
    return SparseRows(
        matrix.indptr.astype(np.uint64),
        matrix.indices.astype(np.uint64),
        np.ascontiguousarray(matrix.data, dtype=float),
    )


@dataclass(frozen=True)
class StepOperators:
    """The matrices of one step of the scheme (docs/theory.md §4) with B = M + dt/2 C and
    X = M - dt/2 C, on one of two paths (`step_operators`).

    Block path (``factor`` None): step_rows: A_u = B^-1 X and A_f K (A_f = dt B^-1) on their
    union pattern, the values (A_u, A_f K) per entry, for u_free = A_u u_k + A_f (... - K q_M)
    (`kernel.advance`); free_forces: the columns A_f f0, A_f f1, A_f w_a, A_f w_t (n x 4; w_a,
    w_t = W's columns 0 and 1, the directions of W^c and T^c); AW_rows: B^-1 W by rows.

    Factorised path (``factor`` a `LaneFactor` of B): the kernel works in the factor's order
    of the DOFs (`to_kernel`, `from_kernel`; W_columns, C_rows and the force vectors given to
    the kernel are in that order too): the right-hand side from the factor's stencil of X and
    dt K and its forces dt f0, dt f1, dt w_a, dt w_t, substituted through the factor (u_free =
    B^-1 rhs); step_rows, free_forces and AW_rows are empty (zero): B^-1 W Lambda is a second
    substitution of W Lambda, or with the factor's tail only its tail's.

    Both: W_columns: W by columns; G = W^T B^-1 W (dense, m x m, the Delassus matrix of
    `kernel.solve_laws`; on the factorised path without its entries below G_DROP sqrt(G_ii
    G_jj)); C_rows: C by rows (work of the damping).

    Sparse because the models are: M and C are diagonal in a rig's physical coordinates but for
    the AST's D_b and its spline reduction x = T q, which couple only U_u, U_l and Phi_l, and the
    Kelvin-Voigt damping beta K (`string_model`), tridiagonal per chain like K. Without the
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
    G: np.ndarray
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


def step_operators(
    model: Model, dt: float, keep_zeros: bool = False, factorise: bool | None = None
) -> StepOperators:
    """`StepOperators` of ``model`` at the step ``dt`` [s]; ``keep_zeros`` stores every entry
    (the dense pattern: the kernel then computes what its dense products did, the check of the
    sparse one in tests/test_solver.py). ``factorise``: the path, by default the structural rule:
    factorised when B's largest connected component has more than FACTOR_MIN_BLOCK DOFs."""
    M, C, K, W = model.M, model.C, model.K, model.W
    n, m = W.shape
    B = cast(Matrix, M + 0.5 * dt * C)  # (dense for the lumped models, sparse for rigs)
    X = cast(Matrix, M - 0.5 * dt * C)
    dtK = cast(Matrix, dt * K)
    n_blocks, block = connected_components(csr_matrix(_canonical(B) != 0.0), directed=False)
    if factorise is None:
        factorise = int(np.max(np.bincount(block))) > FACTOR_MIN_BLOCK
    forces = [np.ascontiguousarray(v, dtype=float) for v in (model.f0, model.f1, W[:, 0], W[:, 1])]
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
        G = _delassus(factor, W)
        scale = np.sqrt(np.abs(np.diag(G)))
        for j in range(m):  # (column by column: no m x m temporaries)
            column = G[:, j]
            column[np.abs(column) <= G_DROP * (scale * scale[j])] = 0.0
        return StepOperators(
            step_rows=SparseRows.empty(n, 2),
            free_forces=np.zeros((n, 4)),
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
    free_forces = np.zeros((n, 4))
    G = np.zeros((m, m))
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
                G[np.ix_(columns, columns)] += _dense_block(W, rows, columns).T @ product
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
        G=G,
        C_rows=C_rows,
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


def _delassus(factor: LaneFactor, W: Matrix) -> np.ndarray:
    """G = W^T B^-1 W (m x m, dense as the kernel takes it) column by column: B^-1 w_j by the
    factor's substitutions (`LaneFactor.solve`), then W^T of it (W sparse): memory O(n + m^2),
    no n x m or n x n array."""
    n, m = W.shape
    columns = csc_array(W, dtype=float)
    transpose = csr_array(columns.T)
    G = np.zeros((m, m))
    for j in range(m):
        column = np.zeros(n)
        entries = slice(columns.indptr[j], columns.indptr[j + 1])
        column[columns.indices[entries]] = columns.data[entries]
        G[:, j] = transpose @ factor.solve(column)
    return G


@dataclass
class Channels:
    """Column layout of the record array (defined by `kernel.channel_offsets` and the kernel's
    A_* slots of the running integrals)."""

    n_dof: int
    n_laws: int
    q: int = field(init=False)
    u: int = field(init=False)
    W_c: int = field(init=False)
    lam: int = field(init=False)
    cum: int = field(init=False)
    width: int = field(init=False)

    def __post_init__(self) -> None:
        self.q, self.u, self.W_c, self.lam, self.cum, self.width = kernel.channel_offsets(
            self.n_dof, self.n_laws
        )

    @property
    def T_c(self) -> int:
        return self.W_c + 1

    @property
    def depth(self) -> int:
        return self.W_c + 2

    @property
    def cum_W_c(self) -> int:
        return self.cum + kernel.A_WC

    @property
    def cum_T_c(self) -> int:
        return self.cum + kernel.A_TC

    @property
    def cum_lam(self) -> int:
        return self.cum + kernel.A_LAM

    @property
    def cum_stick(self) -> int:
        return self.cum + kernel.A_STICK

    @property
    def cum_bounce(self) -> int:
        return self.cum + kernel.A_BOUNCE

    @property
    def cum_backward(self) -> int:
        return self.cum + kernel.A_BACKWARD

    @property
    def cum_work(self) -> dict[str, int]:
        """Columns of the exact discrete work of each force term [J] (docs/theory.md §4.2;
        accumulated with `SolverSettings.work_integrals`)."""
        return {
            "weight": self.cum + kernel.A_WORK_WEIGHT,
            "drive": self.cum + kernel.A_WORK_DRIVE,
            "viscous": self.cum + kernel.A_WORK_VISCOUS,
            "cutting": self.cum + kernel.A_WORK_CUTTING,
            "laws": self.cum + kernel.A_WORK_LAWS,
        }


class Integrator:
    """Moreau midpoint time-stepping of ``model`` from the state (q0, u0) at t = 0, with the
    nominal motion as the history before t = 0 (eq. 8)."""

    def __init__(
        self,
        model: Model,
        nominal: NominalSolution,
        q0: np.ndarray,
        u0: np.ndarray,
        settings: SolverSettings = SolverSettings(),
        operators: StepOperators | None = None,
    ) -> None:
        self.model = model
        self._nominal = nominal
        self.settings = settings
        self.dt = settings.dt if settings.dt is not None else default_dt(model, settings.step_rtol)
        dt = self.dt
        p = model.params
        # the step's matrices (``operators``: prepared by the caller at this step, e.g. on the
        # other path or with every entry stored, for the checks of tests/test_kernel_sparse.py)
        self.operators = step_operators(model, dt) if operators is None else operators
        self.G = self.operators.G
        self.W = model.W  # (dense for the lumped models, sparse for rigs)
        disc, ratio_a, ratio_t = bit_disc(model)
        kinetic = model.disc_bounds.astype(float)
        assert model.static_bounds is not None  # (resolved by the model)
        static = model.static_bounds.astype(float)
        self.settings_kernel = kernel.Settings(
            dt=float(dt),
            W_f=float(p.W_f),
            arm=float(p.wearflat_arm),
            k_cut=float(p.k_cut),
            k_torque=float(p.k_torque),
            blade_angle=2.0 * math.pi / p.n,
            sweep_tol=float(settings.tol),
            max_sweeps=int(settings.max_iter),
            stick_speed=float(settings.stick_speed),
            backward_speed=float(settings.backward_speed),
            certificate_tol=float(settings.certificate_tol),
            bit_disc=int(disc),
            ratio_a=float(ratio_a),
            ratio_t=float(ratio_t),
            work_integrals=bool(settings.work_integrals),
            stiction=bool(np.any(static != kinetic)),
        )
        G_start, G_column, G_values, G_diag, G_bit = kernel.compress_delassus(self.G, disc)
        self.laws = kernel.Laws(G_start, G_column, G_values, G_diag, G_bit, kinetic, static)
        ops = self.operators
        times, winding = model.top_drive.winding()
        coefficients = np.zeros((times.size, 2, 3))
        coefficients[:, 0, 0] = 1.0  # the constant forces f0: amplitude 1
        coefficients[:, 1, :] = winding  # the drive's winding s(t) of f1 = K v_d
        self.forcing = kernel.Forcing(
            roles=np.array([kernel.APPLIED, kernel.DRIVE], dtype=np.int64),
            vectors=np.array([ops.to_kernel(model.f0), ops.to_kernel(model.f1)]),
            drive_velocity=ops.to_kernel(model.drive_velocity),
            times=np.ascontiguousarray(times, dtype=float),
            coefficients=coefficients,
        )
        self.operator_group = kernel.Operators(
            ops.step_rows.arrays,
            ops.free_forces,
            ops.W_columns.arrays,
            ops.AW_rows.arrays,
            ops.C_rows.arrays,
        )
        self.stop: Any = None  # no stop law: the kernel prunes its branches
        if model.stop is not None:  # the stop law is the last column of W
            self.stop = kernel.Stop(
                column=model.n_laws - 1,
                lower=model.stop.closed + STOP_GAP_SLACK,
                upper=model.stop.open - STOP_GAP_SLACK,
                restitution=float(model.stop.restitution),
                # its own impulse scale: the larger of the preload and the wearflat force, per step
                scale=max(model.stop.preload, p.W_f) * dt,
            )
        self.channels = Channels(model.n_dof, model.n_laws)
        n_discs = len(kinetic)
        lam = nominal.lam.astype(float).copy()
        counters = np.zeros(kernel.N_COUNTERS, dtype=np.int64)
        counters[kernel.I_AXIAL] = AXIAL_FULL
        counters[kernel.I_TORQUE] = TORQUE_SLIP_FORWARD
        with np.errstate(invalid="ignore", over="ignore"):  # (a non-finite u0 diverges at once)
            gamma_prev = np.asarray(model.W.T @ np.asarray(u0, dtype=float), dtype=float)
        warm_history = np.zeros(kernel.warm_history_size(n_discs, model.n_laws))
        # Lambda_{k-1}, Lambda_{k-2} of the kernel's extrapolated warm start: the initial impulses
        warm_history[: 2 * model.n_laws] = np.tile(lam * dt, 2)
        self.state = kernel.State(
            time=np.zeros(1),
            q=ops.to_kernel(np.asarray(q0, dtype=float)),
            u=ops.to_kernel(np.asarray(u0, dtype=float)),
            lam=lam,
            counters=counters,
            max_residual=np.zeros(1),
            shifts=np.zeros(n_discs),
            gamma_prev=gamma_prev.copy(),
            warm_history=warm_history,
            integrals=np.zeros(self.channels.width - self.channels.cum),
            # the nominal state slides: every stiction disc starts with its kinetic bound
            stuck=np.zeros(n_discs, dtype=np.int64),
        )
        # history: nominal motion over 1.5 nominal delays before t = 0, then the initial state
        n_past = math.ceil(1.5 * nominal.delay / dt) + 2
        capacity = max(MIN_HISTORY, 1 << math.ceil(math.log2(4 * n_past)))
        hist_phi = np.empty(capacity)
        hist_ub = np.empty(capacity)
        past = nominal.position(-dt * np.arange(n_past, 0, -1))
        hist_phi[:n_past] = model.bit_angle(past)
        hist_ub[:n_past] = model.bit_axial(past)
        hist_phi[n_past] = model.bit_angle(np.asarray(q0, dtype=float))
        hist_ub[n_past] = model.bit_axial(np.asarray(q0, dtype=float))
        ring = np.zeros(RING_SIZE, dtype=np.int64)
        ring[RING_HEAD] = n_past + 1
        self.history = kernel.History(hist_phi, hist_ub, ring)
        self.diverged_at: float | None = None
        self.record_every = max(1, round(settings.record_interval / dt))
        self._initial_row = self._row_now()

    def _row_now(self) -> np.ndarray:
        ch = self.channels
        row = np.full(ch.width, np.nan)
        row[0] = self.state.time[0]
        row[ch.q : ch.q + self.model.n_dof] = self.q
        row[ch.u : ch.u + self.model.n_dof] = self.u
        row[ch.lam : ch.lam + self.model.n_laws] = self.state.lam
        row[ch.cum :] = self.state.integrals
        # cutting at t = 0 from the nominal history: the previous blade passed Phi_b(0) - 2 pi/n
        p = self.model.params
        past = (
            self.model.bit_angle(self.q)
            - 2.0 * math.pi / p.n
            - self.model.bit_angle(self._nominal.q_offset)
        ) / self.model.top_drive.speed(0.0)
        depth = self.model.bit_axial(self.q) - self.model.bit_axial(self._nominal.position(past))
        cut = max(depth, 0.0)
        row[ch.W_c : ch.W_c + 3] = (p.k_cut * cut, p.k_torque * cut, depth)
        return row

    @property
    def t(self) -> float:
        return float(self.state.time[0])

    @property
    def q(self) -> np.ndarray:
        """The coordinates q [m, rad] now (per DOF; a copy)."""
        return np.asarray(self.operators.from_kernel(self.state.q))

    @property
    def u(self) -> np.ndarray:
        """The velocities q' [m/s, rad/s] now (per DOF; a copy)."""
        return np.asarray(self.operators.from_kernel(self.state.u))

    @property
    def lam(self) -> np.ndarray:
        """The law forces lambda of the last step [N, N m] (the kernel's array)."""
        return np.asarray(self.state.lam)

    @property
    def counters(self) -> dict[str, int | float]:
        """Event counters and solver statistics of the run so far.

        uncertified_steps: steps whose certificate (`kernel.law_residual`) exceeded
        ``certificate_tol``; nonconverged_steps is the same number under the name the status
        uses. max_residual: the largest certificate residual [-]. solver_iterations_mean / _max:
        block Gauss-Seidel sweeps per step (1 when the exact bit block is the whole problem).
        sweep_cap_steps: steps that used all ``max_iter`` sweeps; newton_cap_hits: disc solves
        that used all `kernel.DISC_NEWTON_CAP` Newton iterations. bouncing_steps,
        backward_steps: steps with a negative depth of cut, with Phi_b' < -backward_speed.
        history_misses: delay lookups whose target lay before the kept history (cutting then
        uses the oldest kept sample). stop_steps: steps with a nonzero impulse of the AST's
        stop (the tool on its closed or open stop, docs/rigs.md §2); stop_contacts: the
        contacts with a stop, i.e. the runs of consecutive steps with a nonzero stop impulse,
        each counted in its first step (an impact, or the tool coming to rest on the stop); a
        run that continues from the impulse the integrator starts with (the nominal state's,
        nonzero where the tool rests on a stop) is not counted; 0 without stops."""
        s = self.state.counters
        steps = int(s[kernel.I_STEPS])
        return {
            "steps": steps,
            "nonconverged_steps": int(s[kernel.I_UNCERTIFIED]),
            "uncertified_steps": int(s[kernel.I_UNCERTIFIED]),
            "max_residual": float(self.state.max_residual[0]),
            "solver_iterations_mean": int(s[kernel.I_ITER_SUM]) / max(steps, 1),
            "solver_iterations_max": int(s[kernel.I_ITER_MAX]),
            "sweep_cap_steps": int(s[kernel.I_SWEEP_CAP]),
            "newton_cap_hits": int(s[kernel.I_NEWTON_CAP]),
            "bouncing_steps": int(s[kernel.I_BOUNCE]),
            "backward_steps": int(s[kernel.I_BACKWARD]),
            "history_misses": int(s[kernel.I_HISTORY_MISS]),
            "stop_steps": int(s[kernel.I_STOP_STEPS]),
            "stop_contacts": int(s[kernel.I_STOP_CONTACTS]),
        }

    @property
    def history_capacity(self) -> int:
        return int(self.history.phi.shape[0])

    def initial_record(self) -> np.ndarray:
        return self._initial_row[None, :]

    def records_needed(self, duration: float, record_every: int | None = None) -> int:
        """Rows that `advance` may write for ``duration`` (records fall on global step numbers
        that are multiples of the record spacing, plus one row for a diverging step)."""
        every = self.record_every if record_every is None else record_every
        return round(duration / self.dt) // every + 2

    def advance(
        self, duration: float, record_every: int | None = None, out: np.ndarray | None = None
    ) -> np.ndarray:
        """Advance by ``duration`` seconds (rounded to whole steps); return the new records,
        one after every step whose number is a multiple of ``record_every`` (default: the
        settings' record interval), written into ``out`` (at least `records_needed` rows) when
        given. Raises `drillstring.interrupt.Interrupted` between kernel pieces when a stop was
        requested; the integrator then holds the state after the last piece."""
        every = self.record_every if record_every is None else record_every
        n_steps = round(duration / self.dt)
        if self.diverged_at is not None or n_steps <= 0:
            return np.empty((0, self.channels.width))
        if out is None:
            out = np.empty((self.records_needed(duration, every), self.channels.width))
        written = 0
        left = n_steps
        longest = kernel_piece(self.model.n_dof, self.model.n_laws)
        factor = self.operators.factor_arrays
        while left > 0:
            piece = min(left, longest)
            status, n_records, taken, hist_phi, hist_ub = kernel.advance(
                piece,
                every,
                self.state,
                self.history,
                self.operator_group,
                self.laws,
                self.forcing,
                self.settings_kernel,
                out[written:],
                self.stop,
                factor,
            )
            self.history = self.history._replace(phi=hist_phi, ub=hist_ub)
            written += n_records
            left -= taken
            if status == kernel.RUN_DIVERGED:
                self.diverged_at = self.t
                break
            if left > 0:
                interrupt.check()
                reporting.report(self.t)
        return out[:written]
