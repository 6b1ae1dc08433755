"""Baseline 1: the kernel's Moreau midpoint scheme written as a plain Python/NumPy prototype.

Same scheme, matrices, laws, exact wearflat active-set solve, disc secular equation, block
Gauss-Seidel and delay lookup as `drillstring.numerics.kernel.advance`, but written the way a quick
prototype looks: NumPy matrix-vector products and Python control flow per step, the history kept
in growing Python lists. It starts from the state of a `drillstring.numerics.integrator.Integrator` (matrices
A_u, A_f, AW, G, K, f0, f1, W, disc_bounds, values and the delay history), so both can be
advanced from the same state and compared step by step.
"""

from __future__ import annotations

import math

import numpy as np

from drillstring.numerics import kernel
from drillstring.numerics.integrator import Integrator

AXIAL_FULL, AXIAL_FREE = kernel.AXIAL_FULL, kernel.AXIAL_FREE
SLIP_FORWARD, SLIP_BACKWARD = kernel.TORQUE_SLIP_FORWARD, kernel.TORQUE_SLIP_BACKWARD


def wearflat_candidate(sa: int, st: int, ga: float, gt: float, G: np.ndarray, bound: float,
                       arm: float) -> tuple[float, float] | None:
    """Impulses (Lambda_ba, Lambda_bt) of one active state of the wearflat pair, eqs. (9), (12);
    None when the state's linear system is singular."""
    Gaa, Gat, Gta, Gtt = G[0, 0], G[0, 1], G[1, 0], G[1, 1]
    if sa == AXIAL_FREE:
        return 0.0, 0.0
    if sa == AXIAL_FULL:
        x = -bound
        if st == SLIP_FORWARD:
            return x, arm * x
        if st == SLIP_BACKWARD:
            return x, -arm * x
        return (x, -(gt + Gta * x) / Gtt) if Gtt > 0.0 else None
    if st in (SLIP_FORWARD, SLIP_BACKWARD):  # axial stick, torque slipping
        slope = arm if st == SLIP_FORWARD else -arm
        denominator = Gaa + Gat * slope
        if denominator == 0.0:
            return None
        x = -ga / denominator
        return x, slope * x
    det = Gaa * Gtt - Gat * Gta
    if det == 0.0:
        return None
    return (-ga * Gtt + gt * Gat) / det, (-gt * Gaa + ga * Gta) / det


def wearflat_feasible(sa: int, st: int, x: float, y: float, ga: float, gt: float, G: np.ndarray,
                      bound: float, arm: float, slack_v: float, slack_f: float) -> bool:
    va = ga + G[0, 0] * x + G[0, 1] * y
    vt = gt + G[1, 0] * x + G[1, 1] * y
    if sa == AXIAL_FULL:
        if va < -slack_v:
            return False
    elif sa == AXIAL_FREE:
        return va <= slack_v
    elif x < -bound - slack_f or x > slack_f:
        return False
    if st == SLIP_FORWARD:
        return vt >= -slack_v
    if st == SLIP_BACKWARD:
        return vt <= slack_v
    return abs(y) <= -arm * x + slack_f


def solve_wearflat(ga: float, gt: float, G: np.ndarray, bound: float, arm: float,
                   state: tuple[int, int], slack_v: float, slack_f: float
                   ) -> tuple[float, float, tuple[int, int]] | None:
    """Previous active state first, then all nine; None when none is feasible."""
    states = [state] + [(sa, st) for sa in range(3) for st in range(3)
                        if not (sa == AXIAL_FREE and st > 0)]
    for sa, st in states:
        candidate = wearflat_candidate(sa, st, ga, gt, G, bound, arm)
        if candidate is not None and wearflat_feasible(sa, st, *candidate, ga, gt, G, bound, arm,
                                                       slack_v, slack_f):
            return candidate[0], candidate[1], (sa, st)
    return None


