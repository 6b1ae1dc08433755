"""Every method of `METHODS` starts a stepper that implements `Stepper` with one signature, and a
short run through each gives a result with the same fields."""

from __future__ import annotations

import dataclasses
import inspect

import numpy as np
import pytest

import drillstring as ds
from drillstring.numerics.counters import Counters
from drillstring.numerics.nominal import initial_state, nominal_solution
from drillstring.simulation.methods import METHODS
from drillstring.simulation.stepper import Stepper

#: the members of the protocol: properties and methods
MEMBERS = ("t", "dt", "diverged_at", "counters", "history_capacity")
METHODS_OF = ("initial_record", "records_needed", "advance")


def _stepper(name: str) -> Stepper:
    problem = ds.Problem("benchmark", stop=ds.StoppingRule(duration=0.1))
    model = problem.build()
    nominal = nominal_solution(model)
    q0, u0 = initial_state(model, nominal)
    entry = METHODS[name]
    options = entry.resolve_options(None, {})
    return entry.start(model, nominal, q0, u0, ds.SolverSettings(), problem.stop, options)


def _same_signature(protocol: inspect.Signature, implemented: inspect.Signature) -> bool:
    """The protocol's parameters, in order, with their names, kinds and defaults; further ones
    only keyword-only with a default."""
    want = list(protocol.parameters.values())
    have = list(implemented.parameters.values())
    if [(p.name, p.kind, p.default) for p in have[: len(want)]] != [
        (p.name, p.kind, p.default) for p in want
    ]:
        return False
    return all(p.kind is p.KEYWORD_ONLY and p.default is not p.empty for p in have[len(want) :])


@pytest.mark.parametrize("name", list(METHODS))
def test_every_method_implements_the_stepper_protocol(name: str) -> None:
    stepper = _stepper(name)
    assert isinstance(stepper, Stepper)
    for member in METHODS_OF:
        assert _same_signature(
            inspect.signature(getattr(Stepper, member)),
            inspect.signature(getattr(type(stepper), member)),
        ), f"{name}: {member}"
    assert isinstance(stepper.counters, Counters)
    assert stepper.t == 0.0 and stepper.diverged_at is None
    first = stepper.initial_record()
    assert first.ndim == 2 and first.shape[0] == 1
    needed = stepper.records_needed(0.05)
    out = np.full((needed, first.shape[1]), np.nan)
    written = stepper.advance(0.05, out)
    assert 0 < len(written) <= needed and written.shape[1] == first.shape[1]
    np.testing.assert_array_equal(out[: len(written)], written)
    assert stepper.t == pytest.approx(0.05, abs=2 * stepper.dt)
    assert stepper.counters.steps > 0 and stepper.history_capacity > 0
    assert all(hasattr(stepper, member) for member in MEMBERS)


def test_a_short_run_gives_a_result_with_the_same_fields_for_every_method() -> None:
    problem = ds.Problem("benchmark", stop=ds.StoppingRule(duration=0.5))
    results = {name: ds.solve(problem, name) for name in METHODS}
    fields = {f.name for f in dataclasses.fields(ds.SimulationResult)}
    for name, result in results.items():
        assert {f.name for f in dataclasses.fields(result)} == fields
        assert result.method == name and isinstance(result.counters, Counters)
        assert isinstance(result.status, ds.Status)
        assert set(result.summary()) == set(results["moreau"].summary()), name
