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
from typing import Any

import numpy as np

from drillstring import interrupt, reporting
from drillstring.errors import renamed, require, require_number
from drillstring.laws.cutting import RING_HEAD, RING_SIZE, grow_history
from drillstring.laws.wearflat import AXIAL_FULL, TORQUE_SLIP_FORWARD
from drillstring.numerics import kernel
from drillstring.numerics.counters import Counters
from drillstring.numerics.nominal import NominalSolution, nominal_along
from drillstring.numerics.operators import (
    StepOperators,
    bit_disc,
    channel_schedule,
    force_channels,
    motor_group,
    rock_top,
    step_operators,
)
from drillstring.numerics.rocks import Rocks
from drillstring.physics.models import Model, stiffest_frequency

#: a step must resolve the natural time scale (`natural_time_scale`: the shortest natural period
#: and the time between two blades) with at least this many steps (`accurate_dt`, docs/theory.md
#: §8: a coarser user step is refused unless allowed)
MIN_STEPS_PER_PERIOD = 20
#: default bound on the step error: ROP and efficiency within this relative error of their
#: converged values (`default_dt`, `SolverSettings.step_error_rtol`)
STEP_ERROR_RTOL = 1e-3
#: order p of the step error of ROP and efficiency: the midpoint rule's 2, observed 1.5-2.6 at
#: the periodic corners of the design range (benchmarks/step_accuracy.py, docs/theory.md §4)
STEP_ORDER = 2
#: error constant C of |m(dt)/m - 1| = C (dt/tau)^p, tau = `natural_time_scale`: the worst
#: measured over the table of benchmarks/step_accuracy.py (2.30, efficiency at the AST corner
#: 70 deg, 50 kN/m, Theta 0, 150 RPM) rounded up
STEP_ERROR_CONSTANT = 2.5
#: safety factor on the predicted error: the default step aims at step_error_rtol / STEP_SAFETY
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


#: smallest delay-history ring [samples] (it doubles whenever a long stick needs more)
MIN_HISTORY = 1 << 10
#: a stop is active when its gap at the step's midpoint is at most this [m]: far above the
#: round-off of the travel (1e-16 of the positions), so that a tool resting on its stop does not
#: leave it on round-off and fall back in by a step's worth of travel; far below any stroke
STOP_GAP_SLACK = 1e-12


