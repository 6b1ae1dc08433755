"""The regularised method (smoothed laws, scipy's LSODA) converges to the set-valued Moreau
method as its smoothing eps goes to zero, at the measured order: an independent check of the
compiled scheme (``moreau-python`` runs the kernel's own source, so it can only catch a
miscompilation). Measurements and their table: docs/theory.md §4.3."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

import drillstring as ds

#: solver tolerance of the regularised runs: its error in the measures is about 1e-6 relative
#: (rtol 1e-8 against 1e-9 at the benchmark headline, eps = 1.25e-3), far below the smoothing's
RTOL = 1e-8
#: record interval [s] of both methods (the default): records at the same instants
RECORD = 5e-3


def orders(errors: list[float], ratio: float = 2.0) -> np.ndarray:
    """Observed orders log_ratio(e_k / e_k+1) of errors at smoothings eps_0 / ratio^k."""
    e = np.asarray(errors)
    return np.log(e[:-1] / e[1:]) / math.log(ratio)


def test_bit_motion_approaches_the_set_valued_trajectory_at_first_order() -> None:
    """Benchmark headline, the first 5 s from the paper's initial state (before the first
    torsional stick, at 38.8 s, but with an axial stick of the bit in every axial cycle from
    1.4 s): the sup-norm difference of the bit speed from the Moreau trajectory falls with eps at
    first order, since a smoothed law creeps at O(eps v_ref) where the set-valued one sticks.
    Measured: 7.54e-2 rad/s at eps = 2.5e-3, 2.06e-2 rad/s at 6.25e-4 (order 0.93; 1.09 and
    0.89 over the two halvings between them). The Moreau step error (its step against half of
    it: 9e-5 rad/s) is far below both."""
    duration, omega0 = 5.0, 80 * ds.RPM
    step = RECORD / 48  # a record every 48 steps: the records of both methods coincide
    coarse, fine = (
        ds.simulate("benchmark", duration=duration, dt=h).trajectory for h in (step, step / 2)
    )
    step_error = float(np.max(np.abs(coarse.bit_speed - fine.bit_speed)))
    errors = []
    for eps in (2.5e-3, 6.25e-4):
        smoothed = ds.simulate(
            "benchmark", duration=duration, method="regularised", eps=eps, local_error_rtol=RTOL
        ).trajectory
        np.testing.assert_allclose(smoothed.t, fine.t, rtol=0, atol=1e-9)
        errors.append(float(np.max(np.abs(smoothed.bit_speed - fine.bit_speed))))
    (order,) = orders(errors, ratio=4.0)
    assert step_error < 0.05 * errors[-1]
    assert 0.75 <= order <= 1.3, errors
    assert errors[-1] < 5e-3 * omega0  # measured 0.25 % of the top-drive speed


#: case: (fixed duration [s], Moreau step [s], eps_0, halvings, bound on the finest relative
#: error of ROP and of efficiency, range of every observed order). Measured (docs/theory.md
#: §4.3): benchmark, eps = 5e-3 .. 6.25e-4, errors ROP 0.90, 0.43, 0.24, 0.145 %, efficiency
#: 4.14, 2.14, 0.95, 0.62 % (orders 0.60-1.18); AST, eps = 1e-2 .. 2.5e-3, ROP 0.37, 0.22,
#: 0.12 %, efficiency 0.19, 0.15, 0.088 % (orders 0.32-0.88, before the asymptotic range)
SEQUENCES = {
    "benchmark": (200.0, RECORD / 48, 5e-3, 3, (0.003, 0.01), (0.5, 1.4)),
    "ast": (100.0, RECORD / 128, 1e-2, 2, (0.0025, 0.002), (0.2, 1.2)),
}


@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(SEQUENCES))
def test_measures_converge_to_the_set_valued_ones_as_the_smoothing_vanishes(case: str) -> None:
    """ROP and efficiency of the regularised method at eps_0 / 2^k over the same fixed
    duration and by the same averaging rule as the Moreau method at a step far below its
    default (whose own step error, against half of that step, is below 1e-5 relative: measured
    8e-8 and 6e-7 for the benchmark, 3e-7 and 1e-7 for the AST): the errors fall at every
    halving, the finest lies below its stated bound and every observed order lies in its
    stated range."""
    duration, step, eps0, halvings, bounds, (low, high) = SEQUENCES[case]
    reference = ds.simulate(case, duration=duration, dt=step)
    half = ds.simulate(case, duration=duration, dt=step / 2)
    errors: dict[str, list[float]] = {"rop": [], "efficiency": []}
    for k in range(halvings + 1):
        result = ds.simulate(
            case, duration=duration, method="regularised", eps=eps0 / 2**k, local_error_rtol=RTOL
        )
        assert result.status == ds.Status.OK
        for key, values in errors.items():
            exact = getattr(reference.measures, key)
            values.append(abs(getattr(result.measures, key) - exact) / abs(exact))
    for (key, values), bound in zip(errors.items(), bounds, strict=True):
        exact = getattr(reference.measures, key)
        assert abs(getattr(half.measures, key) - exact) / abs(exact) < 1e-5
        assert all(a > b for a, b in itertools.pairwise(values)), (key, values)
        assert values[-1] < bound, (key, values)
        p = orders(values)
        assert np.all((low <= p) & (p <= high)), (key, values, p)
