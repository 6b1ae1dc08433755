"""Baseline 2: what a researcher would otherwise write -- the model with regularised laws
integrated by scipy's `solve_ivp` solvers, with a dense-output history for the state-dependent
delay.

The set-valued laws are smoothed with sgn(v) ~ v / sqrt(v^2 + eps^2 v_ref^2):

    lambda_ba = -W_f (1 + sgn(U_b'))/2                     (eq. 9,  v_ref = V0)
    lambda_bt = c lambda_ba sgn(Phi_b')                     (eq. 12, v_ref = Omega0)
    lambda_T  = -bound gamma / sqrt(|gamma|^2 + eps^2 (R Omega0)^2)   (eq. 25, each disc)

and the delayed cutting law (6)-(8) reads U_b at the past instant where Phi_b was 2 pi / n less,
found on the dense output of the accepted steps (Newton's method on the step's interpolant).
`solve_ivp` itself only hands out its dense output after the run, which a state-dependent delay
needs during it, so this drives solve_ivp's own `OdeSolver` step loop (what solve_ivp does inside)
and keeps each accepted step's interpolant. Running integrals of W^c, T^c and lambda are extra
ODE states, so the measures come out of drillstring's own analysis (`Trajectory`) exactly as for
the kernel, on records sampled at the same spacing (fixed duration or the same stop-when-settled
rule).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from scipy import integrate

from drillstring.simulation.analysis import Measures, Trajectory
from drillstring.physics.models import Model
from drillstring.physics.nominal import NominalSolution, initial_state, nominal_solution
from drillstring.simulation.runner import CHUNK
from drillstring.numerics.integrator import Channels, SolverSettings

SOLVERS = {"LSODA": integrate.LSODA, "RK45": integrate.RK45, "DOP853": integrate.DOP853,
           "Radau": integrate.Radau, "BDF": integrate.BDF}


@dataclass(frozen=True)
class Regularisation:
    """Smoothing and tolerances of one regularised run: eps relative to the velocity scales
    (V0, Omega0, R Omega0); rtol of the solver, atol = rtol times each state's scale."""

    eps: float
    rtol: float
    method: str = "LSODA"


class DelayHistory:
    """Phi_b and U_b of the past: the nominal motion before t = 0, then the dense output of
    every accepted step (steps the delay can no longer reach are dropped)."""

    def __init__(self, model: Model, nominal: NominalSolution, y0: np.ndarray) -> None:
        self.n = model.n_dof
        self.w_a, self.w_t = model.W[:, 0], model.W[:, 1]
        self.nominal = nominal
        self.t_end = [0.0]
        self.phi_end = [float(self.w_t @ y0[:self.n])]
        self.ub_end = [float(self.w_a @ y0[:self.n])]
        self.steps: list = [None]  # steps[k] interpolates (t_end[k-1], t_end[k])
        self.ptr = 0

    def append(self, t: float, y: np.ndarray, interpolant) -> None:
        self.t_end.append(t)
        self.phi_end.append(float(self.w_t @ y[:self.n]))
        self.ub_end.append(float(self.w_a @ y[:self.n]))
        self.steps.append(interpolant)
        if self.ptr > 4096:  # drop what the delay cannot reach any more (keep a margin)
            drop = self.ptr - 1024
            for column in (self.t_end, self.phi_end, self.ub_end, self.steps):
                del column[:drop]
            self.ptr -= drop

    def bit_position_at_angle(self, target: float) -> float:
        """U_b at the latest past instant with Phi_b = target (eq. 8)."""
        phi, last = self.phi_end, len(self.phi_end) - 1
        ptr = self.ptr
        while ptr + 1 <= last and phi[ptr + 1] <= target:
            ptr += 1
        while ptr > 0 and phi[ptr] > target:
            ptr -= 1
        self.ptr = ptr
        if phi[ptr] > target:  # before t = 0: the nominal motion
            nominal = self.nominal
            q0 = nominal.q_offset
            s = (target - self.w_t @ q0) / (self.w_t @ nominal.velocity)
            return float(self.w_a @ nominal.position(s))
        if ptr == last:  # delay shorter than the step being taken
            return self.ub_end[ptr]
        lo, hi = self.t_end[ptr], self.t_end[ptr + 1]
        span = phi[ptr + 1] - phi[ptr]
        s = lo + (hi - lo) * ((target - phi[ptr]) / span if span > 0.0 else 0.0)
        sol = self.steps[ptr + 1]
        n = self.n
        for _ in range(8):  # safeguarded Newton on Phi_b(s) = target
            y = sol(s)
            error = self.w_t @ y[:n] - target
            if abs(error) <= 1e-12 * (1.0 + abs(target)):
                break
            if error > 0.0:
                hi = s
            else:
                lo = s
            speed = self.w_t @ y[n:2 * n]
            s_new = s - error / speed if speed > 0.0 else 0.5 * (lo + hi)
            s = s_new if lo < s_new < hi else 0.5 * (lo + hi)
        else:
            y = sol(s)
        return float(self.w_a @ y[:n])