@renamed(
    {"tol": "sweep_change_tol", "step_rtol": "step_error_rtol"},
)
@dataclass(frozen=True)
class SolverSettings:
    """Numerical settings of the time-stepper, each tolerance named by what it bounds.

    Every value is checked on creation (`InputError` names it and its valid range). The former
    keywords ``tol`` and ``step_rtol`` still work with a `DeprecationWarning` naming the new
    ones.

    Parameters
    ----------
    dt
        Step size [s], > 0; None chooses `default_dt` for the model and ``step_error_rtol``.
    sweep_change_tol
        Bound on the change of a block's impulses between successive block solves, in each
        law's own units, that stops the block Gauss-Seidel iteration between the exact blocks
        (`kernel.solve_laws`) [-], in (0, 1); formerly ``tol``. The former 1e-10 of W_f dt was
        1.4e-9 of the torque impulse's own scale c W_f dt, which 1e-9 keeps for every law.
    max_iter
        Most block Gauss-Seidel sweeps per step (counted when reached), an integer >= 1.
    certificate_tol
        Bound on the natural-map residual of every law, divided by that law's own impulse
        scale, below which a step is certified (`kernel.law_residual`) [-], in (0, 1);
        uncertified steps give the status `nonconverged`.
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
    step_error_rtol
        Bound on the relative step error of ROP and efficiency that the default step aims at
        [-], in [1e-6, 0.1] (`default_dt`; unused when ``dt`` is given); formerly
        ``step_rtol``.
    allow_coarse_step
        Accept a user-given ``dt`` coarser than `accurate_dt`; the run then has the status
        "coarse_step" (never "ok"). Formerly a field of the stopping rule's
        ``Accuracy``.
    """

    dt: float | None = None
    sweep_change_tol: float = 1e-9
    max_iter: int = 5000
    certificate_tol: float = 1e-8
    work_integrals: bool = False
    record_interval: float = 5e-3
    stick_speed: float = 1e-4
    backward_speed: float = 1e-4
    step_error_rtol: float = STEP_ERROR_RTOL
    allow_coarse_step: bool = False

    def __post_init__(self) -> None:
        for name in (
            "sweep_change_tol",
            "certificate_tol",
            "record_interval",
            "stick_speed",
            "backward_speed",
        ):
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
        require_number("step_error_rtol", self.step_error_rtol)
        require(
            math.isfinite(self.step_error_rtol) and 1e-6 <= self.step_error_rtol <= 0.1,
            "step_error_rtol",
            self.step_error_rtol,
            "",
            "the accuracy target of the default step must lie in [1e-6, 0.1]",
        )
        for name in ("sweep_change_tol", "certificate_tol"):
            value = getattr(self, name)
            require(math.isfinite(value) and 0 < value < 1, name, value, "", "must lie in (0, 1)")
        for name in ("work_integrals", "allow_coarse_step"):
            value = getattr(self, name)
            require(isinstance(value, bool), name, value, "", "must be True or False")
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
    the time between two blades 2 pi/(n Omega), the nominal delay of the depth of cut, eq. (8),
    that the history lookup interpolates, at the fastest speed Omega of the top drive's set-point
    (Omega0 but for a speed schedule that turns faster later)."""
    period = 2.0 * math.pi / (stiffest_frequency(model) if omega_max is None else omega_max)
    return min(period, model.params.blade_delay(model.top_drive.max_speed))


def accurate_dt(model: Model, omega_max: float | None = None) -> float:
    """Largest accurate step [s]: MIN_STEPS_PER_PERIOD steps per shortest natural period and
    per time between two blades (`natural_time_scale`)."""
    return natural_time_scale(model, omega_max) / MIN_STEPS_PER_PERIOD


def default_dt(model: Model, step_error_rtol: float = STEP_ERROR_RTOL) -> float:
    """Default step [s] for the step-error bound ``step_error_rtol`` (docs/theory.md §4): the step
    error of ROP and efficiency is C (dt/tau)^p with the measured order p = STEP_ORDER and the
    worst constant C = STEP_ERROR_CONSTANT of the corners of the design range, tau =
    `natural_time_scale`; the step aims at step_error_rtol / STEP_SAFETY,

        dt = tau (step_error_rtol / (STEP_SAFETY C))^(1/p),

    bounded by `accurate_dt` (MIN_STEPS_PER_PERIOD steps per tau) and by STABILITY_MARGIN
    times the explicit stability limit (`stability_limit`). The model's `stiffest_frequency`
    (an n x n eigenvalue problem) is computed once for all three."""
    omega_max = stiffest_frequency(model)
    tau = natural_time_scale(model, omega_max)
    target = tau * math.pow(step_error_rtol / (STEP_SAFETY * STEP_ERROR_CONSTANT), 1.0 / STEP_ORDER)
    return min(
        target,
        accurate_dt(model, omega_max),
        STABILITY_MARGIN * stability_limit(model, omega_max),
    )


def stability_limit(model: Model, omega_max: float | None = None) -> float:
    """Explicit stability limit 2 / omega_max of the midpoint scheme [s] (``omega_max``: the
    model's `stiffest_frequency` [rad/s] where the caller has it)."""
    return 2.0 / (stiffest_frequency(model) if omega_max is None else omega_max)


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
    nominal motion as the history before t = 0 (eq. 8).

    The stepper of the method "moreau" (and, run uncompiled, of its debugging backend
    "moreau-python"): it implements `drillstring.simulation.stepper.Stepper`, which
    `drillstring.solve` drives; a run goes through `drillstring.solve`, not through this class.
    """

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
        self.dt = (
            settings.dt if settings.dt is not None else default_dt(model, settings.step_error_rtol)
        )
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
            sweep_tol=float(settings.sweep_change_tol),
            max_sweeps=int(settings.max_iter),
            stick_speed=float(settings.stick_speed),
            backward_speed=float(settings.backward_speed),
            certificate_tol=float(settings.certificate_tol),
            bit_disc=int(disc),
            ratio_a=float(ratio_a),
            ratio_t=float(ratio_t),
            work_integrals=bool(settings.work_integrals),
            stiction=bool(np.any(static != kinetic)),
            on_bottom=bool(model.on_bottom),
            rock_top=rock_top(model, q0),
            # a rig's contacts (sparse W): `kernel.flagged_sweep`; the lumped models as before
            jacobi_first=not isinstance(model.W, np.ndarray),
        )
        self.laws = kernel.law_data(
            self.G,
            disc,
            kinetic,
            static,
            float(dt),
            float(p.W_f),
            float(p.wearflat_arm),
            all_laws=bool(settings.work_integrals),
        )
        ops = self.operators
        roles, times, coefficients = channel_schedule(model, q0)
        self.forcing = kernel.Forcing(
            roles=roles,  # (a tuple: the channels' count a compile-time constant)
            vectors=np.array([ops.to_kernel(f) for f in force_channels(model)]),
            drive_velocity=ops.to_kernel(model.drive_velocity),
            times=np.ascontiguousarray(times, dtype=float),
            coefficients=coefficients,
        )
        self.operator_group = kernel.Operators(
            ops.step_rows.arrays,
            ops.free_forces,
            ops.W_columns.arrays,
            # (B^-1 W by rows in the laws' columns that carry an impulse: the others' are 0)
            ops.AW_rows.in_columns(self.laws.local).arrays,
            ops.C_rows.arrays,
            np.arange(model.n_dof, dtype=np.uint64) if ops.factor is None else ops.factor.index,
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
        self.motor = motor_group(model, ops, dt)  # (None without a limit: the kernel prunes it)
        self.rocks = Rocks.of(model, self.settings_kernel, self.laws, q0)
        self.crossings = self.rocks.crossings  #: formation crossings so far (`Rocks.crossings`)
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
        past = -dt * np.arange(n_past, 0, -1)
        hist_phi[:n_past] = nominal_along(nominal, model.W[:, 1], past)
        hist_ub[:n_past] = nominal_along(nominal, model.W[:, 0], past)
        hist_phi[n_past] = model.bit_angle(np.asarray(q0, dtype=float))
        hist_ub[n_past] = model.bit_axial(np.asarray(q0, dtype=float))
        ring = np.zeros(RING_SIZE, dtype=np.int64)
        ring[RING_HEAD] = n_past + 1
        self.history = kernel.History(hist_phi, hist_ub, ring)
        self.scratch = kernel.scratch(
            self.state.q.size, model.n_laws, len(self.forcing.roles), n_discs
        )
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
    def counters(self) -> Counters:
        """Event counters and solver statistics of the run so far (`Counters`; every field but
        ``rhs_calls`` and ``wall_limit_hit`` is counted)."""
        s = self.state.counters
        steps = int(s[kernel.I_STEPS])
        return Counters(
            steps=steps,
            uncertified_steps=int(s[kernel.I_UNCERTIFIED]),
            max_residual=float(self.state.max_residual[0]),
            solver_iterations_mean=int(s[kernel.I_ITER_SUM]) / max(steps, 1),
            solver_iterations_max=int(s[kernel.I_ITER_MAX]),
            sweep_cap_steps=int(s[kernel.I_SWEEP_CAP]),
            newton_cap_hits=int(s[kernel.I_NEWTON_CAP]),
            bouncing_steps=int(s[kernel.I_BOUNCE]),
            backward_steps=int(s[kernel.I_BACKWARD]),
            history_misses=int(s[kernel.I_HISTORY_MISS]),
            stop_steps=int(s[kernel.I_STOP_STEPS]),
            stop_contacts=int(s[kernel.I_STOP_CONTACTS]),
        )

    @property
    def history_capacity(self) -> int:
        """Delay-history samples held [-]."""
        return int(self.history.phi.shape[0])

    def initial_record(self) -> np.ndarray:
        """The record of the initial state, one row of the kernel's layout."""
        return self._initial_row[None, :]

    def records_needed(self, duration: float, *, record_every: int | None = None) -> int:
        """Rows that `advance` may write for ``duration`` (records fall on global step numbers
        that are multiples of the record spacing, plus one row for a diverging step)."""
        every = self.record_every if record_every is None else record_every
        return round(duration / self.dt) // every + 2

    def advance(
        self, duration: float, out: np.ndarray | None = None, *, record_every: int | None = None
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
            out = np.empty((self.records_needed(duration, record_every=every), self.channels.width))
        written = 0
        left = n_steps
        longest = kernel_piece(self.model.n_dof, self.model.n_laws)
        piece = min(left, longest)  # (steps left of the piece: a call may stop early, RUN_*)
        factor = self.operators.factor_arrays
        while left > 0:
            status, n_records, taken = kernel.advance(
                piece,
                every,
                self.state,
                self.history,
                self.operator_group,
                self.laws,
                self.forcing,
                self.settings_kernel,
                self.scratch,
                out[written:],
                self.stop,
                factor,
                self.motor,
                self.rocks.bounds,
            )
            if self.rocks.layered:  # the bit may have crossed into another rock
                self.settings_kernel, self.laws = self.rocks.follow(self.t, self.history)
            if status == kernel.RUN_HISTORY_FULL:  # (the compiled loop allocates nothing)
                phi, ub = grow_history(self.history.phi, self.history.ub, self.history.ring)
                self.history = self.history._replace(phi=phi, ub=ub)
            written += n_records
            left -= taken
            piece -= taken
            if status == kernel.RUN_DIVERGED:
                self.diverged_at = self.t
                break
            if piece == 0 and left > 0:  # between two pieces
                interrupt.check()
                reporting.report(self.t)
                piece = min(left, longest)
        return out[:written]
