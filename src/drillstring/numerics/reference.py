"""The ``moreau-python`` method: the compiled kernel's Moreau midpoint scheme written as a plain
Python/NumPy prototype (the reference the kernel's speed is measured against).

Same scheme, matrices, laws, exact wearflat active-set solve, scaled disc secular equation with
its Newton warm start, block Gauss-Seidel with the kernel's stopping rule, delay lookup, counters
and record layout as `drillstring.numerics.kernel.advance`, written the way a quick prototype
looks: NumPy matrix-vector products and Python control flow per step, the delay history in
growing Python lists. `ReferenceIntegrator` starts from the state of an
`drillstring.numerics.integrator.Integrator` (its matrices, settings and delay history) and
offers the same interface, so both can be advanced from one state and compared step by step
(tests/test_problem.py: they agree to round-off).
"""

from __future__ import annotations

import math

import numpy as np

from drillstring.numerics import kernel
from drillstring.numerics.integrator import Integrator

AXIAL_FULL, AXIAL_FREE = kernel.AXIAL_FULL, kernel.AXIAL_FREE
SLIP_FORWARD, SLIP_BACKWARD = kernel.TORQUE_SLIP_FORWARD, kernel.TORQUE_SLIP_BACKWARD
#: wearflat active states in the kernel's order of enumeration (axial free has one)
STATES = tuple((sa, st) for sa in range(3) for st in range(3) if not (sa == AXIAL_FREE and st))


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
    for sa, st in (state, *STATES):
        candidate = wearflat_candidate(sa, st, ga, gt, G, bound, arm)
        if candidate is not None and wearflat_feasible(sa, st, *candidate, ga, gt, G, bound, arm,
                                                       slack_v, slack_f):
            return candidate[0], candidate[1], (sa, st)
    return None


def solve_disc(g: np.ndarray, H: np.ndarray, bound: float, shift: float
               ) -> tuple[np.ndarray, float]:
    """Isotropic Coulomb disc (25): stick, or Lambda = -(H + s I)^-1 g on the circle |Lambda| =
    bound, with s from Newton's method on 1 - |mu(s)| for mu = Lambda / bound, started from the
    previous step's ``shift``. Returns (Lambda, s)."""
    if bound <= 0.0:
        return np.zeros(2), 0.0
    h = g / bound
    mu = -np.linalg.solve(H, h)
    if mu @ mu <= 1.0:
        return mu * bound, 0.0
    if shift > 0.0:
        s = shift
    else:  # left of the root
        s = max(0.0, math.sqrt(h @ h) - float(np.max(np.linalg.eigvals(H).real)))
    for _ in range(60):
        shifted = H + s * np.eye(2)
        mu = -np.linalg.solve(shifted, h)
        norm2 = mu @ mu
        step = (1.0 - math.sqrt(norm2)) * norm2 / (mu @ np.linalg.solve(shifted, mu))
        s = max(s - step, 0.5 * s)
        if not abs(step) > 1e-8 * s:
            break
    mu = -np.linalg.solve(H + s * np.eye(2), h)
    return mu * (bound / math.sqrt(mu @ mu)), s


