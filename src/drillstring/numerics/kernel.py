"""The compiled time-stepping kernel (numba): `advance`, a short loop over the stages of one step.

The kernel advances a *linear* mechanical model with set-valued laws and delayed cutting,

    M q'' = sum_c a_c(t) f_c - K q - C q' - w_a W^c - w_t T^c + W lambda  (eq. 2, theory.md §1)

by a Moreau midpoint scheme with impulses Lambda = lambda dt (docs/theory.md §4):

    q_M   = q_k + dt/2 u_k,                      t_M = t_k + dt/2
    (M + dt/2 C) u_{k+1} = (M - dt/2 C) u_k + dt F(t_M, q_M) + W Lambda
    q_{k+1} = q_M + dt/2 u_{k+1}

Stiffness, cutting and the forcing act explicitly at the midpoint, damping is trapezoidal
(implicit), and all set-valued laws are imposed on the end-of-step velocities gamma = W^T u_{k+1}
and solved together every step (`solve_laws`).

The stages of a step, each a small function inlined by numba (`advance` is the loop over them):
`midpoint` (q_M, the bit's coordinates), `cutting` (the depth of cut from the delay history, eqs.
6-8), `forcing` (the amplitudes a_c(t_M) of the force channels: the model's constant forces and
the drive, `drillstring.physics.drive`, on the schedule's segment of the call,
`schedule_segment`), `free_velocity` (u_free and gamma_free = W^T u_free),
`stop_side` (which stop of the AST is active), the law solve (`solve_bit_step` where the bit block
is the whole problem, else `solve_laws`), `certificate` (`law_residual`, the tested residual),
`commit` (u_{k+1}, q_{k+1}), `accumulate` (running integrals and the exact discrete work) and
`push_history` / `write_record`.

The arrays come in named groups (`collections.namedtuple`, built by the integrator): `State` (what
the kernel carries from step to step, updated in place, so that a trajectory does not depend on
how it is cut into calls), `History` (the delay's ring buffer), `Operators` (the step's sparse
matrices), `Laws` (the Delassus matrix G in compressed pair rows, the discs' bounds and the laws
a step computes), `Forcing` (the force channels and their schedule), `Settings` (scalars) and
`Scratch` (the step's vectors, allocated by the caller). Two optional arguments, ``stop``
(the AST's stop law) and ``factor`` (the factorised path), are None for models without them, and
numba prunes their branches at compile time.

Sparse step (docs/theory.md §4). With B = M + dt/2 C the step is u_free = A_u u_k + A_f (sum_c a_c
f_c - K q_M - w_a W^c - w_t T^c), gamma_free = W^T u_free, u_{k+1} = u_free + B^-1 W Lambda, with
A_u = B^-1 (M - dt/2 C) and A_f = dt B^-1, prepared once per step size
(`drillstring.numerics.integrator.step_operators`) on one of two paths. Block path (``factor``
None: B splits into small blocks, the built-in models and rigs without Kelvin-Voigt damping): A_u
and A_f K on the union of their patterns (``step_rows``), A_f f_c for each channel and A_f w_a,
A_f w_t as the columns of ``free_forces``, B^-1 W by rows (``AW_rows``). Factorised path
(``factor`` the arrays of `integrator.LaneFactor`, P B P^T = L D U: rigs with Kelvin-Voigt
damping, whose B^-1 is dense): the kernel's vectors are in the factor's order (two interleaved
lanes of chains, then the separators, zero padding; factor[0] gives each DOF's index for the
records); the right-hand side X u_k - dt K q_M + dt (...) is a 3-point stencil down the lanes plus
the entries at the separators, substituted through the factor (`_forward`, `_backward`); B^-1 W
Lambda is a second substitution of W Lambda. Where the factor orders all of W's DOFs last (its
tail, the vertical rig's bit), only those rows of u_free are substituted back before the laws and
one back substitution gives u_{k+1}. On the block path every sum runs over the stored entries of
its row in ascending column order, the order of the dense products this replaced, and a skipped
entry is an exact zero, so the records are those of the dense computation
(tests/test_kernel_sparse.py).

Columns of W (the model's `LawInstance` list): 0 = wearflat axial (also the direction of W^c; its
transpose gives U_b), 1 = wearflat torque (direction of T^c, gives Phi_b), then one pair per disc
contact (Coulomb or stiction), and last, where the model has one, the AST's stop law.

Per-step solver (docs/theory.md §4.1). The laws are grouped into blocks that are solved exactly:
the bit block (`drillstring.laws.bit`: the wearflat pair and, where the model has one, the disc
whose columns are parallel to the wearflat's), every other disc (`drillstring.laws.coulomb`) and
the active stop (`drillstring.laws.stop`). Blocks are coupled by block Gauss-Seidel
(`solve_laws`), warm-started from the last step's impulses (extrapolated while discs slide,
`extrapolate_warm_start`); a rig's contacts (``Settings.jacobi_first``) by a Jacobi sweep, then
Gauss-Seidel over the blocks that a change reached only (`flagged_sweep`, docs/theory.md §4.1),
to the same stopping rule. G is stored by pairs of rows (a law's two rows; the stop's row alone):
for each pair the columns where either row is nonzero, ascending, with both rows' values, so a
sweep costs O(m) for m laws along a well and the memory is O(nonzeros) (`compress_delassus`).
With no other block (the headline cases) the step solves the bit block alone (`solve_bit_step`)
and computes gamma from the bit block's columns of G only. A disc of the stiction law takes its
bound of the step from its state (`drillstring.laws.stiction.step_bound`).

The rigs' contacts, measured per step of `deviated_ast` (47 discs): a Gauss-Seidel sweep cost
about 97 ns a disc, its pair sum (`pair_sum`, 18 entries with their skip tests) 30 ns and the
exact solve (`solve_disc`: five divisions, two square roots) 50 ns, each waiting for the solve
before it, and a step took two sweeps wherever the bit's state changed (its axial stick-slip of
long runs: the change reaches the discs near the bit). The Jacobi sweep (`jacobi_sweep`: one
product with G, then independent solves that the processor overlaps) and the flagged
Gauss-Seidel sweeps that re-solve only the blocks the change reached (on average 16 of the 48
pairs in that stick-slip) replace them; G's compressed pairs take unsigned indices and the local
velocities one tight loop (`local_velocities`: 1.1 -> 0.64 us).

Certificate: after every solve the kernel evaluates the natural-map residual of every law in that
law's own units (`law_residual`); a step whose largest residual exceeds the certificate tolerance
is counted as uncertified, whatever the iteration did.

Speed notes. `advance` is compiled without numba's reference counting (``_nrt=False``): numba
otherwise counts a reference (two atomic updates) to every array that an inlined stage binds, on
every step, 40-50 ns of a 120 ns step; the stages could not be written so that numba prunes all
of those counts. Without it the function may not allocate nor return an array, so it only reads
and writes what it is given: the scratch vectors (`Scratch`), the per-step law data (`law_data`)
and the records' DOF order come from the integrator, and a call returns where the delay ring
must grow (RUN_HISTORY_FULL: the caller grows it, `grow_history`, and calls again). The rest
measured step by step (ns per step of the benchmark / AST headline, integrator level): inlined
stages that store their counts under plain branches; the wearflat solve inlined into the
bit-block dispatch (a call of its own cost 8 ns); unsigned indices wherever numba cannot see
that an index is >= 0 (each signed one costs its wraparound test: the sparse products, the delay
ring's slots 3-5 ns, the factorised right-hand side, where the test also kept the loop from
vectorising, a third of a step of the vertical rig) and a record's blocks written through their
slices; the laws that can carry no impulse (discs of bound 0: the headline models' bit disc and
the AST's stabilizers) skipped in the step's local velocities, impulses and B^-1 W Lambda
(`Laws`.local, `Operators`.AW_rows; 10-15 ns of the AST); the forcing's schedule segment fixed
within a call (the loop stops at the next breakpoint and the caller calls again) and the number
of channels a constant of the compiled code (``Forcing.roles`` a tuple), so that the amplitudes
cost a few multiplications (a segment looked up in the loop cost 5 ns). `solve_laws` is called
only where blocks must iterate, and it and `local_velocities` are inlined into `advance` like
every stage: called, each took its groups' arrays (``laws``) with reference counts, 25-30 % of a
step of the AST where its discs slide (about 100 ns of 390). The delay lookup walks a pointer
through the ring (amortised O(1)).
"""

from __future__ import annotations

import contextlib
import hashlib
import math
import sys
from collections import namedtuple
from pathlib import Path
from typing import Any

import numpy as np
from numba import njit

from drillstring.laws.bit import solve_bit_block
from drillstring.laws.coulomb import disc_residual, solve_disc
from drillstring.laws.cutting import RING_HEAD, RING_OLDEST, delayed_bit_position, trim_history
from drillstring.laws.motor import motor_residual, solve_motor
from drillstring.laws.stiction import step_bound
from drillstring.laws.stop import solve_stop, stop_residual
from drillstring.laws.wearflat import (
    AXIAL_STICK,
    TORQUE_STICK,
    velocity_slack,
    wearflat_residual,
)

# Run status codes returned by `advance`: all steps taken; the state stopped being finite; the
# delay ring is full of samples the delay still needs (the caller grows it, `grow_history`, and
# calls again: the compiled loop allocates nothing).
RUN_OK, RUN_DIVERGED, RUN_HISTORY_FULL = 0, 1, 2

#: Counters (``State.counters``, int64): the bit block's active state, then the event counts.
(
    I_AXIAL,
    I_TORQUE,
    I_STEPS,
    I_UNCERTIFIED,
    I_BOUNCE,
    I_BACKWARD,
    I_HISTORY_MISS,
    I_ITER_SUM,
    I_ITER_MAX,
    I_SWEEP_CAP,
    I_NEWTON_CAP,
    I_STOP_STEPS,
    I_STOP_CONTACTS,
) = range(13)
N_COUNTERS = 13

# Running integrals (``State.integrals``), written into every record row: W^c dt, T^c dt, stick
# time, counts of bouncing / backward / history-miss / uncertified steps, the exact discrete work
# of each force term (applied forces, top drive, viscous damping, cutting, set-valued laws;
# docs/theory.md §4.2), then the impulses Lambda of the n_laws laws.
(
    A_WC,
    A_TC,
    A_STICK,
    A_BOUNCE,
    A_BACKWARD,
    A_HISTORY_MISS,
    A_UNCERTIFIED,
    A_WORK_WEIGHT,
    A_WORK_DRIVE,
    A_WORK_VISCOUS,
    A_WORK_CUTTING,
    A_WORK_LAWS,
    A_LAM,
) = range(13)

