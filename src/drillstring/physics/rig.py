"""A drilling rig as data: string sections, BHA components, bit, mud, top drive and well survey.

A rig file is TOML (docs/rigs.md lists every key, its unit and default). Every quantity is SI
unless given as a string ``"VALUE UNIT"`` with one of the units of its kind (`UNITS`), e.g.
``od = "5 in"``, ``density = "10.8 ppg"``, ``wob = "192 kN"``, ``rpm = "80 rpm"``. Bad input raises
`InputError` naming the key, the value and what is expected, before any work starts.

The string is listed from the top (``[[string]]``, tubular sections) and continues with the BHA
(``[[bha]]``): tubulars (``collar``, ``hwdp``, ``sub``) stacked in the listed order down to the bit,
and point components (``stabilizer``, ``ast``) at a ``position`` measured upward from the bit.
A rig file may also hold an operation, the ``[schedule]`` and ``[[formation]]`` tables of a
schedule file (`drillstring.physics.schedule_file`, docs/schedules.md): `Rig.schedule`.
"""

from __future__ import annotations

import os
from dataclasses import replace
from importlib import resources
from pathlib import Path
from typing import Any

from drillstring.errors import InputError
from drillstring.physics.rig_data import Rig, bha_length
from drillstring.physics.rig_parser import parse_rig
from drillstring.physics.rig_values import RANGES, quantity
from drillstring.physics.schedule_file import parse_schedule
from drillstring.tomlfile import parse_toml, read_toml


def with_ast(
    rig: Rig,
    *,
    lead_angle: float | None = None,
    K_b: float | None = None,
    position: float | None = None,
) -> Rig:
    """``rig`` with its AST's lead angle beta [deg], spring stiffness K_b [N/m] or position
    [m above the bit] changed (None: as in the file). `InputError` names the parameter, the
    value and the valid range: the rig must have an AST, beta and K_b in the ranges of a rig
    file (`RANGES`: lead_angle, stiffness; the scenario's too), the position within the BHA
    tubulars [0, BHA length] and not at a stabilizer."""
    if lead_angle is None and K_b is None and position is None:
        return rig
    tool = rig.ast
    if tool is None:
        given = next(
            name
            for name, value in (
                ("lead_angle", lead_angle),
                ("K_b", K_b),
                ("ast_position", position),
            )
            if value is not None
        )
        raise InputError(
            f"{given} is invalid for rig '{rig.name}': the rig has no AST (add a [[bha]] table "
            'with type = "ast")'
        )
    changes: dict[str, float] = {}
    if lead_angle is not None:
        changes["lead_angle"] = RANGES["lead_angle"].of("", "lead_angle", lead_angle, "angle")
    if K_b is not None:
        changes["K_b"] = RANGES["stiffness"].of("", "K_b", K_b, "stiffness")
    if position is not None:
        length = bha_length(rig)
        value = quantity("", "ast_position", position, "length", minimum=None)
        stabilizers = sorted(s.position for s in rig.stabilizers)
        valid = f"the AST sits in the BHA of rig '{rig.name}': [0, {length:g}] m above the bit" + (
            f", not at a stabilizer ({', '.join(f'{p:g}' for p in stabilizers)} m)"
            if stabilizers
            else ""
        )
        if not 0.0 <= value <= length + 1e-9:
            raise InputError(f"ast_position = {position!r} m is invalid: {valid}")
        if any(abs(value - p) < 1e-6 for p in stabilizers):
            raise InputError(
                f"ast_position = {position!r} m is invalid: a stabilizer sits there; {valid}"
            )
        changes["position"] = value
    return replace(rig, ast=replace(tool, **changes))


def example_name(value: str | Path, option: str = "rig") -> str | None:
    """The built-in example (`EXAMPLES`) that ``value`` names, or None for a path: a str equal
    to an example's name names it, a `Path` or any other str is a file. `InputError` for a bare
    name that names both an example and a file in the current folder (write ``./NAME`` for the
    file), naming ``option``."""
    if not isinstance(value, str) or value not in EXAMPLES:
        return None
    if os.path.lexists(value):
        raise InputError(
            f"{option} = {value!r} is ambiguous: it names the built-in example '{value}' and the "
            f"file '{os.path.abspath(value)}'; write ./{value} for the file, or rename the file "
            "to use the example"
        )
    return value


def load_rig(path: str | Path) -> Rig:
    """Read and validate a rig file (TOML) or a built-in example.

    Parameters
    ----------
    path
        A rig file's path (docs/rigs.md describes the format; lengths in m, diameters in m or
        in, masses in kg, ...) or the name of a built-in example of `EXAMPLES`
        ("paper_equivalent", "vertical_3000m", "deviated_ast", "deviated_stroke", "deviated_pi",
        "deviated_off_bottom"; see `example_name`: a `Path` is always a file, and a bare name
        that is also a local file is refused as ambiguous).

    Returns
    -------
    Rig
        The validated rig: sections, stabilizers, AST, bit, survey and top drive in SI units.

    Raises
    ------
    InputError
        For a missing or malformed file, an unknown key, a wrong unit or an invalid value
        (the message names the file and the key).
    """
    origin = str(path)
    if example_name(path) is not None:
        document = parse_toml(
            resources.files("drillstring.physics").joinpath(f"data/rigs/{origin}.toml").read_bytes()
        )
    else:
        path = Path(path)
        if not path.exists():
            raise InputError(
                f"rig file not found: tried '{path}' (built-in examples: {', '.join(EXAMPLES)})"
            )
        document = read_toml(path, "rig file")
    operation: dict[str, Any] = {
        k: document.pop(k) for k in ("schedule", "formation") if k in document
    }
    rig = parse_rig(document, origin)
    return replace(rig, schedule=parse_schedule(operation)) if operation else rig


#: built-in example rigs (src/drillstring/physics/data/rigs/NAME.toml)
EXAMPLES = (
    "paper_equivalent",
    "vertical_3000m",
    "deviated_ast",
    "deviated_stroke",
    "deviated_pi",
    "deviated_off_bottom",
)