class ReferenceIntegrator:
    """Plain Python/NumPy copy of the kernel scheme, started from an `Integrator`'s state, with
    the `Integrator`'s interface (advance, counters, records)."""

    def __init__(self, integrator: Integrator) -> None:
        s = integrator
        v = s.values
        self.model, self.settings, self.channels = s.model, s.settings, s.channels
        self.dt = float(v[kernel.S_DT])
        self.w_f, self.arm = float(v[kernel.S_W_F]), float(v[kernel.S_ARM])
        self.k_cut, self.k_torque = float(v[kernel.S_K_CUT]), float(v[kernel.S_K_TORQUE])
        self.blade_angle = float(v[kernel.S_BLADE_ANGLE])
        self.tol, self.max_iter = float(v[kernel.S_TOL]), int(v[kernel.S_MAX_ITER])
        self.stick_speed = float(v[kernel.S_STICK_SPEED])
        self.backward_speed = float(v[kernel.S_BACKWARD_SPEED])
        self.A_u, self.A_f, self.AW, self.G = s.A_u.copy(), s.A_f.copy(), s.AW.copy(), s.G.copy()
        self.K, self.f0, self.f1, self.W = s.K.copy(), s.f0.copy(), s.f1.copy(), s.W.copy()
        self.w_a, self.w_t = self.W[:, 0].copy(), self.W[:, 1].copy()
        self.disc_bounds = s.disc_bounds.copy()
        self.time = s.t
        self.q, self.u, self.lam = s.q.copy(), s.u.copy(), s.lam.copy()
        self.acc = s.acc.copy()
        state = s.int_state
        self.state = (int(state[kernel.I_AXIAL]), int(state[kernel.I_TORQUE]))
        self.count = {"steps": int(state[kernel.I_STEPS]),
                      "nonconverged_steps": int(state[kernel.I_NONCONV]),
                      "bouncing_steps": int(state[kernel.I_BOUNCE]),
                      "backward_steps": int(state[kernel.I_BACKWARD]),
                      "max_solver_sweeps": int(state[kernel.I_ITER_MAX])}
        head, tail = int(state[kernel.I_HEAD]), int(state[kernel.I_TAIL])
        mask = s.hist_phi.shape[0] - 1
        order = [k & mask for k in range(tail, head)]
        self.hist_phi = [float(x) for x in s.hist_phi[order]]
        self.hist_ub = [float(x) for x in s.hist_ub[order]]
        self.ptr = int(state[kernel.I_PTR]) - tail
        self.shifts = np.zeros(len(self.disc_bounds))
        self.record_every = s.record_every
        self.diverged_at: float | None = s.diverged_at
        self._initial = s.initial_record()

    # the Integrator's interface ----------------------------------------------------------
    @property
    def t(self) -> float:
        return self.time

    @property
    def counters(self) -> dict[str, int]:
        return dict(self.count)

    @property
    def history_capacity(self) -> int:
        return len(self.hist_phi)

    def initial_record(self) -> np.ndarray:
        return self._initial

    def records_needed(self, duration: float, record_every: int | None = None) -> int:
        every = self.record_every if record_every is None else record_every
        return int(round(duration / self.dt)) // every + 1

    def advance(self, duration: float, record_every: int | None = None,
                out: np.ndarray | None = None) -> np.ndarray:
        """Take round(duration / dt) steps; return a record row (the kernel's layout) every
        ``record_every`` steps, also written into ``out`` when given."""
        every = self.record_every if record_every is None else record_every
        rows = []
        for k in range(int(round(duration / self.dt)) if self.diverged_at is None else 0):
            cut = self.step()
            finite = bool(np.all(np.isfinite(self.u)) and np.all(np.isfinite(self.q)))
            if (k + 1) % every == 0 or not finite:
                rows.append(np.concatenate(([self.time], self.q, self.u, cut, self.lam,
                                            self.acc)))
            if not finite:
                self.diverged_at = self.time
                break
        records = np.array(rows).reshape(len(rows), self.channels.width)
        if out is not None:
            out[:len(records)] = records
        return records

    # the scheme ----------------------------------------------------------------------------
    def delayed_bit_position(self, target: float) -> tuple[float, bool]:
        """U_b where Phi_b last equalled ``target`` (eq. 8): pointer walk, linear interpolation;
        found is False when the target lies outside the kept history."""
        phi, ptr, last = self.hist_phi, self.ptr, len(self.hist_phi) - 1
        while ptr + 1 <= last and phi[ptr + 1] <= target:
            ptr += 1
        while ptr > 0 and phi[ptr] > target:
            ptr -= 1
        self.ptr = ptr
        if phi[ptr] > target or ptr + 1 > last:
            return self.hist_ub[ptr], False
        frac = (target - phi[ptr]) / (phi[ptr + 1] - phi[ptr])
        return self.hist_ub[ptr] + frac * (self.hist_ub[ptr + 1] - self.hist_ub[ptr]), True

    def solve_laws(self, gamma_free: np.ndarray, impulse: np.ndarray,
                   bound: float) -> tuple[np.ndarray, bool, int]:
        """All set-valued laws of one step: block Gauss-Seidel of exact block solves, stopped
        once every block has been solved without a change above tol (the kernel's rule)."""
        G, arm, discs = self.G, self.arm, self.disc_bounds * self.dt
        scale = max(bound, 1e-300, *discs)
        slack_f = 1e-12 * scale
        slack_v = 1e-12 * (abs(gamma_free[0]) + abs(gamma_free[1]) + 1e-3)
        active = [d for d, b in enumerate(discs) if b > 0.0]
        if not active:
            impulse[2:] = 0.0
            solution = solve_wearflat(gamma_free[0], gamma_free[1], G, bound, arm, self.state,
                                      slack_v, slack_f)
            if solution is None:
                return impulse, False, 1
            impulse[0], impulse[1], self.state = solution
            return impulse, True, 1
        for d, b in enumerate(discs):
            if b <= 0.0:
                impulse[2 + 2 * d:4 + 2 * d] = 0.0
        blocks, step_tol = 1 + len(active), self.tol * scale
        unchanged, iteration = 0, 0
        while iteration < self.max_iter:
            iteration += 1
            g = gamma_free[:2] + G[:2, 2:] @ impulse[2:]
            solution = solve_wearflat(g[0], g[1], G, bound, arm, self.state, slack_v, slack_f)
            if solution is None:
                return impulse, False, iteration
            x, y, self.state = solution
            change = max(abs(x - impulse[0]), abs(y - impulse[1]))
            impulse[0], impulse[1] = x, y
            unchanged = unchanged + 1 if change <= step_tol else 1
            if unchanged >= blocks:
                return impulse, True, iteration
            for d in active:
                i = slice(2 + 2 * d, 4 + 2 * d)
                H = G[i, i]
                g = gamma_free[i] + G[i, :] @ impulse - H @ impulse[i]
                new, self.shifts[d] = solve_disc(g, H, discs[d], self.shifts[d])
                change = float(np.max(np.abs(new - impulse[i])))
                impulse[i] = new
                unchanged = unchanged + 1 if change <= step_tol else 1
                if unchanged >= blocks:
                    return impulse, True, iteration
        return impulse, False, iteration

    def step(self) -> tuple[float, float, float]:
        """One Moreau midpoint step; returns (W^c, T^c, d_n) of the step."""
        dt, m = self.dt, len(self.lam)
        t_mid = self.time + 0.5 * dt
        q_mid = self.q + 0.5 * dt * self.u
        past, found = self.delayed_bit_position(self.w_t @ q_mid - self.blade_angle)
        depth = self.w_a @ q_mid - past  # eqs. (6)-(8)
        if not found:  # only after a long backward rotation: flagged as such
            self.count["backward_steps"] += 1
            self.acc[2 + m + 2] += 1.0
        cutting, contact = True, 1.0
        if depth < 0.0:  # bit bouncing: no cutting, no wearflat contact
            self.count["bouncing_steps"] += 1
            self.acc[2 + m + 1] += 1.0
            cutting, contact = False, 0.0
        if self.w_t @ self.u < -self.backward_speed:
            self.count["backward_steps"] += 1
            self.acc[2 + m + 2] += 1.0
            cutting = False
        w_cut = self.k_cut * depth if cutting else 0.0
        t_cut = self.k_torque * depth if cutting else 0.0
        force = self.f0 + self.f1 * t_mid - self.K @ q_mid - self.w_a * w_cut - self.w_t * t_cut
        u_free = self.A_u @ self.u + self.A_f @ force
        impulse, converged, sweeps = self.solve_laws(self.W.T @ u_free, self.lam * dt,
                                                     self.w_f * dt * contact)
        if not converged:
            self.count["nonconverged_steps"] += 1
            self.acc[2 + m + 3] += 1.0
        self.count["max_solver_sweeps"] = max(self.count["max_solver_sweeps"], sweeps)
        self.u = u_free + self.AW @ impulse
        self.q = q_mid + 0.5 * dt * self.u
        self.lam = impulse / dt
        self.time = t_mid + 0.5 * dt
        self.count["steps"] += 1
        self.acc[0] += w_cut * dt
        self.acc[1] += t_cut * dt
        self.acc[2:2 + m] += impulse
        if abs(self.W[:, 1] @ self.u) <= self.stick_speed:
            self.acc[2 + m] += dt
        self.hist_phi.append(float(self.w_t @ self.q))
        self.hist_ub.append(float(self.w_a @ self.q))
        if self.ptr > 1 << 16:  # drop what the delay no longer reaches (keep a margin)
            drop = self.ptr - (1 << 14)
            del self.hist_phi[:drop], self.hist_ub[:drop]
            self.ptr -= drop
        return w_cut, t_cut, depth
