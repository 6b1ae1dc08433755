"""The bit block: the wearflat pair (`drillstring.laws.wearflat`) together with the Coulomb disc
that acts along the same directions (the benchmark's stabilizer, the AST's friction below the
tool: its columns of W are ratio_a, ratio_t times the wearflat's), solved exactly as one block
(docs/theory.md §4.1).

The Delassus matrix of this block is singular when the bit sticks (wearflat and disc push along
the same directions); the split of the unique total impulse is then fixed by a stated rule,
applied exactly: the wearflat carries all it can and the disc the least it must (`_stick_split`).
`solve_bit_block` is the one dispatch that the kernel calls, in its single-block step and in the
block Gauss-Seidel alike."""

from __future__ import annotations

from numba import njit

from drillstring.laws.coulomb import solve_disc
from drillstring.laws.projections import vector_norm
from drillstring.laws.wearflat import (
    AXIAL_FREE,
    AXIAL_FULL,
    AXIAL_STICK,
    TORQUE_SLIP_BACKWARD,
    TORQUE_SLIP_FORWARD,
    TORQUE_STICK,
    solve_wearflat,
)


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


@njit(cache=True, error_model="numpy", inline="always")
def solve_bit_block(
    ga,
    gt,
    Gaa,
    Gat,
    Gta,
    Gtt,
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
    """The bit block's one dispatch: `solve_bit` while the disc on the bit has a bound, else
    `solve_wearflat` (the wearflat pair alone, no disc impulse, no Newton iteration). Returns
    (x, y, xi, eta, state_a, state_t, shift, newton caps, found)."""
    if disc_bound > 0.0:
        return solve_bit(
            ga,
            gt,
            Gaa,
            Gat,
            Gta,
            Gtt,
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
        )
    x, y, sa, st, found = solve_wearflat(
        ga, gt, Gaa, Gat, Gta, Gtt, bound, arm, state_a, state_t, slack_v, slack_f
    )
    return x, y, 0.0, 0.0, sa, st, shift, 0, found
