"""Study options in field units, as typed on the command line or written in a TOML study file."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

from drillstring.errors import InputError, closest_key_hint, require
from drillstring.numerics.integrator import SolverSettings
from drillstring.physics.conditions import RPM
from drillstring.physics.discretisation import Discretisation
from drillstring.physics.parameters import Parameters, load_parameters
from drillstring.physics.rig import EXAMPLES
from drillstring.physics.rig_data import check_discretisation
from drillstring.physics.rig_values import quantity
from drillstring.simulation.rigs import RigSetup, as_rig_setup
from drillstring.studies.definitions import Study, axis_values, design_study, sweep_study
from drillstring.studies.points import STUDY_MAX_DURATION
from drillstring.tomlfile import read_toml

# ------------------------------------------------------------------------------------------
# Study files (TOML, field units like the command line)

#: options of each kind of study and what each takes: "axis" (``START:STOP:POINTS``, a comma
#: list, a list of numbers or one number), "number", "cases" (comma list or list of names) or
#: "path"
SWEEP_OPTIONS = {
    "wob_axis": "axis",
    "rpm_axis": "axis",
    "fixed_wob": "number",
    "fixed_rpm": "number",
    "inclinations": "axis",
    "cases": "cases",
}
DESIGN_OPTIONS = {
    "lead_angle_axis": "axis",
    "spring_stiffness_axis": "axis",
    "rpms": "axis",
    "inclinations": "axis",
    "wob": "number",
    "delta": "number",
    "ast_position_axis": "axis",
}
#: old keys of each kind whose meaning moved to a new key (version 0.2.0), refused with it:
#: the singular is one value, ``_axis`` an axis, as on the command line
RENAMED_OPTIONS = {
    "sweep": {"wob": "wob_axis", "rpm": "rpm_axis"},
    "design": {
        "lead_angle": "lead_angle_axis",
        "spring_stiffness": "spring_stiffness_axis",
        "ast_position": "ast_position_axis",
    },
}
COMMON_OPTIONS = {
    "max_duration": "number",
    "params": "path",
    "rig": "path",
    "element_length": "length",
    "elements_per_section": "integer",
}
#: the options of a rig's discretisation (`drillstring.physics.discretisation.Discretisation`)
DISCRETISATION_OPTIONS = ("element_length", "elements_per_section")
KINDS = ("sweep", "design")
EXPECTED = {
    "axis": "START:STOP:POINTS, a comma list or a list of numbers",
    "number": "a number",
    "cases": "a comma list or a list of case names",
    "path": "a file path",
    "integer": "an integer",
    "length": "a number [m] or a string 'VALUE UNIT' (m, mm, cm, km, in, ft)",
}


def _is_number(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def parse_axis(
    text: str | Sequence[float] | float, name: str, unit: str, log: bool = False
) -> tuple[float, ...]:
    """An axis typed as ``START:STOP:POINTS``, as a comma list ``A,B,C``, or given as a list
    of numbers or one number."""
    if _is_number(text):
        values: tuple[float, ...] = (float(text),)  # type: ignore[arg-type]  # a number here
    elif isinstance(text, (list, tuple)):
        require(all(_is_number(v) for v in text), name, text, unit, f"write {EXPECTED['axis']}")
        values = tuple(float(v) for v in text)
    elif not isinstance(text, str):
        raise InputError(f"{name} = {text!r} is invalid: write {EXPECTED['axis']} [{unit}]")
    elif ":" in text:
        parts = text.split(":")
        require(len(parts) == 3, name, text, unit, "write START:STOP:POINTS, e.g. 155:225:8")
        try:
            start, stop, points = float(parts[0]), float(parts[1]), int(parts[2])
        except ValueError:
            raise InputError(
                f"{name} = {text!r} is invalid: write START:STOP:POINTS with "
                f"numbers, e.g. 155:225:8"
            ) from None
        return axis_values(start, stop, points, log=log, name=name, unit=unit)
    else:
        try:
            values = tuple(float(v) for v in text.split(",") if v.strip())
        except ValueError:
            raise InputError(
                f"{name} = {text!r} is invalid: write a comma list of numbers "
                f"[{unit}] or START:STOP:POINTS"
            ) from None
    require(
        len(values) > 0 and all(math.isfinite(v) for v in values),
        name,
        text,
        unit,
        "needs at least one finite value",
    )
    return values


def _number(options: dict[str, Any], name: str, unit: str) -> float:
    value = options[name]
    require(
        _is_number(value) and math.isfinite(value), name, value, unit, "must be a finite number"
    )
    return float(value)


def _discretised(rig: RigSetup | None, options: dict[str, Any]) -> RigSetup | None:
    """``rig`` with the discretisation of the options ``element_length`` [m] or
    ``elements_per_section`` where given (else its own), checked against the element cap
    (`drillstring.physics.rig_data.check_discretisation`); `InputError` for them without a rig."""
    given = {k: options[k] for k in DISCRETISATION_OPTIONS if k in options}
    if not given:
        if rig is not None:  # the rig's own discretisation (its file's, else the default)
            try:
                check_discretisation(rig.rig)
            except InputError as error:
                if "rig" not in options:
                    raise
                raise InputError(f"rig = '{options['rig']}' is invalid: {error}") from None
        return rig
    if rig is None:
        name, value = next(iter(given.items()))
        raise InputError(
            f"{name} = {value!r} is invalid without a rig: the paper's lumped models have no "
            "elements (give a rig)"
        )
    length, count = given.get("element_length"), given.get("elements_per_section")
    if isinstance(length, str):  # "50 m", "150 ft": the units of a rig file
        length = quantity("", "element_length", length, "length")
    check_discretisation(rig.rig, length, count)
    return replace(
        rig,
        discretisation=Discretisation(None if length is None else float(length), count),
    )


def _cases(value: object) -> tuple[str, ...]:
    if isinstance(value, str):
        return tuple(c.strip() for c in value.split(","))
    require(
        isinstance(value, (list, tuple)) and all(isinstance(c, str) for c in value),
        "cases",
        value,
        "",
        f"write {EXPECTED['cases']}",
    )
    return tuple(value)  # type: ignore[arg-type]  # a list or tuple of str: required above


def study_from_options(
    kind: str,
    options: dict[str, Any],
    params: Parameters | None = None,
    settings: SolverSettings | None = None,
    rig: RigSetup | None = None,
) -> Study:
    """A study from field-unit options (the command line's and a study file's keys): sweep
    options `SWEEP_OPTIONS`, design options `DESIGN_OPTIONS`, both `COMMON_OPTIONS`; missing
    keys take the paper's defaults. Axes accept ``START:STOP:POINTS``, ``A,B,C`` or a list.
    ``rig`` (or the ``rig`` option, a rig file's path): the study of a rig (docs/rigs.md), with
    the options ``element_length`` [m] or ``elements_per_section`` its discretisation (checked by
    `drillstring.physics.rig_data.check_discretisation`; without them the rig's own)."""
    require(kind in KINDS, "kind", kind, "", "must be 'sweep' or 'design'")
    valid = (SWEEP_OPTIONS if kind == "sweep" else DESIGN_OPTIONS) | COMMON_OPTIONS
    for key in options:
        renamed = RENAMED_OPTIONS[kind].get(key)
        if renamed is not None:
            raise InputError(
                f"{kind} option {key} = {options[key]!r} is invalid: the axis is {renamed} "
                "now (START:STOP:POINTS, a comma list or a list of numbers)"
            )
        if key not in valid:
            raise InputError(
                f"unknown {kind} option '{key}'"
                + closest_key_hint(key, tuple(valid))
                + f"; valid: {', '.join(valid)}"
            )
    o = {k: v for k, v in options.items() if v is not None}
    if "params" in o and params is None:
        require(
            isinstance(o["params"], (str, Path)),
            "params",
            o["params"],
            "",
            f"write {EXPECTED['path']}",
        )
        params = load_parameters(Path(o["params"]))
    if "rig" in o and rig is None:
        require(isinstance(o["rig"], (str, Path)), "rig", o["rig"], "", f"write {EXPECTED['path']}")
        named = o["rig"]
        rig = as_rig_setup(named if named in EXAMPLES else Path(named), "rig")
    rig = _discretised(rig, o)
    max_duration = _number(o, "max_duration", "s") if "max_duration" in o else STUDY_MAX_DURATION
    require(max_duration > 0, "max_duration", max_duration, "s", "must be a finite number > 0")
    common: dict[str, Any] = dict(
        params=params, settings=settings, max_duration=max_duration, rig=rig
    )
    inclinations = (
        parse_axis(o["inclinations"], "inclinations", "deg") if "inclinations" in o else None
    )
    if kind == "sweep":
        kw: dict[str, Any] = {}
        if "wob_axis" in o:
            kw["W0"] = tuple(v * 1e3 for v in parse_axis(o["wob_axis"], "wob_axis", "kN"))
        if "rpm_axis" in o:
            kw["Omega0"] = tuple(v * RPM for v in parse_axis(o["rpm_axis"], "rpm_axis", "RPM"))
        if "fixed_wob" in o:
            kw["W0_fixed"] = _number(o, "fixed_wob", "kN") * 1e3
        if "fixed_rpm" in o:
            kw["Omega0_fixed"] = _number(o, "fixed_rpm", "RPM") * RPM
        if inclinations is not None:
            kw["inclinations"] = inclinations
        if "cases" in o:
            kw["cases"] = _cases(o["cases"])
        return sweep_study(**kw, **common)
    kw = {}
    if "lead_angle_axis" in o:
        kw["lead_angle"] = parse_axis(o["lead_angle_axis"], "lead_angle_axis", "deg")
    if "spring_stiffness_axis" in o:
        kw["K_b"] = tuple(
            v * 1e3
            for v in parse_axis(
                o["spring_stiffness_axis"], "spring_stiffness_axis", "kN/m", log=True
            )
        )
    if "rpms" in o:
        kw["Omega0s"] = tuple(v * RPM for v in parse_axis(o["rpms"], "rpms", "RPM"))
    if inclinations is not None:
        kw["inclinations"] = inclinations
    if "wob" in o:
        kw["W0"] = _number(o, "wob", "kN") * 1e3
    if "delta" in o:
        kw["Delta"] = _number(o, "delta", "")
    if "ast_position_axis" in o:
        kw["ast_position"] = parse_axis(o["ast_position_axis"], "ast_position_axis", "m")
    return design_study(**kw, **common)


def load_study_file(path: Path) -> tuple[str, dict[str, Any]]:
    """Read a TOML study file: top-level ``kind = "sweep" | "design"`` and the options of
    `study_from_options`. Returns (kind, options). Anything wrong with the file (not UTF-8,
    not TOML, a wrong key or value) raises `InputError` naming the path, the key, the value
    and what is expected (for TOML syntax, the line)."""
    path = Path(path)
    document = read_toml(path, "study file")
    kind = document.pop("kind", None)
    require(kind in KINDS, f"kind in '{path}'", kind, "", 'must be "sweep" or "design"')
    for key in ("params", "rig"):  # paths relative to the study file (not a rig example)
        if isinstance(document.get(key), str) and document[key] not in EXAMPLES:
            document[key] = str((path.parent / document[key]).resolve())
    try:
        study_from_options(kind, dict(document))  # every key and value checked now
    except InputError as error:
        raise InputError(f"study file '{path}': {error}") from None
    return kind, document