class RegularisedModel:
    """First-order ODE y' = f(t, y) of ``model`` with regularised laws; y = [q, q', integrals of
    W^c, T^c and lambda]."""

    def __init__(self, model: Model, nominal: NominalSolution, eps: float) -> None:
        p = model.params
        self.model = model
        self.n, self.m = model.n_dof, model.n_laws
        self.M_inv = np.linalg.inv(model.M)
        self.K, self.C, self.W = model.K, model.C, model.W
        self.f0, self.f1 = model.f0, model.f1
        self.w_a, self.w_t = model.W[:, 0], model.W[:, 1]
        self.W_f, self.arm = p.W_f, p.wearflat_arm
        self.k_cut, self.k_torque = p.n * p.a_eps_zeta, 0.5 * p.n * p.eps_a2
        self.blade_angle = 2.0 * math.pi / p.n
        omega0 = model.conditions.Omega0
        self.eps_axial = eps * nominal.V0
        self.eps_torsion = eps * omega0
        self.eps_disc = eps * p.R * omega0
        self.disc_bounds = model.disc_bounds
        self.backward_speed = SolverSettings().backward_speed
        self.history: DelayHistory | None = None

    def laws(self, t: float, y: np.ndarray) -> tuple[float, float, np.ndarray]:
        """(W^c, T^c, lambda) at state y."""
        n = self.n
        q, u = y[:n], y[n:2 * n]
        depth = self.w_a @ q - self.history.bit_position_at_angle(self.w_t @ q - self.blade_angle)
        bit_speed = self.w_t @ u
        contact = depth >= 0.0  # bouncing: no cutting, no wearflat contact
        cutting = contact and bit_speed >= -self.backward_speed
        lam = np.zeros(self.m)
        if contact:
            axial = self.w_a @ u
            lam[0] = -0.5 * self.W_f * (1.0 + axial / math.hypot(axial, self.eps_axial))
            lam[1] = self.arm * lam[0] * bit_speed / math.hypot(bit_speed, self.eps_torsion)
        for d, bound in enumerate(self.disc_bounds):
            if bound > 0.0:
                cols = slice(2 + 2 * d, 4 + 2 * d)
                gamma = self.W[:, cols].T @ u
                lam[cols] = -bound * gamma / math.sqrt(gamma @ gamma + self.eps_disc ** 2)
        w_cut = self.k_cut * depth if cutting else 0.0
        t_cut = self.k_torque * depth if cutting else 0.0
        return w_cut, t_cut, lam

    def rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        n = self.n
        q, u = y[:n], y[n:2 * n]
        w_cut, t_cut, lam = self.laws(t, y)
        force = (self.f0 + self.f1 * t - self.K @ q - self.C @ u - self.w_a * w_cut
                 - self.w_t * t_cut + self.W @ lam)
        return np.concatenate((u, self.M_inv @ force, (w_cut, t_cut), lam))


@dataclass
class RegularisedResult:
    setting: Regularisation
    measures: Measures
    duration: float  #: simulated [s]
    wall_time: float  #: [s]
    steps: int  #: accepted solver steps
    rhs_calls: int
    timed_out: bool


