"""A rig's multi-element string model simulated (docs/rigs.md): the run and its summary with the
rig's extras, shared by ``drillstring rig simulate`` and ``drillstring simulate --rig``."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from drillstring.numerics.integrator import SolverSettings
from drillstring.physics import string_model as sm
from drillstring.physics.conditions import RPM
from drillstring.simulation.problem import MAX_DURATION
from drillstring.simulation.runner import SimulationResult, run
from drillstring.simulation.statistics import Accuracy


def simulate_rig(
    built: sm.RigModel,
    *,
    duration: float | None = None,
    max_duration: float = MAX_DURATION,
    dt: float | None = None,
    accuracy: Accuracy | None = None,
) -> SimulationResult:
    """Simulate the built rig from the paper's perturbed nominal state (eq. 20): for
    ``duration`` [s], else until the averages have settled to ``accuracy`` (at most
    ``max_duration`` [s]), with the step ``dt`` [s] (None: automatic)."""
    return run(
        built.model,
        SolverSettings(dt=dt),
        duration=duration,
        max_duration=max_duration,
        accuracy=accuracy,
    )


def speed_ranges(built: sm.RigModel, result: SimulationResult) -> dict[str, float]:
    """Stick-slip severity along the string over the averaging window (the whole record when
    the run found none): the smallest and largest angular speed [RPM] at the top of the BHA and
    at the bit and, with an AST, the RMS stroke rate [m/s] and twist rate [rad/s] of the tool
    (relative speed of its upper and lower body, eq. 4)."""
    tr = result.trajectory
    m = result.measures
    window = (
        ((tr.t >= m.t_start) & (tr.t <= m.t_end))
        if math.isfinite(m.t_start)
        else np.ones(tr.t.size, bool)
    )
    axial, angular = sm.node_velocities(built, tr.u[window])
    top = sm.bha_top_node(built) - 1
    values = {
        "bha_top_speed_min_rpm": float(angular[:, top].min()) / RPM,
        "bha_top_speed_max_rpm": float(angular[:, top].max()) / RPM,
        "bit_speed_min_rpm": float(angular[:, -1].min()) / RPM,
        "bit_speed_max_rpm": float(angular[:, -1].max()) / RPM,
    }
    if built.structure.ast is not None:
        upper, lower = built.structure.ast
        stroke_rate = axial[:, upper - 1] - axial[:, lower - 1]
        twist_rate = angular[:, upper - 1] - angular[:, lower - 1]
        values.update(
            tool_stroke_rate_rms_m_per_s=float(np.sqrt(np.mean(stroke_rate**2))),
            tool_twist_rate_rms_rad_per_s=float(np.sqrt(np.mean(twist_rate**2))),
        )
    return values


def rig_summary(built: sm.RigModel, result: SimulationResult) -> dict[str, Any]:
    """`SimulationResult.summary` with the rig's extras: `speed_ranges`, the rig's name, the
    variant (``ast``: the tool free, ``locked``: the tool rigid, ``string``: no AST), the degrees
    of freedom and the number of contact discs."""
    summary = result.summary()
    summary.update(speed_ranges(built, result))
    rig = built.structure.rig
    summary["rig"] = rig.name
    summary["variant"] = "ast" if built.structure.ast else "locked" if rig.ast else "string"
    summary["n_dof"] = built.model.n_dof
    summary["contact_discs"] = int(built.model.disc_bounds.size)
    return summary
