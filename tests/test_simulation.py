"""End-to-end physics of the simulator: published numbers, energy, convergence, limits."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.optimize import brentq

import drillstring as ds
from drillstring.laws import cutting
from drillstring.numerics import integrator as integrator_module
from drillstring.numerics.counters import Counters
from drillstring.numerics.integrator import Integrator, SolverSettings, default_dt
from drillstring.numerics.nominal import initial_state, nominal_solution
from drillstring.simulation.analysis import Trajectory
from drillstring.simulation.statistics import MIN_INTERVAL_SAMPLES
from drillstring.simulation.status import status_of


# Published numbers (paper sections 3.3 and 4) -----------------------------------------
@pytest.mark.parametrize(
    "name, rop, efficiency", [("benchmark", 3.94e-3, 0.28), ("ast", 6.08e-3, 0.37)]
)
def test_headline_case_reproduced(headline, name: str, rop: float, efficiency: float) -> None:
    result = headline[name]
    assert result.status == "ok"
    assert result.measures.rop == pytest.approx(rop, rel=0.05)
    assert abs(result.measures.efficiency_paper - efficiency) <= 0.02
    assert abs(result.measures.efficiency - efficiency) <= 0.02
    assert result.measures.cycles >= 5


#: drillstring's own headline numbers (default step and stopping rule), pinned so that any change of
#: the scheme, the solver or the analysis that moves them is seen; a deliberate change updates
#: them in the same commit and says why in CHANGELOG.md
OWN_HEADLINE = {
    # (0.2.0: the periodic window holds every super-period of the run's second half, 4 of them
    # here, not the last 2: 3.992776e-3 and 0.2773762 before)
    "benchmark": (3.993014613009309e-3, 0.27737284689674224, "periodic"),
    "ast": (6.176887210337591e-3, 0.3760601756720208, "irregular"),
}


@pytest.mark.parametrize("name", sorted(OWN_HEADLINE))
def test_own_headline_numbers_are_pinned(headline, name: str) -> None:
    rop, efficiency, motion = OWN_HEADLINE[name]
    m = headline[name].measures
    assert m.rop == pytest.approx(rop, rel=1e-6)
    assert m.efficiency == pytest.approx(efficiency, rel=1e-6)
    assert m.motion == motion
    # the pins lie inside the package's own 95 % interval of the paper comparison above; the
    # benchmark's periodic window holds 4 super-periods, too few effective samples for an
    # interval (n/a)
    if m.effective_samples >= MIN_INTERVAL_SAMPLES:
        assert m.rop_ci < 5e-3 * m.rop and m.efficiency_ci < 5e-3 * m.efficiency
    else:
        assert name == "benchmark" and math.isnan(m.rop_ci) and math.isnan(m.efficiency_ci)


def test_ast_improves_rop_and_efficiency(headline) -> None:
    """Paper: more than 50 % ROP and 30 % efficiency gain with the AST at the headline case."""
    bench, ast = headline["benchmark"].measures, headline["ast"].measures
    assert ast.rop / bench.rop > 1.5
    assert ast.efficiency / bench.efficiency > 1.3


def test_benchmark_limit_cycle_is_torsional_stick_slip(headline) -> None:
    m = headline["benchmark"].measures
    assert 0.0 < m.stick_fraction < 0.5
    assert m.bit_speed_min == pytest.approx(0.0, abs=1e-3)
    assert m.bit_speed_max > 1.5 * 80 * ds.RPM


# Work-energy balance --------------------------------------------------------------------------
def _energy_balance(model: ds.Model, warmup: float, window: float) -> tuple[float, float]:
    """(work in by top drive and hook, dissipation + change of kinetic and elastic energy) over a
    window recorded at every step, with continuous-time power integrals (midpoint rule)."""
    nominal = nominal_solution(model)
    q0, u0 = initial_state(model, nominal)
    integrator = Integrator(model, nominal, q0, u0)
    start = integrator.advance(warmup)[-1:]
    records = np.concatenate([start, integrator.advance(window, record_every=1)])
    tr = Trajectory(model, records)
    dt = np.diff(tr.t)
    u_mid = 0.5 * (tr.u[1:] + tr.u[:-1])
    q_mid = 0.5 * (tr.q[1:] + tr.q[:-1])
    t_mid = 0.5 * (tr.t[1:] + tr.t[:-1])
    work_in = np.sum(dt * (u_mid @ model.f0 + model.drive_power(t_mid, q_mid)))
    viscous = np.sum(dt * np.einsum("ki,ij,kj->k", u_mid, model.C, u_mid))
    cutting = np.sum(
        dt * (tr.W_c[1:] * (u_mid @ model.W[:, 0]) + tr.T_c[1:] * (u_mid @ model.W[:, 1]))
    )
    laws = -np.sum(dt * np.einsum("kj,kj->k", tr.lam[1:], tr.u[1:] @ model.W))
    energy = model.kinetic_energy(tr.u) + model.elastic_energy(tr.t, tr.q)
    return work_in, viscous + cutting + laws + energy[-1] - energy[0]


def energy_balance(integrator: Integrator, seconds: float) -> tuple[float, dict[str, float]]:
    """Advance a run with the work integrals on by ``seconds``: (the change of the scheme's
    discrete energy minus the sum of the kernel's discrete work over it [J], that work by force
    term [J])."""
    model, dt = integrator.model, integrator.dt
    before = _discrete_energy(model, dt, integrator.t, integrator.q, integrator.u)
    start = integrator.state.integrals.copy()
    integrator.advance(seconds)
    after = _discrete_energy(model, dt, integrator.t, integrator.q, integrator.u)
    ch = integrator.channels
    work = {
        key: float(integrator.state.integrals[col - ch.cum] - start[col - ch.cum])
        for key, col in ch.cum_work.items()
    }
    return after - before - sum(work.values()), work


@pytest.mark.parametrize(
    "name, inclination, Delta, warmup",
    [
        ("benchmark", 0.0, 1.0, 60.0),
        ("benchmark", 90.0, 1.0, 60.0),
        ("ast", 90.0, 0.5, 60.0),
        ("ast", 0.0, 1.0, 150.0),
    ],
)
def test_work_energy_balance(name: str, inclination: float, Delta: float, warmup: float) -> None:
    model = ds.build_model(name, ds.Scenario(inclination=inclination, Delta=Delta))
    work_in, spent = _energy_balance(model, warmup, 10.0)
    assert work_in > 0
    assert spent == pytest.approx(work_in, rel=5e-3)


def _discrete_energy(model: ds.Model, dt: float, t: float, q: np.ndarray, u: np.ndarray) -> float:
    """Energy the midpoint scheme balances exactly (docs/theory.md §4.2): kinetic plus elastic
    energy minus dt^2/8 u^T K u."""
    return float(
        model.kinetic_energy(u)
        - 0.125 * dt**2 * u @ model.K @ u
        + model.elastic_energy(np.asarray(t), q)
    )


@pytest.mark.parametrize(
    "name, inclination, Delta, warmup",
    [
        ("benchmark", 0.0, 1.0, 60.0),
        ("benchmark", 90.0, 1.0, 60.0),
        ("ast", 90.0, 0.5, 60.0),
        ("ast", 0.0, 1.0, 150.0),
    ],
)
def test_discrete_work_energy_balance_closes_to_roundoff(name, inclination, Delta, warmup) -> None:
    """The kernel's exact discrete work of weight, top drive, damping, cutting and the
    set-valued laws equals the change of the scheme's discrete energy to 1e-9 of the work put
    in (measured: below 1e-10), through stick-slip, bouncing-free contact and sliding discs."""
    model = ds.build_model(name, ds.Scenario(inclination=inclination, Delta=Delta))
    nominal = nominal_solution(model)
    integrator = Integrator(
        model, nominal, *initial_state(model, nominal), SolverSettings(work_integrals=True)
    )
    integrator.advance(warmup)
    imbalance, work = energy_balance(integrator, 10.0)
    work_in = work["weight"] + work["drive"]
    assert work_in > 0 and work["viscous"] < 0 and work["cutting"] < 0 and work["laws"] < 0
    assert abs(imbalance) <= 1e-9 * work_in


@pytest.mark.parametrize("name, rpm", [("benchmark", 80), ("benchmark", 50)])
def test_delay_history_grows_through_sticks_without_changing_results(
    monkeypatch, name, rpm
) -> None:
    """Stick phases keep old history samples alive (the bit turns less than one blade angle
    for seconds): the ring buffer grows past its initial size, and a buffer large enough from
    the start gives the same trajectory bit for bit."""

    def run() -> tuple[Integrator, int, np.ndarray]:
        model = ds.build_model(name)
        nominal = nominal_solution(model)
        integrator = Integrator(model, nominal, *initial_state(model, nominal))
        initial = integrator.history_capacity
        return integrator, initial, integrator.advance(60.0)

    grown, initial, records = run()
    assert grown.history_capacity > initial
    assert np.mean(np.abs(Trajectory(grown.model, records).bit_speed) < 1e-4) > 0.02  # sticks
    monkeypatch.setattr(integrator_module, "MIN_HISTORY", 4 * grown.history_capacity)
    large, initial_large, records_large = run()
    assert large.history_capacity == initial_large == 4 * grown.history_capacity
    assert np.array_equal(records, records_large)
    assert grown.counters == large.counters and grown.counters.history_misses == 0


# Step size -------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "name, lead_angle", [("benchmark", None), ("ast", None), ("ast", 10.0), ("ast", 70.0)]
)
def test_halving_default_dt_changes_measures_below_half_percent(name, lead_angle) -> None:
    coarse = ds.simulate(name, lead_angle=lead_angle)
    fine = ds.simulate(name, lead_angle=lead_angle, dt=coarse.dt / 2)
    assert coarse.status == fine.status == "ok"
    for key in ("rop", "efficiency"):
        a, b = getattr(coarse.measures, key), getattr(fine.measures, key)
        assert abs(a - b) <= 5e-3 * abs(b), key


def _frequency_error(integrator: Integrator, dt: float) -> float:
    """Largest error of the scheme's discrete eigenvalues log(mu)/dt against the continuous
    ones s, for the linear part of the model (stiffness with the instantaneous cutting
    stiffness on U_b, damping), relative to the stiffest frequency."""
    from drillstring.physics.models import stiffest_frequency

    model = integrator.model
    p = model.params
    n = model.n_dof
    w_a, w_t = model.W[:, 0], model.W[:, 1]
    K = model.K + p.k_cut * np.outer(w_a, w_a) + p.k_torque * np.outer(w_t, w_a)
    M_plus_inv = np.linalg.inv(model.M + 0.5 * dt * model.C)
    A_u = M_plus_inv @ (model.M - 0.5 * dt * model.C)
    A_f = dt * M_plus_inv
    # one step of the kernel's scheme as a linear map of (q, u): q_M, u', q'
    half = np.block([[np.eye(n), 0.5 * dt * np.eye(n)], [np.zeros((n, n)), np.eye(n)]])
    kick = np.block([[np.eye(n), np.zeros((n, n))], [-A_f @ K, A_u]])
    step = half @ kick @ half
    discrete = np.log(np.linalg.eigvals(step).astype(complex)) / dt
    Minv = np.linalg.inv(model.M)
    continuous = np.linalg.eigvals(
        np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ model.C]])
    )
    error = max(np.min(np.abs(discrete - s)) for s in continuous)
    return float(error / stiffest_frequency(model))


@pytest.mark.parametrize(
    "name, lead_angle, K_b",
    [("benchmark", None, None), ("ast", 10.0, 11133e3), ("ast", 45.0, None), ("ast", 70.0, 50e3)],
)
def test_default_dt_resolves_the_stiffest_mode(name, lead_angle, K_b) -> None:
    """At the default step the scheme's eigenvalues match the model's with the midpoint rule's
    error (omega dt)^2 / 24 of the stiffest frequency (within 2 %), at most that of
    2 pi / omega_max / dt = 1 / sqrt(step_rtol / (STEP_SAFETY C)) = 70.7 steps per shortest
    period (`default_dt`, docs/theory.md §4), growing 16-fold for 4 dt (second order)."""
    from drillstring.numerics.integrator import STEP_ERROR_CONSTANT, STEP_ERROR_RTOL, STEP_SAFETY
    from drillstring.physics.models import stiffest_frequency

    model = ds.build_model(name, lead_angle=lead_angle, K_b=K_b)
    nominal = nominal_solution(model)
    integrator = Integrator(model, nominal, *initial_state(model, nominal))
    dt = default_dt(model)
    error = _frequency_error(integrator, dt)
    fewest = (STEP_SAFETY * STEP_ERROR_CONSTANT / STEP_ERROR_RTOL) ** 0.5
    assert error <= (2 * np.pi / fewest) ** 2 / 24 * 1.02
    assert error == pytest.approx((stiffest_frequency(model) * dt) ** 2 / 24, rel=0.02)
    assert _frequency_error(integrator, 4 * dt) / error == pytest.approx(16.0, rel=0.02)


# Limits ----------------------------------------------------------------------------------------
def test_rigid_tool_approaches_the_benchmark(headline) -> None:
    """K_b -> infinity locks the spline (U = U_b, Phi = Phi_b): the AST model becomes the
    benchmark (D_Phib = 0 so that the damping is the same)."""
    params = ds.load_parameters(D_Phib=0.0)
    bench = headline["benchmark"].measures
    errors = []
    for K_b in (1e10, 1e11):
        result = ds.simulate("ast", K_b=K_b, params=params)
        assert result.status == "ok"
        errors.append(
            max(
                abs(result.measures.rop / bench.rop - 1),
                abs(result.measures.efficiency / bench.efficiency - 1),
            )
        )
        stroke = result.trajectory.q[:, 0] - result.trajectory.q[:, 1]
        # the spring stroke oscillates less than 5 % of the depth of cut, shrinking like 1/K_b
        assert np.ptp(stroke[len(stroke) // 2 :]) < 0.05 * result.nominal.depth_of_cut * 1e10 / K_b
    assert errors[1] < errors[0]
    assert errors[1] < 5e-3


def test_unperturbed_nominal_motion_stays_nominal() -> None:
    """With zero perturbation the nominal motion is a fixed point of the discrete scheme (exact
    delay lookup of the nominal history, sliding laws): only roundoff departs from it, and the
    fast axial instability (growth ~10/s) needs seconds to amplify it."""
    for name in ("benchmark", "ast"):
        result = ds.simulate(name, perturbation=0.0, duration=0.5)
        tr = result.trajectory
        V0 = result.nominal.V0
        assert np.max(np.abs(tr.bit_axial_speed - V0)) <= 1e-8 * V0
        assert np.max(np.abs(tr.depth_of_cut / result.nominal.depth_of_cut - 1)) <= 1e-8


def test_delay_lookup_is_second_order_exact() -> None:
    """U_b at the instant Phi_b = target, from a stored non-uniform rotation, against brentq."""
    Omega, dt = 8.0, 1e-3

    def phi(s: np.ndarray | float) -> np.ndarray | float:
        return Omega * s + 0.5 * np.sin(3.0 * s)  # monotone: phi' >= 6.5

    def ub(s: np.ndarray | float) -> np.ndarray | float:
        return 1e-3 * s + 1e-4 * np.cos(5.0 * s)

    errors = []
    for h in (dt, dt / 2):
        times = np.arange(0.0, 3.0, h)
        capacity = 1 << int(np.ceil(np.log2(times.size + 1)))
        hist_phi = np.zeros(capacity)
        hist_ub = np.zeros(capacity)
        hist_phi[: times.size] = phi(times)
        hist_ub[: times.size] = ub(times)
        ring = np.zeros(cutting.RING_SIZE, dtype=np.int64)
        ring[cutting.RING_HEAD] = times.size
        worst = 0.0
        for target in np.linspace(1.0, 20.0, 50):
            value, found = cutting.delayed_bit_position(target, hist_phi, hist_ub, ring)
            assert found
            s = brentq(lambda x, target=target: phi(x) - target, 0.0, 3.0, xtol=1e-14)
            worst = max(worst, abs(value - ub(s)))
        errors.append(worst)
    assert errors[0] < 1e-8
    assert errors[0] / errors[1] == pytest.approx(4.0, rel=0.3)  # O(h^2)


# Outside the paper's model ---------------------------------------------------------------------
def test_bit_bouncing_is_detected_and_physical() -> None:
    """A bit lifted 5 L* above the nominal surface starts off bottom: no cutting and no wearflat
    force while the depth of cut is negative, never a negative cutting force."""
    result = ds.simulate("benchmark", perturbation=-5.0, duration=10.0)
    tr = result.trajectory
    assert result.status != "ok"  # judged on the averaging window (after the landing)
    assert result.counters.bouncing_steps > result.window_counters["bouncing_steps"]
    assert np.all(np.isfinite(tr.records))
    assert np.all(tr.W_c >= 0) and np.all(tr.T_c >= 0)
    off = tr.depth_of_cut[1:] < 0  # step records (the first row is the initial state)
    assert off.any()
    assert np.all(tr.W_c[1:][off] == 0) and np.all(tr.lam[1:][off, 0] == 0)


def test_backward_rotation_is_detected_and_cuts_nothing() -> None:
    """A pipe spring unwound by 30 rad drives the bit backwards: counted, and no cutting while
    the bit turns backwards."""
    model = ds.build_model("benchmark")
    nominal = nominal_solution(model)
    unwound = dataclasses.replace(nominal, q_offset=nominal.q_offset + np.array([0.0, 30.0]))
    q0, u0 = initial_state(model, unwound, 0.0)
    integrator = Integrator(model, unwound, q0, u0)
    tr = Trajectory(model, integrator.advance(10.0, record_every=1))
    assert integrator.counters.backward_steps > 0
    backward = (tr.bit_speed[1:] < -1e-4) & (tr.bit_speed[:-1] < -1e-4)
    assert backward.sum() > 1000
    assert np.all(tr.T_c[1:][backward] == 0) and np.all(tr.W_c[1:][backward] == 0)
    assert status_of(integrator.counters) in ("bit_bouncing", "backward_rotation")


def test_non_finite_state_stops_with_diverged_status() -> None:
    model = ds.build_model("benchmark")
    nominal = nominal_solution(model)
    q0, u0 = initial_state(model, nominal)
    u0[0] = np.inf
    integrator = Integrator(model, nominal, q0, u0)
    records = integrator.advance(1.0)
    assert integrator.diverged_at == pytest.approx(integrator.dt)
    assert records.shape[0] == 1 and integrator.counters.steps == 1


def test_status_precedence() -> None:
    clean = Counters(uncertified_steps=0)
    assert status_of(clean) == "ok"
    assert status_of(clean, settled=False) == "unsettled"
    assert status_of(clean, diverged=True) == "diverged"
    assert status_of(dataclasses.replace(clean, bouncing_steps=3)) == "bit_bouncing"
    assert (
        status_of(dataclasses.replace(clean, uncertified_steps=1, bouncing_steps=3))
        == "nonconverged"
    )
    assert status_of(dataclasses.replace(clean, history_misses=2)) == "backward_rotation"


def test_step_above_stability_limit_is_refused() -> None:
    with pytest.raises(
        ds.InputError,
        match=r"dt = 0.1 s is invalid: must be below the explicit "
        r"stability limit",
    ):
        ds.simulate("ast", dt=0.1)


def test_repeated_runs_are_bit_identical(headline) -> None:
    again = ds.simulate("ast")
    assert again.measures == headline["ast"].measures
    assert again.summary()["input_hash"] == headline["ast"].summary()["input_hash"]


def test_fixed_duration_runs_exactly_that_long() -> None:
    result = ds.simulate("benchmark", duration=12.34)
    assert result.duration == pytest.approx(12.34, abs=result.dt)
    # too short for ten limit cycles: complete as asked, and it says that it did not settle
    assert result.status == "ok" and not result.measures.settled
    assert result.note is not None and result.note.startswith("not settled within the requested")
