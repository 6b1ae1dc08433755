"""The values of a rig file: units (`UNITS`), plausible ranges (`RANGES`) and the checks of its
tables; every quantity is SI unless given as a string ``"VALUE UNIT"`` (docs/rigs.md).
"""

from __future__ import annotations

import math
import re
import unicodedata
from dataclasses import dataclass
from typing import Any

from drillstring.errors import InputError, closest_key_hint

RPM = 2.0 * math.pi / 60.0


#: unit -> factor to SI, by kind of quantity
UNITS: dict[str, dict[str, float]] = {
    "length": {"m": 1.0, "mm": 1e-3, "cm": 1e-2, "km": 1e3, "in": 0.0254, "ft": 0.3048},
    "mass": {"kg": 1.0, "t": 1e3, "lb": 0.45359237},
    "density": {
        "kg/m3": 1.0,
        "kg/m^3": 1.0,
        "g/cm3": 1e3,
        "sg": 1e3,
        "ppg": 119.826427,
        "lb/gal": 119.826427,
    },
    "modulus": {"Pa": 1.0, "kPa": 1e3, "MPa": 1e6, "GPa": 1e9, "psi": 6894.757293168},
    "force": {"N": 1.0, "kN": 1e3, "MN": 1e6, "lbf": 4.4482216152605, "klbf": 4448.2216152605},
    "angle": {"deg": 1.0, "rad": 180.0 / math.pi},  # angles are kept in degrees
    "speed": {"rad/s": 1.0, "rpm": RPM},
    "stiffness": {"N/m": 1.0, "kN/m": 1e3, "MN/m": 1e6},
    "inertia": {"kg m^2": 1.0, "kg m2": 1.0, "kg*m^2": 1.0},
    "damping": {"N s/m": 1.0, "kN s/m": 1e3},
    "torsional_damping": {"N m s/rad": 1.0, "kN m s/rad": 1e3},
    "torsional_stiffness": {"N m/rad": 1.0, "kN m/rad": 1e3},
    "torque": {
        "N m": 1.0,
        "kN m": 1e3,
        "ft lbf": 1.3558179483314004,
        "kft lbf": 1355.8179483314004,
    },
    "frequency": {"rad/s": 1.0, "Hz": 2.0 * math.pi},
    "axial_damping_per_length": {"N s/m^2": 1.0, "N s/m2": 1.0},
    "torsional_damping_per_length": {"N s": 1.0, "N m s/rad/m": 1.0},
    "acceleration": {"m/s^2": 1.0, "m/s2": 1.0},
    "time": {"s": 1.0, "ms": 1e-3},
    "duration": {"s": 1.0, "min": 60.0, "h": 3600.0},
    "block_speed": {
        "m/s": 1.0,
        "m/h": 1.0 / 3600.0,
        "ft/h": 0.3048 / 3600.0,
        "m/min": 1.0 / 60.0,
        "ft/min": 0.3048 / 60.0,
    },
    "ratio": {"": 1.0},
}


STEEL = {"E": 207e9, "G": 79.3e9, "density": 7850.0}


TUBULARS = ("drill_pipe", "hwdp", "collar", "sub")


POINTS = ("stabilizer", "ast")


def quantity(
    origin: str,
    key: str,
    value: Any,
    kind: str,
    *,
    minimum: float | None = 0.0,
    strict: bool = True,
    maximum: float | None = None,
    why: str = "",
) -> float:
    """``value`` (a number in SI or a ``"VALUE UNIT"`` string of ``kind``) in SI units; raises
    `InputError` naming ``origin.key`` unless it is finite and above ``minimum`` (``strict``: >,
    else >=) and at most ``maximum``; ``why`` (the reason of the range) ends the message."""
    units = UNITS[kind]
    si_unit = next(iter(units))
    name = f"{origin}.{key}" if origin else key
    if isinstance(value, str):
        match = re.fullmatch(r"\s*([-+0-9.eE]+)\s*(.*?)\s*", value)
        number = None
        if match:
            try:
                number = float(match.group(1))
            except ValueError:
                number = None
        if number is None or match is None or match.group(2) not in units:
            named = ", ".join(u for u in units if u)
            raise InputError(
                f"{name} = {value!r} is invalid: "
                + (
                    f"expected a number in {si_unit or '1'} or a string 'VALUE UNIT' with UNIT "
                    f"one of {named}"
                    if named
                    else "expected a plain number (this key takes no unit)"
                )
            )
        result = number * units[match.group(2)]
    elif isinstance(value, (int, float)) and not isinstance(value, bool):
        result = float(value)
    else:
        raise InputError(
            f"{name} = {value!r} is invalid: expected a number in {si_unit or '1'}"
            + (f" or 'VALUE UNIT' ({', '.join(u for u in units if u)})" if len(units) > 1 else "")
        )
    shown = f"{name} = {value!r}"
    if not math.isfinite(result):
        raise InputError(f"{shown} is invalid: must be finite")
    below = minimum is not None and (result <= minimum if strict else result < minimum)
    if below or (maximum is not None and result > maximum):
        raise InputError(
            f"{shown} is invalid: {_rule(minimum, strict, maximum, si_unit, below, why)}"
        )
    return result


