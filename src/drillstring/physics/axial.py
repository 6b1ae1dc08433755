"""The axial set-point of an operation attached to a model (docs/theory.md §4.8).

`attach_axial` turns an `drillstring.physics.hoisting.AxialSchedule` into a force channel of the
kernel (`drillstring.physics.hoisting.AxialLoad`), so that a weight on bit, hook load or block
speed that varies in time needs no change of the kernel's signature:

- ``weight_on_bit`` W(t) (lumped models and rigs): f0 holds the weight on bit W(0) (the lumped
  models' W0 on their first DOF; a rig's buoyed weight minus the hook load H0 = W_s - W(0) on its
  top node, eq. 53); the channel adds the unit axial force on that DOF with amplitude
  W(t) - W(0): the hook load H(t) = W_s - W(t);
- ``hook_load`` H(t) (rigs only: a lumped model has no string weight): the same channel with
  amplitude H(0) - H(t);
- ``block_speed`` V(t) (rigs only): the drill line, a spring k_line between the travelling block
  and the top node, in K; the block's position z_b(t) = int_0^t V dt is the channel's amplitude
  (piecewise quadratic, exact at each step's midpoint like the drive's winding).

The schedule's first value must be the model's own (its W0 or H0): the run starts from the
model's state at t = 0 (`drillstring.simulation.problem.Problem` builds the model at it). A
constant force schedule adds no channel: the model is returned unchanged, its records today's
bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from drillstring.errors import InputError
from drillstring.physics.drive import integral_coefficients, linear_coefficients
from drillstring.physics.hoisting import AxialLoad, AxialSchedule
from drillstring.physics.models import Model, line_stiffness


def attach_axial(model: Model, schedule: AxialSchedule) -> Model:
    """``model`` driven by the axial set-point ``schedule`` (module docstring; a block-speed
    schedule's drill line of stiffness ``schedule.k_line``).

    Raises `InputError`, naming the schedule's entry, for a quantity the model cannot take (a
    hook load or block speed on a lumped model), a first value other than the model's (its W0
    or hook load H0), a weight on bit above a rig's buoyed weight W_s (a negative hook load), a
    hook load above W_s (a negative weight on bit), or a model with an axial set-point
    already."""
    quantity = schedule.quantity
    if model.axial is not None:
        raise InputError(
            f"axial schedule of {quantity}: the '{model.name}' model already has an axial "
            f"set-point ({model.axial.schedule.quantity}); give one axial quantity only"
        )
    W_s = model.buoyed_weight
    if W_s is None and quantity != "weight_on_bit":
        raise InputError(
            f"axial schedule of {quantity} is invalid for the lumped '{model.name}' model: it has "
            "no string weight to hang from a hook nor a drill line; give a weight_on_bit "
            "schedule, or a rig"
        )
    if quantity == "block_speed":
        return _attach_line(model, schedule)
    start = model.held_wob if quantity == "weight_on_bit" else model.hook_load
    assert start is not None  # (a rig for a hook load: checked above)
    _require_start(model, schedule, start)
    if W_s is not None:
        require_within_weight(schedule, W_s, model.name)
    if schedule.constant:
        return model  # (today's single operating point: no channel)
    times = schedule.breakpoints
    values = np.asarray(schedule.values, dtype=float)
    amplitude = values - start if quantity == "weight_on_bit" else start - values
    vector = np.zeros(model.n_dof)
    vector[0] = 1.0  # (the axial DOF where f0's weight on bit acts: a rig's top node U_1)
    load = AxialLoad(schedule, vector, times, linear_coefficients(times, amplitude))
    return replace(model, axial=load)


def require_within_weight(schedule: AxialSchedule, W_s: float, name: str) -> None:
    """`InputError`, naming the entry, for a weight on bit above the buoyed weight ``W_s`` [N]
    of the string of the model ``name`` (a negative hook load) or a hook load above it (a
    negative weight on bit); a block speed passes."""
    if schedule.quantity == "block_speed":
        return
    for k, value in enumerate(schedule.values):
        if value <= W_s:
            continue
        what = (
            "the hook load would be negative: the top drive would push the string down"
            if schedule.quantity == "weight_on_bit"
            else "the weight on bit would be negative: the hook would lift the bit off bottom"
        )
        raise InputError(
            f"axial schedule of {schedule.quantity}, entry {k + 1}: value {value / 1e3:.6g} kN "
            f"is invalid for the '{name}' model: it lies above the string's buoyed weight along "
            f"the well W_s = {W_s / 1e3:.6g} kN ({what})"
        )


def _require_start(model: Model, schedule: AxialSchedule, start: float) -> None:
    """`InputError` unless the schedule's first value is ``start`` (the model's own)."""
    first = schedule.values[0]
    if not math.isclose(first, start, rel_tol=1e-12, abs_tol=1e-9):
        raise InputError(
            f"axial schedule of {schedule.quantity}, entry 1: value {first:.6g} "
            f"{'m/s' if schedule.quantity == 'block_speed' else 'N'} is invalid for the "
            f"'{model.name}' model: the run starts from its state at {start:.6g}; the schedule "
            "must start there (build the model at the schedule's first value)"
        )


def _attach_line(model: Model, schedule: AxialSchedule) -> Model:
    """A rig lowered by its block at the schedule's speed V(t) through the drill line."""
    k_line = schedule.k_line
    times = schedule.breakpoints
    values = np.asarray(schedule.values, dtype=float)
    vector = np.zeros(model.n_dof)
    vector[0] = k_line  # (the line pulls the top node U_1)
    load = AxialLoad(
        schedule, vector, times, integral_coefficients(times, values, 1.0), top=0, k_line=k_line
    )
    return replace(model, K=line_stiffness(model.K, 0, k_line), axial=load)


def axial_series(model: Model, t: np.ndarray, q: np.ndarray) -> dict[str, np.ndarray]:
    """The axial set-point's time series at record times ``t`` [s] with coordinates ``q`` (rows;
    ``q[0]`` the state at t = 0): ``wob_set_point`` W(t) [N] (the weight on bit that f0 and a
    force schedule impose: the model's W0 when constant, absent with a drill line),
    ``hook_load`` H(t) [N] (rigs: W_s - W(t) under a force schedule; with a drill line its force
    H0 + k_line (U_top - U_top(0) - z_b)) and, with a drill line, ``block_position`` z_b(t) [m]
    (positive down, from 0)."""
    axial = model.axial
    H0 = model.hook_load
    series: dict[str, np.ndarray] = {}
    applied = np.zeros_like(t) if axial is None else np.asarray(axial.amplitude(t), dtype=float)
    if axial is not None and axial.k_line > 0.0:
        stretch = q[:, axial.top] - q[0, axial.top] - applied
        assert H0 is not None  # (a drill line only on a rig)
        series["hook_load"] = H0 + axial.k_line * stretch
        series["block_position"] = applied
        return series
    wob = model.held_wob + applied  # (a hook load's amplitude is H(0) - H(t): W(t) - W(0) too)
    series["wob_set_point"] = wob
    if model.buoyed_weight is not None:
        series["hook_load"] = model.buoyed_weight - wob
    return series