def simulate_regularised(model: Model, setting: Regularisation, duration: float,
                         settle: bool = True, wall_limit: float = math.inf,
                         record_interval: float = SolverSettings().record_interval
                         ) -> RegularisedResult:
    """Integrate the regularised ``model`` from the paper's initial state for ``duration`` [s]
    (with ``settle``: at most, stopping once the limit cycle has settled by drillstring's test,
    checked every CHUNK seconds); give up once ``wall_limit`` [s] of wall time is spent."""
    start = time.perf_counter()
    nominal = nominal_solution(model)
    q0, u0 = initial_state(model, nominal)
    ode = RegularisedModel(model, nominal, setting.eps)
    n, m = model.n_dof, model.n_laws
    y0 = np.concatenate((q0, u0, np.zeros(2 + m)))
    ode.history = DelayHistory(model, nominal, y0)
    p = model.params
    axial = model.axial_pattern > 0
    scale_q = np.where(axial, p.L_star, 1e-2)
    scale_u = np.where(axial, nominal.V0, 1e-2 * model.conditions.Omega0)
    scale = np.concatenate((scale_q, scale_u, np.full(2 + m, p.W_f * 1e-3)))
    calls = [0]

    def fun(t: float, y: np.ndarray) -> np.ndarray:
        calls[0] += 1
        return ode.rhs(t, y)

    solver = SOLVERS[setting.method](fun, 0.0, y0, duration, rtol=setting.rtol,
                                     atol=setting.rtol * scale)
    channels = Channels(n, m)
    rows: list[np.ndarray] = [_record(channels, 0.0, y0, n, m)]
    next_record = record_interval
    next_check = CHUNK
    measures, steps, timed_out = Measures.invalid(), 0, False
    while solver.status == "running":
        solver.step()
        steps += 1
        interpolant = solver.dense_output()
        ode.history.append(solver.t, solver.y, interpolant)
        while next_record <= solver.t:
            rows.append(_record(channels, next_record, interpolant(next_record), n, m))
            next_record += record_interval
        if time.perf_counter() - start > wall_limit:
            timed_out = True
            break
        if settle and solver.t >= next_check and solver.status == "running":
            next_check += CHUNK
            measures = Trajectory(model, np.array(rows)).steady_measures()
            if measures.settled:
                break
    if not settle or not measures.settled:
        measures = Trajectory(model, np.array(rows)).steady_measures(fixed_duration=not settle)
    return RegularisedResult(setting=setting, measures=measures, duration=solver.t,
                             wall_time=time.perf_counter() - start, steps=steps,
                             rhs_calls=calls[0], timed_out=timed_out)


def _record(channels: Channels, t: float, y: np.ndarray, n: int, m: int) -> np.ndarray:
    """A record row in the kernel's layout; columns the analysis does not use are NaN."""
    row = np.full(channels.width, np.nan)
    row[0] = t
    row[channels.q:channels.q + n] = y[:n]
    row[channels.u:channels.u + n] = y[n:2 * n]
    row[channels.cum_W_c] = y[2 * n]
    row[channels.cum_T_c] = y[2 * n + 1]
    row[channels.cum_lam:channels.cum_lam + m] = y[2 * n + 2:]
    row[channels.cum_bounce] = 0.0
    return row


def relative_errors(measures: Measures, reference: Measures) -> dict[str, float]:
    """|regularised / set-valued - 1| of ROP and drilling efficiency."""
    return {"rop": abs(measures.rop / reference.rop - 1.0),
            "efficiency": abs(measures.efficiency / reference.efficiency - 1.0)}


#: the tightening ladder: smoothing and tolerances tightened together
LADDER = (Regularisation(1e-1, 1e-4), Regularisation(3e-2, 1e-5), Regularisation(1e-2, 1e-6),
          Regularisation(3e-3, 1e-7), Regularisation(1e-3, 1e-8), Regularisation(3e-4, 1e-9))


def match_accuracy(model: Model, reference: Measures, duration: float, budget: float,
                   target: float = 0.01, ladder: tuple[Regularisation, ...] = LADDER
                   ) -> tuple[RegularisedResult | None, list[dict]]:
    """Tighten eps and the tolerances along ``ladder`` until ROP and efficiency over a fixed
    ``duration`` [s] agree with the set-valued ``reference`` (the kernel's measures over the
    same duration) within ``target``, within ``budget`` seconds of wall time in all.
    Returns (the first matching run or None, a log of every attempt)."""
    start = time.perf_counter()
    log = []
    for setting in ladder:
        left = budget - (time.perf_counter() - start)
        if left <= 0.0:
            break
        result = simulate_regularised(model, setting, duration, settle=False, wall_limit=left)
        errors = relative_errors(result.measures, reference)
        matched = not result.timed_out and max(errors.values()) <= target
        log.append({"eps": setting.eps, "rtol": setting.rtol, "method": setting.method,
                    "rop_error": errors["rop"], "efficiency_error": errors["efficiency"],
                    "settled": result.measures.settled, "timed_out": result.timed_out,
                    "duration_s": result.duration, "wall_s": result.wall_time,
                    "steps": result.steps, "rhs_calls": result.rhs_calls, "matched": matched})
        if matched:
            return result, log
    return None, log
