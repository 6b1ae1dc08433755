"""Where the kernel's time goes: the per-step solver, the delay lookup and history push, the
record rows, and the rest of the step (midpoint update, matrix-vector products, running
integrals), plus the Python analysis between chunks.

The parts are timed by replaying a recorded trajectory through the kernel's own compiled
sub-functions in small compiled loops, the way `drillstring.numerics.kernel.advance` calls them
(calling a compiled function from a Python loop costs more than the part itself): the solver
replay takes the step loop's own path, the bit block's solve (`kernel.solve_bit_step`) when no
disc off the bit has a bound, else `kernel.solve_laws`, then the end-of-step local velocities and
the certificate (`kernel.law_residual`). It rebuilds every step's free velocities
from the records exactly (gamma_free = W^T u_{k+1} - G Lambda_{k+1}) and warm-starts from the
previous step's impulses, extrapolated as the kernel does
(`kernel.extrapolate_warm_start`). The history push replays the ring's append with
`cutting.trim_history` / `cutting.grow_history`, the lookup `cutting.delayed_bit_position`.
"""

from __future__ import annotations

import math
import time

import numpy as np
from numba import njit

from drillstring.laws.cutting import (
    RING_HEAD,
    RING_OLDEST,
    RING_POINTER,
    RING_SIZE,
    delayed_bit_position,
    grow_history,
    trim_history,
)
from drillstring.laws.wearflat import AXIAL_FULL, TORQUE_SLIP_FORWARD, velocity_slack
from drillstring.numerics import kernel
from drillstring.numerics.integrator import Integrator


