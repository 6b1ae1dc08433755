"""The accuracy-driven default step (`drillstring.numerics.integrator.default_dt`, docs/theory.md
§4): it meets its accuracy target at the corners of the design range, never exceeds the explicit
stability limit or the accurate step of `check_step`, and its target is validated."""

from __future__ import annotations

import math
from itertools import product

import numpy as np
import pytest

import drillstring as ds
from cli_support import run, strict_json
from drillstring.errors import InputError
from drillstring.numerics.integrator import (
    STABILITY_MARGIN,
    STEP_ERROR_RTOL,
    SolverSettings,
    accurate_dt,
    default_dt,
    natural_time_scale,
    stability_limit,
)
from drillstring.physics import string_model as sm
from drillstring.physics.conditions import RPM
from drillstring.physics.discretisation import Discretisation
from drillstring.physics.rig import load_rig
from drillstring.simulation.runner import check_step

#: fixed simulated time of both runs of a corner [s]: identical settings and initial state, so
#: that the averages cover the same time and differ only by the step (and, for irregular
#: motion, by the statistical error of the window)
DURATION = 1000.0


#: design-range corners (design study inputs W0 = 201 kN, Delta = 1): AST lead angle [deg],
#: K_b [N/m], Theta [deg], Omega0 [RPM]; benchmark Theta x Omega0; and the headline cases
CORNERS = (
    [("benchmark", {}), ("ast", {})]
    + [
        ("benchmark", {"W0": 201e3, "inclination": theta, "Omega0": rpm * RPM})
        for theta, rpm in product((0.0, 90.0), (30.0, 150.0))
    ]
    + [
        (
            "ast",
            {
                "W0": 201e3,
                "Delta": 1.0,
                "lead_angle": lead,
                "K_b": K_b,
                "inclination": theta,
                "Omega0": rpm * RPM,
            },
        )
        for lead, K_b, theta, rpm in product(
            (10.0, 70.0), (50e3, 11133e3), (0.0, 90.0), (30.0, 150.0)
        )
    ]
)
#: periodic corners of the default run, among them the one with the largest measured error
#: constant (AST 70 deg, 50 kN/m, Theta 0, 150 RPM)
FAST_CORNERS = (
    ("benchmark", {}),
    ("ast", {"W0": 201e3, "lead_angle": 70.0, "K_b": 50e3, "Omega0": 150 * RPM}),
    (
        "ast",
        {"W0": 201e3, "lead_angle": 10.0, "K_b": 11133e3, "inclination": 90.0, "Omega0": 150 * RPM},
    ),
)


def _default_and_quarter(
    model: str, scenario: dict[str, float], duration: float | None
) -> tuple[ds.SimulationResult, ds.SimulationResult]:
    """Runs at the default step and at a quarter of it, for the same fixed duration (None: the
    default stopping rule)."""
    stop = ds.StoppingRule(duration=duration)
    problem = ds.Problem(model=model, scenario=ds.Scenario(**scenario), stop=stop)
    dt = default_dt(problem.build())
    return ds.solve(problem), ds.solve(problem, settings={"dt": dt / 4})


@pytest.mark.parametrize("model, scenario", FAST_CORNERS)
def test_default_step_meets_the_target_at_periodic_corners(model, scenario) -> None:
    """Periodic motion, the default stopping rule (averages over whole super-periods once they
    repeat, no statistical error to speak of): the default step's ROP and efficiency lie within
    step_rtol of those at a quarter of the step, which are converged to about 1/16 of the
    default step's error (second order)."""
    default, fine = _default_and_quarter(model, scenario, None)
    assert default.dt == pytest.approx(4 * fine.dt)
    for result in (default, fine):
        assert result.measures.motion == "periodic"
    for key in ("rop", "efficiency"):
        a, b = getattr(default.measures, key), getattr(fine.measures, key)
        assert abs(a / b - 1.0) <= STEP_ERROR_RTOL, key


@pytest.mark.slow
@pytest.mark.parametrize("model, scenario", CORNERS)
def test_default_step_meets_the_target_at_every_corner(model, scenario) -> None:
    """Every corner: |m(dt)/m(dt/4) - 1| <= step_rtol + the combined relative 95 % interval of
    the two averages. For periodic motion the interval (the spread between successive
    super-periods) is negligible and the bound is step_rtol; irregular motion's averages carry
    a statistical error that no step can remove (the trajectories at two steps decorrelate),
    so the step is judged on what the statistics can resolve, the target on top of it."""
    default, fine = _default_and_quarter(model, scenario, DURATION)
    for key in ("rop", "efficiency"):
        a, b = getattr(default.measures, key), getattr(fine.measures, key)
        interval = math.hypot(
            getattr(default.measures, f"{key}_ci") / a, getattr(fine.measures, f"{key}_ci") / b
        )
        assert abs(a / b - 1.0) <= STEP_ERROR_RTOL + interval, key


