"""The compiled time-stepping kernel (numba). Everything compiled lives in this module.

The kernel advances a *linear* mechanical model with set-valued laws and delayed cutting,

    M q'' = f0 + f1 t - K q - C q' - w_a W^c - w_t T^c + W lambda        (eq. 2, docs/theory.md §1)

by a Moreau midpoint scheme with impulses Lambda = lambda dt (docs/theory.md §4):

    q_M   = q_k + dt/2 u_k,                      t_M = t_k + dt/2
    (M + dt/2 C) u_{k+1} = (M - dt/2 C) u_k + dt F(t_M, q_M) + W Lambda
    q_{k+1} = q_M + dt/2 u_{k+1}

Stiffness and cutting act explicitly at the midpoint, damping is trapezoidal (implicit), and all
set-valued laws are imposed on the end-of-step velocities gamma = W^T u_{k+1} and solved together
every step (`solve_laws`).

Sparse step (docs/theory.md §4). With B = M + dt/2 C the step is u_free = A_u u_k + A_f (f0 + f1
t_M - K q_M - w_a W^c - w_t T^c), gamma_free = W^T u_free, u_{k+1} = u_free + B^-1 W Lambda, with
A_u = B^-1 (M - dt/2 C) and A_f = dt B^-1. The caller prepares these once per step size
(`integrator.step_operators`) in compressed sparse form, on one of two paths. Block path
(``factor`` None: B splits into small blocks, the built-in models and rigs without Kelvin-Voigt
damping): A_u and A_f K on the union of their patterns (``step_rows``), A_f f0, A_f f1, A_f w_a,
A_f w_t as the columns of ``free_forces``, B^-1 W by rows (``AW_rows``). Factorised path
(``factor`` the arrays of `integrator.LaneFactor`, P B P^T = L D U: B couples many DOFs, rigs
with Kelvin-Voigt damping, whose B^-1 is dense): the kernel's vectors are in the factor's order
P (two interleaved lanes of chains, then the separators, zero padding; factor[0] gives each
DOF's index for the records), and the caller gives W's columns, C and the force vectors in it
too; the right-hand side X u_k - dt K q_M + dt (f0 + f1 t_M - w_a W^c - w_t T^c), X = M - dt/2
C, is a 3-point stencil down the lanes plus the few entries at the separators (contiguous
loops, no gathers), substituted through the factor (`_forward`, `_backward`: the two lanes'
recursions side by side, carries in registers); B^-1 W Lambda is a second substitution of W
Lambda; ``step_rows`` and ``AW_rows`` (no entries) and ``free_forces`` (zeros) are unused.
Where the factor orders all of W's DOFs last (its tail, factor[2] rows > 0: the vertical rig's
bit), only those rows of u_free are substituted back before the laws, L^-1 W Lambda (nonzero
only in the tail) is added to the forward result, and one back substitution gives u_{k+1}: one
forward and one back substitution per step. Both: W by columns
(``W_columns``; they also give U_b = w_a^T q, Phi_b = w_t^T q and the stop's travel) and C by
rows (``C_rows``, the work of the damping); each is a tuple (start, index, values) of
`integrator.SparseRows` with unsigned indices. A rig's matrices
have O(n) entries (diagonal M in physical coordinates but for the AST's 3 x 3 block, K and the
Kelvin-Voigt part of C tridiagonal per chain, L, D and U about 3 entries per row), so a step costs
O(n) for n degrees of freedom, the laws aside. On the block path every sum runs over the stored
entries of its row in ascending column order, the order of the dense products this replaced, and
a skipped entry is an exact zero, so the records are those of the dense computation
(tests/test_kernel_sparse.py; the built-in 2- and 3-DOF models store every nonzero of their small
dense matrices and run as fast as with the dense loops); the factorised path agrees with it to
round-off. Like ``stop_data``, ``factor`` None prunes the factorised branches at compile time.

Columns of W: 0 = wearflat axial (also the direction of W^c, its transpose gives the bit axial
position U_b), 1 = wearflat torque (direction of T^c, gives Phi_b), then one pair of columns per
isotropic Coulomb disc (axial, tangential), and last, where the model has one, the AST's stop
law (column STOP_COLUMN of ``stop_data``; its transpose gives the tool's travel x = w_s^T q,
docs/theory.md §4, docs/rigs.md).

Stop law (Moreau's sweeping process with Newton's impact law; Moreau 1988, Glocker 2001, Acary &
Brogliato 2008): the travel has the stops x >= x_closed (STOP_LOWER) and x <= x_open
(STOP_UPPER; the caller shifts both inwards by a round-off slack, `integrator.STOP_GAP_SLACK`).
A stop is active in a step when its gap at the midpoint, x_M - x_closed or x_open - x_M, is <= 0;
then gamma_{k+1} + e gamma_k >= 0 ⊥ Lambda >= 0 on the closed side (the mirror image on the
open side, e = STOP_RESTITUTION) is imposed on the end-of-step travel velocity (`solve_stop`), as
one more exact 1-D block of the block Gauss-Seidel, with its certificate (`stop_residual`, in
units of STOP_SCALE [N s]); its work enters the law work like every law's. Without a stop (the
built-in models, rigs with unlimited stroke) ``stop_data`` is None: numba prunes every
``stop_data is not None`` branch (and `solve_laws`'s ``stop is not None`` ones) at compile time, so
those models run the step loop they ran before the stop law existed.

Per-step solver (docs/theory.md §4.1). The laws are grouped into blocks that are solved exactly:
the *bit block* holds the wearflat pair and, where the model has one, the disc whose two columns
are parallel to the wearflat's (the benchmark's stabilizer, the AST's friction below the tool);
every other disc is a block of its own. The bit block is solved by enumerating its nine velocity
states (each of U_b', Phi_b' positive, negative or zero); inside a state everything is a linear
solve or, for a sliding disc, the disc's secular equation (`solve_disc`). The Delassus matrix of
the bit block is singular when the bit sticks (wearflat and disc push along the same directions),
and the split of the unique total impulse is then fixed by a stated rule, applied exactly: the
wearflat carries all it can and the disc the least it must (`_stick_split`). Blocks acting on
different directions are coupled by block Gauss-Seidel (`solve_laws`); each block is exact for
the others' current impulses and has a positive definite diagonal block, which is what the
iteration needs (not a non-singular Delassus matrix); laws acting along the same directions belong
in one block. The sweeps start from the last step's impulses and Newton shifts, extrapolated
from the last three steps where the discs slide (`extrapolate_warm_start`). Discs of radius 0
carry no impulse and get no work; with no disc off the bit that
has a bound (the headline cases), the step loop solves the bit block itself (`solve_bit`, or
`solve_wearflat` while the disc on the bit has no bound) and computes only the bit block's
columns of gamma = gamma_free + G Lambda.

Certificate: after every solve the kernel evaluates the natural-map residual of every law in
that law's own units (`law_residual`; inline in the step loop as `wearflat_residual` and
`disc_residual`, skipping discs of radius 0, whose impulse is exactly 0); a step whose largest
residual exceeds the certificate tolerance is counted as uncertified, whatever the iteration
did. The largest residual, the iterations per step (sum and maximum), the steps that hit the
sweep cap and the disc Newton iterations that hit their cap are counted as well. The kernel also
accumulates the exact discrete work of each force term (docs/theory.md §4.2), and everything it
carries from step to step lives in the caller's arrays, so a trajectory does not depend on how
it is cut into calls.

State named once: the integer slots I_*, the float slots R_*, the settings S_*, the running
integrals A_* and the rows P_* of the per-step problem below are the only place their positions
are defined; `channel_offsets` gives the columns of a record row. Speed notes: no allocation
inside the step loop, unsigned indices in the sparse products (a signed index costs numba's
wraparound test for negative indices on every access, a third of a small product's time), the
product with B^-1 W by rows in the loop that updates q (by columns, in a loop of its own, the
headline steps cost 5-10 ns more), and few per-step calls with array arguments (numba counts a
reference to every array argument of a call that the compiler does not inline, two atomic
updates each: that was most of the step's cost): the step
loop calls scalar functions, small array functions that get inlined (`_delayed_bit_position`,
`local_velocities`, `_trim_history`, `extrapolate_warm_start`), `solve_laws`, which takes its
per-step problem in one array, and `_add_work` (only with the work integrals on); nor does the
loop rebind an array (the delay-history ring grows between passes of the loop, `_grow_history`).
Constants of a call (which blocks have work, the bit block's Delassus entries, the slacks in and
out of contact) are computed once per `advance`. The delay lookup walks a pointer through the
ring buffer (amortised O(1)); the previous active state of the bit block is tried first.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# Active states of the wearflat pair (= velocity states of the bit block) -------------------------
AXIAL_FULL, AXIAL_FREE, AXIAL_STICK = 0, 1, 2  # lambda_ba = -W_f | 0 | interior (U_b' = 0)
TORQUE_SLIP_FORWARD, TORQUE_SLIP_BACKWARD, TORQUE_STICK = 0, 1, 2  # eq. (12)

# Run status codes returned by `advance`.
RUN_OK, RUN_DIVERGED = 0, 1

# Integer state slots (``int_state``): history ring (head, tail, lookup pointer), the active state
# of the bit block, and the counters.
(
    I_HEAD,
    I_TAIL,
    I_PTR,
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
) = range(16)
N_INT_STATE = 16

# Float state slots (``real_state``): the largest certificate residual seen, then one Newton shift
# per disc (warm starts carried from step to step and from call to call), then the local
# velocities gamma = W^T u of the last step (n_laws of them, for the discrete work of the laws),
# then the impulses Lambda_{k-1}, Lambda_{k-2} of the two steps before the last (2 n_laws) and the
# Newton shifts s_{k-1}, s_{k-2} (2 n_discs), from which the block Gauss-Seidel's warm start is
# extrapolated (`extrapolate_warm_start`).
R_MAX_RESIDUAL, R_SHIFTS = 0, 1


@njit(cache=True, error_model="numpy")
def real_state_size(n_discs, n_laws):
    """Length of ``real_state``; the gamma slots start at R_SHIFTS + n_discs, the previous
    impulses (Lambda_{k-1}, then Lambda_{k-2}) at R_SHIFTS + n_discs + n_laws, the previous
    shifts (s_{k-1}, then s_{k-2}) at R_SHIFTS + n_discs + 3 n_laws."""
    return R_SHIFTS + 3 * n_discs + 3 * n_laws


# Scalar inputs (float array ``settings``).
(
    S_DT,
    S_W_F,
    S_ARM,
    S_K_CUT,
    S_K_TORQUE,
    S_BLADE_ANGLE,
    S_TOL,
    S_MAX_ITER,
    S_STICK_SPEED,
    S_BACKWARD_SPEED,
    S_CERTIFICATE_TOL,
    S_BIT_DISC,
    S_RATIO_A,
    S_RATIO_T,
    S_WORK_INTEGRALS,
) = range(15)
N_SETTINGS = 15

# The stop law's data (float array ``stop_data`` of `advance`, None for a model without a stop): its
# column of W, the travel limits [m] (x >= lower, x <= upper; +-inf for none), Newton's
# restitution coefficient e and the stop's impulse scale [N s] (certificate and iteration units).
STOP_COLUMN, STOP_LOWER, STOP_UPPER, STOP_RESTITUTION, STOP_SCALE = range(5)
N_STOP_DATA = 5

# Running integrals (``acc``), written into every record row: W^c dt, T^c dt, stick time, counts of
# bouncing / backward / history-miss / uncertified steps, the exact discrete work of each force term
# (weight f0, top drive, viscous damping, cutting, set-valued laws; docs/theory.md §4.2), then the
# impulses Lambda of the n_laws laws.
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

# Rows of the per-step problem of `solve_laws` (``problem``, (P_G + 2 m + 1) x m, made by
# `laws_problem`): the free local velocities, the impulses Lambda (warm start in, solution out),
# the law data (disc d's bound [N s] in column 2 + 2 d, its Newton shift of `solve_disc` in
# column 3 + 2 d; the stop's side sigma of this step in column P_STOP_SIDE and its impact target
# e gamma_k in column P_STOP_TARGET, see `solve_stop`), then the m rows of the Delassus matrix G,
# then G's pattern: in row P_G + m + i the columns where G's row i or the other row of its pair
# is nonzero (ascending, as floats, exact), in row P_G + 2 m their count per row. One array,
# because every array argument of a compiled call costs reference counting on every call.
P_FREE, P_LAMBDA, P_DISCS, P_G = range(4)
P_STOP_SIDE, P_STOP_TARGET = 0, 1  # columns of row P_DISCS that the wearflat pair leaves unused

#: Newton iterations of one disc solve before it counts as capped (quadratic convergence needs < 10)
DISC_NEWTON_CAP = 60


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


@njit(cache=True, error_model="numpy")
def prox_interval(x, lower, upper):
    """Proximal point (projection) onto the interval [lower, upper]."""
    if x < lower:
        return lower
    if x > upper:
        return upper
    return x


@njit(cache=True, error_model="numpy")
def vector_norm(x, y):
    """|(x, y)|: sqrt(x^2 + y^2) where the squares neither overflow nor underflow, else
    math.hypot (which is safe everywhere but about twice as slow)."""
    norm2 = x * x + y * y
    if 1e-290 < norm2 < 1e290:
        return math.sqrt(norm2)
    return math.hypot(x, y)


@njit(cache=True, error_model="numpy")
def prox_disc(x, y, bound):
    """Proximal point (projection) of (x, y) onto the disc of radius ``bound``."""
    norm = vector_norm(x, y)
    if norm <= bound:
        return x, y
    scale = bound / norm
    return x * scale, y * scale


@njit(cache=True, error_model="numpy")
def residual_factors(G, wearflat_scale, arm, disc_bounds):
    """Constant factors of `law_residual` for one Delassus matrix: r_i = 1 / G_ii per law
    (1 / max of the two diagonal entries for a disc, in both of its slots) and the inverse
    impulse scale of each law, 1 / (W_f dt), 1 / (arm W_f dt), 1 / bound per disc (0 for a disc
    of radius 0, whose impulse the solver sets to 0). Returns (r, inverse scales)."""
    m = G.shape[0]
    r = np.empty(m)
    inv_scale = np.empty(2 + disc_bounds.shape[0])
    r[0] = 1.0 / G[0, 0]
    r[1] = 1.0 / G[1, 1]
    inv_scale[0] = 1.0 / wearflat_scale
    inv_scale[1] = 1.0 / (arm * wearflat_scale)
    for d in range(disc_bounds.shape[0]):
        i = 2 + 2 * d
        r[i] = r[i + 1] = 1.0 / max(G[i, i], G[i + 1, i + 1])
        inv_scale[2 + d] = 1.0 / disc_bounds[d] if disc_bounds[d] > 0.0 else 0.0
    return r, inv_scale


@njit(cache=True, error_model="numpy")
def wearflat_residual(lam_a, lam_t, gamma_a, gamma_t, r_a, r_t, inv_a, inv_t, bound, arm):
    """Natural-map residual of the wearflat pair (eqs. 16, 17) in its own units: the larger of
    |Lambda_a - prox(Lambda_a - r_a gamma_a)| inv_a and the same for the torque impulse, whose
    interval C_t depends on Lambda_a (eq. 13); see `law_residual`."""
    pa = prox_interval(lam_a - r_a * gamma_a, -bound, 0.0)  # eq. (16)
    res = abs(lam_a - pa) * inv_a
    bound_t = -arm * lam_a  # C_t depends on lambda_ba, eq. (13)
    pt = prox_interval(lam_t - r_t * gamma_t, -bound_t, bound_t)  # eq. (17)
    return max(res, abs(lam_t - pt) * inv_t)


@njit(cache=True, error_model="numpy")
def disc_residual(lam_x, lam_y, gamma_x, gamma_y, r, inv, bound):
    """Natural-map residual of one isotropic Coulomb disc (eq. 26) of radius ``bound`` > 0 in
    its own units (``inv`` = 1 / bound); see `law_residual`."""
    px, py = prox_disc(lam_x - r * gamma_x, lam_y - r * gamma_y, bound)
    dx = lam_x - px
    dy = lam_y - py
    return math.sqrt(dx * dx + dy * dy) * inv


@njit(cache=True, error_model="numpy")
def solve_stop(g, G_ss, side, target):
    """Exact solution of an active stop (Newton's impact law, docs/theory.md §4) for the end-of-step
    travel velocity gamma = g + G_ss Lambda: on the closed side (``side`` = +1, gap x - x_closed
    <= 0 at the midpoint) gamma + e gamma_k >= 0 ⊥ Lambda >= 0, on the open side (``side`` = -1)
    the mirror image gamma + e gamma_k <= 0 ⊥ Lambda <= 0; ``target`` = e gamma_k. Returns
    Lambda = side max(0, -side (g + e gamma_k) / G_ss)."""
    return side * max(0.0, -side * (g + target) / G_ss)


@njit(cache=True, error_model="numpy")
def stop_residual(lam, gamma, r, inv, side, target):
    """Natural-map residual of an active stop in its own units (``inv`` = 1 / its impulse scale):
    |Lambda - side max(0, side (Lambda - r (gamma + e gamma_k)))| inv with r = 1 / G_ss, zero
    exactly when the impact law of `solve_stop` holds (an inactive stop carries Lambda = 0 and
    is not evaluated)."""
    return abs(lam - side * max(0.0, side * (lam - r * (gamma + target)))) * inv


@njit(cache=True, error_model="numpy")
def law_residual(lam, gamma, r, inv_scale, wearflat_bound, arm, disc_bounds):
    """Certificate of one step: the largest natural-map residual of the laws (eqs. 16, 17, 26),
    each divided by that law's own impulse scale s_i,

        |Lambda_i - prox_{C_i}(Lambda_i - r_i gamma_i)| / s_i,     r_i = 1 / G_ii,

    with s = W_f dt for the wearflat axial impulse [N s], arm W_f dt for the wearflat torque
    impulse [N m s] and the bound for each disc [N s] (W_f dt also while the bit bounces and
    ``wearflat_bound`` is 0); r and 1/s come from `residual_factors`. r_i turns the law's
    velocity into the impulse that would cancel it, so velocities are measured in the same
    units. Zero exactly when every inclusion holds; dimensionless. Discs of radius 0 are skipped:
    the solver sets their impulse to exactly 0, which satisfies their law for any velocity.
    `advance` evaluates the same two parts (`wearflat_residual`, `disc_residual`) inline."""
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


@njit(cache=True, error_model="numpy")
def _wearflat_candidate(state_a, state_t, ga, gt, Gaa, Gat, Gta, Gtt, bound, arm):
    """Impulses (x, y) of the wearflat pair for one active state; feasibility is checked by the
    caller. Returns (x, y, ok) with ok False when the state's linear system is singular."""
    if state_a == AXIAL_FREE:
        return 0.0, 0.0, True
    if state_a == AXIAL_FULL:
        x = -bound
        if state_t == TORQUE_SLIP_FORWARD:
            return x, arm * x, True
        if state_t == TORQUE_SLIP_BACKWARD:
            return x, -arm * x, True
        if Gtt <= 0.0:
            return 0.0, 0.0, False
        return x, -(gt + Gta * x) / Gtt, True
    # axial stick: U_b' = 0
    if state_t in (TORQUE_SLIP_FORWARD, TORQUE_SLIP_BACKWARD):
        slope = arm if state_t == TORQUE_SLIP_FORWARD else -arm
        denominator = Gaa + Gat * slope
        if denominator == 0.0:
            return 0.0, 0.0, False
        x = -ga / denominator
        return x, slope * x, True
    det = Gaa * Gtt - Gat * Gta
    if det == 0.0:
        return 0.0, 0.0, False
    x = (-ga * Gtt + gt * Gat) / det
    y = (-gt * Gaa + ga * Gta) / det
    return x, y, True


@njit(cache=True, error_model="numpy")
def _wearflat_feasible(
    state_a, state_t, x, y, ga, gt, Gaa, Gat, Gta, Gtt, bound, arm, slack_v, slack_f
):
    va = ga + Gaa * x + Gat * y
    vt = gt + Gta * x + Gtt * y
    if state_a == AXIAL_FULL:
        if va < -slack_v:
            return False
    elif state_a == AXIAL_FREE:
        return va <= slack_v
    elif x < -bound - slack_f or x > slack_f:
        return False
    limit = -arm * x
    if state_t == TORQUE_SLIP_FORWARD:
        return vt >= -slack_v
    if state_t == TORQUE_SLIP_BACKWARD:
        return vt <= slack_v
    return abs(y) <= limit + slack_f


@njit(cache=True, error_model="numpy")
def solve_wearflat(ga, gt, Gaa, Gat, Gta, Gtt, bound, arm, state_a, state_t, slack_v, slack_f):
    """Exact active-set solution of the coupled wearflat laws (9) and (12) for the local problem
    v_a = ga + Gaa x + Gat y, v_t = gt + Gta x + Gtt y (x = Lambda_ba, y = Lambda_bt).

    The previous active state is tried first, then all nine states. Returns
    (x, y, state_a, state_t, found)."""
    x, y, ok = _wearflat_candidate(state_a, state_t, ga, gt, Gaa, Gat, Gta, Gtt, bound, arm)
    if ok and _wearflat_feasible(
        state_a, state_t, x, y, ga, gt, Gaa, Gat, Gta, Gtt, bound, arm, slack_v, slack_f
    ):
        return x, y, state_a, state_t, True
    for sa in range(3):
        for st in range(3):
            if sa == AXIAL_FREE and st > 0:
                continue
            x, y, ok = _wearflat_candidate(sa, st, ga, gt, Gaa, Gat, Gta, Gtt, bound, arm)
            if ok and _wearflat_feasible(
                sa, st, x, y, ga, gt, Gaa, Gat, Gta, Gtt, bound, arm, slack_v, slack_f
            ):
                return x, y, sa, st, True
    return x, y, state_a, state_t, False


@njit(cache=True, error_model="numpy")
def _nearest_on_segment(px, py, ax, ay, bx, by):
    """Point of the segment [a, b] nearest to p, and its squared distance."""
    ex = bx - ax
    ey = by - ay
    length2 = ex * ex + ey * ey
    t = 0.0
    if length2 > 0.0:
        t = min(max(((px - ax) * ex + (py - ay) * ey) / length2, 0.0), 1.0)
    zx = ax + t * ex
    zy = ay + t * ey
    return zx, zy, (px - zx) ** 2 + (py - zy) ** 2


@njit(cache=True, error_model="numpy")
def _stick_split(Pa, Pt, bound, arm, ratio_a, ratio_t):
    """Tie-break of the bit block at rest: the wearflat impulse (x, y) that leaves the disc the
    smallest impulse (xi, eta) = ((Pa - x) / ratio_a, (Pt - y) / ratio_t) for the total impulse
    (Pa, Pt), i.e. the wearflat carries all it can ("wearflat first").

    The wearflat set of eqs. (13), (16) is the triangle x in [-bound, 0], |y| <= -arm x; (x, y) is
    the projection of P onto it in the metric diag(1/ratio_a^2, 1/ratio_t^2) (unique: the triangle
    is convex and the metric strictly convex), computed exactly as P itself when P lies in the
    triangle, else the nearest of the projections onto its three edges."""
    if -bound <= Pa <= 0.0 and abs(Pt) <= -arm * Pa:
        return Pa, Pt
    px = Pa / ratio_a  # scaled coordinates: the metric becomes Euclidean
    py = Pt / ratio_t
    cx = -bound / ratio_a
    cy = arm * bound / ratio_t
    x1, y1, d1 = _nearest_on_segment(px, py, 0.0, 0.0, cx, cy)
    x2, y2, d2 = _nearest_on_segment(px, py, 0.0, 0.0, cx, -cy)
    x3, y3, d3 = _nearest_on_segment(px, py, cx, cy, cx, -cy)
    if d2 < d1:
        x1, y1, d1 = x2, y2, d2
    if d3 < d1:
        x1, y1 = x3, y3
    return x1 * ratio_a, y1 * ratio_t


@njit(cache=True, error_model="numpy")
def _bit_state(
    state_a,
    state_t,
    ga,
    gt,
    Haa,
    Hat,
    Hta,
    Htt,
    bound,
    arm,
    disc_bound,
    ratio_a,
    ratio_t,
    shift,
    slack_v,
    slack_f,
):
    """Impulses of the bit block (wearflat x = Lambda_ba, y = Lambda_bt and the disc on the bit
    (xi, eta)) in one velocity state, for v = g + H P with the total impulse
    P = (x + ratio_a xi, y + ratio_t eta) along the wearflat's directions.

    The velocity state fixes every impulse up to a linear solve or the disc's secular equation:
    a sliding bit fixes the wearflat (eqs. 9, 12) and the disc's direction (eq. 25); a bit at rest
    (both stick) gets P = -H^-1 g, split by `_stick_split`. Returns
    (x, y, xi, eta, shift, capped, consistent): ``consistent`` says that the state's own
    inequalities hold (to the slacks). A sliding state whose velocity comes out zero is not
    consistent: a bit at rest is the stick state, with its split."""
    capped = False
    x = 0.0
    y = 0.0
    xi = 0.0
    eta = 0.0
    if state_a == AXIAL_STICK and state_t == TORQUE_STICK:  # at rest: v = 0
        det = Haa * Htt - Hat * Hta
        if det == 0.0:
            return x, y, xi, eta, shift, capped, False
        Pa = (-ga * Htt + gt * Hat) / det
        Pt = (-gt * Haa + ga * Hta) / det
        x, y = _stick_split(Pa, Pt, bound, arm, ratio_a, ratio_t)
        xi = (Pa - x) / ratio_a
        eta = (Pt - y) / ratio_t
        return x, y, xi, eta, shift, capped, vector_norm(xi, eta) <= disc_bound + slack_f
    if state_a == AXIAL_STICK:  # U_b' = 0, Phi_b' of sign s: disc slides tangentially
        s = 1.0 if state_t == TORQUE_SLIP_FORWARD else -1.0
        eta = -s * disc_bound
        denominator = Haa + s * arm * Hat
        if denominator == 0.0:
            return x, y, xi, eta, shift, capped, False
        x = (-ga + s * Hat * ratio_t * disc_bound) / denominator
        y = s * arm * x
        if x < -bound - slack_f or x > slack_f:
            return x, y, xi, eta, shift, capped, False
    elif state_t == TORQUE_STICK and state_a == AXIAL_FULL:  # Phi_b' = 0, U_b' > 0
        x = -bound
        xi = -disc_bound
        Pa = x + ratio_a * xi
        if Htt <= 0.0:
            return x, y, xi, eta, shift, capped, False
        y = -(gt + Hta * Pa) / Htt
        if abs(y) > arm * bound + slack_f:
            return x, y, xi, eta, shift, capped, False
    else:  # sliding bit (or lifting off): wearflat fixed, disc from its secular equation
        if state_a == AXIAL_FULL:
            x = -bound
            y = arm * x if state_t == TORQUE_SLIP_FORWARD else -arm * x
        ha = ratio_a * (ga + Haa * x + Hat * y)
        ht = ratio_t * (gt + Hta * x + Htt * y)
        xi, eta, shift, capped = solve_disc(
            ha,
            ht,
            ratio_a * ratio_a * Haa,
            ratio_a * ratio_t * Hat,
            ratio_t * ratio_a * Hta,
            ratio_t * ratio_t * Htt,
            disc_bound,
            shift,
        )
    Pa = x + ratio_a * xi
    Pt = y + ratio_t * eta
    va = ga + Haa * Pa + Hat * Pt
    vt = gt + Hta * Pa + Htt * Pt
    if abs(va) <= slack_v and abs(vt) <= slack_v:
        return x, y, xi, eta, shift, capped, False  # at rest: the stick state decides
    if state_a == AXIAL_FULL:
        ok = va >= -slack_v
    elif state_a == AXIAL_FREE:
        return x, y, xi, eta, shift, capped, va <= slack_v
    else:
        ok = True
    if state_t == TORQUE_SLIP_FORWARD:
        ok = ok and vt >= -slack_v
    elif state_t == TORQUE_SLIP_BACKWARD:
        ok = ok and vt <= slack_v
    return x, y, xi, eta, shift, capped, ok


@njit(cache=True, error_model="numpy")
def solve_bit(
    ga,
    gt,
    Haa,
    Hat,
    Hta,
    Htt,
    bound,
    arm,
    disc_bound,
    ratio_a,
    ratio_t,
    state_a,
    state_t,
    shift,
    slack_v,
    slack_f,
):
    """Exact solution of the bit block: the wearflat laws (9), (12) and the disc (25) of radius
    ``disc_bound`` > 0 acting along the same directions (its columns are ratio_a, ratio_t times the
    wearflat's), for v = g + H P (H = the wearflat pair's 2 x 2 Delassus block).

    The nine velocity states of the bit (`_bit_state`) are tried: the previous step's state
    first, then the fixed order (FULL, FREE, STICK) x (FORWARD, BACKWARD, STICK), the order of
    `solve_wearflat`, which is this solver without a disc. Where several states are consistent
    (the non-associated wearflat law can admit more than one), the first one tried is taken.
    Returns (x, y, xi, eta, state_a, state_t, shift, newton caps, found)."""
    caps = 0
    x = y = xi = eta = 0.0
    for k in range(10):  # k = 0: the previous state; then the nine states in a fixed order
        if k == 0:
            sa, st = state_a, state_t
        else:
            sa, st = (k - 1) // 3, (k - 1) % 3
            if (sa == AXIAL_FREE and st > 0) or (sa == state_a and st == state_t):
                continue
        x, y, xi, eta, shift, capped, ok = _bit_state(
            sa,
            st,
            ga,
            gt,
            Haa,
            Hat,
            Hta,
            Htt,
            bound,
            arm,
            disc_bound,
            ratio_a,
            ratio_t,
            shift,
            slack_v,
            slack_f,
        )
        caps += capped
        if ok:
            return x, y, xi, eta, sa, st, shift, caps, True
    return x, y, xi, eta, state_a, state_t, shift, caps, False


@njit(cache=True, error_model="numpy")
def velocity_slack(gamma_a, gamma_t):
    """Slack of the exact block solves' velocity inequalities: 1e-12 of the wearflat pair's free
    local velocities (plus 1e-3)."""
    return 1e-12 * (abs(gamma_a) + abs(gamma_t) + 1e-3)


@njit(cache=True, error_model="numpy", inline="always")
def force_slack(wearflat_bound, problem):
    """Slack of the exact block solves' impulse inequalities: 1e-12 of the largest bound (the
    disc bounds are in row P_DISCS of ``problem``, see `solve_laws`)."""
    scale = max(wearflat_bound, 1e-300)
    for i in range(2, problem.shape[1], 2):
        scale = max(scale, problem[P_DISCS, i])
    return 1e-12 * scale


@njit(cache=True, error_model="numpy")
def laws_problem(G):
    """The per-step problem array of `solve_laws` for the Delassus matrix G (rows P_*): zero but
    for G and its pattern: for each row, the columns in ascending order where G is nonzero in
    that row's pair of rows (the wearflat pair 0, 1, disc d's 2 + 2 d, 3 + 2 d; the stop's row
    alone), which the block solves and `local_velocities` sum over for both rows of the pair at
    once, in the order of the dense sums (the other row's zero entries there add exact zeros).
    A law couples only to the laws at its own nodes (the wearflat pair and the disc on the bit,
    a contact disc, the AST's block), so that a sweep costs O(m) for m laws along a well; a full
    row (count m, the built-in models) is summed without looking its columns up."""
    m = G.shape[0]
    problem = np.zeros((P_G + 2 * m + 1, m))
    problem[P_G : P_G + m] = G
    for i in range(0, m, 2):
        last = min(i + 1, m - 1)  # the pair's second row (the stop's row has none)
        count = 0
        for j in range(m):
            if G[i, j] != 0.0 or G[last, j] != 0.0:
                problem[P_G + m + i, count] = j
                problem[P_G + m + last, count] = j
                count += 1
        problem[P_G + 2 * m, i] = count
        problem[P_G + 2 * m, last] = count
    return problem


@njit(cache=True, error_model="numpy")
def local_velocities(problem, gamma):
    """gamma = gamma_free + G Lambda from the per-step problem (`laws_problem`), the end-of-step
    local velocities (zero impulses skipped: no work for the laws that carry none)."""
    m = gamma.shape[0]
    for i in range(0, m, 2):  # a pair of rows at a time, over their pattern (`laws_problem`)
        pair = i + 1 < m
        acc = problem[P_FREE, i]
        acc_pair = problem[P_FREE, i + 1] if pair else 0.0
        count = int(problem[P_G + 2 * m, i])
        for p in range(count):
            j = p if count == m else int(problem[P_G + m + i, p])
            if problem[P_LAMBDA, j] != 0.0:
                acc += problem[P_G + i, j] * problem[P_LAMBDA, j]
                if pair:
                    acc_pair += problem[P_G + i + 1, j] * problem[P_LAMBDA, j]
        gamma[i] = acc
        if pair:
            gamma[i + 1] = acc_pair


@njit(cache=True, error_model="numpy", inline="always")
def extrapolate_warm_start(problem, history, bounds, bit_disc, bit_shift):
    """Warm start of the block Gauss-Seidel (`solve_laws`) extrapolated from the last three
    steps, for every disc that slid in all three (its Newton shift s > 0):
    3 (Lambda_k - Lambda_{k-1}) + Lambda_{k-2} for the impulses of a disc off the bit (row
    P_LAMBDA of ``problem`` holds Lambda_k; the bit block's own warm start does not enter its
    exact solve) and 3 (s_k - s_{k-1}) + s_{k-2} for the shift of every disc (row P_DISCS; the
    bit disc's s_k is ``bit_shift``). Both change smoothly while a disc slides, so the sweeps and
    the Newton iterations start O(dt^3) off, not O(dt); across a stick-slip transition the
    extrapolation would be worse than none (far off, the sweeps can wander), so it is not used
    there. The fixed point, the stopping rule and the certificate are those of any warm start.
    ``history`` (Lambda_{k-1}, Lambda_{k-2} of the m laws, then s_{k-1}, s_{k-2} of the discs)
    is shifted by one step; ``bounds`` are the discs' bounds [N s]."""
    m = problem.shape[1]
    n_discs = bounds.shape[0]
    for d in range(n_discs):
        if bounds[d] > 0.0:
            s_k = bit_shift if d == bit_disc else problem[P_DISCS, 3 + 2 * d]
            s_1 = history[2 * m + d]
            s_2 = history[2 * m + n_discs + d]
            sliding = s_k > 0.0 and s_1 > 0.0 and s_2 > 0.0
            if d != bit_disc:
                for i in range(2 + 2 * d, 4 + 2 * d):
                    value = problem[P_LAMBDA, i]
                    last = history[i]
                    if sliding:
                        problem[P_LAMBDA, i] = 3.0 * (value - last) + history[m + i]
                    history[m + i] = last
                    history[i] = value
            problem[P_DISCS, 3 + 2 * d] = (
                max(3.0 * (s_k - s_1) + s_2, 0.5 * s_k) if sliding else s_k
            )  # (s stays > 0, as in Newton)
            history[2 * m + n_discs + d] = s_1
            history[2 * m + d] = s_k


@njit(cache=True, error_model="numpy")
def solve_laws(
    problem,
    wearflat_bound,
    wearflat_scale,
    arm,
    bit_disc,
    ratio_a,
    ratio_t,
    tol,
    max_iter,
    state_a,
    state_t,
    stop=None,
    stop_scale=1.0,
):
    """Solve all set-valued laws of one step together: find Lambda with gamma = gamma_free +
    G Lambda satisfying (9), (12) and (25) for every disc and the impact law of the stop
    (docs/theory.md §4.1).

    Blocks, each solved exactly: the bit block (`solve_bit`: the wearflat pair plus disc
    ``bit_disc``, the disc whose columns are ratio_a, ratio_t times the wearflat's; -1 for none;
    `solve_wearflat` while that disc has no bound) and every other disc with a positive bound
    (`solve_disc`). With no other disc the bit block is the whole problem: one exact solve (the
    step loop of `advance` then calls the block solve itself, with scalars only). Otherwise block
    Gauss-Seidel, warm-started from the previous step (extrapolated by the caller,
    `extrapolate_warm_start`): it stops once every block has been solved,
    since the last change larger than ``tol`` in that block's own units (wearflat axial impulse /
    W_f dt = ``wearflat_scale``, torque impulse / (arm W_f dt), disc impulse / its bound), without
    changing (every block is then exact for the others' current impulses), or after ``max_iter``
    sweeps. Whether the result solves the laws is judged afterwards by the certificate
    (`law_residual`), not by this stopping rule. (state_a, state_t) is the bit block's previous
    active state. Returns (sweeps, capped, state_a, state_t, newton caps): capped is True when
    ``max_iter`` sweeps ended it.

    The problem comes in one array, ``problem`` (rows P_*): gamma_free, Lambda (warm start in,
    solution out; gamma then follows from `local_velocities`), each disc's bound and Newton
    shift (warm start in, updated out), G and its pattern (`laws_problem`: the sums over the
    other blocks' impulses run over the nonzero entries only, O(m) per sweep along a well).
    ``stop`` is the column of the AST's stop law (None: no stop; numba prunes its branches at
    compile time); while it is active this step (row P_DISCS, column P_STOP_SIDE nonzero) it is
    a 1-D block of its own (`solve_stop`), whose changes count in units of ``stop_scale`` [N s];
    an inactive stop's impulse is 0."""
    m = problem.shape[1]
    n_discs = (m - 2) // 2  # (a stop column, the last, does not change this count)
    columns = P_G + m  # row of the nonzero columns of G's rows i and its pair: columns + i
    counts = P_G + 2 * m  # their number, column i
    slack_v = velocity_slack(problem[P_FREE, 0], problem[P_FREE, 1])
    slack_f = force_slack(wearflat_bound, problem)
    inv_a = 1.0 / wearflat_scale  # the units of `residual_factors`
    inv_t = 1.0 / (arm * wearflat_scale)
    bit_bound = problem[P_DISCS, 2 + 2 * bit_disc] if bit_disc >= 0 else 0.0
    bi = 2 + 2 * bit_disc  # the bit disc's first column (when there is one)
    others = 0
    for d in range(n_discs):
        if problem[P_DISCS, 2 + 2 * d] <= 0.0:
            problem[P_LAMBDA, 2 + 2 * d] = 0.0
            problem[P_LAMBDA, 3 + 2 * d] = 0.0
        elif d != bit_disc:
            others += 1
    side = 0.0
    if stop is not None:
        side = problem[P_DISCS, P_STOP_SIDE]
        if side != 0.0:
            others += 1
        else:
            problem[P_LAMBDA, stop] = 0.0
    shift = problem[P_DISCS, 3 + 2 * bit_disc] if bit_disc >= 0 else 0.0
    newton_caps = 0
    sweeps = 0
    capped = False
    unchanged = 0  # consecutive block solves that changed their impulses by at most tol
    while True:
        sweeps += 1
        # bit block, exact, for the velocities the other blocks leave: g = gamma_free + sum
        ga = problem[P_FREE, 0]
        gt = problem[P_FREE, 1]
        if others > 0:
            count = int(problem[counts, 0])
            for p in range(count):
                j = p if count == m else int(problem[columns, p])
                if j >= 2 and (bit_disc < 0 or (j != bi and j != bi + 1)):
                    ga += problem[P_G, j] * problem[P_LAMBDA, j]
                    gt += problem[P_G + 1, j] * problem[P_LAMBDA, j]
        if bit_bound > 0.0:
            x, y, xi, eta, sa, st, shift, caps, found = solve_bit(
                ga,
                gt,
                problem[P_G, 0],
                problem[P_G, 1],
                problem[P_G + 1, 0],
                problem[P_G + 1, 1],
                wearflat_bound,
                arm,
                bit_bound,
                ratio_a,
                ratio_t,
                state_a,
                state_t,
                shift,
                slack_v,
                slack_f,
            )
            newton_caps += caps
        else:  # no disc on the bit: the wearflat pair alone
            x, y, sa, st, found = solve_wearflat(
                ga,
                gt,
                problem[P_G, 0],
                problem[P_G, 1],
                problem[P_G + 1, 0],
                problem[P_G + 1, 1],
                wearflat_bound,
                arm,
                state_a,
                state_t,
                slack_v,
                slack_f,
            )
            xi = eta = 0.0
        if not found:
            break  # no consistent state for the others' impulses: the certificate says so
        state_a = sa
        state_t = st
        change = max(abs(x - problem[P_LAMBDA, 0]) * inv_a, abs(y - problem[P_LAMBDA, 1]) * inv_t)
        problem[P_LAMBDA, 0] = x
        problem[P_LAMBDA, 1] = y
        if bit_bound > 0.0:
            inv = 1.0 / bit_bound
            change = max(
                change,
                abs(xi - problem[P_LAMBDA, bi]) * inv,
                abs(eta - problem[P_LAMBDA, bi + 1]) * inv,
            )
            problem[P_LAMBDA, bi] = xi
            problem[P_LAMBDA, bi + 1] = eta
        if others == 0:
            break  # the exact bit block was the whole problem
        unchanged = unchanged + 1 if change <= tol else 1
        if unchanged > others:  # every block is exact for the current others
            break
        done = False
        for d in range(n_discs):
            bound = problem[P_DISCS, 2 + 2 * d]
            if bound <= 0.0 or d == bit_disc:
                continue
            i = 2 + 2 * d
            gx = problem[P_FREE, i]
            gy = problem[P_FREE, i + 1]
            count = int(problem[counts, i])
            for p in range(count):
                j = p if count == m else int(problem[columns + i, p])
                if j != i and j != i + 1:
                    gx += problem[P_G + i, j] * problem[P_LAMBDA, j]
                    gy += problem[P_G + i + 1, j] * problem[P_LAMBDA, j]
            bx, by, problem[P_DISCS, 3 + 2 * d], cap = solve_disc(
                gx,
                gy,
                problem[P_G + i, i],
                problem[P_G + i, i + 1],
                problem[P_G + i + 1, i],
                problem[P_G + i + 1, i + 1],
                bound,
                problem[P_DISCS, 3 + 2 * d],
            )
            newton_caps += cap
            change = max(abs(bx - problem[P_LAMBDA, i]), abs(by - problem[P_LAMBDA, i + 1])) * (
                1.0 / bound
            )
            problem[P_LAMBDA, i] = bx
            problem[P_LAMBDA, i + 1] = by
            unchanged = unchanged + 1 if change <= tol else 1
            if unchanged > others:
                done = True
                break
        if done:
            break
        if stop is not None:  # noqa: SIM102 (a branch of its own: numba prunes it without a stop)
            if side != 0.0:  # the stop block, exact for the others' current impulses
                g = problem[P_FREE, stop]
                count = int(problem[counts, stop])
                for p in range(count):
                    j = p if count == m else int(problem[columns + stop, p])
                    if j != stop:
                        g += problem[P_G + stop, j] * problem[P_LAMBDA, j]
                value = solve_stop(
                    g, problem[P_G + stop, stop], side, problem[P_DISCS, P_STOP_TARGET]
                )
                change = abs(value - problem[P_LAMBDA, stop]) / stop_scale
                problem[P_LAMBDA, stop] = value
                unchanged = unchanged + 1 if change <= tol else 1
                if unchanged > others:
                    break
        if sweeps >= max_iter:
            capped = True
            break
    if bit_disc >= 0:
        problem[P_DISCS, 3 + 2 * bit_disc] = shift
    return sweeps, capped, state_a, state_t, newton_caps


@njit(cache=True, error_model="numpy")
def _delayed_bit_position(target, hist_phi, hist_ub, int_state):
    """U_b at the past instant at which Phi_b equalled ``target`` (eq. 8), linearly
    interpolated between stored steps. The search pointer moves from its last position, so while
    the bit turns forward it finds the one crossing; after backward rotation it finds the
    crossing nearest to the previous one. Returns (U_b, found); found is False when the target
    lies outside the kept history."""
    mask = hist_phi.shape[0] - 1
    tail = int_state[I_TAIL]
    last = int_state[I_HEAD] - 1
    ptr = int_state[I_PTR]
    while ptr + 1 <= last and hist_phi[(ptr + 1) & mask] <= target:
        ptr += 1
    while ptr > tail and hist_phi[ptr & mask] > target:
        ptr -= 1
    int_state[I_PTR] = ptr
    phi0 = hist_phi[ptr & mask]
    if phi0 > target or ptr + 1 > last:
        return hist_ub[ptr & mask], False
    phi1 = hist_phi[(ptr + 1) & mask]
    frac = (target - phi0) / (phi1 - phi0)
    u0 = hist_ub[ptr & mask]
    return u0 + frac * (hist_ub[(ptr + 1) & mask] - u0), True


@njit(cache=True, error_model="numpy")
def _trim_history(int_state, capacity):
    """Free slots of a full history ring by dropping the samples the delay no longer needs (all
    older than a margin of capacity / 4 behind the lookup pointer, kept for backward rotation).
    Returns False, dropping nothing, when fewer than capacity / 4 could go: the ring must then
    grow (`_grow_history`)."""
    keep_from = int_state[I_PTR] - capacity // 4
    if keep_from - int_state[I_TAIL] >= capacity // 4:
        int_state[I_TAIL] = keep_from
        return True
    return False


@njit(cache=True, error_model="numpy")
def _grow_history(hist_phi, hist_ub, int_state):
    """The history ring copied into buffers of twice its size (same global sample numbers)."""
    cap = hist_phi.shape[0]
    new_phi = np.empty(2 * cap)
    new_ub = np.empty(2 * cap)
    new_mask = 2 * cap - 1
    for k in range(int_state[I_TAIL], int_state[I_HEAD]):
        new_phi[k & new_mask] = hist_phi[k & (cap - 1)]
        new_ub[k & new_mask] = hist_ub[k & (cap - 1)]
    return new_phi, new_ub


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


@njit(cache=True, error_model="numpy")
def _add_work(
    acc,
    dt,
    t_mid,
    q_mid,
    u_prev,
    u,
    f0,
    f1,
    drive_velocity,
    C_rows,
    impulse,
    gamma_prev,
    gamma,
    w_cut,
    t_cut,
):
    """Add the exact discrete work of each force term over one step to the running integrals,
    with u_bar = (u_k + u_{k+1})/2, q_bar = (q_k + q_{k+1})/2 = q_M + dt/4 (u_{k+1} - u_k) and
    W^T u_bar = (gamma_k + gamma_{k+1})/2 (docs/theory.md §4.2); then gamma_k <- gamma_{k+1}.
    ``C_rows``: the damping matrix C in compressed sparse rows (`advance`)."""
    c_start, c_index, c_values = C_rows
    n = u.shape[0]
    m = impulse.shape[0]
    work_weight = 0.0
    work_drive = 0.0
    work_viscous = 0.0
    for i in range(n):
        ui = 0.5 * (u_prev[i] + u[i])
        work_weight += f0[i] * ui
        work_drive -= f1[i] * (
            q_mid[i] + 0.25 * dt * (u[i] - u_prev[i]) - drive_velocity[i] * t_mid
        )
        damping = 0.0
        for p in range(c_start[i], c_start[i + 1]):
            j = c_index[p]
            damping += c_values[p] * (u_prev[j] + u[j])
        work_viscous -= ui * damping
    work_laws = 0.0
    for k in range(m):
        work_laws += impulse[k] * (gamma_prev[k] + gamma[k])
    acc[A_WORK_WEIGHT] += dt * work_weight
    acc[A_WORK_DRIVE] += dt * work_drive
    acc[A_WORK_VISCOUS] += 0.5 * dt * work_viscous
    acc[A_WORK_CUTTING] -= (
        0.5 * dt * ((gamma_prev[0] + gamma[0]) * w_cut + (gamma_prev[1] + gamma[1]) * t_cut)
    )
    acc[A_WORK_LAWS] += 0.5 * work_laws
    for k in range(m):
        gamma_prev[k] = gamma[k]


@njit(cache=True, error_model="numpy")
def advance(
    n_steps,
    record_every,
    time,
    q,
    u,
    lam,
    int_state,
    real_state,
    acc,
    hist_phi,
    hist_ub,
    step_rows,
    free_forces,
    W_columns,
    AW_rows,
    G,
    C_rows,
    f0,
    f1,
    drive_velocity,
    disc_bounds,
    settings,
    out,
    stop_data=None,
    factor=None,
):
    """Advance the state ``n_steps`` steps, writing one record row to ``out`` after every step
    whose global number (int_state[I_STEPS]) is a multiple of ``record_every``. ``time``
    (1 element), q, u (with a factor in its order, `integrator.StepOperators.to_kernel`, as
    are f0, f1, drive_velocity, W_columns and C_rows; the records are per DOF), lam (forces
    lambda), int_state, real_state (certificate maximum, Newton
    warm starts) and acc (running integrals) are updated in place, so that a trajectory does not
    depend on how it is cut into calls. ``step_rows`` .. ``C_rows`` and ``factor``: the step's
    matrices (`integrator.StepOperators`, see "Sparse step" above; ``factor`` None: the block
    path); G = W^T B^-1 W, the dense m x m Delassus matrix of the laws.

    Returns (status, records written, steps taken, hist_phi, hist_ub); status is RUN_DIVERGED as
    soon as the state stops being finite (the step that produced it is the last one taken)."""
    n = q.shape[0]  # the kernel's vectors (with the factor: its order, padding included)
    n_dof = n
    m = lam.shape[0]
    dt = settings[S_DT]
    w_f = settings[S_W_F]
    arm = settings[S_ARM]
    k_cut = settings[S_K_CUT]
    k_torque = settings[S_K_TORQUE]
    blade_angle = settings[S_BLADE_ANGLE]
    tol = settings[S_TOL]
    max_iter = int(settings[S_MAX_ITER])
    stick_speed = settings[S_STICK_SPEED]
    backward_speed = settings[S_BACKWARD_SPEED]
    certificate_tol = settings[S_CERTIFICATE_TOL]
    bit_disc = int(settings[S_BIT_DISC])
    work_integrals = settings[S_WORK_INTEGRALS] != 0.0
    ratio_a = settings[S_RATIO_A]
    ratio_t = settings[S_RATIO_T]
    stop = -1  # the stop law's column (STOP_* of ``stop_data``; None: no stop, pruned branches)
    r_stop = 0.0
    inv_stop = 0.0
    if stop_data is not None:
        stop = int(stop_data[STOP_COLUMN])
        r_stop = 1.0 / G[stop, stop]
        inv_stop = 1.0 / stop_data[STOP_SCALE]
    if factor is not None:
        n_dof = factor[0].shape[0]
    oq, ou, owc, olam, ocum, _width = channel_offsets(n_dof, m)

    q_mid = np.empty(n)
    # the step's matrices in compressed sparse rows (`integrator.StepOperators`): each sum runs
    # over the stored entries of its row in ascending column order, the order of a dense product
    step_start, step_index, step_values = step_rows  # (A_u, A_f K) per entry
    w_start, w_index, w_values = W_columns  # W by columns: w_index are rows
    aw_start, aw_index, aw_values = AW_rows
    u_free = np.zeros(n)  # (zero in the factor's padding, which no step writes)
    u_prev = np.empty(n)
    correction = np.zeros(n)  # B^-1 W Lambda on the factorised path (stays 0 with a tail)
    work = np.empty(n)  # the substitutions' scratch
    tail = 0  # the factor's last rows, which hold every row of W (0: none such)
    if factor is not None:  # (unpacked once: each unpacking counts references)
        dof_index, lanes_end, tail, lower_part, upper_part, rhs_part = factor
        step_forces, stencil, coupling_row, coupling_column, coupling_values = rhs_part
        tail_start = n - 2 - tail  # the tail's first index
        rhs = np.zeros(n)  # the right-hand side
    problem = laws_problem(G)  # the per-step problem of `solve_laws`
    gamma_free = problem[P_FREE]
    gamma = np.empty(m)
    impulse = problem[P_LAMBDA]
    shifts = real_state[R_SHIFTS : R_SHIFTS + disc_bounds.shape[0]]
    bounds_dt = disc_bounds * dt
    for d in range(disc_bounds.shape[0]):
        problem[P_DISCS, 2 + 2 * d] = bounds_dt[d]
        problem[P_DISCS, 3 + 2 * d] = shifts[d]
    slot = R_SHIFTS + disc_bounds.shape[0]
    gamma_prev = real_state[slot : slot + m]  # W^T u_k
    history = real_state[slot + m :]  # Lambda_{k-1}, Lambda_{k-2}, s_{k-1}, s_{k-2}
    wearflat_scale = w_f * dt
    inv_dt = 1.0 / dt
    r, inv_scale = residual_factors(G, wearflat_scale, arm, bounds_dt)
    # constant over the call: which blocks have work (discs of radius 0 carry no impulse), the
    # bit block's Delassus entries and the impulse slacks in and out of contact
    n_discs = bounds_dt.shape[0]
    others = 0  # discs with a positive bound off the bit: block Gauss-Seidel (`solve_laws`)
    for d in range(n_discs):
        if bounds_dt[d] <= 0.0:
            lam[2 + 2 * d] = 0.0
            lam[3 + 2 * d] = 0.0
        elif d != bit_disc:
            others += 1
    bit_bound = bounds_dt[bit_disc] if bit_disc >= 0 else 0.0
    bi = 2 + 2 * bit_disc  # the bit disc's first column (when it has a positive bound)
    Gaa, Gat, Gta, Gtt = G[0, 0], G[0, 1], G[1, 0], G[1, 1]
    slack_f_contact = force_slack(wearflat_scale, problem)
    slack_f_bounce = force_slack(0.0, problem)
    bs = 3 + 2 * bit_disc  # the bit disc's Newton shift in row P_DISCS
    shift = problem[P_DISCS, bs] if bit_disc >= 0 else 0.0  # its warm start
    n_records = 0
    to_record = record_every - int_state[I_STEPS] % record_every  # steps to the next record
    t = time[0]
    finite = True
    taken = n_steps
    # passes of the step loop: a pass ends early only when the delay-history ring must grow, so
    # that the loop itself never rebinds an array (rebinding costs reference counting per step)
    start = 0
    while True:
        grow = False
        capacity = hist_phi.shape[0]
        mask = capacity - 1
        for step in range(start, n_steps):
            t_mid = t + 0.5 * dt
            for i in range(n):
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
            # depth of cut from the previous blade, eqs. (7)-(8)
            target = phi_mid - blade_angle
            ub_past, in_history = _delayed_bit_position(target, hist_phi, hist_ub, int_state)
            depth = ub_mid - ub_past
            if not in_history:  # the target lies before the kept history (after backward rotation)
                int_state[I_HISTORY_MISS] += 1
                acc[A_HISTORY_MISS] += 1.0
            cutting = True
            contact = 1.0
            if depth < 0.0:  # bit bouncing: off bottom, no cutting and no wearflat contact
                int_state[I_BOUNCE] += 1
                acc[A_BOUNCE] += 1.0
                cutting = False
                contact = 0.0
            if bit_speed < -backward_speed:  # backward rotation: cutter faces leave the rock
                int_state[I_BACKWARD] += 1
                acc[A_BACKWARD] += 1.0
                cutting = False
            w_cut = k_cut * depth if cutting else 0.0  # eq. (6)
            t_cut = k_torque * depth if cutting else 0.0
            if factor is None:  # u_free = A_u u + A_f (f0 + f1 t_M - K q_M - w_a W^c - w_t T^c)
                for i in range(n):
                    acc_u = (
                        free_forces[i, 0]
                        + free_forces[i, 1] * t_mid
                        - free_forces[i, 2] * w_cut
                        - free_forces[i, 3] * t_cut
                    )
                    for p in range(step_start[i], step_start[i + 1]):
                        j = step_index[p]
                        acc_u += step_values[p, 0] * u[j] - step_values[p, 1] * q_mid[j]
                    u_free[i] = acc_u
            else:  # the right-hand side by the factor's stencil, then u_free = B^-1 rhs
                for i in range(2, n - 2):  # dt F + X u_k - dt K q_M down the lanes
                    rhs[i] = (
                        step_forces[0, i]
                        + step_forces[1, i] * t_mid
                        - step_forces[2, i] * w_cut
                        - step_forces[3, i] * t_cut
                        + stencil[0, 0, i] * u[i - 2]
                        + stencil[1, 0, i] * u[i]
                        + stencil[2, 0, i] * u[i + 2]
                        - stencil[0, 1, i] * q_mid[i - 2]
                        - stencil[1, 1, i] * q_mid[i]
                        - stencil[2, 1, i] * q_mid[i + 2]
                    )
                for p in range(coupling_values.shape[0]):  # the entries at the separators
                    j = coupling_column[p]
                    rhs[coupling_row[p]] += (
                        coupling_values[p, 0] * u[j] - coupling_values[p, 1] * q_mid[j]
                    )
                _forward(lanes_end, lower_part, rhs, work)
                # with a tail only W's rows (the factor's last ones) of u_free are needed
                _backward(lanes_end, upper_part, work, u_free, tail_start if tail > 0 else 0)
            for k in range(m):
                acc_g = 0.0
                for p in range(w_start[k], w_start[k + 1]):
                    acc_g += w_values[p] * u_free[w_index[p]]
                gamma_free[k] = acc_g
                impulse[k] = lam[k] * dt
            wearflat_bound = wearflat_scale * contact
            side = 0.0  # the stop's side: active when its gap at the midpoint is <= 0
            if stop_data is not None:
                travel = 0.0  # x_M = w_s^T q_M and gamma_k = w_s^T u_k
                travel_rate = 0.0
                for p in range(w_start[stop], w_start[stop + 1]):
                    travel += w_values[p] * q_mid[w_index[p]]
                    travel_rate += w_values[p] * u_prev[w_index[p]]
                if travel <= stop_data[STOP_LOWER]:
                    side = 1.0
                elif travel >= stop_data[STOP_UPPER]:
                    side = -1.0
                else:
                    impulse[stop] = 0.0
                problem[P_DISCS, P_STOP_SIDE] = side
                problem[P_DISCS, P_STOP_TARGET] = stop_data[STOP_RESTITUTION] * travel_rate
            if others == 0 and side == 0.0:  # the exact bit block is the whole problem
                # the same dispatch as in `solve_laws`, written out here on purpose: routed
                # through one shared (even inlined) helper the headline steps cost 3-8 ns more
                slack_v = velocity_slack(gamma_free[0], gamma_free[1])
                slack_f = slack_f_contact if contact > 0.0 else slack_f_bounce
                if bit_bound > 0.0:
                    x, y, xi, eta, sa, st, shift, caps, found = solve_bit(
                        gamma_free[0],
                        gamma_free[1],
                        Gaa,
                        Gat,
                        Gta,
                        Gtt,
                        wearflat_bound,
                        arm,
                        bit_bound,
                        ratio_a,
                        ratio_t,
                        int_state[I_AXIAL],
                        int_state[I_TORQUE],
                        shift,
                        slack_v,
                        slack_f,
                    )
                else:
                    x, y, sa, st, found = solve_wearflat(
                        gamma_free[0],
                        gamma_free[1],
                        Gaa,
                        Gat,
                        Gta,
                        Gtt,
                        wearflat_bound,
                        arm,
                        int_state[I_AXIAL],
                        int_state[I_TORQUE],
                        slack_v,
                        slack_f,
                    )
                    xi = eta = 0.0
                    caps = 0
                if found:
                    impulse[0] = x
                    impulse[1] = y
                    if bit_bound > 0.0:
                        impulse[bi] = xi
                        impulse[bi + 1] = eta
                sweeps = 1
                capped = False
                for i in range(m):  # gamma = gamma_free + G Lambda: the bit block's columns
                    acc_g = gamma_free[i] + G[i, 0] * impulse[0] + G[i, 1] * impulse[1]
                    if bit_bound > 0.0:
                        acc_g += G[i, bi] * impulse[bi] + G[i, bi + 1] * impulse[bi + 1]
                    gamma[i] = acc_g
            else:
                extrapolate_warm_start(problem, history, bounds_dt, bit_disc, shift)
                if stop_data is None:
                    sweeps, capped, sa, st, caps = solve_laws(
                        problem,
                        wearflat_bound,
                        wearflat_scale,
                        arm,
                        bit_disc,
                        ratio_a,
                        ratio_t,
                        tol,
                        max_iter,
                        int_state[I_AXIAL],
                        int_state[I_TORQUE],
                    )
                else:
                    sweeps, capped, sa, st, caps = solve_laws(
                        problem,
                        wearflat_bound,
                        wearflat_scale,
                        arm,
                        bit_disc,
                        ratio_a,
                        ratio_t,
                        tol,
                        max_iter,
                        int_state[I_AXIAL],
                        int_state[I_TORQUE],
                        stop,
                        stop_data[STOP_SCALE],
                    )
                found = True  # (the last consistent state of the bit block)
                if bit_disc >= 0:
                    shift = problem[P_DISCS, bs]
                local_velocities(problem, gamma)
            if found:
                int_state[I_AXIAL] = sa
                int_state[I_TORQUE] = st
            int_state[I_NEWTON_CAP] += caps
            int_state[I_ITER_SUM] += sweeps
            if sweeps > int_state[I_ITER_MAX]:
                int_state[I_ITER_MAX] = sweeps
            if capped:
                int_state[I_SWEEP_CAP] += 1
            # the certificate, each law in its own units (`law_residual`, inline)
            residual = wearflat_residual(
                impulse[0],
                impulse[1],
                gamma[0],
                gamma[1],
                r[0],
                r[1],
                inv_scale[0],
                inv_scale[1],
                wearflat_bound,
                arm,
            )
            for d in range(n_discs):
                if bounds_dt[d] > 0.0:
                    i = 2 + 2 * d
                    residual = max(
                        residual,
                        disc_residual(
                            impulse[i],
                            impulse[i + 1],
                            gamma[i],
                            gamma[i + 1],
                            r[i],
                            inv_scale[2 + d],
                            bounds_dt[d],
                        ),
                    )
            if stop_data is not None:  # noqa: SIM102 (pruned by numba without a stop)
                if side != 0.0:
                    residual = max(
                        residual,
                        stop_residual(
                            impulse[stop],
                            gamma[stop],
                            r_stop,
                            inv_stop,
                            side,
                            problem[P_DISCS, P_STOP_TARGET],
                        ),
                    )
            if residual > real_state[R_MAX_RESIDUAL]:
                real_state[R_MAX_RESIDUAL] = residual
            if not residual <= certificate_tol:  # (a NaN residual is uncertified too)
                int_state[I_UNCERTIFIED] += 1
                acc[A_UNCERTIFIED] += 1.0
            finite = True
            if factor is not None:  # W Lambda by W's columns
                if tail == 0:  # (with a tail, correction is 0 here: W's rows are reset below)
                    for i in range(n):
                        correction[i] = 0.0
                for k in range(m):
                    if impulse[k] != 0.0:
                        for p in range(w_start[k], w_start[k + 1]):
                            correction[w_index[p]] += w_values[p] * impulse[k]
                if tail > 0:  # L^-1 W Lambda lives in the tail: add it, substitute back
                    _tail_forward(lanes_end, tail_start, lower_part, correction)
                    for k in range(tail_start, n - 2):
                        work[k] += correction[k]
                        correction[k] = 0.0  # (u_free becomes u_{k+1} itself)
                    _backward(lanes_end, upper_part, work, u_free, 0)
                else:  # B^-1 W Lambda
                    _forward(lanes_end, lower_part, correction, work)
                    _backward(lanes_end, upper_part, work, correction, 0)
            for i in range(n):
                acc_u = u_free[i]
                if factor is not None:
                    acc_u += correction[i]
                else:
                    for p in range(aw_start[i], aw_start[i + 1]):
                        acc_u += aw_values[p] * impulse[aw_index[p]]
                q_end = q_mid[i] + 0.5 * dt * acc_u
                u[i] = acc_u
                q[i] = q_end
                # (a flag and-ed without a branch: the loop then vectorises, 4x faster at n = 300)
                finite &= math.isfinite(acc_u) & math.isfinite(q_end)
            if stop_data is not None:  # noqa: SIM102 (pruned by numba without a stop)
                if impulse[stop] != 0.0:  # on a stop; a contact begins where the last step was off
                    int_state[I_STOP_STEPS] += 1
                    if lam[stop] == 0.0:
                        int_state[I_STOP_CONTACTS] += 1
            for k in range(m):
                lam[k] = impulse[k] * inv_dt
            t = t_mid + 0.5 * dt
            int_state[I_STEPS] += 1
            # running integrals (exact averages over any window of records)
            acc[A_WC] += w_cut * dt
            acc[A_TC] += t_cut * dt
            for k in range(m):
                acc[A_LAM + k] += impulse[k]
            if abs(gamma[1]) <= stick_speed:
                acc[A_STICK] += dt
            if work_integrals:
                _add_work(
                    acc,
                    dt,
                    t_mid,
                    q_mid,
                    u_prev,
                    u,
                    f0,
                    f1,
                    drive_velocity,
                    C_rows,
                    impulse,
                    gamma_prev,
                    gamma,
                    w_cut,
                    t_cut,
                )
            ub_end = 0.0
            for p in range(w_start[0], w_start[1]):
                ub_end += w_values[p] * q[w_index[p]]
            phi_end = 0.0
            for p in range(w_start[1], w_start[2]):
                phi_end += w_values[p] * q[w_index[p]]
            head = int_state[I_HEAD]  # the ring always has room here (made below)
            hist_phi[head & mask] = phi_end
            hist_ub[head & mask] = ub_end
            int_state[I_HEAD] = head + 1
            to_record -= 1
            if to_record == 0 or not finite:
                to_record = record_every
                out[n_records, 0] = t
                for i in range(n_dof):  # (per DOF: from the factor's order where it has one)
                    if factor is None:
                        out[n_records, oq + i] = q[i]
                        out[n_records, ou + i] = u[i]
                    else:
                        out[n_records, oq + i] = q[dof_index[i]]
                        out[n_records, ou + i] = u[dof_index[i]]
                out[n_records, owc] = w_cut
                out[n_records, owc + 1] = t_cut
                out[n_records, owc + 2] = depth
                for k in range(m):
                    out[n_records, olam + k] = lam[k]
                for k in range(acc.shape[0]):
                    out[n_records, ocum + k] = acc[k]
                n_records += 1
            if not finite:
                taken = step + 1
                break
            if head + 1 - int_state[I_TAIL] == capacity and not _trim_history(int_state, capacity):
                grow = True  # full of needed samples: the ring grows between passes
                break
        if not grow:
            break
        hist_phi, hist_ub = _grow_history(hist_phi, hist_ub, int_state)
        start = step + 1
    time[0] = t
    for d in range(n_discs):
        shifts[d] = problem[P_DISCS, 3 + 2 * d]
    if bit_disc >= 0:
        shifts[bit_disc] = shift
    return RUN_OK if finite else RUN_DIVERGED, n_records, taken, hist_phi, hist_ub
