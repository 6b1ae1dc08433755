"""The ``regularised`` method: what a researcher would otherwise write -- the model with
regularised laws integrated by one of scipy's `solve_ivp` solvers, with a dense-output history
for the state-dependent delay.

The set-valued laws are smoothed with sgn(v) ~ v / sqrt(v^2 + eps^2 v_ref^2):

    lambda_ba = -W_f (1 + sgn(U_b'))/2                     (eq. 9,  v_ref = V0)
    lambda_bt = c lambda_ba sgn(Phi_b')                     (eq. 12, v_ref = Omega0)
    lambda_T  = -bound gamma / sqrt(|gamma|^2 + eps^2 (R Omega0)^2)   (eq. 25, each disc)

and the delayed cutting law (6)-(8) reads U_b at the past instant where Phi_b was 2 pi / n less,
found on the dense output of the accepted steps (Newton's method on the step's interpolant).
`solve_ivp` itself only hands out its dense output after the run, which a state-dependent delay
needs during it, so `RegularisedIntegrator` drives solve_ivp's own `OdeSolver` step loop (what
solve_ivp does inside) and keeps each accepted step's interpolant. Running integrals of W^c, T^c
and lambda are extra ODE states, and the records come in the kernel's layout at the settings'
record interval, so the measures and the stopping rule are drillstring's own, exactly as for the
kernel. `RegularisedIntegrator` implements `drillstring.simulation.stepper.Stepper`, as
`drillstring.numerics.integrator.Integrator` does.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy import integrate

from drillstring.errors import InputError, as_float, renamed, require
from drillstring.laws import law_module
from drillstring.laws.scales import Scales
from drillstring.numerics.counters import Counters
from drillstring.numerics.integrator import Channels, SolverSettings
from drillstring.numerics.nominal import NominalSolution
from drillstring.physics.matrices import dense
from drillstring.physics.models import Model

SOLVERS = {
    "LSODA": integrate.LSODA,
    "RK45": integrate.RK45,
    "DOP853": integrate.DOP853,
    "Radau": integrate.Radau,
    "BDF": integrate.BDF,
}


@renamed({"rtol": "local_error_rtol"})
@dataclass(frozen=True)
class Regularisation:
    """Options of the ``regularised`` method. The defaults agree with the set-valued measures
    within 1 % (tested).

    Parameters
    ----------
    eps
        Smoothing of the set-valued laws relative to the velocity scales (V0, Omega0,
        R Omega0) [-], in (0, 1).
    local_error_rtol
        Bound on the ODE solver's local error estimate per step, relative to each state
        (atol = local_error_rtol times each state's scale) [-], in (0, 1); formerly ``rtol``
        (which still works with a `DeprecationWarning`).
    solver
        The scipy solver (`SOLVERS`).
    wall_limit
        Wall time after which the run stops [s], > 0 (status "timed_out").
    """

    eps: float = 1e-2
    local_error_rtol: float = 1e-6
    solver: str = "LSODA"
    wall_limit: float = math.inf

    def __post_init__(self) -> None:
        for name in ("eps", "local_error_rtol"):
            value = as_float(name, getattr(self, name))
            require(0 < value < 1, name, value, "", "must lie in (0, 1)")
            object.__setattr__(self, name, value)
        require(
            self.solver in SOLVERS, "solver", self.solver, "", f"choose one of {', '.join(SOLVERS)}"
        )
        limit = as_float("wall_limit", self.wall_limit, "s")
        require(limit > 0, "wall_limit", self.wall_limit, "s", "must be a number > 0")
        object.__setattr__(self, "wall_limit", limit)


class DelayHistory:
    """Phi_b and U_b of the past: the nominal motion before t = 0, then the dense output of
    every accepted step (steps the delay can no longer reach are dropped)."""

    def __init__(self, model: Model, nominal: NominalSolution, y0: np.ndarray) -> None:
        self.n = model.n_dof
        self.w_a, self.w_t = model.W[:, 0], model.W[:, 1]
        self.nominal = nominal
        self.t_end = [0.0]
        self.phi_end = [float(self.w_t @ y0[: self.n])]
        self.ub_end = [float(self.w_a @ y0[: self.n])]
        self.steps: list = [None]  # steps[k] interpolates (t_end[k-1], t_end[k])
        self.ptr = 0

    def append(self, t: float, y: np.ndarray, interpolant: Callable[[float], np.ndarray]) -> None:
        self.t_end.append(t)
        self.phi_end.append(float(self.w_t @ y[: self.n]))
        self.ub_end.append(float(self.w_a @ y[: self.n]))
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
            speed = self.w_t @ y[n : 2 * n]
            s_new = s - error / speed if speed > 0.0 else 0.5 * (lo + hi)
            s = s_new if lo < s_new < hi else 0.5 * (lo + hi)
        else:
            y = sol(s)
        return float(self.w_a @ y[:n])


class RegularisedModel:
    """First-order ODE y' = f(t, y) of ``model`` with regularised laws; y = [q, q', integrals of
    W^c, T^c and lambda]."""

    def __init__(
        self,
        model: Model,
        nominal: NominalSolution,
        eps: float,
        backward_speed: float = SolverSettings().backward_speed,
    ) -> None:
        p = model.params
        if model.stop is not None:
            raise InputError(
                f"model {model.name!r} has the AST's stroke limits: the regularised method has "
                "no impact law; use the method 'moreau'"
            )
        if model.formations is not None:
            raise InputError(
                f"model {model.name!r} drills through formations: the regularised method does "
                "not switch the rock at an interface; use the method 'moreau'"
            )
        if model.tag_height is not None:
            raise InputError(
                f"model {model.name!r} tags bottom (tag_height): the regularised method has no "
                "uncut rock top; use the method 'moreau'"
            )
        if model.axial is not None and model.axial.k_line > 0.0:
            raise InputError(
                f"model {model.name!r} hangs from a drill line (a block_speed schedule): the "
                "regularised method has none; use the method 'moreau'"
            )
        self.model = model
        self.n, self.m = model.n_dof, model.n_laws
        self.M_inv = np.linalg.inv(dense(model.M))  # (dense: an independent check, not fast)
        self.K, self.C, self.W = model.K, model.C, model.W
        self.f0, self.f1 = model.f0, model.f1
        self.w_a, self.w_t = model.W[:, 0], model.W[:, 1]
        self.W_f, self.arm = p.W_f, p.wearflat_arm
        self.k_cut, self.k_torque = p.n * p.a_eps_zeta, 0.5 * p.n * p.eps_a2
        self.blade_angle = 2.0 * math.pi / p.n
        omega0 = model.top_drive.speed(0.0)
        self.scales = Scales(axial=eps * nominal.V0, torsion=eps * omega0, disc=eps * p.R * omega0)
        self.set_valued = [law for law in model.laws if law.carries_force]
        self.backward_speed = backward_speed
        self.history: DelayHistory | None = None
        self.bouncing = 0  #: evaluations with the bit off bottom
        self.backward = 0  #: evaluations with the bit turning backwards

    def laws(self, t: float, y: np.ndarray) -> tuple[float, float, np.ndarray]:
        """(W^c, T^c, lambda) at state y."""
        n = self.n
        q, u = y[:n], y[n : 2 * n]
        assert self.history is not None, "the integrator sets the history before the first step"
        depth = self.w_a @ q - self.history.bit_position_at_angle(self.w_t @ q - self.blade_angle)
        bit_speed = self.w_t @ u
        contact = depth >= 0.0  # bouncing: no cutting, no wearflat contact
        cutting = contact and bit_speed >= -self.backward_speed
        self.bouncing += bool(not contact)
        self.backward += bool(bit_speed < -self.backward_speed)
        lam = np.zeros(self.m)
        for law in self.set_valued:  # each law's smoothed force (`drillstring.laws`)
            gamma = self.W[:, law.span].T @ u
            lam[law.span] = law_module(law.kind).smoothed(
                law, gamma, self.model.params, self.scales, contact
            )
        w_cut = self.k_cut * depth if cutting else 0.0
        t_cut = self.k_torque * depth if cutting else 0.0
        return w_cut, t_cut, lam

    def axial_force(self, t: float) -> np.ndarray | float:
        """The axial set-point's force a(t) f_a (`drillstring.physics.hoisting.AxialLoad`)."""
        axial = self.model.axial
        return 0.0 if axial is None else axial.vector * float(axial.amplitude(t))

    def rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        n = self.n
        q, u = y[:n], y[n : 2 * n]
        w_cut, t_cut, lam = self.laws(t, y)
        force = (
            self.f0
            + self.f1 * self.model.top_drive.winding_at(t)
            + self.axial_force(t)
            - self.K @ q
            - self.C @ u
            - self.w_a * w_cut
            - self.w_t * t_cut
            + self.W @ lam
        )
        return np.concatenate((u, self.M_inv @ force, (w_cut, t_cut), lam))