@njit(cache=True)
def replay_solver(gamma_free, warm, bounds, laws, settings, disc_bounds):
    """Solve each row's laws and certify them as `kernel.advance` does (`kernel.solve_bit_step`
    where the bit block is the whole problem, else `kernel.solve_laws`, then
    `kernel.law_residual`); returns the total sweeps taken and the largest residual."""
    m = gamma_free.shape[1]
    n_discs = disc_bounds.shape[0]
    bit_disc = settings.bit_disc
    gamma = np.empty(m)
    impulse = np.empty(m)
    free = np.empty(m)
    flags = np.zeros((m + 1) // 2)
    shifts = np.zeros(n_discs)
    scale = settings.W_f * settings.dt
    r, inv_scale = kernel.residual_factors(laws.G_diag, scale, settings.arm, disc_bounds)
    others = 0
    for d in range(n_discs):
        if disc_bounds[d] > 0.0 and d != bit_disc:
            others += 1
    bit_bound = disc_bounds[bit_disc] if bit_disc >= 0 else 0.0
    shift = 0.0
    history = np.zeros(2 * m + 2 * n_discs)  # of the extrapolated warm start, as in the kernel
    for i in range(m):
        history[i] = history[m + i] = warm[0, i]
    state_a, state_t = AXIAL_FULL, TORQUE_SLIP_FORWARD
    sweeps = 0
    residual = 0.0
    for k in range(gamma_free.shape[0]):
        for i in range(m):
            free[i] = gamma_free[k, i]
            impulse[i] = warm[k, i]
        if others == 0:
            slacks = (velocity_slack(free[0], free[1]), kernel.force_slack(bounds[k], disc_bounds))
            sa, st, shift, _, found = kernel.solve_bit_step(
                laws.G_diag,
                laws.G_bit,
                free,
                impulse,
                gamma,
                bit_disc,
                settings.arm,
                settings.ratio_a,
                settings.ratio_t,
                bounds[k],
                bit_bound,
                (state_a, state_t, shift),
                slacks,
                laws.local,
            )
            if found:
                state_a, state_t = sa, st
            iterations = 1
        else:
            kernel.extrapolate_warm_start(impulse, shifts, history, disc_bounds, bit_disc, shift)
            iterations, _, state_a, state_t, _, res = kernel.solve_laws(
                laws,
                free,
                impulse,
                gamma,
                flags,
                disc_bounds,
                shifts,
                settings,
                bounds[k],
                state_a,
                state_t,
            )
            if bit_disc >= 0:
                shift = shifts[bit_disc]
        if others == 0:
            res = kernel.law_residual(
                impulse, gamma, r, inv_scale, bounds[k], settings.arm, disc_bounds
            )
        residual = max(residual, res)
        sweeps += iterations
    return sweeps, residual


@njit(cache=True)
def replay_delay(targets, hist_phi, hist_ub, ring):
    """Call `cutting.delayed_bit_position` once per target; returns the sum of the results."""
    total = 0.0
    for k in range(targets.shape[0]):
        ub, _ = delayed_bit_position(targets[k], hist_phi, hist_ub, ring)
        total += ub
    return total


@njit(cache=True)
def replay_push(phi, ub, hist_phi, hist_ub, ring):
    """Append one sample per step as the kernel does (the pointer follows one delay behind),
    making room right after a push that filled the ring: `cutting.trim_history`, else
    `cutting.grow_history` between passes of the loop."""
    lag = ring[RING_HEAD]
    start = 0
    while start < phi.shape[0]:
        capacity = hist_phi.shape[0]
        mask = capacity - 1
        grow = False
        for k in range(start, phi.shape[0]):
            head = ring[RING_HEAD]
            hist_phi[head & mask] = phi[k]
            hist_ub[head & mask] = ub[k]
            ring[RING_HEAD] = head + 1
            ring[RING_POINTER] = ring[RING_HEAD] - lag
            if head + 1 - ring[RING_OLDEST] == capacity and not trim_history(ring, capacity):
                grow = True
                start = k + 1
                break
        if not grow:
            break
        hist_phi, hist_ub = grow_history(hist_phi, hist_ub, ring)
    return hist_phi.shape[0]


def cpu_time(function) -> float:
    """Processor time of ``function()`` [s]: unlike wall time it does not count the time this
    process waits while others (the CPU is shared) run."""
    start = time.process_time()
    function()
    return time.process_time() - start


def _best(function, repeats: int) -> float:
    """Shortest of ``repeats`` processor times of ``function()`` [s]."""
    return min(cpu_time(function) for _ in range(repeats))


def kernel_ns_per_step(
    integrator: Integrator,
    seconds: float,
    repeats: int = 5,
    record_every: tuple[int, ...] | None = None,
) -> list[float]:
    """Processor time per step of `Integrator.advance` over chunks of ``seconds`` [ns], best
    of ``repeats``, for each record spacing in ``record_every`` (interleaved; default: the
    integrator's own)."""
    spacings = record_every if record_every is not None else (integrator.record_every,)
    own = integrator.record_every
    steps = int(round(seconds / integrator.dt))
    best = [math.inf] * len(spacings)
    for _ in range(repeats):
        for k, every in enumerate(spacings):
            integrator.record_every = every
            best[k] = min(best[k], cpu_time(lambda: integrator.advance(seconds)))
    integrator.record_every = own
    return [b / steps * 1e9 for b in best]


def profile(integrator: Integrator, seconds: float, repeats: int = 5) -> dict[str, float]:
    """Kernel time per step split into its parts [ns per step], measured on ``integrator``
    from its current state (past the transient), chunks of ``seconds`` of simulated time."""
    model = integrator.model
    n, m = model.n_dof, model.n_laws
    dt = integrator.dt
    default_every = integrator.record_every
    total, every_step = kernel_ns_per_step(integrator, seconds, repeats, (default_every, 1))
    integrator.record_every = 1
    records = integrator.advance(seconds)  # one row per step, for the replays
    integrator.record_every = default_every
    ch = integrator.channels
    rows = records.shape[0]
    W, G = integrator.W, integrator.G
    u = records[:, ch.u : ch.u + n]
    impulse = records[:, ch.lam : ch.lam + m] * dt
    gamma_free = np.ascontiguousarray(u @ W - impulse @ G.T)
    warm = np.ascontiguousarray(np.vstack((impulse[:1], impulse[:-1])))
    v = integrator.settings_kernel
    bounds = np.where(records[:, ch.depth] < 0.0, 0.0, v.W_f * dt)

    def solver() -> None:
        replay_solver(
            gamma_free[1:], warm[1:], bounds[1:], integrator.laws, v, model.disc_bounds * dt
        )

    q = records[:, ch.q : ch.q + n]
    phi_end, ub_end = q @ W[:, 1], q @ W[:, 0]
    phi_mid = (q - 0.5 * dt * u) @ W[:, 1]
    targets = phi_mid - v.blade_angle
    start = int(np.argmax(targets >= phi_end[0])) + 1  # the first step with a recorded past
    capacity = 1 << int(math.ceil(math.log2(rows + 1)))
    hist_phi, hist_ub = np.zeros(capacity), np.zeros(capacity)
    hist_phi[:rows], hist_ub[:rows] = phi_end, ub_end

    def delay() -> None:
        ring = np.zeros(RING_SIZE, dtype=np.int64)
        ring[RING_HEAD] = rows
        replay_delay(targets[start:], hist_phi, hist_ub, ring)

    delay_steps = rows - start
    lag = rows - start  # history length of one delay, as in the kernel's ring buffer

    def push() -> None:
        size = 1 << int(math.ceil(math.log2(4 * max(lag, 1))))
        ring = np.zeros(RING_SIZE, dtype=np.int64)
        ring[RING_HEAD] = min(lag, size // 2)
        replay_push(phi_end, ub_end, np.zeros(size), np.zeros(size), ring)

    solver()
    delay()
    push()  # compile or load the replays before timing
    solver_ns = _best(solver, repeats) / (rows - 1) * 1e9
    delay_ns = _best(delay, repeats) / max(delay_steps, 1) * 1e9
    push_ns = _best(push, repeats) / rows * 1e9
    record_ns = (every_step - total) * default_every / max(default_every - 1, 1)
    record_share = record_ns / default_every
    return {
        "kernel_ns_per_step": total,
        "kernel_ns_per_step_record_every_step": every_step,
        "solver_ns": solver_ns,
        "delay_lookup_ns": delay_ns,
        "history_push_ns": push_ns,
        "record_row_ns": record_ns,
        "records_ns_per_step": record_share,
        "rest_ns": total - solver_ns - delay_ns - push_ns - record_share,
        "record_every": default_every,
    }