def solve_disc(gx: float, gy: float, H: np.ndarray, bound: float) -> tuple[float, float]:
    """Isotropic Coulomb disc (25): stick, or Lambda = -(H + s I)^-1 g on the circle |Lambda| =
    bound with s from Newton's method on 1/|Lambda(s)| - 1/bound."""
    if bound <= 0.0:
        return 0.0, 0.0
    g = np.array([gx, gy])
    lam = -np.linalg.solve(H, g)
    if lam @ lam <= bound * bound:
        return float(lam[0]), float(lam[1])
    s = 0.0
    for _ in range(60):
        shifted = H + s * np.eye(2)
        lam = -np.linalg.solve(shifted, g)
        norm = math.sqrt(lam @ lam)
        h = np.linalg.solve(shifted, lam)
        step = (1.0 / norm - 1.0 / bound) / (lam @ h / norm**3)
        s -= step
        if abs(step) <= 1e-15 * s:
            break
    lam = -np.linalg.solve(H + s * np.eye(2), g)
    lam *= bound / math.sqrt(lam @ lam)
    return float(lam[0]), float(lam[1])


def law_residual(lam: np.ndarray, gamma: np.ndarray, G: np.ndarray, bound: float, arm: float,
                 disc_bounds: np.ndarray) -> float:
    """Natural-map residual of all laws (eqs. 16, 17, 26)."""
    pa = min(max(lam[0] - gamma[0] / G[0, 0], -bound), 0.0)
    bound_t = -arm * lam[0]
    pt = min(max(lam[1] - gamma[1] / G[1, 1], -bound_t), bound_t)
    res = max(abs(lam[0] - pa), abs(lam[1] - pt))
    for d, disc_bound in enumerate(disc_bounds):
        i = 2 + 2 * d
        r = 1.0 / max(G[i, i], G[i + 1, i + 1])
        p = lam[i:i + 2] - r * gamma[i:i + 2]
        norm = math.sqrt(p @ p)
        if norm > disc_bound:
            p = p * (disc_bound / norm)
        res = max(res, float(np.max(np.abs(lam[i:i + 2] - p))))
    return res


