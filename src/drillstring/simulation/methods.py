"""The registry of solution methods: each turns a built model, its nominal solution, an initial
state, the solver settings and the stopping rule into a stepper with the interface of
`drillstring.numerics.integrator.Integrator` (``t``, ``dt``, ``advance``, ``records_needed``,
``initial_record``, ``counters``, ``diverged_at``, ``history_capacity``), which
`drillstring.simulation.runner.solve` drives to the same `SimulationResult`.

Adding a method is one `Method` entry in `METHODS`.
"""

from __future__ import annotations

import dataclasses
import importlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from drillstring.errors import InputError, closest_key_hint
from drillstring.numerics.integrator import Integrator, SolverSettings
from drillstring.numerics.nominal import NominalSolution
from drillstring.physics.models import Model
from drillstring.simulation.problem import StoppingRule

#: (model, nominal, q0, u0, settings, stopping rule, options) -> stepper
Start = Callable[
    [Model, NominalSolution, np.ndarray, np.ndarray, SolverSettings, StoppingRule, Any], Any
]


@dataclass(frozen=True)
class Method:
    """A solution method of `METHODS`.

    Attributes
    ----------
    name
        Its name, the ``method`` argument of `solve` and `simulate`.
    description
        What it is.
    accuracy
        Its accuracy against the default method.
    start
        How it starts a stepper (a function of model, nominal solution, initial state,
        settings, longest duration [s] and options).
    options
        The dataclass of its options as "module:name" (imported when used; None: it takes
        none).
    fixed_step
        True if it steps by `SolverSettings.dt` (the explicit stability limit applies).
    """

    name: str
    description: str
    accuracy: str
    start: Start
    options: str | None = None
    fixed_step: bool = True  #: steps of SolverSettings.dt (the explicit stability limit applies)

    def check_options(self, options: Mapping[str, Any]) -> Any:
        """The options object of this method from keyword ``options`` (`InputError` for an
        unknown one, naming the valid ones)."""
        kind = None
        if self.options is not None:
            module, name = self.options.split(":")
            kind = getattr(importlib.import_module(module), name)
        valid = [f.name for f in dataclasses.fields(kind)] if kind is not None else []
        for key in options:
            if key not in valid:
                accepted = f"its options are {', '.join(valid)}" if valid else "it takes none"
                raise InputError(
                    f"option '{key}' is invalid for method '{self.name}': "
                    f"{accepted}" + closest_key_hint(key, valid)
                )
        return kind(**options) if kind is not None else None


def _moreau(
    model: Model,
    nominal: NominalSolution,
    q0: np.ndarray,
    u0: np.ndarray,
    settings: SolverSettings,
    stop: StoppingRule,
    options: None,
) -> Integrator:
    return Integrator(model, nominal, q0, u0, settings)


def _moreau_python(
    model: Model,
    nominal: NominalSolution,
    q0: np.ndarray,
    u0: np.ndarray,
    settings: SolverSettings,
    stop: StoppingRule,
    options: None,
) -> Any:
    from drillstring.numerics.reference import interpreted

    return interpreted().Integrator(model, nominal, q0, u0, settings)


def _regularised(
    model: Model,
    nominal: NominalSolution,
    q0: np.ndarray,
    u0: np.ndarray,
    settings: SolverSettings,
    stop: StoppingRule,
    options: Any,
) -> Any:
    from drillstring.numerics.regularised import RegularisedIntegrator

    return RegularisedIntegrator(model, nominal, q0, u0, settings, stop.longest, options)


METHODS: dict[str, Method] = {
    m.name: m
    for m in (
        Method(
            "moreau",
            "Moreau midpoint time-stepping of the set-valued laws, compiled "
            "(drillstring.numerics.kernel)",
            "the reference: converged in dt (docs/theory.md §4)",
            _moreau,
        ),
        Method(
            "moreau-python",
            "the kernel's own source run by the Python interpreter, uncompiled "
            "(drillstring.numerics.reference), several hundred times slower",
            "equal to 'moreau' to round-off (bit for bit where the compiler keeps the order of "
            "operations)",
            _moreau_python,
        ),
        Method(
            "regularised",
            "smoothed laws integrated by a scipy solve_ivp solver "
            "(drillstring.numerics.regularised)",
            "ROP and efficiency within 1-2 % of 'moreau' at the default eps = 1e-2, rtol = 1e-6",
            _regularised,
            options="drillstring.numerics.regularised:Regularisation",
            fixed_step=False,
        ),
    )
}
"""The solution methods by name; the first, "moreau", is the default: "moreau" (Moreau
midpoint time-stepping of the set-valued laws, compiled), "moreau-python" (the same kernel run
by the Python interpreter, for checks) and "regularised" (smoothed laws integrated by a scipy
ODE solver). Each `Method` says what it is and its accuracy against the default."""
DEFAULT_METHOD = "moreau"


def get_method(name: object) -> Method:
    """The method called ``name`` (`InputError` naming the valid ones otherwise)."""
    if not isinstance(name, str) or name not in METHODS:
        hint = closest_key_hint(name, list(METHODS)) if isinstance(name, str) else ""
        raise InputError(f"method = {name!r} is invalid: choose one of {', '.join(METHODS)}" + hint)
    return METHODS[name]
