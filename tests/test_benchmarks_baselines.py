"""The benchmark baselines compute the same model as the package (no timing here: speed is
measured by benchmarks/run.py and reported as ratios)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks.plain_python import PlainIntegrator  # noqa: E402
from benchmarks.regularised import (DelayHistory, Regularisation, RegularisedModel,  # noqa: E402
                                    relative_errors, simulate_regularised)
from drillstring import simulate  # noqa: E402
from drillstring.physics.nominal import initial_state, nominal_solution  # noqa: E402
from drillstring.physics.conditions import RPM, OperatingConditions  # noqa: E402
from drillstring.simulation.runner import build_model  # noqa: E402
from drillstring.numerics.integrator import Integrator  # noqa: E402


def _integrator(name: str, conditions: OperatingConditions, **design: float) -> Integrator:
    model = build_model(name, conditions, None, design.get("lead_angle"), design.get("K_b"))
    nominal = nominal_solution(model)
    return Integrator(model, nominal, *initial_state(model, nominal))


def _same_trajectory(integrator: Integrator, steps: int) -> np.ndarray:
    """Advance the kernel and the plain stepper from the same state; return the kernel rows
    after asserting both trajectories (t, q, u, W^c, T^c, d_n, lambda) agree."""
    plain = PlainIntegrator(integrator)
    integrator.record_every = 1
    reference = integrator.advance(steps * integrator.dt)
    rows = plain.advance(steps)
    width = rows.shape[1]
    scale = np.max(np.abs(reference[:, :width]), axis=0)
    assert np.all(np.abs(rows - reference[:, :width]) <= 1e-8 * scale)
    assert plain.nonconverged_steps == 0
    return reference


def test_plain_python_stepper_follows_kernel_through_stick_slip() -> None:
    """Benchmark model, headline case: over one torsional period of the stick-slip limit cycle
    the plain stepper reproduces the kernel step by step, sticking included."""
    integrator = _integrator("benchmark", OperatingConditions())
    integrator.advance(60.0)
    rows = _same_trajectory(integrator, 15000)  # 3 s > one period (2.8 s)
    bit_speed = rows[:, integrator.channels.u + 1]
    assert np.mean(np.abs(bit_speed) < 1e-6) > 0.01  # the window holds a stick phase
    assert bit_speed.max() > 80 * RPM  # and a slip phase


def test_plain_python_stepper_follows_kernel_with_sliding_stabilizer() -> None:
    """AST design point (lead angle 10 deg, 45 deg inclination): the stabilizer disc slides on
    its bound and the block Gauss-Seidel path is taken; the plain stepper agrees."""
    conditions = OperatingConditions(W0=201e3, Omega0=50 * RPM, inclination=45.0, Delta=1.0)
    integrator = _integrator("ast", conditions, lead_angle=10.0)
    integrator.advance(20.0)
    rows = _same_trajectory(integrator, 1500)
    ch = integrator.channels
    disc = np.hypot(rows[:, ch.lam + 2], rows[:, ch.lam + 3])
    np.testing.assert_allclose(disc, integrator.model.disc_bounds[0], rtol=1e-9)


def test_regularised_model_balances_the_nominal_motion() -> None:
    """On the nominal motion the regularised laws (eps -> 0) give the set-valued nominal forces,
    so the accelerations vanish and the delayed depth of cut is d0."""
    model = build_model("ast", OperatingConditions(inclination=90.0), None, None, None)
    nominal = nominal_solution(model)
    ode = RegularisedModel(model, nominal, eps=1e-4)
    t = 0.5 * nominal.delay  # the delayed instant lies before t = 0: the nominal history
    y = np.concatenate((nominal.position(t), nominal.velocity, np.zeros(2 + model.n_laws)))
    ode.history = DelayHistory(model, nominal, np.concatenate(
        (nominal.position(0.0), nominal.velocity, np.zeros(2 + model.n_laws))))
    w_cut, t_cut, lam = ode.laws(t, y)
    assert w_cut == pytest.approx(nominal.W_c, rel=1e-9)
    np.testing.assert_allclose(lam, nominal.lam, rtol=1e-6, atol=1e-6 * model.params.W_f)
    acceleration = ode.rhs(t, y)[model.n_dof:2 * model.n_dof]
    assert np.max(np.abs(model.M @ acceleration)) < 1e-5 * model.params.W_f


@pytest.mark.slow
def test_regularised_baseline_approaches_set_valued_measures() -> None:
    """With eps = 1e-2 and rtol = 1e-6 the regularised AST headline case agrees with the
    kernel's set-valued measures within 1 % over the same 40 s."""
    reference = simulate("ast", duration=40.0)
    result = simulate_regularised(reference.model, Regularisation(1e-2, 1e-6), 40.0, settle=False)
    assert max(relative_errors(result.measures, reference.measures).values()) < 0.01
