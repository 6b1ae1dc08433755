"""The compiled time-stepping kernel (numba). Everything compiled lives in this module.

The kernel advances a *linear* mechanical model with set-valued laws and delayed cutting,

    M q'' = f0 + f1 t - K q - C q' - w_a W^c - w_t T^c + W lambda        (eq. 2, docs/theory.md §1)

by a Moreau midpoint scheme with impulses Lambda = lambda dt:

    q_M   = q_k + dt/2 u_k,                      t_M = t_k + dt/2
    (M + dt/2 C) u_{k+1} = (M - dt/2 C) u_k + dt F(t_M, q_M) + W Lambda
    q_{k+1} = q_M + dt/2 u_{k+1}

Stiffness and cutting act explicitly at the midpoint, damping is trapezoidal (implicit), and all
set-valued laws are imposed on the end-of-step velocities gamma = W^T u_{k+1} and solved together
every step (see `solve_laws`). Columns of W: 0 = wearflat axial (also the direction of W^c, its
transpose gives the bit axial position U_b), 1 = wearflat torque (direction of T^c, gives Phi_b),
then one pair of columns per isotropic Coulomb disc (axial, tangential).

Speed notes: no allocation inside the step loop; the delay lookup walks a pointer through a ring
buffer (amortised O(1)); the per-step solver tries the previous active set of the wearflat pair
first and skips the block iteration when every disc has a zero bound.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# Active states of the wearflat pair -------------------------------------------------------------
AXIAL_FULL, AXIAL_FREE, AXIAL_STICK = 0, 1, 2  # lambda_ba = -W_f | 0 | interior (U_b' = 0)
TORQUE_SLIP_FORWARD, TORQUE_SLIP_BACKWARD, TORQUE_STICK = 0, 1, 2  # eq. (12)

# Run status codes returned by `advance`.
RUN_OK, RUN_DIVERGED = 0, 1

# Integer state slots.
I_HEAD, I_TAIL, I_PTR, I_AXIAL, I_TORQUE, I_STEPS, I_NONCONV, I_BOUNCE, I_BACKWARD, I_ITER_MAX = \
    range(10)
N_INT_STATE = 10

# Scalar inputs (float array ``settings``).
S_DT, S_W_F, S_ARM, S_K_CUT, S_K_TORQUE, S_BLADE_ANGLE, S_TOL, S_MAX_ITER, S_STICK_SPEED, \
    S_BACKWARD_SPEED = range(10)
N_SETTINGS = 10


@njit(cache=True, error_model="numpy")
def channel_offsets(n_dof, n_laws):
    """Column offsets of a record row: t, q, u, W^c, T^c, d_n, lambda, and the cumulative
    integrals of W^c, T^c, lambda, stick time and of the event counters (bounce, backward,
    non-converged steps)."""
    q = 1
    u = q + n_dof
    wc = u + n_dof
    lam = wc + 3
    cum = lam + n_laws  # cum_Wc, cum_Tc, then cum_lambda (n_laws), then stick, bounce, ...
    width = cum + 2 + n_laws + 4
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
def prox_disc(x, y, bound):
    """Proximal point (projection) of (x, y) onto the disc of radius ``bound``."""
    norm = math.hypot(x, y)  # no underflow for tiny components
    if norm <= bound:
        return x, y
    scale = bound / norm
    return x * scale, y * scale


@njit(cache=True, error_model="numpy")
def law_residual(lam, gamma, G, wearflat_bound, arm, disc_bounds):
    """Natural-map residual max_i |Lambda_i - prox_{C_i}(Lambda_i - r_i gamma_i)| with
    r_i = 1 / G_ii (eqs. 16, 17, 26). Zero exactly when every inclusion holds."""
    res = 0.0
    r = 1.0 / G[0, 0]
    pa = prox_interval(lam[0] - r * gamma[0], -wearflat_bound, 0.0)  # eq. (16)
    res = max(res, abs(lam[0] - pa))
    r = 1.0 / G[1, 1]
    bound_t = -arm * lam[0]  # C_t depends on lambda_ba, eq. (13)
    pt = prox_interval(lam[1] - r * gamma[1], -bound_t, bound_t)  # eq. (17)
    res = max(res, abs(lam[1] - pt))
    for d in range(disc_bounds.shape[0]):
        i = 2 + 2 * d
        r = 1.0 / max(G[i, i], G[i + 1, i + 1])
        px, py = prox_disc(lam[i] - r * gamma[i], lam[i + 1] - r * gamma[i + 1], disc_bounds[d])
        res = max(res, abs(lam[i] - px), abs(lam[i + 1] - py))  # eq. (26)
    return res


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
    if state_t == TORQUE_SLIP_FORWARD or state_t == TORQUE_SLIP_BACKWARD:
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
def _wearflat_feasible(state_a, state_t, x, y, ga, gt, Gaa, Gat, Gta, Gtt, bound, arm, slack_v,
                       slack_f):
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
    if ok and _wearflat_feasible(state_a, state_t, x, y, ga, gt, Gaa, Gat, Gta, Gtt, bound, arm,
                                 slack_v, slack_f):
        return x, y, state_a, state_t, True
    for sa in range(3):
        for st in range(3):
            if sa == AXIAL_FREE and st > 0:
                continue
            x, y, ok = _wearflat_candidate(sa, st, ga, gt, Gaa, Gat, Gta, Gtt, bound, arm)
            if ok and _wearflat_feasible(sa, st, x, y, ga, gt, Gaa, Gat, Gta, Gtt, bound, arm,
                                         slack_v, slack_f):
                return x, y, sa, st, True
    return x, y, state_a, state_t, False


@njit(cache=True, error_model="numpy")
def solve_disc(gx, gy, Gxx, Gxy, Gyx, Gyy, bound, shift):
    """Exact solution of an isotropic Coulomb disc (25) for v = g + G Lambda, |Lambda| <= bound.

    Stick if the sticking impulse fits in the disc; otherwise Lambda = -(G + s I)^-1 g on the
    circle, with s > 0 found by Newton's method on phi(s) = 1/|mu(s)| - 1, mu = Lambda / bound
    (scaled so that tiny or huge bounds neither underflow nor overflow). phi is convex and
    increasing, as in the trust-region subproblem, so Newton converges from any s >= 0: it steps
    over the root at most once and then decreases monotonically. ``shift`` is the s of the
    previous step (warm start; <= 0 for none). Returns (Lambda_x, Lambda_y, s), and then
    v = -s Lambda: the force opposes the sliding velocity."""
    if bound <= 0.0:
        return 0.0, 0.0, 0.0
    # everything below is scaled by the bound (mu = Lambda / bound): no underflow or overflow
    hx0 = gx / bound
    hy0 = gy / bound
    det = Gxx * Gyy - Gxy * Gyx
    inv = 1.0 / det
    mx = -(Gyy * hx0 - Gxy * hy0) * inv
    my = -(-Gyx * hx0 + Gxx * hy0) * inv
    if mx * mx + my * my <= 1.0:
        return mx * bound, my * bound, 0.0
    if shift > 0.0:
        s = shift
    else:  # left of the root: |mu(s)| >= |h| / (lambda_max(G) + s) >= 1 there
        trace = Gxx + Gyy
        lambda_max = 0.5 * (trace + math.sqrt(max(trace * trace - 4.0 * det, 0.0)))
        s = max(0.0, math.sqrt(hx0 * hx0 + hy0 * hy0) - lambda_max)
    for _ in range(60):
        a, b, c, d = Gxx + s, Gxy, Gyx, Gyy + s
        inv = 1.0 / (a * d - b * c)
        mx = -(d * hx0 - b * hy0) * inv
        my = -(-c * hx0 + a * hy0) * inv
        norm2 = mx * mx + my * my
        norm = math.sqrt(norm2)
        # H^-1 mu
        hx = (d * mx - b * my) * inv
        hy = (-c * mx + a * my) * inv
        step = (1.0 - norm) * norm2 / (mx * hx + my * hy)
        s = max(s - step, 0.5 * s)  # H = G + s I stays positive definite
        if not abs(step) > 1e-8 * s:  # quadratic convergence: s is now exact to ~1e-16
            break  # (also stops on a non-finite step)
    a, b, c, d = Gxx + s, Gxy, Gyx, Gyy + s
    inv = 1.0 / (a * d - b * c)
    mx = -(d * hx0 - b * hy0) * inv
    my = -(-c * hx0 + a * hy0) * inv
    scale = bound / math.sqrt(mx * mx + my * my)  # remove the last rounding off the circle
    return mx * scale, my * scale, s


@njit(cache=True, error_model="numpy")
def solve_laws(gamma_free, G, lam, gamma, wearflat_bound, arm, disc_bounds, tol, max_iter,
               int_state, shifts):
    """Solve all set-valued laws of one step together: find Lambda with gamma = gamma_free +
    G Lambda satisfying (9), (12) and (25) for every disc.

    Block Gauss-Seidel over blocks that are each solved exactly (the wearflat pair by active-set
    enumeration, each disc by its secular equation). The coupling that defeats a scalar
    fixed-point iteration (the torque bound depends on the axial impulse) lies inside the exact
    wearflat block. The iteration stops once every block has been solved, since the last
    change larger than ``tol`` (relative to the wearflat bound), without changing: then every
    block is exact for the current values of the others, and the natural-map residual
    (`law_residual`, checked by the tests) is of the order of ``tol``. ``lam`` holds the warm
    start on entry and the solution on exit; ``gamma``
    receives the end-of-step local velocities; ``shifts`` carries each disc's Newton shift from
    step to step (warm start). Returns (converged, iterations)."""
    m = lam.shape[0]
    scale = max(wearflat_bound, 1e-300)  # impulse scale of the tolerances
    for d in range(disc_bounds.shape[0]):  # (the wearflat bound is 0 while the bit bounces)
        scale = max(scale, disc_bounds[d])
    slack_f = 1e-12 * scale
    slack_v = 1e-12 * (abs(gamma_free[0]) + abs(gamma_free[1]) + 1e-3)
    n_discs = disc_bounds.shape[0]
    active_discs = 0
    for d in range(n_discs):
        if disc_bounds[d] > 0.0:
            active_discs += 1
    if active_discs == 0:
        # no active disc: the exact wearflat block is the whole problem
        for k in range(2, m):
            lam[k] = 0.0
        x, y, sa, st, found = solve_wearflat(gamma_free[0], gamma_free[1], G[0, 0], G[0, 1],
                                             G[1, 0], G[1, 1], wearflat_bound, arm,
                                             int_state[I_AXIAL], int_state[I_TORQUE], slack_v,
                                             slack_f)
        lam[0] = x
        lam[1] = y
        int_state[I_AXIAL] = sa
        int_state[I_TORQUE] = st
        for i in range(m):
            gamma[i] = gamma_free[i] + G[i, 0] * x + G[i, 1] * y
        return found, 1
    for d in range(n_discs):
        if disc_bounds[d] <= 0.0:
            lam[2 + 2 * d] = 0.0
            lam[3 + 2 * d] = 0.0
    blocks = 1 + active_discs
    step_tol = tol * scale
    unchanged = 0  # consecutive block solves that left their impulses unchanged
    converged = False
    iteration = 0
    while iteration < max_iter and not converged:
        iteration += 1
        # wearflat pair, exact, for the velocities the other blocks leave: g = gamma_free + sum
        ga = gamma_free[0]
        gt = gamma_free[1]
        for j in range(2, m):
            ga += G[0, j] * lam[j]
            gt += G[1, j] * lam[j]
        x, y, sa, st, found = solve_wearflat(ga, gt, G[0, 0], G[0, 1], G[1, 0], G[1, 1],
                                             wearflat_bound, arm, int_state[I_AXIAL],
                                             int_state[I_TORQUE], slack_v, slack_f)
        if not found:
            break
        int_state[I_AXIAL] = sa
        int_state[I_TORQUE] = st
        change = max(abs(x - lam[0]), abs(y - lam[1]))
        lam[0] = x
        lam[1] = y
        unchanged = unchanged + 1 if change <= step_tol else 1
        if unchanged >= blocks:  # every block is exact for the current others
            converged = True
            break
        for d in range(n_discs):
            if disc_bounds[d] <= 0.0:
                continue
            i = 2 + 2 * d
            gx = gamma_free[i]
            gy = gamma_free[i + 1]
            for j in range(m):
                if j != i and j != i + 1:
                    gx += G[i, j] * lam[j]
                    gy += G[i + 1, j] * lam[j]
            bx, by, shifts[d] = solve_disc(gx, gy, G[i, i], G[i, i + 1], G[i + 1, i],
                                           G[i + 1, i + 1], disc_bounds[d], shifts[d])
            change = max(abs(bx - lam[i]), abs(by - lam[i + 1]))
            lam[i] = bx
            lam[i + 1] = by
            unchanged = unchanged + 1 if change <= step_tol else 1
            if unchanged >= blocks:
                converged = True
                break
    for i in range(m):  # end-of-step local velocities
        acc = gamma_free[i]
        for j in range(m):
            if lam[j] != 0.0:
                acc += G[i, j] * lam[j]
        gamma[i] = acc
    return converged, iteration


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
def _make_room(hist_phi, hist_ub, int_state):
    """Free a slot of a full history ring: drop samples the delay no longer needs, or grow the
    buffer if it is full of needed samples. Returns the (possibly new) buffers."""
    cap = hist_phi.shape[0]
    head = int_state[I_HEAD]
    tail = int_state[I_TAIL]
    keep_from = int_state[I_PTR] - cap // 4  # margin for backward rotation
    if keep_from - tail >= cap // 4:
        int_state[I_TAIL] = keep_from
        return hist_phi, hist_ub
    new_phi = np.empty(2 * cap)
    new_ub = np.empty(2 * cap)
    new_mask = 2 * cap - 1
    for k in range(tail, head):
        new_phi[k & new_mask] = hist_phi[k & (cap - 1)]
        new_ub[k & new_mask] = hist_ub[k & (cap - 1)]
    return new_phi, new_ub


@njit(cache=True, error_model="numpy")
def advance(n_steps, record_every, time, q, u, lam, int_state, acc, hist_phi, hist_ub,
            A_u, A_f, AW, G, K, f0, f1, W, disc_bounds, settings, out):
    """Advance the state ``n_steps`` steps, writing one record row every ``record_every`` steps
    to ``out``. ``time`` (1 element), q, u, lam (forces lambda), int_state and acc (cumulative
    integrals) are updated in place.

    Returns (status, records written, steps taken, hist_phi, hist_ub); status is RUN_DIVERGED as
    soon as the state stops being finite (the step that produced it is the last one taken)."""
    n = q.shape[0]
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
    oq, ou, owc, olam, ocum, width = channel_offsets(n, m)

    q_mid = np.empty(n)
    free_K = A_f @ K
    free_f0 = A_f @ f0
    free_f1 = A_f @ f1
    free_wa = A_f @ np.ascontiguousarray(W[:, 0])
    free_wt = A_f @ np.ascontiguousarray(W[:, 1])
    u_free = np.empty(n)
    gamma_free = np.empty(m)
    gamma = np.empty(m)
    impulse = np.empty(m)
    bounds_dt = disc_bounds * dt
    shifts = np.zeros(disc_bounds.shape[0])  # Newton warm starts of the discs
    n_records = 0
    t = time[0]
    for step in range(n_steps):
        t_mid = t + 0.5 * dt
        for i in range(n):
            q_mid[i] = q[i] + 0.5 * dt * u[i]
        phi_mid = 0.0
        ub_mid = 0.0
        bit_speed = 0.0
        for i in range(n):
            ub_mid += W[i, 0] * q_mid[i]
            phi_mid += W[i, 1] * q_mid[i]
            bit_speed += W[i, 1] * u[i]
        # depth of cut from the previous blade, eqs. (7)-(8)
        ub_past, found = _delayed_bit_position(phi_mid - blade_angle, hist_phi, hist_ub,
                                               int_state)
        depth = ub_mid - ub_past
        if not found:  # only after a long backward rotation: flag it as such
            int_state[I_BACKWARD] += 1
            acc[2 + m + 2] += 1.0
        cutting = True
        contact = 1.0
        if depth < 0.0:  # bit bouncing: off bottom, no cutting and no wearflat contact
            int_state[I_BOUNCE] += 1
            acc[2 + m + 1] += 1.0
            cutting = False
            contact = 0.0
        if bit_speed < -backward_speed:  # backward rotation: cutter faces leave the rock
            int_state[I_BACKWARD] += 1
            acc[2 + m + 2] += 1.0
            cutting = False
        w_cut = k_cut * depth if cutting else 0.0  # eq. (6)
        t_cut = k_torque * depth if cutting else 0.0
        # u_free = A_u u + A_f (f0 + f1 t_M - K q_M - w_a W^c - w_t T^c), with A_f folded in
        for i in range(n):
            acc_u = free_f0[i] + free_f1[i] * t_mid - free_wa[i] * w_cut - free_wt[i] * t_cut
            for j in range(n):
                acc_u += A_u[i, j] * u[j] - free_K[i, j] * q_mid[j]
            u_free[i] = acc_u
        for k in range(m):
            acc_g = 0.0
            for i in range(n):
                acc_g += W[i, k] * u_free[i]
            gamma_free[k] = acc_g
            impulse[k] = lam[k] * dt
        converged, iterations = solve_laws(gamma_free, G, impulse, gamma, w_f * dt * contact,
                                           arm, bounds_dt, tol, max_iter, int_state, shifts)
        if not converged:
            int_state[I_NONCONV] += 1
            acc[2 + m + 3] += 1.0
        if iterations > int_state[I_ITER_MAX]:
            int_state[I_ITER_MAX] = iterations
        finite = True
        for i in range(n):
            acc_u = u_free[i]
            for k in range(m):
                acc_u += AW[i, k] * impulse[k]
            u[i] = acc_u
            q[i] = q_mid[i] + 0.5 * dt * acc_u
            if not (math.isfinite(acc_u) and math.isfinite(q[i])):
                finite = False
        for k in range(m):
            lam[k] = impulse[k] / dt
        t = t_mid + 0.5 * dt
        int_state[I_STEPS] += 1
        # cumulative integrals (exact averages over any window of records)
        acc[0] += w_cut * dt
        acc[1] += t_cut * dt
        for k in range(m):
            acc[2 + k] += impulse[k]
        if abs(gamma[1]) <= stick_speed:
            acc[2 + m] += dt
        phi_end = 0.0
        ub_end = 0.0
        for i in range(n):
            ub_end += W[i, 0] * q[i]
            phi_end += W[i, 1] * q[i]
        head = int_state[I_HEAD]
        if head - int_state[I_TAIL] == hist_phi.shape[0]:  # full: trim or grow (rare)
            hist_phi, hist_ub = _make_room(hist_phi, hist_ub, int_state)
        mask = hist_phi.shape[0] - 1
        hist_phi[head & mask] = phi_end
        hist_ub[head & mask] = ub_end
        int_state[I_HEAD] = head + 1
        if (step + 1) % record_every == 0 or not finite:
            row = out[n_records]
            row[0] = t
            for i in range(n):
                row[oq + i] = q[i]
                row[ou + i] = u[i]
            row[owc] = w_cut
            row[owc + 1] = t_cut
            row[owc + 2] = depth
            for k in range(m):
                row[olam + k] = lam[k]
            for k in range(acc.shape[0]):
                row[ocum + k] = acc[k]
            n_records += 1
        if not finite:
            time[0] = t
            return RUN_DIVERGED, n_records, step + 1, hist_phi, hist_ub
    time[0] = t
    return RUN_OK, n_records, n_steps, hist_phi, hist_ub
