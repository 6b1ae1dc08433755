"""drillstring: coupled axial-torsional drill-string dynamics with set-valued bit-rock and
stabilizer friction laws, the anti-stall tool (AST), and design studies.

Reference: Wildemans, Aribowo, Detournay & van de Wouw, Nonlinear Dynamics 98 (2019) 2631-2650.

Layers, each importing only the ones before it: `errors`, `interrupt` (base) -> `physics`
(parameters, conditions, models, nominal solution) -> `numerics` (force laws, compiled kernel,
integrator) -> `simulation` (problem, analysis, result) -> `studies` -> `stability` ->
`plotting` -> `paper` -> `cli`. A `Problem` is solved by ``solve(problem, method=...)`` with a
method of `METHODS` ("moreau", the default, "moreau-python", "regularised"); `simulate` is the
short path from keywords. The public names below are imported lazily (PEP 562), so that
``import drillstring`` and ``drillstring --help`` do not load numba, scipy or xarray.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from drillstring._version import __version__
from drillstring.errors import InputError

#: public name -> module that defines it
_PUBLIC = {
    "Parameters": "drillstring.physics.parameters",
    "load_parameters": "drillstring.physics.parameters",
    "resolve_parameters": "drillstring.physics.parameters",
    "RPM": "drillstring.physics.conditions",
    "OperatingConditions": "drillstring.physics.conditions",
    "Scenario": "drillstring.physics.conditions",
    "SCENARIO_FIELDS": "drillstring.physics.conditions",
    "MODELS": "drillstring.physics.models",
    "Model": "drillstring.physics.models",
    "SolverSettings": "drillstring.numerics.integrator",
    "Problem": "drillstring.simulation.problem",
    "StoppingRule": "drillstring.simulation.problem",
    "Status": "drillstring.simulation.status",
    "METHODS": "drillstring.simulation.methods",
    "Method": "drillstring.simulation.methods",
    "SimulationResult": "drillstring.simulation.runner",
    "build_model": "drillstring.simulation.runner",
    "simulate": "drillstring.simulation.runner",
    "solve": "drillstring.simulation.runner",
}

__all__ = ["InputError", "__version__", *sorted(_PUBLIC)]

if TYPE_CHECKING:
    from drillstring.numerics.integrator import SolverSettings
    from drillstring.physics.conditions import RPM, SCENARIO_FIELDS, OperatingConditions, Scenario
    from drillstring.physics.models import MODELS, Model
    from drillstring.physics.parameters import Parameters, load_parameters, resolve_parameters
    from drillstring.simulation.methods import METHODS, Method
    from drillstring.simulation.problem import Problem, StoppingRule
    from drillstring.simulation.runner import SimulationResult, build_model, simulate, solve
    from drillstring.simulation.status import Status


def __getattr__(name: str) -> Any:
    module = _PUBLIC.get(name)
    if module is None:
        raise AttributeError(f"module 'drillstring' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_PUBLIC))
