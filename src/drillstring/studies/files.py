"""Study options in field units, as typed on the command line or written in a TOML study file."""

from __future__ import annotations

import math
import tomllib
from collections.abc import Sequence
from pathlib import Path
from typing import Any


from drillstring.errors import InputError, closest_key_hint, require
from drillstring.physics.parameters import Parameters, load_parameters
from drillstring.physics.conditions import RPM
from drillstring.numerics.integrator import SolverSettings

from drillstring.studies.points import (STUDY_MAX_DURATION)
from drillstring.studies.definitions import (Study, axis_values, design_study, sweep_study)


# ------------------------------------------------------------------------------------------
# Study files (TOML, field units like the command line)

SWEEP_KEYS = ("wob", "rpm", "fixed_wob", "fixed_rpm", "inclinations", "cases")
DESIGN_KEYS = ("lead_angle", "spring_stiffness", "rpms", "inclinations", "wob", "delta")
COMMON_KEYS = ("kind", "max_duration", "params")


def parse_axis(text: str | Sequence[float], name: str, unit: str,
               log: bool = False) -> tuple[float, ...]:
    """An axis typed as ``START:STOP:POINTS`` or as a comma list ``A,B,C`` (or a list)."""
    if not isinstance(text, str):
        values = tuple(float(v) for v in text)
    elif ":" in text:
        parts = text.split(":")
        require(len(parts) == 3, name, text, unit, "write START:STOP:POINTS, e.g. 155:225:8")
        try:
            start, stop, points = float(parts[0]), float(parts[1]), int(parts[2])
        except ValueError:
            raise InputError(f"{name} = {text!r} is invalid: write START:STOP:POINTS with "
                             f"numbers, e.g. 155:225:8") from None
        return axis_values(start, stop, points, log=log, name=name, unit=unit)
    else:
        try:
            values = tuple(float(v) for v in text.split(",") if v.strip())
        except ValueError:
            raise InputError(f"{name} = {text!r} is invalid: write a comma list of numbers "
                             f"[{unit}] or START:STOP:POINTS") from None
    require(len(values) > 0 and all(math.isfinite(v) for v in values), name, text, unit,
            "needs at least one finite value")
    return values


def study_from_options(kind: str, options: dict[str, Any], params: Parameters | None = None,
                       settings: SolverSettings | None = None) -> Study:
    """A study from field-unit options (the command line's and a study file's keys): sweep
    keys `SWEEP_KEYS`, design keys `DESIGN_KEYS`, both `COMMON_KEYS`; missing keys take the
    paper's defaults. Axes accept ``START:STOP:POINTS``, ``A,B,C`` or a list."""
    require(kind in ("sweep", "design"), "kind", kind, "", "must be 'sweep' or 'design'")
    valid = (SWEEP_KEYS if kind == "sweep" else DESIGN_KEYS) + COMMON_KEYS
    for key in options:
        if key not in valid:
            raise InputError(f"unknown {kind} option '{key}'" + closest_key_hint(key, valid)
                             + f"; valid: {', '.join(valid)}")
    o = {k: v for k, v in options.items() if v is not None}
    if "params" in o and params is None:
        params = load_parameters(Path(o["params"]))
    max_duration = float(o.get("max_duration", STUDY_MAX_DURATION))
    require(math.isfinite(max_duration) and max_duration > 0, "max_duration", max_duration, "s",
            "must be a finite number > 0")
    common = dict(params=params, settings=settings, max_duration=max_duration)
    inclinations = parse_axis(o["inclinations"], "inclinations", "deg") \
        if "inclinations" in o else None
    if kind == "sweep":
        kw: dict[str, Any] = {}
        if "wob" in o:
            kw["W0"] = tuple(v * 1e3 for v in parse_axis(o["wob"], "wob", "kN"))
        if "rpm" in o:
            kw["Omega0"] = tuple(v * RPM for v in parse_axis(o["rpm"], "rpm", "RPM"))
        if "fixed_wob" in o:
            kw["W0_fixed"] = float(o["fixed_wob"]) * 1e3
        if "fixed_rpm" in o:
            kw["Omega0_fixed"] = float(o["fixed_rpm"]) * RPM
        if inclinations is not None:
            kw["inclinations"] = inclinations
        if "cases" in o:
            cases = o["cases"]
            kw["cases"] = tuple(c.strip() for c in cases.split(",")) if isinstance(cases, str) \
                else tuple(cases)
        return sweep_study(**kw, **common)
    kw = {}
    if "lead_angle" in o:
        kw["lead_angle"] = parse_axis(o["lead_angle"], "lead_angle", "deg")
    if "spring_stiffness" in o:
        kw["K_b"] = tuple(v * 1e3 for v in parse_axis(o["spring_stiffness"], "spring_stiffness",
                                                      "kN/m", log=True))
    if "rpms" in o:
        kw["Omega0s"] = tuple(v * RPM for v in parse_axis(o["rpms"], "rpms", "RPM"))
    if inclinations is not None:
        kw["inclinations"] = inclinations
    if "wob" in o:
        kw["W0"] = float(o["wob"]) * 1e3
    if "delta" in o:
        kw["Delta"] = float(o["delta"])
    return design_study(**kw, **common)


def load_study_file(path: Path) -> tuple[str, dict[str, Any]]:
    """Read a TOML study file: top-level ``kind = "sweep" | "design"`` and the options of
    `study_from_options`. Returns (kind, options)."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"study file not found: tried '{path}'")
    try:
        with path.open("rb") as handle:
            document = tomllib.load(handle)
    except tomllib.TOMLDecodeError as error:
        raise InputError(f"malformed TOML in '{path}': {error}") from None
    kind = document.pop("kind", None)
    require(kind in ("sweep", "design"), "kind", kind, "", f"'{path}' must set kind = "
            "\"sweep\" or \"design\"")
    if "params" in document:
        document["params"] = str((path.parent / document["params"]).resolve())
    return kind, document