def _rule(
    minimum: float | None, strict: bool, maximum: float | None, unit: str, below: bool, why: str
) -> str:
    """The range rule of a message ("must be > 0 N and <= 1e+08 N (why)"), the bound that the
    value breaks (``below``: the lower one) first."""
    parts = [] if minimum is None else [f"{'>' if strict else '>='} {minimum:g} {unit}"]
    parts += [] if maximum is None else [f"<= {maximum:g} {unit}"]
    if not below:
        parts.reverse()
    return "must be " + " and ".join(part.rstrip() for part in parts) + (f" ({why})" if why else "")


@dataclass(frozen=True)
class Range:
    """The physical range of a rig file's quantity: ``low`` .. ``high`` in SI units (``open_low``:
    ``low`` excluded) and why (ends the message of a value outside)."""

    low: float
    high: float
    why: str
    open_low: bool = True

    def check(self, name: str, value: float, unit: str) -> float:
        """``value`` [SI, ``unit``], or `InputError` naming ``name`` and this range (for values
        that are numbers already, e.g. a parameter set's)."""
        below = not (value > self.low if self.open_low else value >= self.low)
        if not math.isfinite(value) or below or value > self.high:
            unit = "" if unit == "1" else unit
            rule = _rule(self.low, self.open_low, self.high, unit, below, self.why)
            shown = f"{value!r} {unit}".rstrip()
            raise InputError(f"{name} = {shown} is invalid: {rule}")
        return value

    def of(self, origin: str, key: str, value: Any, kind: str) -> float:
        """`quantity` of ``value`` checked against this range."""
        return quantity(
            origin,
            key,
            value,
            kind,
            minimum=self.low,
            strict=self.open_low,
            maximum=self.high,
            why=self.why,
        )


#: deepest measured depth of a rig's string and survey [m]: about 8 times the deepest borehole
#: drilled (Kola SG-3, 12.26 km)
MAX_DEPTH = 1e5


