"""Time-stepper driver: prepares the kernel's matrices and state and runs it in chunks.

This is plain Python around `drillstring.numerics.kernel.advance`. An `Integrator` can be advanced
repeatedly (the analysis layer uses that to stop once the limit cycle has settled); its memory is
the delay history (grown only as far as the delay needs) plus the records asked for.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from drillstring.numerics import kernel
from drillstring.errors import require, require_number
from drillstring.physics.models import Model, stiffest_frequency
from drillstring.physics.nominal import NominalSolution

#: default step: this many steps per period of the stiffest mode (see `default_dt`)
STEPS_PER_FASTEST_PERIOD = 400
#: and never more than this [s]
MAX_DEFAULT_DT = 2e-4


@dataclass(frozen=True)
class SolverSettings:
    """Numerical settings of the time-stepper.

    dt: step size [s]; None chooses `default_dt` for the model.
    tol: per-step tolerance of the block solves, relative to W_f dt (see `kernel.solve_laws`).
    max_iter: block Gauss-Seidel sweeps per step before a step counts as not converged (rare
        degenerate steps, with a sticking force shared by a saturated wearflat and a saturated
        disc, need a few hundred).
    record_interval: spacing of the stored time series [s] (averages use exact running integrals,
        so this only affects plots, the cycle markers and min/max speeds).
    stick_speed: |Phi_b'| below which the bit counts as stuck [rad/s].
    backward_speed: Phi_b' below minus this counts as backward rotation [rad/s].
    """

    dt: float | None = None
    tol: float = 1e-10
    max_iter: int = 5000
    record_interval: float = 5e-3
    stick_speed: float = 1e-4
    backward_speed: float = 1e-4

    def __post_init__(self) -> None:
        for name in ("tol", "record_interval", "stick_speed", "backward_speed"):
            require_number(name, getattr(self, name))
        if self.dt is not None:
            require_number("dt", self.dt, "s")
            require(math.isfinite(self.dt) and self.dt > 0, "dt", self.dt, "s",
                    "the step size must be a finite number > 0")
        require(math.isfinite(self.tol) and 0 < self.tol < 1, "tol", self.tol, "",
                "must lie in (0, 1)")
        require(isinstance(self.max_iter, int) and not isinstance(self.max_iter, bool)
                and self.max_iter >= 1, "max_iter", self.max_iter,
                "", "must be an integer >= 1")
        require(math.isfinite(self.record_interval) and self.record_interval > 0,
                "record_interval", self.record_interval, "s", "must be a finite number > 0")
        for name in ("stick_speed", "backward_speed"):
            value = getattr(self, name)
            require(math.isfinite(value) and value > 0, name, value, "rad/s",
                    "must be a finite number > 0")


def default_dt(model: Model) -> float:
    """Step giving converged measures (dt convergence is tested): a fixed fraction of the
    period of the stiffest mode, capped at `MAX_DEFAULT_DT`."""
    period = 2.0 * math.pi / stiffest_frequency(model)
    return min(MAX_DEFAULT_DT, period / STEPS_PER_FASTEST_PERIOD)


def stability_limit(model: Model) -> float:
    """Explicit stability limit 2 / omega_max of the midpoint scheme [s]."""
    return 2.0 / stiffest_frequency(model)


@dataclass
class Channels:
    """Column layout of the record array (see `kernel.channel_offsets`)."""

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
            self.n_dof, self.n_laws)

    @property
    def T_c(self) -> int:
        return self.W_c + 1

    @property
    def depth(self) -> int:
        return self.W_c + 2

    @property
    def cum_W_c(self) -> int:
        return self.cum

    @property
    def cum_T_c(self) -> int:
        return self.cum + 1

    @property
    def cum_lam(self) -> int:
        return self.cum + 2

    @property
    def cum_stick(self) -> int:
        return self.cum + 2 + self.n_laws

    @property
    def cum_bounce(self) -> int:
        return self.cum_stick + 1


class Integrator:
    """Moreau midpoint time-stepping of ``model`` from the state (q0, u0) at t = 0, with the
    nominal motion as the history before t = 0 (eq. 8)."""

    def __init__(self, model: Model, nominal: NominalSolution, q0: np.ndarray, u0: np.ndarray,
                 settings: SolverSettings = SolverSettings()) -> None:
        self.model = model
        self._nominal = nominal
        self.settings = settings
        self.dt = settings.dt if settings.dt is not None else default_dt(model)
        dt = self.dt
        p = model.params
        M_plus = model.M + 0.5 * dt * model.C
        M_plus_inv = np.linalg.inv(M_plus)
        self.A_u = M_plus_inv @ (model.M - 0.5 * dt * model.C)
        self.A_f = dt * M_plus_inv
        self.AW = M_plus_inv @ model.W
        self.G = model.W.T @ self.AW
        self.K = np.ascontiguousarray(model.K)
        self.f0 = model.f0.astype(float)
        self.f1 = model.f1.astype(float)
        self.W = np.ascontiguousarray(model.W)
        self.disc_bounds = model.disc_bounds.astype(float)
        values = np.zeros(kernel.N_SETTINGS)
        values[kernel.S_DT] = dt
        values[kernel.S_W_F] = p.W_f
        values[kernel.S_ARM] = p.wearflat_arm
        values[kernel.S_K_CUT] = p.k_cut
        values[kernel.S_K_TORQUE] = p.k_torque
        values[kernel.S_BLADE_ANGLE] = 2.0 * math.pi / p.n
        values[kernel.S_TOL] = settings.tol
        values[kernel.S_MAX_ITER] = settings.max_iter
        values[kernel.S_STICK_SPEED] = settings.stick_speed
        values[kernel.S_BACKWARD_SPEED] = settings.backward_speed
        self.values = values
        self.channels = Channels(model.n_dof, model.n_laws)
        self.time = np.zeros(1)
        self.q = np.array(q0, dtype=float)
        self.u = np.array(u0, dtype=float)
        self.lam = nominal.lam.astype(float).copy()
        self.int_state = np.zeros(kernel.N_INT_STATE, dtype=np.int64)
        self.int_state[kernel.I_AXIAL] = kernel.AXIAL_FULL
        self.int_state[kernel.I_TORQUE] = kernel.TORQUE_SLIP_FORWARD
        self.acc = np.zeros(self.channels.width - self.channels.cum)
        # history: nominal motion over 1.5 nominal delays before t = 0, then the initial state
        n_past = int(math.ceil(1.5 * nominal.delay / dt)) + 2
        capacity = 1 << max(10, int(math.ceil(math.log2(4 * n_past))))
        self.hist_phi = np.empty(capacity)
        self.hist_ub = np.empty(capacity)
        past = nominal.position(-dt * np.arange(n_past, 0, -1))
        self.hist_phi[:n_past] = model.bit_angle(past)
        self.hist_ub[:n_past] = model.bit_axial(past)
        self.hist_phi[n_past] = model.bit_angle(self.q)
        self.hist_ub[n_past] = model.bit_axial(self.q)
        self.int_state[kernel.I_HEAD] = n_past + 1
        self.diverged_at: float | None = None
        self.record_every = max(1, int(round(settings.record_interval / dt)))
        self._initial_row = self._row_now()

    def _row_now(self) -> np.ndarray:
        ch = self.channels
        row = np.full(ch.width, np.nan)
        row[0] = self.time[0]
        row[ch.q:ch.q + self.model.n_dof] = self.q
        row[ch.u:ch.u + self.model.n_dof] = self.u
        row[ch.lam:ch.lam + self.model.n_laws] = self.lam
        row[ch.cum:] = self.acc
        # cutting at t = 0 from the nominal history: the previous blade passed Phi_b(0) - 2 pi/n
        p = self.model.params
        past = (self.model.bit_angle(self.q) - 2.0 * math.pi / p.n
                - self.model.bit_angle(self._nominal.q_offset)) / self.model.conditions.Omega0
        depth = self.model.bit_axial(self.q) - self.model.bit_axial(self._nominal.position(past))
        cut = max(depth, 0.0)
        row[ch.W_c:ch.W_c + 3] = (p.k_cut * cut, p.k_torque * cut, depth)
        return row

    @property
    def t(self) -> float:
        return float(self.time[0])

    @property
    def counters(self) -> dict[str, int]:
        s = self.int_state
        return {"steps": int(s[kernel.I_STEPS]), "nonconverged_steps": int(s[kernel.I_NONCONV]),
                "bouncing_steps": int(s[kernel.I_BOUNCE]),
                "backward_steps": int(s[kernel.I_BACKWARD]),
                "max_solver_sweeps": int(s[kernel.I_ITER_MAX])}

    @property
    def history_capacity(self) -> int:
        return int(self.hist_phi.shape[0])

    def initial_record(self) -> np.ndarray:
        return self._initial_row[None, :]

    def records_needed(self, duration: float, record_every: int | None = None) -> int:
        """Rows that `advance` may write for ``duration``."""
        every = self.record_every if record_every is None else record_every
        return int(round(duration / self.dt)) // every + 1

    def advance(self, duration: float, record_every: int | None = None,
                out: np.ndarray | None = None) -> np.ndarray:
        """Advance by ``duration`` seconds (rounded to whole steps); return the new records,
        one every ``record_every`` steps (default: the settings' record interval), written into
        ``out`` (at least `records_needed` rows) when given."""
        every = self.record_every if record_every is None else record_every
        n_steps = int(round(duration / self.dt))
        if self.diverged_at is not None or n_steps <= 0:
            return np.empty((0, self.channels.width))
        if out is None:
            out = np.empty((self.records_needed(duration, every), self.channels.width))
        status, n_records, _, self.hist_phi, self.hist_ub = kernel.advance(
            n_steps, every, self.time, self.q, self.u, self.lam, self.int_state,
            self.acc, self.hist_phi, self.hist_ub, self.A_u, self.A_f, self.AW, self.G, self.K,
            self.f0, self.f1, self.W, self.disc_bounds, self.values, out)
        if status == kernel.RUN_DIVERGED:
            self.diverged_at = self.t
        return out[:n_records]