class RegularisedIntegrator:
    """The regularised ``model`` from the state (q0, u0) at t = 0, stepped by scipy's solver
    up to ``t_end`` [s], a `drillstring.simulation.stepper.Stepper` (records in the kernel's
    layout every ``settings.record_interval``; columns the analysis does not use are NaN)."""

    def __init__(
        self,
        model: Model,
        nominal: NominalSolution,
        q0: np.ndarray,
        u0: np.ndarray,
        settings: SolverSettings,
        t_end: float,
        options: Regularisation = Regularisation(),
    ) -> None:
        self.model, self.settings, self.options = model, settings, options
        self.ode = RegularisedModel(model, nominal, options.eps, settings.backward_speed)
        n, m = model.n_dof, model.n_laws
        y0 = np.concatenate((q0, u0, np.zeros(2 + m)))
        self.history = self.ode.history = DelayHistory(model, nominal, y0)
        p = model.params
        axial = model.axial_pattern > 0
        scale = np.concatenate(
            (
                np.where(axial, p.L_star, 1e-2),
                np.where(axial, nominal.V0, 1e-2 * model.conditions.Omega0),
                np.full(2 + m, p.W_f * 1e-3),
            )
        )
        self.rhs_calls = 0

        def fun(t: float, y: np.ndarray) -> np.ndarray:
            self.rhs_calls += 1
            return self.ode.rhs(t, y)

        self.solver = SOLVERS[options.solver](
            fun,
            0.0,
            y0,
            t_end,
            rtol=options.local_error_rtol,
            atol=options.local_error_rtol * scale,
        )
        self.channels = Channels(n, m)
        self.interval = settings.record_interval
        self.steps = 0
        self.records_written = 0  # rows after the initial one
        self.diverged_at: float | None = None
        self.timed_out = False
        self.wall_time = 0.0
        self._initial = self._row(0.0, y0)[None, :]

    @property
    def t(self) -> float:
        """Simulated time of the last record written [s]."""
        return self.records_written * self.interval

    @property
    def dt(self) -> float:
        """Mean accepted step [s] (the solver's steps vary)."""
        return self.solver.t / self.steps if self.steps else math.nan

    @property
    def counters(self) -> Counters:
        """Accepted steps, right-hand-side calls, evaluations with the bit off bottom or
        turning backwards and whether the wall-time limit ended the run (`Counters`; no
        certificate, so no ``uncertified_steps``)."""
        return Counters(
            steps=self.steps,
            rhs_calls=self.rhs_calls,
            bouncing_steps=self.ode.bouncing,
            backward_steps=self.ode.backward,
            wall_limit_hit=self.timed_out,
        )

    @property
    def history_capacity(self) -> int:
        """Accepted steps held in the delay history [-]."""
        return len(self.history.t_end)

    def initial_record(self) -> np.ndarray:
        """The record of the initial state, one row of the kernel's layout."""
        return self._initial

    def records_needed(self, duration: float) -> int:
        """Rows that `advance` may write for ``duration`` [s]."""
        return math.floor(duration / self.interval + 1e-9) + 1

    def advance(self, duration: float, out: np.ndarray | None = None) -> np.ndarray:
        """Step until ``duration`` more seconds of records are written (or the solver fails,
        reaches t_end or the wall-time limit); return the new records."""
        target = self.records_written + round(duration / self.interval)
        rows: list[np.ndarray] = []
        start = time.perf_counter()
        solver = self.solver
        while self.records_written < target and self.diverged_at is None and not self.timed_out:
            if solver.status != "running":
                break
            solver.step()
            if solver.status == "failed" or not np.all(np.isfinite(solver.y)):
                self.diverged_at = solver.t
                break
            self.steps += 1
            interpolant = solver.dense_output()
            self.history.append(solver.t, solver.y, interpolant)
            while self.records_written < target and (
                self.records_written + 1
            ) * self.interval <= solver.t * (1 + 1e-12):
                self.records_written += 1
                when = self.records_written * self.interval
                rows.append(self._row(when, interpolant(min(when, solver.t))))
            if self.wall_time + time.perf_counter() - start > self.options.wall_limit:
                self.timed_out = True
        self.wall_time += time.perf_counter() - start
        records = np.array(rows).reshape(len(rows), self.channels.width)
        if out is not None:
            out[: len(records)] = records
        return records

    def _row(self, t: float, y: np.ndarray) -> np.ndarray:
        ch, n, m = self.channels, self.model.n_dof, self.model.n_laws
        row = np.full(ch.width, np.nan)
        row[0] = t
        row[ch.q : ch.q + n] = y[:n]
        row[ch.u : ch.u + n] = y[n : 2 * n]
        row[ch.cum_W_c] = y[2 * n]
        row[ch.cum_T_c] = y[2 * n + 1]
        row[ch.cum_lam : ch.cum_lam + m] = y[2 * n + 2 :]
        # per-step event counters have no meaning for an adaptive ODE solver (its own counts
        # are in `counters`); the stick time stays NaN: smoothed laws have no exact stick
        row[ch.cum_bounce] = row[ch.cum_backward] = 0.0
        return row