class PlainIntegrator:
    """Plain Python/NumPy copy of the kernel scheme, started from an `Integrator`'s state."""

    def __init__(self, integrator: Integrator) -> None:
        s = integrator
        v = s.values
        self.dt = float(v[kernel.S_DT])
        self.w_f, self.arm = float(v[kernel.S_W_F]), float(v[kernel.S_ARM])
        self.k_cut, self.k_torque = float(v[kernel.S_K_CUT]), float(v[kernel.S_K_TORQUE])
        self.blade_angle = float(v[kernel.S_BLADE_ANGLE])
        self.tol, self.max_iter = float(v[kernel.S_TOL]), int(v[kernel.S_MAX_ITER])
        self.backward_speed = float(v[kernel.S_BACKWARD_SPEED])
        self.A_u, self.A_f, self.AW, self.G = s.A_u.copy(), s.A_f.copy(), s.AW.copy(), s.G.copy()
        self.K, self.f0, self.f1, self.W = s.K.copy(), s.f0.copy(), s.f1.copy(), s.W.copy()
        self.w_a, self.w_t = self.W[:, 0].copy(), self.W[:, 1].copy()
        self.disc_bounds = s.disc_bounds.copy()
        self.t = s.t
        self.q, self.u, self.lam = s.q.copy(), s.u.copy(), s.lam.copy()
        state = s.int_state
        self.state = (int(state[kernel.I_AXIAL]), int(state[kernel.I_TORQUE]))
        head, tail = int(state[kernel.I_HEAD]), int(state[kernel.I_TAIL])
        mask = s.hist_phi.shape[0] - 1
        order = [k & mask for k in range(tail, head)]
        self.hist_phi = [float(x) for x in s.hist_phi[order]]
        self.hist_ub = [float(x) for x in s.hist_ub[order]]
        self.ptr = int(state[kernel.I_PTR]) - tail
        self.nonconverged_steps = 0

    def delayed_bit_position(self, target: float) -> float:
        """U_b where Phi_b last equalled ``target`` (eq. 8): pointer walk, linear interpolation."""
        phi, ptr, last = self.hist_phi, self.ptr, len(self.hist_phi) - 1
        while ptr + 1 <= last and phi[ptr + 1] <= target:
            ptr += 1
        while ptr > 0 and phi[ptr] > target:
            ptr -= 1
        self.ptr = ptr
        if phi[ptr] > target or ptr + 1 > last:
            return self.hist_ub[ptr]
        frac = (target - phi[ptr]) / (phi[ptr + 1] - phi[ptr])
        return self.hist_ub[ptr] + frac * (self.hist_ub[ptr + 1] - self.hist_ub[ptr])

    def solve_laws(self, gamma_free: np.ndarray, impulse: np.ndarray,
                   bound: float) -> tuple[np.ndarray, bool]:
        """All set-valued laws of one step (block Gauss-Seidel of exact block solves)."""
        G, arm = self.G, self.arm
        scale = max(bound, 1e-300)
        slack_f = 1e-12 * scale
        slack_v = 1e-12 * (abs(gamma_free[0]) + abs(gamma_free[1]) + 1e-3)
        if not np.any(self.disc_bounds > 0.0):
            impulse[2:] = 0.0
            solution = solve_wearflat(gamma_free[0], gamma_free[1], G, bound, arm, self.state,
                                      slack_v, slack_f)
            if solution is None:
                return impulse, False
            impulse[0], impulse[1], self.state = solution
            return impulse, True
        gamma = gamma_free + G @ impulse
        for _ in range(self.max_iter):
            ga = gamma[0] - G[0, 0] * impulse[0] - G[0, 1] * impulse[1]
            gt = gamma[1] - G[1, 0] * impulse[0] - G[1, 1] * impulse[1]
            solution = solve_wearflat(ga, gt, G, bound, arm, self.state, slack_v, slack_f)
            if solution is None:
                return impulse, False
            x, y, self.state = solution
            gamma += G[:, 0] * (x - impulse[0]) + G[:, 1] * (y - impulse[1])
            impulse[0], impulse[1] = x, y
            for d, disc_bound in enumerate(self.disc_bounds * self.dt):
                i = 2 + 2 * d
                H = G[i:i + 2, i:i + 2]
                g = gamma[i:i + 2] - H @ impulse[i:i + 2]
                new = np.array(solve_disc(g[0], g[1], H, disc_bound))
                gamma += G[:, i:i + 2] @ (new - impulse[i:i + 2])
                impulse[i:i + 2] = new
            if law_residual(impulse, gamma, G, bound, arm, self.disc_bounds * self.dt) \
                    <= self.tol * scale:
                return impulse, True
        return impulse, False

    def step(self) -> tuple[float, float, float]:
        """One Moreau midpoint step; returns (W^c, T^c, d_n) of the step."""
        dt = self.dt
        t_mid = self.t + 0.5 * dt
        q_mid = self.q + 0.5 * dt * self.u
        depth = self.w_a @ q_mid - self.delayed_bit_position(self.w_t @ q_mid - self.blade_angle)
        contact = 1.0 if depth >= 0.0 else 0.0  # eqs. (6)-(8); bouncing: no contact
        cutting = depth >= 0.0 and self.w_t @ self.u >= -self.backward_speed
        w_cut = self.k_cut * depth if cutting else 0.0
        t_cut = self.k_torque * depth if cutting else 0.0
        force = self.f0 + self.f1 * t_mid - self.K @ q_mid - self.w_a * w_cut - self.w_t * t_cut
        u_free = self.A_u @ self.u + self.A_f @ force
        impulse, converged = self.solve_laws(self.W.T @ u_free, self.lam * dt,
                                             self.w_f * dt * contact)
        self.nonconverged_steps += not converged
        self.u = u_free + self.AW @ impulse
        self.q = q_mid + 0.5 * dt * self.u
        self.lam = impulse / dt
        self.t = t_mid + 0.5 * dt
        self.hist_phi.append(float(self.w_t @ self.q))
        self.hist_ub.append(float(self.w_a @ self.q))
        return w_cut, t_cut, depth

    def advance(self, n_steps: int, record_every: int = 1) -> np.ndarray:
        """Take ``n_steps`` steps; rows [t, q, u, W^c, T^c, d_n, lambda] every ``record_every``."""
        rows = []
        for k in range(n_steps):
            cut = self.step()
            if (k + 1) % record_every == 0:
                rows.append(np.concatenate(([self.t], self.q, self.u, cut, self.lam)))
        return np.array(rows)
