"""The registry of solution methods: each turns a built model, its nominal solution, an initial
state, the solver settings, the stopping rule and its options (a frozen dataclass per method,
`Method.options`) into a `drillstring.simulation.stepper.Stepper`, which
`drillstring.simulation.runner.solve` drives to the same `SimulationResult`.

Adding a method is one `Method` entry in `METHODS` (tests/test_stepper_protocol.py checks its
stepper).
"""

from __future__ import annotations

import dataclasses
import importlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from drillstring.errors import InputError, closest_key_hint, renamed_key
from drillstring.numerics.integrator import Integrator, SolverSettings
from drillstring.numerics.nominal import NominalSolution
from drillstring.physics.models import Model
from drillstring.simulation.problem import StoppingRule
from drillstring.simulation.stepper import Stepper

#: (model, nominal, q0, u0, settings, stopping rule, options) -> stepper
Start = Callable[
    [Model, NominalSolution, np.ndarray, np.ndarray, SolverSettings, StoppingRule, Any], Stepper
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
        The frozen dataclass of its options as "module:name" (imported when used,
        `options_class`; None: it takes none).
    fixed_step
        True if it steps by `SolverSettings.dt` (the explicit stability limit applies).
    """

    name: str
    description: str
    accuracy: str
    start: Start
    options: str | None = None
    fixed_step: bool = True  #: steps of SolverSettings.dt (the explicit stability limit applies)

    @property
    def options_class(self) -> type | None:
        """The frozen dataclass of this method's options (None: it takes none)."""
        if self.options is None:
            return None
        module, name = self.options.split(":")
        kind: type = getattr(importlib.import_module(module), name)
        return kind

    @property
    def option_names(self) -> list[str]:
        """The fields of this method's options (none: an empty list)."""
        kind = self.options_class
        return [f.name for f in dataclasses.fields(kind)] if kind is not None else []

    def resolve_options(
        self,
        options: object,
        keywords: Mapping[str, Any],
        caller: str = "solve",
        arguments: tuple[str, ...] = (),
    ) -> Any:
        """The options object of this method: ``options`` (an instance of `options_class`, or
        None) or, as a shortcut, its fields as ``keywords`` (not both).

        Raises
        ------
        InputError
            For options of another type, both forms at once, or a keyword that is neither an
            option of this method nor an argument of ``caller`` (``arguments``): the message
            names the keyword and the closest valid one (or the option's new spelling).
        """
        kind = self.options_class
        valid = self.option_names
        for key in keywords:
            if key in valid:
                continue
            moved = renamed_key(kind, key) if kind is not None else None
            if moved is not None:
                continue  # the options class warns and passes it on (or names the new place)
            elsewhere = [m.name for m in METHODS.values() if key in m.option_names]
            accepted = (
                f"the options of method '{self.name}' are {', '.join(valid)}"
                if valid
                else f"method '{self.name}' takes no options"
            )
            where = (
                f"; it is an option of method '{elsewhere[0]}' (method='{elsewhere[0]}')"
                if elsewhere
                else ""
            )
            raise InputError(
                f"'{key}' is not a known argument of {caller}"
                + closest_key_hint(key, [*arguments, *valid])
                + f"{where}; {accepted}"
            )
        if options is not None:
            if kind is None or not isinstance(options, kind):
                wanted = f"a {kind.__name__}" if kind is not None else "None (it takes none)"
                raise InputError(
                    f"options = {options!r} is invalid for method '{self.name}': give {wanted}"
                )
            if keywords:
                raise InputError(
                    f"options of method '{self.name}' given twice: as options = {options!r} "
                    f"and as keywords {', '.join(keywords)}; give one of them"
                )
            return options
        return kind(**keywords) if kind is not None else None


def _moreau(
    model: Model,
    nominal: NominalSolution,
    q0: np.ndarray,
    u0: np.ndarray,
    settings: SolverSettings,
    stop: StoppingRule,
    options: None,
) -> Stepper:
    return Integrator(model, nominal, q0, u0, settings)


def _moreau_python(
    model: Model,
    nominal: NominalSolution,
    q0: np.ndarray,
    u0: np.ndarray,
    settings: SolverSettings,
    stop: StoppingRule,
    options: None,
) -> Stepper:
    from drillstring.numerics.reference import interpreted

    stepper: Stepper = interpreted().Integrator(model, nominal, q0, u0, settings)
    return stepper


def _regularised(
    model: Model,
    nominal: NominalSolution,
    q0: np.ndarray,
    u0: np.ndarray,
    settings: SolverSettings,
    stop: StoppingRule,
    options: Any,
) -> Stepper:
    from drillstring.numerics.regularised import RegularisedIntegrator

    return RegularisedIntegrator(model, nominal, q0, u0, settings, stop.longest, options)


METHODS: dict[str, Method] = {
    m.name: m
    for m in (
        Method(
            "moreau",
            "Moreau midpoint time-stepping of the set-valued laws, compiled "
            "(drillstring.numerics.kernel)",
            "the default: converged in dt (docs/theory.md §4)",
            _moreau,
        ),
        Method(
            "moreau-python",
            "a debugging backend of 'moreau', not an independent method: the compiled kernel's "
            "own source run by the Python interpreter (drillstring.numerics.reference), several "
            "hundred times slower; a disagreement with 'moreau' points at the compiler",
            "equal to 'moreau' to round-off (bit for bit where the compiler keeps the order of "
            "operations)",
            _moreau_python,
        ),
        Method(
            "regularised",
            "smoothed laws integrated by a scipy solve_ivp solver "
            "(drillstring.numerics.regularised)",
            "ROP and efficiency within 1-2 % of 'moreau' at the default eps = 1e-2, "
            "local_error_rtol = 1e-6",
            _regularised,
            options="drillstring.numerics.regularised:Regularisation",
            fixed_step=False,
        ),
    )
}
"""The solution methods by name; the first, "moreau", is the default: "moreau" (Moreau
midpoint time-stepping of the set-valued laws, compiled), "moreau-python" (its debugging
backend: the same kernel source run by the Python interpreter) and "regularised" (smoothed laws
integrated by a scipy ODE solver, an independent method). Each `Method` says what it is and its
accuracy against the default."""
DEFAULT_METHOD = "moreau"


def get_method(name: object) -> Method:
    """The method called ``name`` (`InputError` naming the valid ones otherwise)."""
    if not isinstance(name, str) or name not in METHODS:
        hint = closest_key_hint(name, list(METHODS)) if isinstance(name, str) else ""
        raise InputError(f"method = {name!r} is invalid: choose one of {', '.join(METHODS)}" + hint)
    return METHODS[name]
