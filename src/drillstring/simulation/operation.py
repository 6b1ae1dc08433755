"""The phases of a run (docs/schedules.md "Phases"): `Operation`, the attribute
`SimulationResult.operation`, cut from the schedule's breakpoints and the times at which the bit
crossed from one formation into the next.

Two families of phases, each covering the run from 0 to its end:

- the set-point phases, one per segment of the schedule between two breakpoints of its speed and
  axial tables (a step is a breakpoint of no length): ``kind`` "constant" where every set-point
  holds, "ramp" where one changes linearly; a run without a schedule is one constant phase;
- with formations, one phase of ``kind`` "formation" per stay of the bit in a layer, from the
  crossing into it (or 0) to the crossing out of it (or the end), labelled with its name.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from itertools import pairwise
from typing import Any

from drillstring.physics.conditions import RPM
from drillstring.physics.drive import SpeedSchedule
from drillstring.physics.models import Model
from drillstring.physics.schedule import Schedule

#: how a set-point table's value is shown in a phase's label: (name, unit, factor from SI)
SHOWN: dict[str, tuple[str, str, float]] = {
    "speed": ("speed", "rpm", 1.0 / RPM),
    "weight_on_bit": ("weight on bit", "kN", 1e-3),
    "hook_load": ("hook load", "kN", 1e-3),
    "block_speed": ("block speed", "m/h", 3600.0),
}


@dataclass(frozen=True)
class Phase:
    """One phase of a run: from ``t_start`` to ``t_end`` [s], its ``kind`` ("constant", "ramp"
    or "formation") and a ``label`` (the set-points, or the formation's name)."""

    t_start: float
    t_end: float
    kind: str
    label: str


@dataclass(frozen=True)
class Crossing:
    """The bit crossing an interface: at time ``t`` [s] (the end of the step that crossed) at
    measured depth ``depth`` [m], from the formation ``left`` into ``entered`` (their names)."""

    t: float
    depth: float
    left: str
    entered: str


@dataclass(frozen=True)
class Operation:
    """The phases of a run (module docstring): ``phases`` sorted by start (the set-point phases,
    then with formations the formation phases, each family covering [0, duration]), the
    formation ``crossings`` in order and the bit's measured depth at t = 0 ``bit_depth`` [m]."""

    phases: tuple[Phase, ...]
    crossings: tuple[Crossing, ...]
    bit_depth: float

    def of_kind(self, *kinds: str) -> tuple[Phase, ...]:
        """The phases of the given kinds ("constant", "ramp", "formation")."""
        return tuple(p for p in self.phases if p.kind in kinds)

    def as_dict(self) -> dict[str, Any]:
        """A JSON-ready dict: ``phases`` and ``crossings`` as lists of dicts (SI) and
        ``bit_depth_m``."""
        return {
            "phases": [asdict(p) for p in self.phases],
            "crossings": [asdict(c) for c in self.crossings],
            "bit_depth_m": self.bit_depth,
        }


#: a set-point table: (times [s], values [SI]), linear in between, a time twice at a step
Table = tuple[tuple[float, ...], tuple[float, ...]]


def _tables(model: Model, schedule: Schedule | None) -> dict[str, Table]:
    """The run's set-point tables by name: the speed (the schedule's, else a `SpeedSchedule`
    given to a built model as its drive) and, on bottom or where
    the model has one (`Model.axial`), the axial set-point; the scenario's constant ones where
    there is none."""
    c = model.conditions
    speed = schedule.speed if schedule is not None else None
    if speed is None and isinstance(model.top_drive, SpeedSchedule):  # (given to a built model)
        speed = model.top_drive
    tables = {"speed": (speed.times, speed.speeds) if speed is not None else ((0.0,), (c.Omega0,))}
    axial = model.axial.schedule if model.axial is not None else None  # (`attach_axial`)
    if axial is not None:
        tables[axial.quantity] = (axial.times, axial.values)
    elif model.on_bottom:
        tables["weight_on_bit"] = ((0.0,), (c.W0,))
    return tables


def _at(table: Table, t: float, after: bool) -> float:
    """The table's value at ``t`` [s], just after a step there (``after``) or just before it."""
    times, values = table
    if t in times:
        k = len(times) - 1 - times[::-1].index(t) if after else times.index(t)
        return values[k]
    k = max((i for i, s in enumerate(times) if s < t), default=0)
    if k + 1 == len(times):
        return values[k]
    x = (t - times[k]) / (times[k + 1] - times[k])
    return values[k] + x * (values[k + 1] - values[k])


def _label(name: str, start: float, end: float) -> str:
    """``name``'s value over a phase from ``start`` to ``end`` [SI]."""
    shown, unit, factor = SHOWN[name]
    if start == end:
        return f"{shown} {start * factor:.4g} {unit}"
    return f"{shown} {start * factor:.4g} -> {end * factor:.4g} {unit}"


def setpoint_phases(model: Model, schedule: Schedule | None, duration: float) -> tuple[Phase, ...]:
    """The set-point phases of a run of ``duration`` [s] (module docstring)."""
    tables = _tables(model, schedule)
    cuts = sorted(
        {0.0, duration} | {t for times, _ in tables.values() for t in times if t < duration}
    )
    phases = []
    for start, end in pairwise(cuts):
        values = {
            name: (_at(table, start, True), _at(table, end, False))
            for name, table in tables.items()
        }
        ramp = any(a != b for a, b in values.values())
        label = ", ".join(_label(name, a, b) for name, (a, b) in values.items())
        phases.append(Phase(start, end, "ramp" if ramp else "constant", label))
    return tuple(phases)


def operation_of(
    model: Model,
    schedule: Schedule | None,
    crossings: list[tuple[float, float, int, int]],
    duration: float,
    bit_depth: float,
) -> Operation:
    """The `Operation` of a run of ``model`` under ``schedule`` that lasted ``duration`` [s]
    with the stepper's formation ``crossings`` (t [s], depth [m], layer left, layer entered);
    ``bit_depth``: the bit's measured depth at t = 0 [m] (a rig's string length) where neither
    the model's formations nor the schedule say."""
    phases = list(setpoint_phases(model, schedule, duration))
    formations = model.formations
    found: list[Crossing] = []
    if formations is not None:
        names = formations.names
        found = [Crossing(t, depth, names[a], names[b]) for t, depth, a, b in crossings]
        starts = [0.0, *(c.t for c in found)]
        ends = [*(c.t for c in found), duration]
        layers = [names[formations.start], *(c.entered for c in found)]
        phases += [
            Phase(a, b, "formation", name) for a, b, name in zip(starts, ends, layers, strict=True)
        ]
    depth = formations.bit_depth if formations is not None else bit_depth
    if formations is None and schedule is not None and schedule.bit_depth is not None:
        depth = schedule.bit_depth
    phases.sort(key=lambda p: (p.t_start, p.kind == "formation"))
    return Operation(tuple(phases), tuple(found), depth)


def schedule_summary(schedule: Schedule) -> dict[str, Any]:
    """A JSON-ready dict of ``schedule`` (SI, a speed also in RPM): ``name``, ``speed``
    (times_s, rad_per_s, rpm), ``axial`` (quantity, times_s, values in SI), ``formations``
    (each layer's given keys), ``bit_depth_m`` and ``tag_height_m``; None for a part it leaves
    out (a block speed's drill line: ``line_stiffness_N_per_m``, ``line_damping_N_s_per_m``)."""
    speed = schedule.speed
    axial = schedule.axial
    return {
        "name": schedule.name,
        "speed": None
        if speed is None
        else {
            "times_s": list(speed.times),
            "rad_per_s": list(speed.speeds),
            "rpm": [v / RPM for v in speed.speeds],
        },
        "axial": None
        if axial is None
        else {
            "quantity": axial.quantity,
            "times_s": list(axial.times),
            "values": list(axial.values),
            **(
                {"line_stiffness_N_per_m": axial.k_line, "line_damping_N_s_per_m": axial.c_line}
                if axial.quantity == "block_speed"
                else {}
            ),
        },
        "formations": [
            {k: v for k, v in asdict(layer).items() if v is not None and v != ""}
            for layer in schedule.formations
        ],
        "bit_depth_m": schedule.bit_depth,
        "tag_height_m": schedule.tag_height,
    }
