"""Nominal (steady drilling) solution, docs/theory.md §3."""

from __future__ import annotations

import math

import numpy as np
import pytest

import drillstring as ds
from drillstring.numerics.nominal import initial_state, nominal_solution
from physics_support import nominal_residual


@pytest.mark.parametrize("name", ["benchmark", "ast"])
@pytest.mark.parametrize(
    "W0, rpm, inclination, Delta", [(192e3, 80, 0, 1), (171e3, 50, 45, 0), (225e3, 150, 90, 0.3)]
)
def test_nominal_solution_has_zero_residual(name, W0, rpm, inclination, Delta) -> None:
    model = ds.build_model(name, ds.Scenario(W0, rpm * ds.RPM, inclination, Delta))
    nominal = nominal_solution(model)
    for t in (0.0, 7.3, 1000.0):
        residual = nominal_residual(model, nominal, t)
        assert np.max(np.abs(residual)) <= 1e-9 * W0


@pytest.mark.parametrize("inclination", [0.0, 90.0])
def test_corrected_eq32_for_V0(inclination) -> None:
    p = ds.load_parameters()
    conditions = ds.Scenario(W0=200e3, Omega0=60 * ds.RPM, inclination=inclination)
    V0s = [nominal_solution(ds.build_model(name, conditions)).V0 for name in ("benchmark", "ast")]
    V0 = V0s[0]
    x = V0 / (conditions.Omega0 * p.R)
    lhs = (
        p.D * V0
        + 2 * math.pi * p.a_eps_zeta / conditions.Omega0 * V0
        + p.W_f
        + p.mu_w * p.normal_force(inclination) * x / math.sqrt(1 + x * x)
    )
    assert lhs == pytest.approx(conditions.W0, rel=1e-12)
    assert V0s[1] == pytest.approx(V0, rel=1e-12)  # both models share the same nominal ROP


def test_nominal_forces_and_offsets() -> None:
    p = ds.load_parameters()
    model = ds.build_model("ast", ds.Scenario(inclination=90.0, Delta=0.25))
    nominal = nominal_solution(model)
    assert nominal.lam[0] == -p.W_f
    assert nominal.lam[1] == pytest.approx(-p.wearflat_arm * p.W_f)
    above, below = nominal.lam[2:4], nominal.lam[4:6]
    assert np.linalg.norm(above) == pytest.approx(0.25 * p.mu_w * p.normal_force(90.0))
    assert np.linalg.norm(below) == pytest.approx(0.75 * p.mu_w * p.normal_force(90.0))
    assert nominal.q_offset[1] == 0.0  # U_b0 = V0 t, eq. (45)
    assert nominal.depth_of_cut == pytest.approx(nominal.V0 * nominal.delay)


def test_no_drilling_at_or_below_wearflat_force() -> None:
    with pytest.raises(
        ds.InputError,
        match=r"W0 = 154.9 kN is at or below the full wearflat "
        r"force W_f = 154.9 kN.*must exceed 154.9 kN",
    ):
        ds.simulate("benchmark", W0=154.9e3)


def test_initial_state_is_the_papers_perturbation() -> None:
    p = ds.load_parameters()
    model = ds.build_model("ast")
    nominal = nominal_solution(model)
    q0, u0 = initial_state(model, nominal)
    dq = q0 - nominal.q_offset
    # q0 - q_offset loses ~1e-16 of the offset (a few rad) to cancellation
    np.testing.assert_allclose(dq, [1e-4 * p.L_star, 1e-4 * p.L_star, 1e-4], rtol=1e-9)
    np.testing.assert_array_equal(u0, nominal.velocity)
