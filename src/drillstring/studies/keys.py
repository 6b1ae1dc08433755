"""Cache keys of study points: a point's inputs, its parameter set, its point function with
its settings, the package version and the source of the code that computes it."""

from __future__ import annotations

import functools
import hashlib
import json
from dataclasses import asdict
from importlib import resources
from typing import Any


from drillstring._version import __version__
from drillstring.physics.parameters import Parameters
from drillstring.physics.conditions import OperatingConditions
from drillstring.simulation.runner import build_model

from drillstring.studies.points import (PHYSICS_MODULES, Point, PointFunction)


@functools.cache
def code_fingerprint(modules: tuple[str, ...] = PHYSICS_MODULES) -> str:
    """SHA-256 of the source of ``modules`` of this package: a store never serves a point
    computed by other code, even at an unchanged package version."""
    digest = hashlib.sha256()
    for name in modules:
        digest.update(resources.files("drillstring").joinpath(f"{name}.py").read_bytes())
    return digest.hexdigest()


def _sha256(payload: dict[str, Any]) -> str:
    return hashlib.sha256(json.dumps(payload, sort_keys=True, default=repr).encode()).hexdigest()


def context_key(params: Parameters, function: PointFunction) -> str:
    """SHA-256 of what the points of a study share: every parameter value, the point
    function's name and settings, the package version and the source of the function's
    modules."""
    return _sha256({"parameters": {k: v for k, v in asdict(params).items() if k != "units"},
                    "function": function.name, "settings": asdict(function),
                    "version": __version__, "code": code_fingerprint(function.modules)})


def point_key(point: Point, params: Parameters, context: str) -> str:
    """SHA-256 of everything that determines a point's result: its inputs (model, scenario,
    AST design; `Study.canonical` normalises those that cannot matter) and the `context_key`
    ``context`` of ``params`` and the point function. Invalid inputs raise `InputError` here,
    before any work starts."""
    build_model(point.model, _conditions(point), params, point.lead_angle, point.K_b)
    return _sha256({"point": asdict(point), "context": context})


def _conditions(point: Point) -> OperatingConditions:
    return OperatingConditions(W0=point.W0, Omega0=point.Omega0, inclination=point.inclination,
                               Delta=point.Delta)