#: the physical ranges of a rig file's quantities (docs/rigs.md §1): values outside them
#: describe no drill string and would overflow the model's arithmetic (e.g. od^4)
RANGES: dict[str, Range] = {
    "length": Range(
        0.01, MAX_DEPTH, "from a 1 cm spacer to about 8 x the deepest borehole, 12.26 km", False
    ),
    "od": Range(0.01, 2.0, "from 1 cm to the widest hole", open_low=False),
    "hole": Range(0.025, 2.0, "bits from 1 in slim-hole coring bits to ~2 x the largest, 36 in"),
    "modulus": Range(
        1e9,
        1e12,
        "elastic moduli of solid tubulars: composites ~1e10 Pa to diamond 1.2e12 Pa",
        open_low=False,
    ),
    "density": Range(
        1e3,
        2e4,
        "tubular materials from composites ~1.5e3 to tungsten 1.93e4 kg/m^3",
        open_low=False,
    ),
    "mud": Range(0.0, 3e3, "drilling fluids from air to the heaviest muds, ~2.6 sg (22 ppg)"),
    "g": Range(1.0, 30.0, "gravity from the Moon's 1.62 to Jupiter's 24.8 m/s^2", open_low=False),
    "rpm": Range(
        RPM, 1000.0 * RPM, "drilling turns the bit at 1 to about 1000 rpm (mud motors)", False
    ),
    "force": Range(0.0, 1e8, "hook loads and weights on bit of rigs stay below ~1e7 N (1000 t)"),
    "stress": Range(
        1e6,
        1e10,
        "rock strengths and specific energies from 1 MPa to ~10 x the hardest rock's",
        open_low=False,
    ),
    "coefficient": Range(0.0, 10.0, "the bit law's dimensionless numbers are of order 1"),
    "mass": Range(0.0, 1e5, "a lumped body heavier than 100 t is heavier than a whole BHA"),
    "inertia": Range(0.0, 1e4, "100 t at a radius of 0.3 m"),
    "tool_mass": Range(1.0, 1e5, "each body of the AST is a piece of steel tubular", False),
    "tool_inertia": Range(1e-3, 1e4, "each body of the AST is a piece of steel tubular", False),
    "stiffness": Range(0.0, 1e12, "AST springs are ~1e5-1e7 N/m; 1e12 reaches the rigid tool"),
    "damping": Range(0.0, 1e9, "far above any string's or tool's damping", open_low=False),
    "torsional_damping": Range(0.0, 1e7, "far above any bit's damping", open_low=False),
    "mud_axial": Range(0.0, 1e6, "mud damping per metre of string is ~1 N s/m^2", open_low=False),
    "mud_torsional": Range(0.0, 1e4, "mud damping per metre is ~1e-4 N s", open_low=False),
    "retardation": Range(0.0, 1.0, "Kelvin-Voigt retardation times of steel are ~1 ms", False),
    "stroke": Range(0.0, 10.0, "AST strokes are centimetres"),
    "radius": Range(0.005, 1.0, "half a diameter from 1 cm to the widest hole", open_low=False),
    "friction": Range(0.0, 2.0, "wall friction coefficients are ~0.1-0.5", open_low=False),
    "spline": Range(0.01, 1.0, "the spline lies in the tool's tubular body", open_low=False),
    "lead_angle": Range(
        0.1,
        89.999,
        "a spline's helix: below 0.1 deg its coupling 1 / alpha overwhelms the tool's masses",
        open_low=False,
    ),
}


#: most blades of a bit (PDC bits have 3 to ~12)
MAX_BLADES = 32


def _table(origin: str, value: Any, allowed: tuple[str, ...]) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise InputError(f"{origin} = {value!r} is invalid: expected a table")
    for key in value:
        if key not in allowed:
            raise InputError(
                f"{origin}: unknown key '{key}'"
                + closest_key_hint(key, allowed)
                + f"; valid keys: {', '.join(allowed)}"
            )
    return value


def _need(origin: str, table: dict[str, Any], key: str) -> Any:
    if key not in table:
        raise InputError(f"{origin}: missing key '{key}'")
    return table[key]


#: longest name of a rig or of one of its components [characters]
MAX_NAME = 200


def _name(key: str, value: Any) -> str:
    """A name: a string of at most `MAX_NAME` printable characters (no line breaks or other
    control characters, which would split the one-line messages that quote it)."""
    if not isinstance(value, str) or not value.strip():
        raise InputError(f"{key} = {value!r} is invalid: expected a name (a non-empty string)")
    if len(value) > MAX_NAME or any(unicodedata.category(c)[0] == "C" for c in value):
        raise InputError(
            f"{key} = {value!r} is invalid: a name is at most {MAX_NAME} printable characters "
            "(no line breaks, tabs or other control characters)"
        )
    return value


def static_friction(origin: str, table: dict[str, Any], friction: float) -> float | None:
    """The optional static wall friction coefficient (the stiction law): a ratio in [friction,
    2]; None where the table gives none (then the static friction is ``friction``)."""
    if "static_friction" not in table:
        return None
    value = RANGES["friction"].of(origin, "static_friction", table["static_friction"], "ratio")
    if value < friction:
        raise InputError(
            f"{origin}: static_friction = {value:g} is below friction = {friction:g}; the "
            "static friction coefficient must be at least the kinetic one"
        )
    return value


def pushing(W_s: float) -> str:
    """Why a weight on bit above the string's buoyed weight along the well ``W_s`` [N] is
    refused (a message's end, after "W0 = ... lies")."""
    return (
        f"above the string's buoyed weight along the well W_s = {W_s / 1e3:.6g} kN (set by the "
        "string, the mud and survey.stations), so the hook load H0 = W_s - W0 would be "
        "negative: the top drive would push the string down; give a W0 of at most "
        f"{W_s / 1e3:.6g} kN, or a survey that puts more of the string's weight along the well"
    )
