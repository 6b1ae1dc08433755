"""The schedule file (docs/schedules.md): a ``[schedule]`` table of set-point tables and
``[[formation]]`` layers, in field units like a rig file (docs/rigs.md §1), read into a
`drillstring.physics.schedule.Schedule`; a rig file may hold the same tables.

Each set-point table (``[schedule.speed]`` and at most one of ``[schedule.weight_on_bit]``,
``[schedule.hook_load]``, ``[schedule.block_speed]``) gives its value at t = 0 as ``start`` or a
list of ``points`` [[time, value], ...] (linear in between), then optionally ``changes``, each
``{at = TIME, to = VALUE}`` (a step), ``{at, to, ramp = DURATION}`` (a linear ramp to the value)
or ``{at, rate = VALUE/s, ramp}`` (a ramp at that rate for that long). After its last entry a
value holds. Times are s (or "VALUE UNIT": s, min, h); values as in a rig file: a speed a bare
number in RPM or "VALUE UNIT" (rpm, rad/s), a force N or "VALUE UNIT" (kN, klbf, ...), the block
speed m/s or "VALUE UNIT" (m/h, ft/h, ...), positive down. Every problem raises `InputError`
naming the entry (``schedule.speed.changes[1].rate = ...``), before any work starts.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from drillstring.errors import InputError
from drillstring.physics.drive import SpeedSchedule
from drillstring.physics.formations import LAW_KEYS, ROCK_KEYS, Formation
from drillstring.physics.hoisting import AXIAL_QUANTITIES, AxialSchedule
from drillstring.physics.rig_values import (
    MAX_DEPTH,
    RANGES,
    RPM,
    Range,
    _name,
    _need,
    _table,
    quantity,
)
from drillstring.physics.schedule import Schedule
from drillstring.tomlfile import read_toml

#: longest time of a schedule [s] (about 12 days: far beyond any simulated operation)
MAX_TIME = 1e6
#: fastest block speed either way [m/s] (tripping speeds are below ~1 m/s)
MAX_BLOCK_SPEED = 2.0

#: the value of each set-point table: (unit kind, range, its unit in messages)
VALUES: dict[str, tuple[str, Range, str]] = {
    "speed": ("speed", RANGES["rpm"], "rad/s"),
    "weight_on_bit": ("force", Range(0.0, RANGES["force"].high, RANGES["force"].why, False), "N"),
    "hook_load": ("force", Range(0.0, RANGES["force"].high, RANGES["force"].why, False), "N"),
    "block_speed": (
        "block_speed",
        Range(-MAX_BLOCK_SPEED, MAX_BLOCK_SPEED, "blocks travel at most ~1 m/s", False),
        "m/s",
    ),
}
SCHEDULE_KEYS = ("name", "bit_depth", *VALUES)
TABLE_KEYS = ("start", "points", "changes")
CHANGE_KEYS = ("at", "to", "rate", "ramp")
#: the keys of a [[formation]] table
LAYER_KEYS = ("name", "top", "thickness", *ROCK_KEYS, *LAW_KEYS)
#: the unit kind of each rock key of a [[formation]] table
LAYER_KINDS = {
    "epsilon": "modulus",
    "zeta": "ratio",
    "sigma": "modulus",
    "mu": "ratio",
    "a_eps_zeta": "stiffness",
    "eps_a2": "force",
    "W_f": "force",
    "wearflat_arm": "length",
}


def _time(name: str, value: Any, *, positive: bool = False) -> float:
    """A time [s] (a number or "VALUE UNIT": s, min, h), in [0, MAX_TIME] (> 0: ``positive``)."""
    return quantity("", name, value, "duration", minimum=0.0, strict=positive, maximum=MAX_TIME)


def _value(table: str, name: str, value: Any) -> float:
    """A value of the set-point ``table`` [SI] (`VALUES`; a speed's bare number is RPM)."""
    kind, limits, _ = VALUES[table]
    if kind == "speed" and isinstance(value, (int, float)) and not isinstance(value, bool):
        in_rpm = Range(limits.low / RPM, limits.high / RPM, limits.why, False)
        return in_rpm.of("", name, value, "ratio") * RPM
    return limits.of("", name, value, kind)


def _rate(table: str, name: str, value: Any) -> float:
    """A rate of the set-point ``table`` [SI per s]: a number (a speed's in RPM/s) or
    "VALUE UNIT/s"."""
    kind = VALUES[table][0]
    if isinstance(value, str):
        text = value.strip()
        if not text.endswith("/s"):
            raise InputError(
                f"{name} = {value!r} is invalid: expected a number or 'VALUE UNIT/s' (a unit of "
                f"{table} per second)"
            )
        value = text[:-2]
    elif kind == "speed" and isinstance(value, (int, float)) and not isinstance(value, bool):
        value = float(value) * RPM
    return quantity("", name, value, kind, minimum=None)


def _shown(table: str, value: float) -> str:
    """A value of ``table`` in messages (a speed in RPM)."""
    if table == "speed":
        return f"{value / RPM:.6g} rpm"
    return f"{value:.6g} {VALUES[table][2]}"


def _points(table: str, entries: dict[str, Any]) -> list[tuple[float, float]]:
    """The (time [s], value [SI]) points of a set-point table (module docstring): a time
    appears twice at a step."""
    where = f"schedule.{table}"
    _table(where, entries, TABLE_KEYS)
    if ("start" in entries) == ("points" in entries):
        raise InputError(f"{where}: give exactly one of 'start' (its value at 0 s) and 'points'")
    if "start" in entries:
        points = [(0.0, _value(table, f"{where}.start", entries["start"]))]
    else:
        points = _point_list(table, entries["points"])
    changes = entries.get("changes", [])
    if not isinstance(changes, list):
        raise InputError(f"{where}.changes = {changes!r} is invalid: expected a list of tables")
    for k, change in enumerate(changes):
        _change(table, f"{where}.changes[{k}]", change, points)
    return points


def _point_list(table: str, given: Any) -> list[tuple[float, float]]:
    """The ``points`` of a set-point table, checked: pairs, from 0 s, times increasing."""
    where = f"schedule.{table}.points"
    if not isinstance(given, list) or not given:
        raise InputError(f"{where} = {given!r} is invalid: expected a list of [time, value] pairs")
    points: list[tuple[float, float]] = []
    for k, pair in enumerate(given):
        name = f"{where}[{k}]"
        if not isinstance(pair, list) or len(pair) != 2:
            raise InputError(f"{name} = {pair!r} is invalid: expected a pair [time, value]")
        t = _time(f"{name} time", pair[0])
        if (k == 0 and t != 0.0) or (points and not t > points[-1][0]):
            rule = "the first point is at 0 s" if k == 0 else "the times must increase strictly"
            before = f" (the point before is at {points[-1][0]:g} s)" if points else ""
            raise InputError(f"{name} time = {pair[0]!r} is invalid: {rule}{before}")
        points.append((t, _value(table, f"{name} value", pair[1])))
    return points


def _change(table: str, name: str, change: Any, points: list[tuple[float, float]]) -> None:
    """Append a step or ramp (module docstring) to ``points``."""
    _table(name, change, CHANGE_KEYS)
    at = _time(f"{name}.at", _need(name, change, "at"))
    last_t, current = points[-1]
    if at < last_t:
        raise InputError(
            f"{name}.at = {change['at']!r} is invalid: the times must increase (the entry before "
            f"ends at {last_t:g} s)"
        )
    if ("to" in change) == ("rate" in change):
        raise InputError(f"{name}: give exactly one of 'to' (the value after it) and 'rate'")
    ramp = _time(f"{name}.ramp", change["ramp"], positive=True) if "ramp" in change else 0.0
    if "to" in change:
        target = _value(table, f"{name}.to", change["to"])
    else:
        if not ramp:
            raise InputError(f"{name}: a 'rate' needs a 'ramp' (how long it lasts)")
        rate = _rate(table, f"{name}.rate", change["rate"])
        target = current + rate * ramp
        limits = VALUES[table][1]
        if not limits.low <= target <= limits.high:
            what = "a negative speed" if table == "speed" and target <= 0.0 else "out of range"
            raise InputError(
                f"{name}.rate = {change['rate']!r} is invalid: the ramp from "
                f"{_shown(table, current)} over {ramp:g} s would end at "
                f"{_shown(table, target)}, {what}; the {table} must stay within "
                f"{_shown(table, limits.low)} and {_shown(table, limits.high)}"
            )
    if ramp == 0.0 and (at == 0.0 or (len(points) > 1 and points[-2][0] == at == last_t)):
        raise InputError(
            f"{name}.at = {change['at']!r} is invalid: "
            + (
                "a step at 0 s: give the value after it as the start"
                if at == 0.0
                else "a second step at the same time: give one step to the last value"
            )
        )
    if ramp == 0.0 and table != "speed":
        raise InputError(
            f"{name}: a step of the {table} is not supported (the axial set-point is continuous); "
            "give it a 'ramp' (how long the change takes)"
        )
    if at > last_t:
        points.append((at, current))
    points.append((at + ramp, target))


def parse_schedule(document: dict[str, Any], origin: str = "schedule file") -> Schedule:
    """The `Schedule` of a document's ``[schedule]`` and ``[[formation]]`` tables (module
    docstring; either may be missing)."""
    entries = _table("schedule", document.get("schedule", {}), SCHEDULE_KEYS)
    axial = [k for k in AXIAL_QUANTITIES if k in entries]
    if len(axial) > 1:
        raise InputError(
            f"schedule: one axial quantity only, got {' and '.join(axial)}: the driller controls "
            "the weight on bit, the hook load or the block speed, one at a time"
        )
    speed = None
    if "speed" in entries:
        points = _points("speed", entries["speed"])
        speed = SpeedSchedule(tuple(t for t, _ in points), tuple(v for _, v in points))
    axial_schedule = None
    if axial:
        points = _points(axial[0], entries[axial[0]])
        axial_schedule = AxialSchedule(
            axial[0], tuple(t for t, _ in points), tuple(v for _, v in points)
        )
    depth = entries.get("bit_depth")
    return Schedule(
        speed=speed,
        axial=axial_schedule,
        formations=_layers(document.get("formation", [])),
        bit_depth=None
        if depth is None
        else quantity("schedule", "bit_depth", depth, "length", strict=False, maximum=MAX_DEPTH),
        name=str(entries.get("name", "")),
    )


def _layers(given: Any) -> tuple[Formation, ...]:
    """The ``[[formation]]`` tables' layers, each top from its own ``top`` or the layer
    above's ``thickness``."""
    if not isinstance(given, list):
        raise InputError(f"formation = {given!r} is invalid: expected [[formation]] tables")
    layers: list[Formation] = []
    below: float | None = None  # the top that the layer above's thickness gives
    for k, entries in enumerate(given):
        where = f"formation[{k}]"
        _table(where, entries, LAYER_KEYS)
        top = None
        if "top" in entries:
            if below is not None:
                raise InputError(
                    f"{where}: its top is given twice (top, and formation[{k - 1}].thickness)"
                )
            top = quantity(where, "top", entries["top"], "length", minimum=None, maximum=MAX_DEPTH)
        elif below is not None:
            top = below
        below = None
        if "thickness" in entries:
            if top is None:
                raise InputError(f"{where}.thickness needs the layer's top (give 'top')")
            below = top + quantity(where, "thickness", entries["thickness"], "length")
        rock = {key: _rock(where, key, entries[key]) for key in LAYER_KINDS if key in entries}
        if set(rock) & set(ROCK_KEYS) and set(rock) & set(LAW_KEYS):
            raise InputError(
                f"{where}: give its rock either as {', '.join(ROCK_KEYS)} (a rig's [bit] keys) "
                f"or as {', '.join(LAW_KEYS)} (a parameter set's), not both"
            )
        name = _name(f"{where}.name", entries["name"]) if "name" in entries else ""
        layers.append(Formation(top=top, name=name, **rock))
    return tuple(layers)


def _rock(where: str, key: str, value: Any) -> float:
    """A rock key of a [[formation]] table [SI]: a [bit] key in a rig file's range, a parameter
    set's constant > 0."""
    if key in ROCK_KEYS:
        return RANGES[ROCK_KEYS[key]].of(where, key, value, LAYER_KINDS[key])
    return quantity(where, key, value, LAYER_KINDS[key])


def load_schedule(path: str | Path) -> Schedule:
    """Read and validate a schedule file (TOML: ``[schedule]`` and ``[[formation]]`` tables,
    module docstring). Raises `InputError` naming the file or the entry."""
    path = Path(path)
    if path.is_dir():
        raise InputError(f"schedule file '{path}' is a directory, not a schedule file")
    document = read_toml(path, "schedule file")
    _table(f"schedule file '{path}'", document, ("schedule", "formation"))
    return parse_schedule(document)
