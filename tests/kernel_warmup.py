"""One tiny run per compiled specialisation of the kernel that the test suite uses, so that a
fresh machine compiles each once, side by side, before the suite's workers start (`conftest`):
otherwise two workers, and the commands the tests run in subprocesses, compile the same
specialisation at the same time (about 25-35 s each on the 2-core CI machine).

``python tests/kernel_warmup.py K N`` runs the entries K, K + N, K + 2 N, ... of
`SPECIALISATIONS`. The table only saves time: a specialisation missing from it is compiled by
the first test that needs it."""

from __future__ import annotations

import dataclasses
import sys
from collections.abc import Callable

import drillstring as ds
from drillstring.physics.controllers import PIDrive
from drillstring.physics.discretisation import Discretisation
from drillstring.physics.hoisting import AxialSchedule
from drillstring.physics.models import Model
from drillstring.physics.rig import load_rig
from drillstring.physics.string_model import build


def _run(model: object, duration: float, **problem: object) -> None:
    ds.solve(ds.Problem(model, stop=ds.StoppingRule(duration=duration), **problem))


def _stroke_without_damping() -> Model:
    """deviated_ast with a finite stroke and no Kelvin-Voigt damping, two elements per section
    (`test_stroke`): the block path with a stop law."""
    rig = load_rig("deviated_ast")
    assert rig.ast is not None
    tool = dataclasses.replace(rig.ast, stroke_closed=0.01, stroke_open=0.1, preload=300e3)
    rig = dataclasses.replace(rig, ast=tool, stiffness_damping=0.0)
    return build(rig, Discretisation(elements_per_section=2)).model


def _weight_on_bit() -> AxialSchedule:
    return AxialSchedule("weight_on_bit", (0.0, 1.0), (180e3, 192e3))


#: what selects a specialisation: the number of force channels (2; 3 with a scheduled axial
#: force; 4 with a drive's states), a stop law (an AST with a finite stroke), a motor limit and
#: the factorised path of a fine rig; slowest first (they are dealt out in turn)
SPECIALISATIONS: dict[str, Callable[[], None]] = {
    "rig, factorised, scheduled axial force": lambda: _run(
        "vertical_3000m", 0.01, axial=_weight_on_bit()
    ),
    "rig, factorised": lambda: _run("vertical_3000m", 0.01),
    "rig with a stroke, factorised": lambda: _run("deviated_stroke", 0.002),
    "drive with a motor limit": lambda: _run(
        "benchmark", 0.05, drive=PIDrive(J_td=500.0, k_p=2000.0, k_i=1e4, torque_limit=2e4)
    ),
    "lumped": lambda: _run("benchmark", 0.05),
    "lumped, scheduled axial force": lambda: _run("benchmark", 0.05, axial=_weight_on_bit()),
    "rig with a stroke, no tubular damping": lambda: _run(_stroke_without_damping(), 0.01),
}


if __name__ == "__main__":
    first, step = int(sys.argv[1]), int(sys.argv[2])
    for run in list(SPECIALISATIONS.values())[first::step]:
        run()