def _rig_model() -> ds.Model:
    return sm.build(load_rig("vertical_3000m"), Discretisation(element_length=300.0)).model


@pytest.mark.parametrize("step_rtol", [1e-6, STEP_ERROR_RTOL, 0.1])
def test_default_step_respects_the_stability_limit_and_the_accurate_step(step_rtol) -> None:
    """Over a fine grid of Omega0 for both models (AST at both ends of the lead-angle range)
    and a multi-element rig: the default step lies below STABILITY_MARGIN times the explicit
    stability limit and at or below `accurate_dt`, so `check_step` accepts it, and it shrinks
    like sqrt(step_rtol) until `accurate_dt` bounds it."""
    models = [
        ds.Problem(model=name, scenario=ds.Scenario(Omega0=rpm * RPM, lead_angle=lead)).build()
        for rpm in np.linspace(5.0, 300.0, 60)
        for name, lead in (("benchmark", None), ("ast", 10.0), ("ast", 70.0))
    ]
    models.append(_rig_model())
    for model in models:
        dt = default_dt(model, step_rtol)
        assert 0.0 < dt <= accurate_dt(model)
        assert dt < STABILITY_MARGIN * stability_limit(model) * (1 + 1e-12)
        assert not check_step(model, dt)
        assert dt <= natural_time_scale(model) / 20
        strict = default_dt(model, step_rtol / 4)
        assert dt / 2 * (1 - 1e-12) <= strict <= dt
        if dt < accurate_dt(model) and dt < STABILITY_MARGIN * stability_limit(model):
            assert strict == pytest.approx(dt / 2, rel=1e-12)


@pytest.mark.parametrize("value", [0.0, -1e-3, 1e-7, 0.5, math.nan, math.inf, "abc", True])
def test_bad_step_rtol_is_refused(value) -> None:
    """The error names the parameter, the value and the valid range before any work starts."""
    with pytest.raises(InputError, match="step_error_rtol") as error:
        SolverSettings(step_error_rtol=value)
    if isinstance(value, float) and math.isfinite(value):
        assert str(value) in str(error.value) and "[1e-6, 0.1]" in str(error.value)


def test_step_rtol_sets_the_default_step_of_a_run() -> None:
    """End to end: the run's step is `default_dt` of its model and step_rtol; a given dt wins."""
    problem = ds.Problem(model="benchmark", stop=ds.StoppingRule(duration=2.0))
    model = problem.build()
    loose = ds.solve(problem, settings={"step_error_rtol": 1e-2})
    assert loose.dt == default_dt(model, 1e-2)
    assert ds.solve(problem).dt == default_dt(model) < loose.dt
    assert ds.solve(problem, settings={"step_error_rtol": 1e-2, "dt": 1e-3}).dt == 1e-3


def test_study_keys_cover_the_step_target() -> None:
    """Stored study points computed for another step target are never served: step_rtol is part
    of the solver settings that the context key hashes (the default step itself follows from the
    point's inputs, which the point key hashes, and from the code, which the context key
    fingerprints)."""
    from drillstring.physics.parameters import load_parameters
    from drillstring.studies.keys import context_key
    from drillstring.studies.points import Simulation

    params = load_parameters()
    keys = {
        context_key(params, Simulation(SolverSettings(step_error_rtol=value)))
        for value in (STEP_ERROR_RTOL, 1e-2, 1e-4)
    }
    assert len(keys) == 3


def test_cli_step_rtol_sets_the_step_and_is_validated(capsys) -> None:
    """``simulate --step-rtol`` runs at `default_dt` of that target; a value outside the range
    exits 2 naming the option, the value and the range, with --rig too (where it sets the rig's
    step: tests/test_cli_rig.py)."""
    code, out, _ = run(
        capsys,
        "simulate",
        "--model",
        "benchmark",
        "--duration",
        "2",
        "--step-rtol",
        "0.01",
        "--json",
    )
    assert code in (0, 1)
    model = ds.Problem(model="benchmark").build()
    assert strict_json(out)["dt_s"] == pytest.approx(default_dt(model, 0.01), rel=1e-12)
    code, _, err = run(capsys, "simulate", "--step-rtol", "0.5")
    assert code == 2 and "step_rtol" in err and "0.5" in err and "[1e-6, 0.1]" in err
    code, _, err = run(capsys, "simulate", "--rig", "vertical_3000m", "--step-rtol", "0.5")
    assert code == 2 and "step_rtol = 0.5 is invalid" in err and "[1e-6, 0.1]" in err