#: Channel roles (``Forcing.roles``): an applied force a(t) f (work a f . u), the drive's winding
#: of the string a(t) = s(t), the drive's displacement in units of its velocity pattern v_d
#: (work s' f . (v_d s - q), f = K v_d), and the drive's damping to its set-point a(t) = s'(t),
#: f = C_d v_d (work a f . u, counted as the drive's: `drillstring.physics.top_drive`).
APPLIED, DRIVE, DRIVE_RATE = 0, 1, 2

#: What the kernel carries from step to step (updated in place): time [s] (1 element), q, u (the
#: kernel's order), lam (forces of the last step), counters (I_*), max_residual (1 element: the
#: largest certificate residual seen), shifts (each disc's Newton shift, the warm start of
#: `solve_disc`), gamma_prev (W^T u_k, for the work of the laws), warm_history (Lambda_{k-1},
#: Lambda_{k-2} of the laws, then s_{k-1}, s_{k-2} of the discs: `extrapolate_warm_start`),
#: integrals (A_*), stuck (int64 per disc: 1 if it stuck in the last step, for stiction).
State = namedtuple(
    "State",
    [
        "time",
        "q",
        "u",
        "lam",
        "counters",
        "max_residual",
        "shifts",
        "gamma_prev",
        "warm_history",
        "integrals",
        "stuck",
    ],
)
#: The delay history: (Phi_b, U_b) samples in a ring buffer and its state (`drillstring.laws.
#: cutting`, RING_*).
History = namedtuple("History", ["phi", "ub", "ring"])
#: The step's matrices (`integrator.StepOperators`); each ``*_rows`` a (start, index, values)
#: tuple of compressed sparse rows (W by columns: W_columns; AW_rows in the columns of the laws
#: `Laws`.local only, the others' impulses being 0); dof_index: each DOF's index in the
#: kernel's order (uint64: 0, 1, ... on the block path, the factor's order with one), for the
#: records.
Operators = namedtuple(
    "Operators", ["step_rows", "free_forces", "W_columns", "AW_rows", "C_rows", "dof_index"]
)
#: The laws' data (`law_data`): the Delassus matrix G = W^T B^-1 W in compressed pair rows
#: (`compress_delassus`: G_start per pair, G_column, G_values (both rows' values per entry)),
#: G_diag (m x 2: row i's entries in its own pair's two columns), G_bit (m x 4: G's columns 0, 1
#: and the bit disc's two; zero without one), the discs' kinetic and static bounds of a step
#: [N s] (bound [N] times dt), the certificate's factors (r, inv_scale: `residual_factors`) and
#: ``local``, the laws whose local velocities and impulses a step computes (uint64, ascending):
#: those that can carry an impulse (the wearflat pair, the discs with a positive bound, the stop,
#: the motor's limit), or all of them with work integrals (the laws' work sums over all). The
#: other laws' impulses stay 0.
Laws = namedtuple(
    "Laws",
    [
        "G_start",
        "G_column",
        "G_values",
        "G_diag",
        "G_bit",
        "kinetic",
        "static",
        "r",
        "inv_scale",
        "local",
    ],
)
#: The force channels: per channel c its role (APPLIED, DRIVE, DRIVE_RATE; ``roles``, a tuple:
#: the number of channels is a constant of the compiled kernel) and per-DOF force f_c
#: (``vectors``, channels x n, the kernel's order), the drive's velocity pattern v_d (n), and the
#: schedule of the amplitudes: breakpoints ``times`` [s] (ascending, times[0] = 0) and per
#: segment and channel the coefficients (a, a', a'') at the segment's start (``coefficients``,
#: segments x channels x 3): a_c(t) = a + x (a' + x a'' / 2), x = t - times[k], on segment k (the
#: first also before times[0]; a constant amplitude 1 and the ideal drive's s(t) = t are exact).
Forcing = namedtuple("Forcing", ["roles", "vectors", "drive_velocity", "times", "coefficients"])
#: Scalars of a run: dt [s], W_f [N], arm [m], k_cut [N/m], k_torque [N], blade_angle [rad],
#: sweep_tol (the block Gauss-Seidel's change tolerance, each block in its own units), max_sweeps,
#: stick_speed [rad/s], backward_speed [rad/s], certificate_tol, bit_disc (the disc in the bit
#: block, -1 none), ratio_a, ratio_t (its columns over the wearflat's), work_integrals (bool),
#: stiction (bool: some disc has a static bound above its kinetic one), on_bottom (bool: False
#: for the bit lifted off bottom, no bit-rock interaction at all), rock_top [m] (the uncut rock's
#: top, the floor of the cut rock below the bit: `cutting`; -inf for none), jacobi_first (bool:
#: the first sweep over the blocks off the bit is a Jacobi sweep, `solve_laws`; the rigs).
Settings = namedtuple(
    "Settings",
    [
        "dt",
        "W_f",
        "arm",
        "k_cut",
        "k_torque",
        "blade_angle",
        "sweep_tol",
        "max_sweeps",
        "stick_speed",
        "backward_speed",
        "certificate_tol",
        "bit_disc",
        "ratio_a",
        "ratio_t",
        "work_integrals",
        "stiction",
        "on_bottom",
        "rock_top",
        "jacobi_first",
    ],
)
#: The AST's stop law (`drillstring.laws.stop`): its column of W, the travel limits [m] (x >= lower,
#: x <= upper; +-inf for none), Newton's restitution e and its impulse scale [N s].
Stop = namedtuple("Stop", ["column", "lower", "upper", "restitution", "scale"])
#: The top drive's motor limit (`drillstring.laws.motor`): its column of W (the first of its
#: pair), the drive's coordinate Phi_td (the kernel's order), the force channel of the
#: integrator's offset (amplitude: the law's running impulse / dt), beta = dt k_p / 2, the limit
#: dt T_max [N m s], dt k_i, dt k_p and the drive's speed at t = 0 Omega0 [rad/s] (the set-point's
#: angle and speed are Omega0 s(t) and Omega0 s'(t), the channels 1 and 2).
Motor = namedtuple(
    "Motor", ["column", "drive", "offset", "beta", "limit", "k_i_dt", "k_p_dt", "Omega0"]
)
#: The step's scratch vectors, allocated once by the caller (`scratch`; the compiled loop
#: allocates nothing): q_M, u_k, u_free, B^-1 W Lambda on the factorised path (``correction``,
#: 0 with a tail), the substitutions' scratch (``work``), the factorised path's right-hand side
#: (``rhs``), gamma_free, gamma, Lambda (``impulse``), the channels' amplitudes and rates, the
#: discs' bounds of the step [N s] (``bounds``), one flag per pair of G's rows (``flags``,
#: `solve_laws`). Nothing in them is read before it is written in
#: the same step, but for the zeros of the factor's padding (u_free, rhs) and ``correction``.
Scratch = namedtuple(
    "Scratch",
    [
        "q_mid",
        "u_prev",
        "u_free",
        "correction",
        "work",
        "rhs",
        "gamma_free",
        "gamma",
        "impulse",
        "amplitude",
        "rate",
        "bounds",
        "flags",
    ],
)


def warm_history_size(n_discs: int, n_laws: int) -> int:
    """Length of `State.warm_history`: 2 n_laws impulses and 2 n_discs shifts."""
    return 2 * n_laws + 2 * n_discs


def scratch(n: int, n_laws: int, n_channels: int, n_discs: int) -> Scratch:
    """`Scratch` for vectors of length n (the kernel's order), n_laws laws, n_channels force
    channels and n_discs discs, all zero."""
    sizes = 6 * [n] + 3 * [n_laws] + 2 * [n_channels] + [n_discs, (n_laws + 1) // 2]
    return Scratch._make(np.zeros(size) for size in sizes)


def law_data(
    G: np.ndarray,
    bit_disc: int,
    kinetic: np.ndarray,
    static: np.ndarray,
    dt: float,
    W_f: float,
    arm: float,
    all_laws: bool = True,
) -> Laws:
    """`Laws` of the Delassus matrix G (m x m, dense or scipy sparse) with the bit disc ``bit_disc``
    (-1 none), the discs' kinetic and static bounds [N], at the step dt [s] for the wearflat
    force W_f [N] and its arm [m]; ``all_laws`` False: a step computes the local velocities of
    the laws that can carry an impulse only (`Laws`.local)."""
    G_start, G_column, G_values, G_diag, G_bit = compress_delassus(G, bit_disc)
    kinetic_dt = np.asarray(kinetic, dtype=float) * dt
    r, inv_scale = residual_factors(G_diag, W_f * dt, arm, kinetic_dt)
    static_dt = np.asarray(static, dtype=float) * dt
    m = G_diag.shape[0]
    carrying = np.ones(m, dtype=bool)
    carrying[2 : 2 + 2 * len(kinetic_dt)] = np.repeat(np.maximum(kinetic_dt, static_dt) > 0.0, 2)
    local = np.flatnonzero(carrying | all_laws).astype(np.uint64)
    return Laws(
        G_start, G_column, G_values, G_diag, G_bit, kinetic_dt, static_dt, r, inv_scale, local
    )


@njit(cache=True, error_model="numpy")
def channel_offsets(n_dof, n_laws):
    """Column offsets of a record row: t, then q, u (n_dof each), W^c, T^c, d_n, lambda (n_laws),
    then the running integrals (A_* slots, A_LAM + n_laws of them). Returns
    (q, u, W^c, lambda, integrals, width)."""
    q = 1
    u = q + n_dof
    wc = u + n_dof
    lam = wc + 3
    cum = lam + n_laws
    width = cum + A_LAM + n_laws
    return q, u, wc, lam, cum, width


# ---------------------------------------------------------------------------------------------
# The Delassus matrix in compressed pair rows


def compress_delassus(G: np.ndarray, bit_disc: int) -> tuple[np.ndarray, ...]:
    """(G_start, G_column, G_values, G_diag, G_bit) of `Laws` for the Delassus matrix G (m x m,
    dense or scipy sparse): for each pair of rows (the wearflat pair 0, 1; disc d's 2 + 2 d,
    3 + 2 d; the stop's row alone) the columns in ascending order where either row is nonzero,
    with both rows' values (the other row's zeros there add exact zeros: the sums of the dense
    computation), so that the block solves sum over the nonzero entries only. A dense G is read
    as it is, its zeros made +0.0 (what a sparse one's unstored entries give)."""
    from scipy.sparse import csr_array  # (plain Python: the integrator calls it once per run)

    rows: Any = G + 0.0 if isinstance(G, np.ndarray) else csr_array(G)
    m = rows.shape[0]
    n_pairs = (m + 1) // 2
    starts = np.zeros(n_pairs + 1, dtype=np.uint64)  # (unsigned: `local_velocities`)
    columns: list[np.ndarray] = []
    values: list[np.ndarray] = []
    diag = np.zeros((m, 2))
    for k in range(n_pairs):
        first = 2 * k
        last = min(first + 1, m - 1)
        pair = _dense_part(rows[[first, last]])
        where = np.flatnonzero((pair[0] != 0.0) | (pair[1] != 0.0))
        block = np.zeros((where.size, 2))
        block[:, 0] = pair[0, where]
        if last != first:
            block[:, 1] = pair[1, where]
        columns.append(where.astype(np.uint64))
        values.append(block)
        starts[k + 1] = starts[k] + where.size
        own = [first, min(first + 1, m - 1)]
        diag[first] = pair[0, own] if last != first else (pair[0, first], 0.0)
        if last != first:
            diag[last] = pair[1, own]
    bit = np.zeros((m, 4))
    picked = [0, 1] + ([2 + 2 * bit_disc, 3 + 2 * bit_disc] if bit_disc >= 0 else [])
    bit[:, : len(picked)] = _dense_part(rows[:, picked])
    return (
        starts,
        np.concatenate(columns) if columns else np.zeros(0, dtype=np.uint64),
        np.concatenate(values) if values else np.zeros((0, 2)),
        diag,
        bit,
    )


def _dense_part(part: Any) -> np.ndarray:
    """The rows or columns ``part`` of `compress_delassus`'s G as a dense array."""
    return part if isinstance(part, np.ndarray) else part.toarray()


# ---------------------------------------------------------------------------------------------
# The certificate


@njit(cache=True, error_model="numpy")
def residual_factors(G_diag, wearflat_scale, arm, disc_bounds):
    """Constant factors of `law_residual`: r_i = 1 / G_ii per law (1 / max of the two diagonal
    entries for a disc, in both of its slots; G_diag of `Laws`) and the inverse impulse scale of
    each law, 1 / (W_f dt), 1 / (arm W_f dt), 1 / bound per disc (its kinetic bound [N s]; 0 for
    a disc of radius 0, whose impulse the solver sets to 0). Returns (r, inverse scales)."""
    m = G_diag.shape[0]
    r = np.empty(m)
    inv_scale = np.empty(2 + disc_bounds.shape[0])
    r[0] = 1.0 / G_diag[0, 0]
    r[1] = 1.0 / G_diag[1, 1]
    inv_scale[0] = 1.0 / wearflat_scale
    inv_scale[1] = 1.0 / (arm * wearflat_scale)
    for d in range(disc_bounds.shape[0]):
        i = 2 + 2 * d
        r[i] = r[i + 1] = 1.0 / max(G_diag[i, 0], G_diag[i + 1, 1])
        inv_scale[2 + d] = 1.0 / disc_bounds[d] if disc_bounds[d] > 0.0 else 0.0
    if m % 2 == 1:  # the stop's row
        r[m - 1] = 1.0 / G_diag[m - 1, 0]
    return r, inv_scale


@njit(cache=True, error_model="numpy", inline="always")
def law_residual(lam, gamma, r, inv_scale, wearflat_bound, arm, disc_bounds):
    """Certificate of one step: the largest natural-map residual of the wearflat pair and the
    discs (eqs. 16, 17, 26), each divided by that law's own impulse scale s_i,

        |Lambda_i - prox_{C_i}(Lambda_i - r_i gamma_i)| / s_i,     r_i = 1 / G_ii,

    with s = W_f dt for the wearflat axial impulse [N s], arm W_f dt for the torque impulse
    [N m s] and each disc's kinetic bound [N s] (W_f dt also while the bit bounces and
    ``wearflat_bound`` is 0); r and 1/s come from `residual_factors`; ``disc_bounds`` are the
    step's bounds [N s]. Zero exactly when every inclusion holds; dimensionless. Discs of radius
    0 are skipped: their impulse is exactly 0, which satisfies their law for any velocity. The
    active stop's residual is added by the caller (`certificate`)."""
    res = wearflat_residual(
        lam[0],
        lam[1],
        gamma[0],
        gamma[1],
        r[0],
        r[1],
        inv_scale[0],
        inv_scale[1],
        wearflat_bound,
        arm,
    )
    for d in range(disc_bounds.shape[0]):
        if disc_bounds[d] > 0.0:
            i = 2 + 2 * d
            res = max(
                res,
                disc_residual(
                    lam[i],
                    lam[i + 1],
                    gamma[i],
                    gamma[i + 1],
                    r[i],
                    inv_scale[2 + d],
                    disc_bounds[d],
                ),
            )
    return res


# ---------------------------------------------------------------------------------------------
# The law solve


@njit(cache=True, error_model="numpy", inline="always")
def force_slack(wearflat_bound, bounds):
    """Slack of the exact block solves' impulse inequalities: 1e-12 of the largest bound."""
    scale = max(wearflat_bound, 1e-300)
    for d in range(bounds.shape[0]):
        scale = max(scale, bounds[d])
    return 1e-12 * scale


#: the first column of no block (`pair_sum`: neither it nor the next one is a column)
NO_BLOCK = -2


@njit(cache=True, error_model="numpy", inline="always")
def pair_sum(G_start, G_column, G_values, i, impulse, g, g_pair, skip, skip_other, skip_zero):
    """(g + (G Lambda)_i, g_pair + (G Lambda)_{i+1}): rows i, i + 1 of G Lambda added to (g,
    g_pair) over G's stored entries of the pair, in ascending column order (the order of the
    dense sums), leaving out the columns of the two blocks that start at columns ``skip`` and
    ``skip_other`` (each a pair of columns; NO_BLOCK for none) and, with ``skip_zero``, zero
    impulses. For a single row (the stop's) g_pair gets exact zeros."""
    k = i // 2
    for p in range(G_start[k], G_start[k + 1]):
        j = np.int64(G_column[p])  # (signed: compared with NO_BLOCK)
        if j in (skip, skip + 1, skip_other, skip_other + 1):
            continue
        if skip_zero and impulse[j] == 0.0:
            continue
        g += G_values[p, 0] * impulse[j]
        g_pair += G_values[p, 1] * impulse[j]
    return g, g_pair


@njit(cache=True, error_model="numpy", inline="always")
def local_velocities(G_start, G_column, G_values, gamma_free, impulse, gamma):
    """gamma = gamma_free + G Lambda over G's stored entries, pair by pair in ascending column
    order (the order of the dense sums; a zero impulse adds an exact zero, gamma_free being
    never -0: the sums of the dense computation to the last bit), one tight loop without the
    skip tests of `pair_sum` and with unsigned indices (`compress_delassus`: 1.1 -> 0.64 us for
    the 864 entries of `deviated_ast`)."""
    m = gamma.shape[0]
    for k in range(G_start.shape[0] - 1):
        i = 2 * k
        pair = i + 1 < m
        g = gamma_free[i]
        g_pair = gamma_free[i + 1] if pair else 0.0
        for p in range(G_start[k], G_start[k + 1]):
            value = impulse[G_column[p]]
            g += G_values[p, 0] * value
            g_pair += G_values[p, 1] * value
        gamma[i] = g
        if pair:
            gamma[i + 1] = g_pair


@njit(cache=True, error_model="numpy", inline="always")
def step_residual(
    laws, impulse, gamma, wearflat_bound, arm, bounds, stop, side, target, motor, motor_a
):
    """The certificate's residual of a step solved by `solve_laws`: `law_residual` and, where
    they take part, the active stop's (`stop_residual`) and the motor limit's
    (`motor_residual`), each in its own units."""
    residual = law_residual(impulse, gamma, laws.r, laws.inv_scale, wearflat_bound, arm, bounds)
    if stop is not None:  # noqa: SIM102 (pruned by numba without a stop)
        if side != 0.0:
            c = stop.column
            residual = max(
                residual,
                stop_residual(
                    impulse[c], gamma[c], 1.0 / laws.G_diag[c, 0], 1.0 / stop.scale, side, target
                ),
            )
    if motor is not None:
        c = motor.column
        residual = max(
            residual, motor_residual(impulse[c], motor_a, motor.beta, gamma[c], motor.limit)
        )
    return residual


@njit(cache=True, error_model="numpy", inline="always")
def extrapolate_warm_start(impulse, shifts, warm_history, bounds, bit_disc, bit_shift):
    """Warm start of the block Gauss-Seidel (`solve_laws`) extrapolated from the last three
    steps, for every disc that slid in all three (its Newton shift s > 0):
    3 (Lambda_k - Lambda_{k-1}) + Lambda_{k-2} for the impulses of a disc off the bit and
    3 (s_k - s_{k-1}) + s_{k-2} for the shift of every disc (the bit disc's s_k is
    ``bit_shift``). Both change smoothly while a disc slides, so the sweeps and the Newton
    iterations start O(dt^3) off, not O(dt); across a stick-slip transition the extrapolation
    would be worse than none, so it is not used there. The fixed point, the stopping rule and the
    certificate are those of any warm start. ``warm_history`` is shifted by one step."""
    m = impulse.shape[0]
    n_discs = bounds.shape[0]
    for d in range(n_discs):
        if bounds[d] > 0.0:
            s_k = bit_shift if d == bit_disc else shifts[d]
            s_1 = warm_history[2 * m + d]
            s_2 = warm_history[2 * m + n_discs + d]
            sliding = s_k > 0.0 and s_1 > 0.0 and s_2 > 0.0
            if d != bit_disc:
                for i in range(2 + 2 * d, 4 + 2 * d):
                    value = impulse[i]
                    last = warm_history[i]
                    if sliding:
                        impulse[i] = 3.0 * (value - last) + warm_history[m + i]
                    warm_history[m + i] = last
                    warm_history[i] = value
            shifts[d] = max(3.0 * (s_k - s_1) + s_2, 0.5 * s_k) if sliding else s_k
            warm_history[2 * m + n_discs + d] = s_1
            warm_history[2 * m + d] = s_k


@njit(cache=True, error_model="numpy", inline="always")
def mark_neighbours(G_start, G_column, k, bit_pair, flags, pending):
    """Flag for a new solve every block coupled to block k through G (pair k's row: the pairs of
    its columns; the bit disc's pair ``bit_pair`` is the bit block's, pair 0), but block k
    itself, which is exact for the others' current impulses (`solve_laws`). Returns the
    count of flagged blocks."""
    bit = np.uint64(bit_pair)  # (unsigned, as G's columns)
    own = np.uint64(0) if k == bit_pair else np.uint64(k)
    for p in range(G_start[k], G_start[k + 1]):
        q = G_column[p] >> np.uint64(1)  # the pair of column j: j // 2
        if q == bit:
            q = np.uint64(0)
        if q != own and flags[q] == 0.0:
            flags[q] = 1.0
            pending += 1
    return pending


@njit(cache=True, error_model="numpy", inline="always")
def bit_block(
    laws, gamma_free, impulse, others, bit_disc, wearflat_bound, bit_bound, settings, state, slacks
):
    """The bit block solved exactly for the velocities the other blocks leave (its own columns:
    the wearflat pair's and the bit disc's; `solve_bit_block`). ``state``: (state_a, state_t,
    the bit disc's Newton shift) of the last solve; ``slacks``: (velocity, impulse). Returns
    (its change in its own units, state_a, state_t, shift, Newton caps, found); not found: no
    consistent state for the others' impulses, the impulses are left as they were."""
    wearflat_scale = settings.W_f * settings.dt
    bi = 2 + 2 * bit_disc  # the bit disc's first column (when there is one)
    ga = gamma_free[0]
    gt = gamma_free[1]
    if others > 0:
        ga, gt = pair_sum(
            laws.G_start,
            laws.G_column,
            laws.G_values,
            0,
            impulse,
            ga,
            gt,
            0,
            bi if bit_disc >= 0 else NO_BLOCK,
            False,
        )
    G_diag = laws.G_diag
    x, y, xi, eta, sa, st, shift, caps, found = solve_bit_block(
        ga,
        gt,
        G_diag[0, 0],
        G_diag[0, 1],
        G_diag[1, 0],
        G_diag[1, 1],
        wearflat_bound,
        settings.arm,
        bit_bound,
        settings.ratio_a,
        settings.ratio_t,
        state[0],
        state[1],
        state[2],
        slacks[0],
        slacks[1],
    )
    if not found:
        return 0.0, state[0], state[1], shift, caps, False
    # (the units of `residual_factors`)
    change = max(
        abs(x - impulse[0]) * (1.0 / wearflat_scale),
        abs(y - impulse[1]) * (1.0 / (settings.arm * wearflat_scale)),
    )
    impulse[0] = x
    impulse[1] = y
    if bit_bound > 0.0:
        inv = 1.0 / bit_bound
        change = max(change, abs(xi - impulse[bi]) * inv, abs(eta - impulse[bi + 1]) * inv)
        impulse[bi] = xi
        impulse[bi + 1] = eta
    return change, sa, st, shift, caps, True


@njit(cache=True, error_model="numpy", inline="always")
def disc_block(laws, gamma_free, impulse, bounds, shifts, d):
    """Disc d solved exactly for the others' current impulses (`solve_disc`). Returns (its
    change in units of its bound, Newton capped)."""
    i = 2 + 2 * d
    G_diag = laws.G_diag
    gx, gy = pair_sum(
        laws.G_start,
        laws.G_column,
        laws.G_values,
        i,
        impulse,
        gamma_free[i],
        gamma_free[i + 1],
        i,
        NO_BLOCK,
        False,
    )
    bound = bounds[d]
    bx, by, shifts[d], cap = solve_disc(
        gx,
        gy,
        G_diag[i, 0],
        G_diag[i, 1],
        G_diag[i + 1, 0],
        G_diag[i + 1, 1],
        bound,
        shifts[d],
    )
    change = max(abs(bx - impulse[i]), abs(by - impulse[i + 1])) * (1.0 / bound)
    impulse[i] = bx
    impulse[i + 1] = by
    return change, cap


@njit(cache=True, error_model="numpy", inline="always")
def stop_block(laws, gamma_free, impulse, stop, side, target):
    """The active stop solved exactly for the others' current impulses (`solve_stop`). Returns
    its change in units of its impulse scale."""
    c = stop.column
    g, _ = pair_sum(
        laws.G_start,
        laws.G_column,
        laws.G_values,
        c,
        impulse,
        gamma_free[c],
        0.0,
        c,
        NO_BLOCK,
        False,
    )
    value = solve_stop(g, laws.G_diag[c, 0], side, target)
    change = abs(value - impulse[c]) / stop.scale
    impulse[c] = value
    return change


@njit(cache=True, error_model="numpy", inline="always")
def motor_block(laws, gamma_free, impulse, motor, motor_a):
    """The motor's limit solved exactly for the others' current impulses (`solve_motor`).
    Returns its change in units of the limit."""
    c = motor.column
    g, _ = pair_sum(
        laws.G_start,
        laws.G_column,
        laws.G_values,
        c,
        impulse,
        gamma_free[c],
        0.0,
        c,
        NO_BLOCK,
        False,
    )
    value = solve_motor(motor_a, motor.beta, g, laws.G_diag[c, 0], motor.limit)
    change = abs(value - impulse[c]) / motor.limit
    impulse[c] = value
    return change


@njit(cache=True, error_model="numpy", inline="always")
def jacobi_sweep(
    laws,
    gamma_free,
    impulse,
    gamma,
    flags,
    bounds,
    shifts,
    bit_disc,
    tol,
    stop,
    side,
    target,
    motor,
    motor_a,
):
    """The first sweep of `solve_laws` with ``settings.jacobi_first``, a Jacobi sweep over the
    blocks off the bit (the discs with a positive bound, the active stop, the motor's limit):
    gamma = gamma_free + G Lambda of the current impulses (`local_velocities`), then every block
    solved exactly for the others' impulses there, its free velocity g_i = gamma_i -
    G_ii Lambda_i (G_ii its own pair's block). The blocks do not wait for one another as they do
    in a Gauss-Seidel sweep (each solve there needs the one before it: a chain of divisions and
    square roots), so the processor overlaps their solves. Every block that changed by more
    than ``tol`` flags its neighbours (`mark_neighbours`). Returns (the flagged blocks, the
    Newton caps)."""
    G_start, G_column, G_diag = laws.G_start, laws.G_column, laws.G_diag
    local_velocities(G_start, G_column, laws.G_values, gamma_free, impulse, gamma)
    bit_pair = 1 + bit_disc
    pending = 0
    newton_caps = 0
    for d in range(bounds.shape[0]):
        bound = bounds[d]
        if bound <= 0.0 or d == bit_disc:
            continue
        i = 2 + 2 * d
        lx = impulse[i]
        ly = impulse[i + 1]
        bx, by, shifts[d], cap = solve_disc(
            gamma[i] - (G_diag[i, 0] * lx + G_diag[i, 1] * ly),
            gamma[i + 1] - (G_diag[i + 1, 0] * lx + G_diag[i + 1, 1] * ly),
            G_diag[i, 0],
            G_diag[i, 1],
            G_diag[i + 1, 0],
            G_diag[i + 1, 1],
            bound,
            shifts[d],
        )
        newton_caps += cap
        impulse[i] = bx
        impulse[i + 1] = by
        if max(abs(bx - lx), abs(by - ly)) > tol * bound:
            pending = mark_neighbours(G_start, G_column, 1 + d, bit_pair, flags, pending)
    if stop is not None:  # noqa: SIM102 (pruned by numba without a stop)
        if side != 0.0:  # (the stop's row is G's last, alone)
            c = stop.column
            value = solve_stop(gamma[c] - G_diag[c, 0] * impulse[c], G_diag[c, 0], side, target)
            if abs(value - impulse[c]) > tol * stop.scale:
                pending = mark_neighbours(G_start, G_column, c // 2, bit_pair, flags, pending)
            impulse[c] = value
    if motor is not None:
        c = motor.column
        g = gamma[c] - (G_diag[c, 0] * impulse[c] + G_diag[c, 1] * impulse[c + 1])
        value = solve_motor(motor_a, motor.beta, g, G_diag[c, 0], motor.limit)
        if abs(value - impulse[c]) > tol * motor.limit:
            pending = mark_neighbours(G_start, G_column, c // 2, bit_pair, flags, pending)
        impulse[c] = value
    return pending, newton_caps


@njit(cache=True, error_model="numpy", inline="always")
def flagged_sweep(
    laws,
    gamma_free,
    impulse,
    flags,
    bounds,
    shifts,
    tol,
    bit_pair,
    stop,
    side,
    target,
    motor,
    motor_a,
    pending,
):
    """A Gauss-Seidel sweep of `solve_laws` with ``settings.jacobi_first`` over the flagged
    blocks off the bit only (those coupled through G to a block that changed by more than
    ``tol`` since their last solve: `mark_neighbours`), in the order of `solve_laws`, each exact
    for the others' current impulses and flagging its own neighbours when it changes by more.
    Returns (the flagged blocks left, the Newton caps)."""
    n_discs = bounds.shape[0]
    G_start, G_column = laws.G_start, laws.G_column
    newton_caps = 0
    for k in range(1, flags.shape[0]):
        if flags[k] == 0.0:
            continue
        flags[k] = 0.0
        pending -= 1
        change = 0.0
        if k <= n_discs:
            if bounds[k - 1] > 0.0:
                change, cap = disc_block(laws, gamma_free, impulse, bounds, shifts, k - 1)
                newton_caps += cap
        else:
            if stop is not None:  # noqa: SIM102 (pruned by numba without a stop)
                if side != 0.0 and k == stop.column // 2:
                    change = stop_block(laws, gamma_free, impulse, stop, side, target)
            if motor is not None:  # noqa: SIM102 (pruned by numba without a motor)
                if k == motor.column // 2:
                    change = motor_block(laws, gamma_free, impulse, motor, motor_a)
        if change > tol:
            pending = mark_neighbours(G_start, G_column, k, bit_pair, flags, pending)
    return pending, newton_caps


@njit(cache=True, error_model="numpy", inline="always")
def solve_laws(
    laws,
    gamma_free,
    impulse,
    gamma,
    flags,
    bounds,
    shifts,
    settings,
    wearflat_bound,
    state_a,
    state_t,
    stop=None,
    side=0.0,
    target=0.0,
    motor=None,
    motor_a=0.0,
):
    """Solve all set-valued laws of one step together: find Lambda with gamma = gamma_free +
    G Lambda satisfying (9), (12) and (25) for every disc, the impact law of the stop and the
    motor's limit (docs/theory.md §4.1, §4.6), by block Gauss-Seidel over exact blocks: the bit
    block (`bit_block`), every other disc with a positive bound (`disc_block`), the stop while
    it is active (``side`` nonzero; `stop_block`, ``target`` = e gamma_k) and the motor's limit
    (`motor_block`, ``motor_a`` the step's controller impulse at zero end speed); then the local
    velocities ``gamma`` of the result (`local_velocities`) and its certificate residual
    (`step_residual`).

    ``impulse`` is the warm start in (extrapolated by the caller, `extrapolate_warm_start`) and
    the solution out; ``bounds`` are the discs' bounds of this step [N s] and ``shifts`` their
    Newton shifts (warm start in, updated out). The sweeps stop once every block has been solved,
    since the last change larger than ``settings.sweep_tol`` in that block's own units (wearflat
    axial impulse / W_f dt, torque impulse / (arm W_f dt), disc impulse / its bound, stop impulse /
    its scale), without changing (every block is then exact for the others' current impulses), or
    after ``settings.max_sweeps`` sweeps.

    With ``settings.jacobi_first`` and a disc off the bit (a rig's contacts, docs/theory.md §4.1;
    a rig without them solves as the lumped models) the first sweep solves the blocks off the bit
    by a Jacobi sweep (`jacobi_sweep`), and every later sweep re-solves only the flagged blocks
    (`flagged_sweep`, the bit block first where it is flagged): those coupled through G to a
    block that changed by more than sweep_tol since their own last solve (`mark_neighbours`,
    ``flags`` one per pair of G's rows), until none is flagged, the same stopping rule: every
    block exact for the others' current impulses to within their last changes. A change flags
    the blocks it reaches, and the change it causes there decays along the string with G's
    entries, so a sweep costs those blocks, not all of them.

    Whether the result solves the laws is judged by the certificate, not by the stopping rule.
    (state_a, state_t) is the bit block's previous active state. Returns (sweeps, capped,
    state_a, state_t, newton caps, residual)."""
    n_discs = bounds.shape[0]
    bit_disc = settings.bit_disc
    tol = settings.sweep_tol
    G_start, G_column = laws.G_start, laws.G_column
    slacks = (velocity_slack(gamma_free[0], gamma_free[1]), force_slack(wearflat_bound, bounds))
    bit_bound = bounds[bit_disc] if bit_disc >= 0 else 0.0
    others = 0
    for d in range(n_discs):
        if bounds[d] <= 0.0:
            impulse[2 + 2 * d] = 0.0
            impulse[3 + 2 * d] = 0.0
        elif d != bit_disc:
            others += 1
    contacts = others  # the discs off the bit with a bound
    if stop is not None:
        if side != 0.0:
            others += 1
        else:
            impulse[stop.column] = 0.0
    if motor is not None:
        others += 1
    shift = shifts[bit_disc] if bit_disc >= 0 else 0.0
    newton_caps = 0
    sweeps = 0
    capped = False
    unchanged = 0  # consecutive block solves that changed their impulses by at most tol
    jacobi = settings.jacobi_first and contacts > 0  # (a rig without contacts: as before)
    bit_pair = 1 + bit_disc  # (the bit disc's pair of G's rows: the bit block's flag is pair 0's)
    pending = 0  # the flagged blocks (``jacobi``)
    if jacobi:
        for k in range(flags.shape[0]):
            flags[k] = 0.0
    change = 0.0
    while True:
        sweeps += 1
        if not jacobi or sweeps == 1 or flags[0] != 0.0:  # (a rig's later sweeps: if flagged)
            if jacobi and flags[0] != 0.0:
                flags[0] = 0.0
                pending -= 1
            change, sa, st, shift, caps, found = bit_block(
                laws,
                gamma_free,
                impulse,
                others,
                bit_disc,
                wearflat_bound,
                bit_bound,
                settings,
                (state_a, state_t, shift),
                slacks,
            )
            newton_caps += caps
            if not found:
                break  # no consistent state for the others' impulses: the certificate says so
            state_a = sa
            state_t = st
            if others == 0:
                break  # the exact bit block was the whole problem
            if jacobi and sweeps > 1 and change > tol:
                pending = mark_neighbours(G_start, G_column, 0, bit_pair, flags, pending)
                if bit_disc >= 0:
                    pending = mark_neighbours(G_start, G_column, bit_pair, bit_pair, flags, pending)
        if jacobi:
            if sweeps == 1:
                pending, caps = jacobi_sweep(
                    laws,
                    gamma_free,
                    impulse,
                    gamma,
                    flags,
                    bounds,
                    shifts,
                    bit_disc,
                    tol,
                    stop,
                    side,
                    target,
                    motor,
                    motor_a,
                )
            else:
                pending, caps = flagged_sweep(
                    laws,
                    gamma_free,
                    impulse,
                    flags,
                    bounds,
                    shifts,
                    tol,
                    bit_pair,
                    stop,
                    side,
                    target,
                    motor,
                    motor_a,
                    pending,
                )
            newton_caps += caps
            if pending == 0:
                break  # every block exact for the others' current impulses to within changes
            if sweeps >= settings.max_sweeps:
                capped = True
                break
            continue
        unchanged = unchanged + 1 if change <= tol else 1
        if unchanged > others:  # every block is exact for the current others
            break
        done = False
        for d in range(n_discs):
            if bounds[d] <= 0.0 or d == bit_disc:
                continue
            change, cap = disc_block(laws, gamma_free, impulse, bounds, shifts, d)
            newton_caps += cap
            unchanged = unchanged + 1 if change <= tol else 1
            if unchanged > others:
                done = True
                break
        if done:
            break
        if stop is not None:  # noqa: SIM102 (a branch of its own: numba prunes it without a stop)
            if side != 0.0:  # the stop block, exact for the others' current impulses
                change = stop_block(laws, gamma_free, impulse, stop, side, target)
                unchanged = unchanged + 1 if change <= tol else 1
                if unchanged > others:
                    break
        if motor is not None:  # the motor's limit, exact for the others' current impulses
            change = motor_block(laws, gamma_free, impulse, motor, motor_a)
            unchanged = unchanged + 1 if change <= tol else 1
            if unchanged > others:
                break
        if sweeps >= settings.max_sweeps:
            capped = True
            break
    if bit_disc >= 0:
        shifts[bit_disc] = shift
    local_velocities(laws.G_start, laws.G_column, laws.G_values, gamma_free, impulse, gamma)
    residual = step_residual(
        laws,
        impulse,
        gamma,
        wearflat_bound,
        settings.arm,
        bounds,
        stop,
        side,
        target,
        motor,
        motor_a,
    )
    return sweeps, capped, state_a, state_t, newton_caps, residual


# ---------------------------------------------------------------------------------------------
# The lane factor's substitutions (the factorised path)


@njit(cache=True, error_model="numpy", inline="always")
def _forward(lanes_end, lower_part, b, work):
    """work <- L^-1 b, the forward substitution through `integrator.LaneFactor` (the kernel's
    order; ``work`` may be ``b``; ``lower_part``: `LaneFactor.lower_arrays`): the two lanes'
    first-order recursions side by side, each row minus L times the row before it in its lane,
    with the carries in registers, then the separators' rows by their stored entries."""
    lower, sep_start, sep_index, sep_values = lower_part
    carry_0 = 0.0
    carry_1 = 0.0
    for k in range(2, lanes_end, 2):
        carry_0 = b[k] - lower[k] * carry_0
        carry_1 = b[k + 1] - lower[k + 1] * carry_1
        work[k] = carry_0
        work[k + 1] = carry_1
    for r in range(sep_start.shape[0] - 1):
        k = lanes_end + r
        acc = b[k]
        for p in range(sep_start[r], sep_start[r + 1]):
            acc -= sep_values[p] * work[sep_index[p]]
        work[k] = acc


@njit(cache=True, error_model="numpy", inline="always")
def _tail_forward(lanes_end, tail_start, lower_part, x):
    """x <- L^-1 x for an x that is zero before index ``tail_start`` (W Lambda where W acts on
    the factor's tail only): the tail's rows, their entries in the tail's columns."""
    _, sep_start, sep_index, sep_values = lower_part
    for r in range(tail_start - lanes_end, sep_start.shape[0] - 1):
        k = lanes_end + r
        acc = x[k]
        for p in range(sep_start[r], sep_start[r + 1]):
            j = sep_index[p]
            if j >= tail_start:
                acc -= sep_values[p] * x[j]
        x[k] = acc


@njit(cache=True, error_model="numpy", inline="always")
def _backward(lanes_end, upper_part, work, x, last):
    """x <- U^-1 D^-1 work, the back substitution through `integrator.LaneFactor` from its last
    row down to index ``last`` among the separators, or through all rows for a ``last`` before
    them (0) (``x`` may be ``work``; ``upper_part``: `LaneFactor.upper_arrays`): the
    separators' rows by their stored entries; then, for the lanes, D^-1 work minus the spikes
    (the lane rows' fill towards the separators, out of the recursions) and the two lanes'
    recursions side by side, each row minus D^-1 U times the row after it in its lane."""
    (
        upper,
        inverse_d,
        spike_row,
        spike_column,
        spike_values,
        sep_start,
        sep_index,
        sep_values,
    ) = upper_part
    for r in range(sep_start.shape[0] - 2, -1, -1):
        k = lanes_end + r
        if k >= last:
            acc = work[k] * inverse_d[k]
            for p in range(sep_start[r], sep_start[r + 1]):
                acc -= sep_values[p] * x[sep_index[p]]
            x[k] = acc
    if last < lanes_end:
        for k in range(2, lanes_end):
            x[k] = work[k] * inverse_d[k]
        for p in range(spike_values.shape[0]):
            x[spike_row[p]] -= spike_values[p] * x[spike_column[p]]
        carry_0 = 0.0
        carry_1 = 0.0
        for k in range(lanes_end - 2, 1, -2):
            carry_0 = x[k] - upper[k] * carry_0
            carry_1 = x[k + 1] - upper[k + 1] * carry_1
            x[k] = carry_0
            x[k + 1] = carry_1


@njit(cache=True, error_model="numpy")
def substitute(factor, x, work):
    """x <- B^-1 x (the kernel's order) by forward and back substitution through the factor of
    B (`_forward`, `_backward`; ``factor``: the arrays of `integrator.LaneFactor`), in O(n);
    ``work`` is scratch of x's length."""
    _, lanes_end, _, lower_part, upper_part, _ = factor
    _forward(lanes_end, lower_part, x, work)
    _backward(lanes_end, upper_part, work, x, 0)


# ---------------------------------------------------------------------------------------------
# The stages of a step (inlined into `advance`)


@njit(cache=True, error_model="numpy", inline="always")
def midpoint(q, u, q_mid, u_prev, dt, w_start, w_index, w_values):
    """q_M = q_k + dt/2 u_k (and u_prev = u_k); returns the bit's U_b, Phi_b at the midpoint and
    its speed Phi_b'(t_k) (W's columns 0 and 1)."""
    for i in range(q.shape[0]):
        q_mid[i] = q[i] + 0.5 * dt * u[i]
        u_prev[i] = u[i]
    ub_mid = 0.0
    for p in range(w_start[0], w_start[1]):
        ub_mid += w_values[p] * q_mid[w_index[p]]
    phi_mid = 0.0
    bit_speed = 0.0
    for p in range(w_start[1], w_start[2]):
        phi_mid += w_values[p] * q_mid[w_index[p]]
        bit_speed += w_values[p] * u[w_index[p]]
    return ub_mid, phi_mid, bit_speed


@njit(cache=True, error_model="numpy", inline="always")
def cutting(
    ub_mid,
    phi_mid,
    bit_speed,
    hist_phi,
    hist_ub,
    ring,
    counters,
    integrals,
    blade_angle,
    backward_speed,
    k_cut,
    k_torque,
    on_bottom,
    rock_top,
):
    """The depth of cut from the previous blade (eqs. 7-8) and the cutting force and torque
    (eq. 6), with the bit's events counted: off the rock (d_n < 0: no cutting and no wearflat
    contact; a bounce where a blade has cut the rock below), turning backwards (no cutting), a
    delay target before the kept history (where it matters: below the cut rock). The rock below
    the bit is the previous blade's cut floored by the uncut rock top ``rock_top`` [m] (tagging
    bottom, docs/theory.md §4.8; -inf: none, today's law exactly). With the bit lifted
    (``on_bottom`` False) nothing cuts or touches and no bounce is counted. Returns (d_n, W^c,
    T^c, contact: 1 on the rock, 0 off)."""
    target = phi_mid - blade_angle
    ub_past, in_history = delayed_bit_position(target, hist_phi, hist_ub, ring)
    uncut = ub_past < rock_top  # no blade has cut below the rock top here yet
    depth = ub_mid - (rock_top if uncut else ub_past)
    # the target lies before the kept history (after backward rotation) where a blade has cut
    miss = not (in_history or uncut)
    off_rock = depth < 0.0  # no cutting, no wearflat contact
    bouncing = off_rock and on_bottom and not uncut  # bit bouncing off the rock it has cut
    backward = bit_speed < -backward_speed  # backward rotation: cutter faces leave the rock
    if miss:
        counters[I_HISTORY_MISS] += 1
        integrals[A_HISTORY_MISS] += 1.0
    if bouncing:
        counters[I_BOUNCE] += 1
        integrals[A_BOUNCE] += 1.0
    if backward:
        counters[I_BACKWARD] += 1
        integrals[A_BACKWARD] += 1.0
    cuts = on_bottom and not (off_rock or backward)
    contact = 1.0 if on_bottom and not off_rock else 0.0
    w_cut = k_cut * depth if cuts else 0.0  # eq. (6)
    t_cut = k_torque * depth if cuts else 0.0
    return depth, w_cut, t_cut, contact


@njit(cache=True, error_model="numpy", inline="always")
def forcing(coefficients, segment, x, amplitude, rate, channels):
    """The amplitudes a_c(t_M) and rates a_c'(t_M) of the ``channels`` force channels from their
    schedule (`Forcing`) on its segment ``segment`` (`schedule_segment`), x = t_M - its start."""
    for c in range(channels):
        a1 = coefficients[segment, c, 1]
        a2 = coefficients[segment, c, 2]
        amplitude[c] = coefficients[segment, c, 0] + x * (a1 + 0.5 * a2 * x)
        rate[c] = a1 + a2 * x


@njit(cache=True, error_model="numpy")
def schedule_segment(times, t):
    """The segment of the force channels' schedule (`Forcing`) at time t [s]: the last k with
    times[k] <= t (0 before times[1]). Returns (k, times[k], the next breakpoint: inf after the
    last)."""
    segment = 0
    while segment + 1 < times.shape[0] and t >= times[segment + 1]:
        segment += 1
    end = times[segment + 1] if segment + 1 < times.shape[0] else np.inf
    return segment, times[segment], end


@njit(cache=True, error_model="numpy", inline="always")
def free_velocity_block(
    step_start, step_index, step_values, forces, amplitude, channels, u, q_mid, w_cut, t_cut, u_free
):
    """u_free = A_u u_k + A_f (sum_c a_c f_c - K q_M - w_a W^c - w_t T^c) on the block path."""
    for i in range(u.shape[0]):
        acc_u = forces[i, 0] * amplitude[0]
        for c in range(1, channels):
            acc_u += forces[i, c] * amplitude[c]
        acc_u = acc_u - forces[i, channels] * w_cut - forces[i, channels + 1] * t_cut
        for p in range(step_start[i], step_start[i + 1]):
            j = step_index[p]
            acc_u += step_values[p, 0] * u[j] - step_values[p, 1] * q_mid[j]
        u_free[i] = acc_u


@njit(cache=True, error_model="numpy", inline="always")
def free_velocity_factor(
    lanes_end,
    tail,
    lower_part,
    upper_part,
    rhs_part,
    amplitude,
    channels,
    u,
    q_mid,
    w_cut,
    t_cut,
    rhs,
    work,
    u_free,
):
    """u_free = B^-1 (X u_k - dt K q_M + dt (sum_c a_c f_c - w_a W^c - w_t T^c)) on the
    factorised path: the right-hand side by the factor's stencil, then the substitutions (with
    a tail only W's rows, the factor's last ones, of u_free)."""
    step_forces, stencil, coupling_row, coupling_column, coupling_values = rhs_part
    n = u.shape[0]
    two = np.uint64(2)  # (unsigned rows: no wraparound test, and the loop vectorises)
    for i in range(two, np.uint64(n - 2)):  # dt F + X u_k - dt K q_M down the lanes
        forces = step_forces[0, i] * amplitude[0]
        for c in range(1, channels):
            forces += step_forces[c, i] * amplitude[c]
        rhs[i] = (
            forces
            - step_forces[channels, i] * w_cut
            - step_forces[channels + 1, i] * t_cut
            + stencil[0, 0, i] * u[i - two]
            + stencil[1, 0, i] * u[i]
            + stencil[2, 0, i] * u[i + two]
            - stencil[0, 1, i] * q_mid[i - two]
            - stencil[1, 1, i] * q_mid[i]
            - stencil[2, 1, i] * q_mid[i + two]
        )
    for p in range(coupling_values.shape[0]):  # the entries at the separators
        j = coupling_column[p]
        rhs[coupling_row[p]] += coupling_values[p, 0] * u[j] - coupling_values[p, 1] * q_mid[j]
    _forward(lanes_end, lower_part, rhs, work)
    _backward(lanes_end, upper_part, work, u_free, n - 2 - tail if tail > 0 else 0)


@njit(cache=True, error_model="numpy", inline="always")
def local_free(w_start, w_index, w_values, u_free, lam, dt, gamma_free, impulse, local):
    """gamma_free = W^T u_free and the warm start Lambda = lambda_k dt of the laws ``local``
    (`Laws`)."""
    for k in local:
        acc_g = 0.0
        for p in range(w_start[k], w_start[k + 1]):
            acc_g += w_values[p] * u_free[w_index[p]]
        gamma_free[k] = acc_g
        impulse[k] = lam[k] * dt


@njit(cache=True, error_model="numpy", inline="always")
def stop_side(stop, w_start, w_index, w_values, q_mid, u_prev, impulse):
    """The stop active in this step: +1 on the closed side (travel x_M = w_s^T q_M at or below
    it), -1 on the open side, 0 none (its impulse is then 0); and the impact target e gamma_k
    (gamma_k = w_s^T u_k). Returns (side, target)."""
    travel = 0.0
    travel_rate = 0.0
    for p in range(w_start[stop.column], w_start[stop.column + 1]):
        travel += w_values[p] * q_mid[w_index[p]]
        travel_rate += w_values[p] * u_prev[w_index[p]]
    side = 0.0
    if travel <= stop.lower:
        side = 1.0
    elif travel >= stop.upper:
        side = -1.0
    else:
        impulse[stop.column] = 0.0
    return side, stop.restitution * travel_rate


@njit(cache=True, error_model="numpy", inline="always")
def solve_bit_step(
    G_diag,
    G_bit,
    gamma_free,
    impulse,
    gamma,
    bit_disc,
    arm,
    ratio_a,
    ratio_t,
    bound,
    bit_bound,
    state,
    slacks,
    local,
):
    """The step's laws where the bit block is the whole problem: its exact solve
    (`solve_bit_block`) and gamma = gamma_free + G Lambda of the laws ``local`` from the bit
    block's columns of G (G_bit). ``state``: (state_a, state_t, shift) of the last step;
    ``slacks``: (velocity, impulse). Returns (state_a, state_t, shift, newton caps, found)."""
    bi = 2 + 2 * bit_disc
    x, y, xi, eta, sa, st, shift, caps, found = solve_bit_block(
        gamma_free[0],
        gamma_free[1],
        G_diag[0, 0],
        G_diag[0, 1],
        G_diag[1, 0],
        G_diag[1, 1],
        bound,
        arm,
        bit_bound,
        ratio_a,
        ratio_t,
        state[0],
        state[1],
        state[2],
        slacks[0],
        slacks[1],
    )
    if found:  # (not found: the warm start stays)
        impulse[0] = x
        impulse[1] = y
        if bit_bound > 0.0:
            impulse[bi] = xi
            impulse[bi + 1] = eta
    for i in local:
        acc_g = gamma_free[i] + G_bit[i, 0] * impulse[0] + G_bit[i, 1] * impulse[1]
        if bit_bound > 0.0:
            acc_g += G_bit[i, 2] * impulse[bi] + G_bit[i, 3] * impulse[bi + 1]
        gamma[i] = acc_g
    return sa, st, shift, caps, found


@njit(cache=True, error_model="numpy", inline="always")
def count_solve(counters, sweeps, capped, caps):
    """The solver's statistics of one step (`State.counters`)."""
    counters[I_NEWTON_CAP] += caps
    counters[I_ITER_SUM] += sweeps
    if sweeps > counters[I_ITER_MAX]:
        counters[I_ITER_MAX] = sweeps
    if capped:
        counters[I_SWEEP_CAP] += 1


@njit(cache=True, error_model="numpy", inline="always")
def certificate(residual, max_residual, counters, integrals, certificate_tol):
    """Record one step's certificate residual (`law_residual`, with the active stop's): the
    largest seen, and the step counted as uncertified above the tolerance (a NaN too)."""
    if residual > max_residual[0]:
        max_residual[0] = residual
    if not residual <= certificate_tol:
        counters[I_UNCERTIFIED] += 1
        integrals[A_UNCERTIFIED] += 1.0


@njit(cache=True, error_model="numpy", inline="always")
def commit(q, u, q_mid, u_free, correction, factored, aw_start, aw_index, aw_values, impulse, dt):
    """u_{k+1} = u_free + B^-1 W Lambda (``correction`` on the factorised path, AW_rows on the
    block path), q_{k+1} = q_M + dt/2 u_{k+1}. Returns whether the state is finite."""
    finite = True
    for i in range(q.shape[0]):
        acc_u = u_free[i]
        if factored:
            acc_u += correction[i]
        else:
            for p in range(aw_start[i], aw_start[i + 1]):
                acc_u += aw_values[p] * impulse[aw_index[p]]
        q_end = q_mid[i] + 0.5 * dt * acc_u
        u[i] = acc_u
        q[i] = q_end
        # (a flag and-ed without a branch: the loop then vectorises, 4x faster at n = 300)
        finite &= math.isfinite(acc_u) & math.isfinite(q_end)
    return finite


@njit(cache=True, error_model="numpy", inline="always")
def factor_correction(
    lanes_end,
    tail,
    lower_part,
    upper_part,
    w_start,
    w_index,
    w_values,
    impulse,
    correction,
    work,
    u_free,
):
    """B^-1 W Lambda into ``correction`` by W's columns and the factor's substitutions; with a
    tail (W acts on the factor's last rows only), L^-1 W Lambda is added to the forward result and
    one back substitution turns u_free into u_{k+1} itself (``correction`` stays 0)."""
    n = correction.shape[0]
    if tail == 0:
        for i in range(n):
            correction[i] = 0.0
    for k in range(impulse.shape[0]):
        if impulse[k] != 0.0:
            for p in range(w_start[k], w_start[k + 1]):
                correction[w_index[p]] += w_values[p] * impulse[k]
    if tail > 0:
        tail_start = n - 2 - tail
        _tail_forward(lanes_end, tail_start, lower_part, correction)
        for k in range(tail_start, n - 2):
            work[k] += correction[k]
            correction[k] = 0.0
        _backward(lanes_end, upper_part, work, u_free, 0)
    else:
        _forward(lanes_end, lower_part, correction, work)
        _backward(lanes_end, upper_part, work, correction, 0)


@njit(cache=True, error_model="numpy")
def add_work(
    integrals,
    dt,
    t_mid,
    q_mid,
    u_prev,
    u,
    roles,
    vectors,
    drive_velocity,
    amplitude,
    rate,
    C_rows,
    impulse,
    gamma_prev,
    gamma,
    w_cut,
    t_cut,
):
    """Add the exact discrete work of each force term over one step to the running integrals,
    with u_bar = (u_k + u_{k+1})/2, q_bar = (q_k + q_{k+1})/2 = q_M + dt/4 (u_{k+1} - u_k) and
    W^T u_bar = (gamma_k + gamma_{k+1})/2 (docs/theory.md §4.2): an applied channel a_c f_c . u_bar
    dt, the drive a_c'(t_M) f_c . (v_d a_c(t_M) - q_bar) dt (exact while the schedule is linear in
    the step, always for the ideal drive; second order otherwise) and its damping channel a_c f_c
    . u_bar dt, the damping, the cutting and the laws; then gamma_k <- gamma_{k+1}."""
    c_start, c_index, c_values = C_rows
    n = u.shape[0]
    m = impulse.shape[0]
    work_weight = 0.0
    work_drive = 0.0
    for c in range(len(roles)):
        f = vectors[c]
        channel = 0.0
        if roles[c] == APPLIED:
            for i in range(n):
                channel += f[i] * (0.5 * (u_prev[i] + u[i]))
            work_weight += amplitude[c] * channel
        elif roles[c] == DRIVE_RATE:
            for i in range(n):
                channel += f[i] * (0.5 * (u_prev[i] + u[i]))
            work_drive += amplitude[c] * channel
        else:
            for i in range(n):
                channel -= f[i] * (
                    q_mid[i] + 0.25 * dt * (u[i] - u_prev[i]) - drive_velocity[i] * amplitude[c]
                )
            work_drive += rate[c] * channel
    work_viscous = 0.0
    for i in range(n):
        ui = 0.5 * (u_prev[i] + u[i])
        damping = 0.0
        for p in range(c_start[i], c_start[i + 1]):
            damping += c_values[p] * (u_prev[c_index[p]] + u[c_index[p]])
        work_viscous -= ui * damping
    work_laws = 0.0
    for k in range(m):
        work_laws += impulse[k] * (gamma_prev[k] + gamma[k])
    integrals[A_WORK_WEIGHT] += dt * work_weight
    integrals[A_WORK_DRIVE] += dt * work_drive
    integrals[A_WORK_VISCOUS] += 0.5 * dt * work_viscous
    integrals[A_WORK_CUTTING] -= (
        0.5 * dt * ((gamma_prev[0] + gamma[0]) * w_cut + (gamma_prev[1] + gamma[1]) * t_cut)
    )
    integrals[A_WORK_LAWS] += 0.5 * work_laws
    for k in range(m):
        gamma_prev[k] = gamma[k]


@njit(cache=True, error_model="numpy", inline="always")
def accumulate(integrals, impulse, gamma, w_cut, t_cut, dt, stick_speed, local):
    """The running integrals of a step: W^c dt, T^c dt, the impulses (of the laws ``local``: the
    others' are 0), the stick time."""
    integrals[A_WC] += w_cut * dt
    integrals[A_TC] += t_cut * dt
    for k in local:
        integrals[A_LAM + k] += impulse[k]
    if abs(gamma[1]) <= stick_speed:
        integrals[A_STICK] += dt


@njit(cache=True, error_model="numpy", inline="always")
def push_history(q, w_start, w_index, w_values, hist_phi, hist_ub, ring):
    """The end-of-step (Phi_b, U_b) into the delay's ring (which always has room here); returns
    U_b."""
    ub_end = 0.0
    for p in range(w_start[0], w_start[1]):
        ub_end += w_values[p] * q[w_index[p]]
    phi_end = 0.0
    for p in range(w_start[1], w_start[2]):
        phi_end += w_values[p] * q[w_index[p]]
    head = ring[RING_HEAD]
    slot = np.uint64(head) & np.uint64(hist_phi.shape[0] - 1)  # (unsigned: no wraparound test)
    hist_phi[slot] = phi_end
    hist_ub[slot] = ub_end
    ring[RING_HEAD] = head + 1
    return ub_end


@njit(cache=True, error_model="numpy", inline="always")
def write_record(row, t, q, u, lam, integrals, dof_index, w_cut, t_cut, depth, offsets):
    """One record row: t, q, u (per DOF: ``dof_index``, `Operators`), W^c, T^c, d_n, lambda and
    the running integrals (`channel_offsets`)."""
    oq, ou, owc, olam, ocum = offsets
    row[0] = t
    # (each block through its slice: an index k >= 0 there needs no wraparound test, row[o + k]
    # does, 24 of them a record)
    q_row = row[oq:ou]
    u_row = row[ou:owc]
    for i in range(dof_index.shape[0]):
        q_row[i] = q[dof_index[i]]
        u_row[i] = u[dof_index[i]]
    row[owc] = w_cut
    row[owc + 1] = t_cut
    row[owc + 2] = depth
    lam_row = row[olam:ocum]
    for k in range(lam.shape[0]):
        lam_row[k] = lam[k]
    cum_row = row[ocum:]
    for k in range(integrals.shape[0]):
        cum_row[k] = integrals[k]


# ---------------------------------------------------------------------------------------------
# The step loop


# (numba's switch of its reference counting, ``_nrt``, is not in its type stubs)
@njit(cache=True, error_model="numpy", _nrt=False)  # type: ignore[call-overload]
def advance(
    n_steps,
    record_every,
    state,
    history,
    operators,
    laws,
    forcing_data,
    settings,
    scratch,
    out,
    stop=None,
    factor=None,
    motor=None,
    layer=(-math.inf, math.inf),
):
    """Advance ``state`` (`State`, updated in place) ``n_steps`` steps, writing one record row to
    ``out`` after every step whose global number (counters[I_STEPS]) is a multiple of
    ``record_every``. ``history`` (`History`): the delay's ring; ``operators`` (`Operators`),
    ``laws`` (`Laws`), ``forcing_data`` (`Forcing`), ``settings`` (`Settings`), ``scratch``
    (`Scratch`); ``stop`` (`Stop`), ``factor`` (the arrays of `integrator.LaneFactor`) and
    ``motor`` (`Motor`) None where the model has none; ``layer`` (low, high): the bit's axial
    coordinates [m] of the interfaces around the formation it drills ((-inf, inf): one rock;
    always a tuple, so that one compiled kernel serves runs with and without formations). With a
    factor q, u and every per-DOF vector are in its order (`integrator.StepOperators.to_kernel`);
    the records are per DOF. Compiled without numba's
    reference counting (``_nrt=False``): it only reads and writes the arrays it is given.

    Returns (status, records written, steps taken); status is RUN_DIVERGED as soon as the state
    stops being finite (the step that produced it is the last one taken) and RUN_HISTORY_FULL
    after a step that filled the delay ring with needed samples (the caller grows it,
    `grow_history`, and calls again for the steps left). Fewer steps than ``n_steps`` with
    RUN_OK: the next step begins a new segment of the forcing's schedule or the last step ended
    with the bit's U_b outside [low, high) (the caller swaps the rock: call again)."""
    # every group unpacked once, before the loop
    q = state.q
    u = state.u
    lam = state.lam
    counters = state.counters
    integrals = state.integrals
    shifts = state.shifts
    max_residual = state.max_residual
    gamma_prev = state.gamma_prev
    warm_history = state.warm_history
    stuck = state.stuck
    w_start, w_index, w_values = operators.W_columns
    step_start, step_index, step_values = operators.step_rows
    free_forces = operators.free_forces
    aw_start, aw_index, aw_values = operators.AW_rows
    C_rows = operators.C_rows
    dof_index = operators.dof_index
    G_diag = laws.G_diag
    G_bit = laws.G_bit
    local = laws.local
    kinetic_dt = laws.kinetic
    static_dt = laws.static
    r = laws.r
    inv_scale = laws.inv_scale
    roles = forcing_data.roles
    channels = len(roles)  # (a constant of the compiled code: `Forcing`)
    vectors = forcing_data.vectors
    drive_velocity = forcing_data.drive_velocity
    times = forcing_data.times
    coefficients = forcing_data.coefficients
    m = lam.shape[0]
    n_discs = shifts.shape[0]
    # the settings as scalars (a stage takes arrays and scalars, never a whole group)
    dt = settings.dt
    bit_disc = settings.bit_disc
    arm = settings.arm
    ratio_a = settings.ratio_a
    ratio_t = settings.ratio_t
    blade_angle = settings.blade_angle
    backward_speed = settings.backward_speed
    k_cut = settings.k_cut
    k_torque = settings.k_torque
    certificate_tol = settings.certificate_tol
    stick_speed = settings.stick_speed
    stiction = settings.stiction
    on_bottom = settings.on_bottom
    rock_top = settings.rock_top
    work_integrals = settings.work_integrals
    factored = factor is not None
    lanes_end = 0
    tail = 0
    if factor is not None:
        _, lanes_end, tail, lower_part, upper_part, rhs_part = factor
    n_dof = dof_index.shape[0]
    oq, ou, owc, olam, ocum, _width = channel_offsets(n_dof, m)
    offsets = (oq, ou, owc, olam, ocum)
    hist_phi = history.phi
    hist_ub = history.ub
    ring = history.ring
    capacity = hist_phi.shape[0]
    q_mid = scratch.q_mid
    u_free = scratch.u_free  # (zero in the factor's padding, which no step writes)
    u_prev = scratch.u_prev
    correction = scratch.correction  # B^-1 W Lambda on the factorised path (0 with a tail)
    work = scratch.work
    rhs = scratch.rhs
    gamma_free = scratch.gamma_free
    gamma = scratch.gamma
    impulse = scratch.impulse
    amplitude = scratch.amplitude
    rate = scratch.rate
    bounds = scratch.bounds
    segment, segment_start, segment_end = schedule_segment(times, state.time[0] + 0.5 * dt)
    # constant over the call: the discs' bounds per step [N s] (a stiction disc's are set every
    # step), which blocks have work, the impulse slacks
    others = 0  # discs with a positive bound off the bit: block Gauss-Seidel (`solve_laws`)
    for d in range(n_discs):
        bounds[d] = kinetic_dt[d]
        if kinetic_dt[d] <= 0.0:
            lam[2 + 2 * d] = 0.0
            lam[3 + 2 * d] = 0.0
        elif d != bit_disc:
            others += 1
    wearflat_scale = settings.W_f * dt
    inv_dt = 1.0 / dt
    slack_f_contact = force_slack(wearflat_scale, static_dt)
    slack_f_bounce = force_slack(0.0, static_dt)
    shift = shifts[bit_disc] if bit_disc >= 0 else 0.0  # the bit disc's Newton warm start
    n_records = 0
    to_record = record_every - counters[I_STEPS] % record_every  # steps to the next record
    t = state.time[0]
    finite = True
    taken = n_steps
    status = RUN_OK
    for step in range(n_steps):
        t_mid = t + 0.5 * dt
        if t_mid >= segment_end:  # the schedule's next segment begins here: the caller calls
            taken = step  # again (within a call the segment is a constant of the loop)
            break
        ub_mid, phi_mid, bit_speed = midpoint(q, u, q_mid, u_prev, dt, w_start, w_index, w_values)
        depth, w_cut, t_cut, contact = cutting(
            ub_mid,
            phi_mid,
            bit_speed,
            hist_phi,
            hist_ub,
            ring,
            counters,
            integrals,
            blade_angle,
            backward_speed,
            k_cut,
            k_torque,
            on_bottom,
            rock_top,
        )
        forcing(coefficients, segment, t_mid - segment_start, amplitude, rate, channels)
        motor_a = 0.0
        if motor is not None:  # the integrator's offset and the controller's impulse
            amplitude[motor.offset] = integrals[A_LAM + motor.column] * inv_dt
            motor_a = (
                motor.k_i_dt * (motor.Omega0 * amplitude[1] - q_mid[motor.drive])
                + dt * amplitude[motor.offset]
                + motor.k_p_dt * motor.Omega0 * amplitude[2]
                - motor.beta * u_prev[motor.drive]
            )
        if factor is None:
            free_velocity_block(
                step_start,
                step_index,
                step_values,
                free_forces,
                amplitude,
                channels,
                u,
                q_mid,
                w_cut,
                t_cut,
                u_free,
            )
        else:
            free_velocity_factor(
                lanes_end,
                tail,
                lower_part,
                upper_part,
                rhs_part,
                amplitude,
                channels,
                u,
                q_mid,
                w_cut,
                t_cut,
                rhs,
                work,
                u_free,
            )
        local_free(w_start, w_index, w_values, u_free, lam, dt, gamma_free, impulse, local)
        if stiction:  # each disc's bound from its state (`stiction.step_bound`)
            for d in range(n_discs):
                bounds[d] = step_bound(static_dt[d], kinetic_dt[d], stuck[d])
        bit_bound = bounds[bit_disc] if bit_disc >= 0 else 0.0
        wearflat_bound = wearflat_scale * contact
        side = 0.0
        target = 0.0
        if stop is not None:
            side, target = stop_side(stop, w_start, w_index, w_values, q_mid, u_prev, impulse)
        if others == 0 and side == 0.0 and motor is None:  # the bit block is the problem
            slacks = (
                velocity_slack(gamma_free[0], gamma_free[1]),
                slack_f_contact if contact > 0.0 else slack_f_bounce,
            )
            sa, st, shift, caps, found = solve_bit_step(
                G_diag,
                G_bit,
                gamma_free,
                impulse,
                gamma,
                bit_disc,
                arm,
                ratio_a,
                ratio_t,
                wearflat_bound,
                bit_bound,
                (counters[I_AXIAL], counters[I_TORQUE], shift),
                slacks,
                local,
            )
            sweeps = 1
            capped = False
            residual = law_residual(impulse, gamma, r, inv_scale, wearflat_bound, arm, bounds)
        else:
            extrapolate_warm_start(impulse, shifts, warm_history, kinetic_dt, bit_disc, shift)
            sweeps, capped, sa, st, caps, residual = solve_laws(
                laws,
                gamma_free,
                impulse,
                gamma,
                scratch.flags,
                bounds,
                shifts,
                settings,
                wearflat_bound,
                counters[I_AXIAL],
                counters[I_TORQUE],
                stop,
                side,
                target,
                motor,
                motor_a,
            )
            found = True  # (the last consistent state of the bit block)
            if bit_disc >= 0:
                shift = shifts[bit_disc]
        if found:
            counters[I_AXIAL] = sa
            counters[I_TORQUE] = st
        count_solve(counters, sweeps, capped, caps)
        if stiction:  # the discs' states for the next step's bounds
            for d in range(n_discs):
                if d == bit_disc:
                    at_rest = sa == AXIAL_STICK and st == TORQUE_STICK
                else:
                    at_rest = shifts[d] == 0.0
                stuck[d] = 1 if at_rest else 0
        certificate(residual, max_residual, counters, integrals, certificate_tol)
        if factor is not None:
            factor_correction(
                lanes_end,
                tail,
                lower_part,
                upper_part,
                w_start,
                w_index,
                w_values,
                impulse,
                correction,
                work,
                u_free,
            )
        finite = commit(
            q,
            u,
            q_mid,
            u_free,
            correction,
            factored,
            aw_start,
            aw_index,
            aw_values,
            impulse,
            dt,
        )
        if stop is not None:  # noqa: SIM102 (pruned by numba without a stop)
            if impulse[stop.column] != 0.0:  # on a stop; a contact begins off one
                counters[I_STOP_STEPS] += 1
                if lam[stop.column] == 0.0:
                    counters[I_STOP_CONTACTS] += 1
        for k in local:
            lam[k] = impulse[k] * inv_dt
        t = t_mid + 0.5 * dt
        counters[I_STEPS] += 1
        accumulate(integrals, impulse, gamma, w_cut, t_cut, dt, stick_speed, local)
        if work_integrals:
            add_work(
                integrals,
                dt,
                t_mid,
                q_mid,
                u_prev,
                u,
                roles,
                vectors,
                drive_velocity,
                amplitude,
                rate,
                C_rows,
                impulse,
                gamma_prev,
                gamma,
                w_cut,
                t_cut,
            )
        ub_end = push_history(q, w_start, w_index, w_values, hist_phi, hist_ub, ring)
        to_record -= 1
        if to_record == 0 or not finite:
            to_record = record_every
            write_record(
                out[n_records],
                t,
                q,
                u,
                lam,
                integrals,
                dof_index,
                w_cut,
                t_cut,
                depth,
                offsets,
            )
            n_records += 1
        if not finite:
            taken = step + 1
            break
        if ring[RING_HEAD] - ring[RING_OLDEST] == capacity and not trim_history(ring, capacity):
            taken = step + 1  # full of needed samples: the caller grows the ring
            status = RUN_HISTORY_FULL
            break
        if ub_end < layer[0] or ub_end >= layer[1]:  # the bit crossed an interface
            taken = step + 1
            break
    state.time[0] = t
    if bit_disc >= 0:
        shifts[bit_disc] = shift
    return status if finite else RUN_DIVERGED, n_records, taken


# ---------------------------------------------------------------------------------------------
# numba's on-disk cache across the compiled modules

#: the modules whose compiled functions call each other (the law modules' solves, the kernel)
COMPILED_MODULES = (
    "drillstring.laws.projections",
    "drillstring.laws.wearflat",
    "drillstring.laws.coulomb",
    "drillstring.laws.bit",
    "drillstring.laws.stop",
    "drillstring.laws.cutting",
    "drillstring.laws.stiction",
    "drillstring.laws.motor",
    "drillstring.numerics.kernel",
)
#: the file beside numba's cache of `advance` that holds the digest of `COMPILED_MODULES`
DIGEST_FILE = "drillstring-compiled.sha256"


def refresh_stale_caches() -> None:
    """Flush numba's cache of every compiled function of `COMPILED_MODULES` when any of their
    sources changed since the cache was written. numba checks only the source file of the
    function it loads, so a cached `advance` would otherwise keep the machine code of a law
    solve from an edited law module (numba's caching does not follow calls into other files).
    The digest (SHA-256 of the modules' sources) is kept beside the cache; a cache folder that
    cannot be written keeps nothing (numba then compiles in memory anyway)."""
    path = getattr(getattr(advance, "_cache", None), "cache_path", None)
    if path is None:  # (caching off, or the interpreted copy of `numerics.reference`)
        return
    modules = [sys.modules[name] for name in COMPILED_MODULES]
    digest = hashlib.sha256(
        b"".join(Path(str(m.__file__)).read_bytes() for m in modules)
    ).hexdigest()
    stamp = Path(path) / DIGEST_FILE
    with contextlib.suppress(OSError):
        if stamp.read_text() == digest:
            return
    for module in modules:
        for value in vars(module).values():
            if getattr(value, "__module__", None) == module.__name__ and hasattr(value, "_cache"):
                value._cache.flush()
    with contextlib.suppress(OSError):
        stamp.write_text(digest)


refresh_stale_caches()
