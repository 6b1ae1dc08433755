"""A drilling rig as data: string sections, BHA components, bit, mud, top drive and well survey.

A rig file is TOML (docs/rigs.md lists every key, its unit and default). Every quantity is SI
unless given as a string ``"VALUE UNIT"`` with one of the units of its kind (`UNITS`), e.g.
``od = "5 in"``, ``density = "10.8 ppg"``, ``wob = "192 kN"``, ``rpm = "80 rpm"``. Bad input raises
`InputError` naming the key, the value and what is expected, before any work starts.

The string is listed from the top (``[[string]]``, tubular sections) and continues with the BHA
(``[[bha]]``): tubulars (``collar``, ``hwdp``, ``sub``) stacked in the listed order down to the bit,
and point components (``stabilizer``, ``ast``) at a ``position`` measured upward from the bit.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
import unicodedata
from dataclasses import asdict, dataclass, field, replace
from importlib import resources
from itertools import pairwise
from pathlib import Path
from typing import Any

import numpy as np

from drillstring.errors import InputError, closest_key_hint
from drillstring.tomlfile import parse_toml, read_toml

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
    "torsional_damping": {"N m s/rad": 1.0},
    "axial_damping_per_length": {"N s/m^2": 1.0, "N s/m2": 1.0},
    "torsional_damping_per_length": {"N s": 1.0, "N m s/rad/m": 1.0},
    "acceleration": {"m/s^2": 1.0, "m/s2": 1.0},
    "time": {"s": 1.0, "ms": 1e-3},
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
    reason = f" ({why})" if why else ""
    if not math.isfinite(result):
        raise InputError(f"{shown} is invalid: must be finite")
    below = minimum is not None and (result <= minimum if strict else result < minimum)
    if below or (maximum is not None and result > maximum):
        parts = [] if minimum is None else [f"{'>' if strict else '>='} {minimum:g} {si_unit}"]
        parts += [] if maximum is None else [f"<= {maximum:g} {si_unit}"]
        if not below:  # the bound that the value breaks comes first
            parts.reverse()
        rule = " and ".join(part.rstrip() for part in parts)
        raise InputError(f"{shown} is invalid: must be {rule}{reason}")
    return result


@dataclass(frozen=True)
class Range:
    """The physical range of a rig file's quantity: ``low`` .. ``high`` in SI units (``open_low``:
    ``low`` excluded) and why (ends the message of a value outside)."""

    low: float
    high: float
    why: str
    open_low: bool = True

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
    "stiffness": Range(0.0, 1e10, "AST springs are ~1e5-1e7 N/m"),
    "damping": Range(0.0, 1e9, "far above any string's or tool's damping", open_low=False),
    "torsional_damping": Range(0.0, 1e7, "far above any bit's damping", open_low=False),
    "mud_axial": Range(0.0, 1e6, "mud damping per metre of string is ~1 N s/m^2", open_low=False),
    "mud_torsional": Range(0.0, 1e4, "mud damping per metre is ~1e-4 N s", open_low=False),
    "retardation": Range(0.0, 1.0, "Kelvin-Voigt retardation times of steel are ~1 ms", False),
    "stroke": Range(0.0, 10.0, "AST strokes are centimetres"),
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


@dataclass(frozen=True)
class Section:
    """A tubular of the string or BHA (SI units)."""

    kind: str  #: drill_pipe, hwdp, collar or sub
    length: float  #: [m]
    od: float  #: outer diameter [m]
    id: float  #: inner diameter [m]
    E: float = STEEL["E"]  #: Young's modulus [Pa]
    G: float = STEEL["G"]  #: shear modulus [Pa]
    density: float = STEEL["density"]  #: steel density [kg/m^3]
    tool_joint_od: float = 0.0  #: tool-joint outer diameter [m] (0: none, contact at od)
    tool_joint_spacing: float = 0.0  #: [m] (documentation of the contact points; 0: none)
    friction: float = 0.25  #: wall friction coefficient of this tubular [-]
    rigid: bool = False  #: treat as one rigid body (no elements)
    bha: bool = False  #: listed in [[bha]]

    @property
    def area(self) -> float:
        """A = pi/4 (OD^2 - ID^2) [m^2]."""
        return 0.25 * math.pi * (self.od**2 - self.id**2)

    @property
    def polar_moment(self) -> float:
        """J = pi/32 (OD^4 - ID^4) [m^4]."""
        return math.pi / 32.0 * (self.od**4 - self.id**4)

    @property
    def contact_radius(self) -> float:
        """Radius at which the tubular touches the wall [m]."""
        return 0.5 * max(self.od, self.tool_joint_od)


@dataclass(frozen=True)
class Stabilizer:
    """A stabilizer of the BHA: a wall contact with friction coefficient mu_w (eqs. 18, 25 of
    the paper) at a fixed distance above the bit, and its extra lumped mass and inertia."""

    position: float  #: distance above the bit [m]
    blade_diameter: float  #: [m]
    friction: float = 0.3  #: mu_w [-]
    mass: float = 0.0  #: extra lumped mass [kg]
    inertia: float = 0.0  #: extra lumped inertia [kg m^2]


@dataclass(frozen=True)
class AntiStallTool:
    """The AST (paper section 2.1.2): helical spline of lead angle beta and radius r_spline,
    spring K_b and damper D_b between an upper and a lower body; optionally stroke limits on the
    travel x = U_u - U_l (positive when the load compresses the spring), -stroke_closed <= x <=
    stroke_open, with Newton's impact law, and a spring preload: the spring force towards the
    closed stop is F_p + K_b x (docs/rigs.md)."""

    position: float  #: distance above the bit [m]
    lead_angle: float  #: beta [deg]
    r_spline: float  #: [m]
    K_b: float  #: [N/m]
    D_b: float  #: [N s/m]
    upper_mass: float  #: [kg]
    lower_mass: float  #: [kg]
    upper_inertia: float  #: [kg m^2]
    lower_inertia: float  #: [kg m^2]
    stroke_closed: float = math.inf  #: travel x from 0 to the closed stop [m] (inf: unlimited)
    stroke_open: float = math.inf  #: travel x from 0 to the open stop [m] (inf: unlimited)
    preload: float = 0.0  #: spring force F_p at x = 0 towards the closed stop [N]
    restitution: float = 0.0  #: Newton restitution coefficient e at the stops [-]

    @property
    def alpha(self) -> float:
        """alpha = r_spline tan(beta) [m/rad], eq. (4)."""
        return self.r_spline * math.tan(math.radians(self.lead_angle))


@dataclass(frozen=True)
class Bit:
    """PDC bit, rate-independent law of eqs. (6)-(13)."""

    radius: float  #: a [m]
    blades: int  #: n
    epsilon: float  #: intrinsic specific energy [Pa]
    zeta: float  #: cutting-face orientation [-]
    sigma: float  #: wearflat contact stress sigma_bar [Pa]
    l: float  #: wearflat length per blade l_n [m]  # noqa: E741 - the paper's symbol, eq. (9)
    mu: float  #: wearflat friction [-]
    xi: float  #: wearflat orientation [-]
    mass: float = 0.0  #: [kg]
    inertia: float = 0.0  #: [kg m^2]
    axial_damping: float = 0.0  #: lumped bit damping [N s/m]
    torsional_damping: float = 0.0  #: lumped bit damping D_Phib [N m s/rad]


@dataclass(frozen=True)
class Survey:
    """The well survey: stations of measured depth [m], inclination [deg] and azimuth [deg]
    from the surface down to (at least) the bit; `drillstring.physics.well.WellPath` runs the
    minimum-curvature path through them."""

    md: np.ndarray  #: measured depth [m]
    inclination: np.ndarray  #: [deg]
    azimuth: np.ndarray  #: [deg]


@dataclass(frozen=True)
class Rig:
    """A drilling rig as read from a rig file (`load_rig`, docs/rigs.md): the string and BHA
    sections from the top, the stabilizers and the AST, the bit, the mud, the top drive (W0 or
    the hook load H0, and Omega0) and the survey, in SI units."""

    name: str
    sections: tuple[Section, ...]  #: string then BHA tubulars, from the top
    stabilizers: tuple[Stabilizer, ...]
    ast: AntiStallTool | None
    bit: Bit
    mud_density: float  #: [kg/m^3]
    Omega0: float  #: top-drive rotary speed [rad/s]
    W0: float | None  #: nominal weight on bit W0 = W_s - H0 [N] (eq. 53), or
    hook_load: float | None  #: H0 [N]
    survey: Survey
    axial_damping: float  #: distributed mud damping [N s/m per m]
    torsional_damping: float  #: distributed mud damping [N m s/rad per m]
    g: float = 9.81
    #: Kelvin-Voigt retardation time beta of the tubulars: damping beta K_e on each element's
    #: deformation rate (docs/rigs.md §2) [s]
    stiffness_damping: float = 0.0
    element_length: float | None = None  #: discretisation default (target length) [m]
    elements_per_section: int | None = None
    description: str = ""
    source: str = field(default="", compare=False, repr=False)  #: the file (not content)

    @property
    def length(self) -> float:
        """Measured depth of the bit [m]."""
        return float(sum(s.length for s in self.sections))


_SECTION_KEYS = (
    "type",
    "length",
    "od",
    "id",
    "E",
    "G",
    "density",
    "tool_joint_od",
    "tool_joint_spacing",
    "friction",
    "rigid",
    "name",
)
_STAB_KEYS = ("type", "position", "blade_diameter", "friction", "mass", "inertia", "name")
_AST_KEYS = (
    "type",
    "position",
    "lead_angle",
    "r_spline",
    "spring_stiffness",
    "damping",
    "upper_mass",
    "lower_mass",
    "upper_inertia",
    "lower_inertia",
    "stroke_closed",
    "stroke_open",
    "preload",
    "restitution",
    "name",
)
_BIT_KEYS = (
    "radius",
    "diameter",
    "blades",
    "epsilon",
    "zeta",
    "sigma",
    "l",
    "mu",
    "xi",
    "mass",
    "inertia",
    "axial_damping",
    "torsional_damping",
)
_TOP = (
    "meta",
    "string",
    "bha",
    "bit",
    "mud",
    "top_drive",
    "survey",
    "damping",
    "well",
    "discretisation",
)


def _section(origin: str, table: dict[str, Any], bha: bool) -> Section:
    kind = table.get("type", "collar" if bha else "drill_pipe")
    if kind not in TUBULARS:
        raise InputError(
            f"{origin}.type = {kind!r} is invalid: expected one of "
            f"{', '.join(TUBULARS + (POINTS if bha else ()))}"
        )
    od = RANGES["od"].of(origin, "od", _need(origin, table, "od"), "length")
    id_ = quantity(origin, "id", table.get("id", 0.0), "length", strict=False)
    if id_ >= od:
        raise InputError(
            f"{origin}.id = {table.get('id')!r} is invalid: must be below od = {od:g} m"
        )
    rigid = table.get("rigid", False)
    if not isinstance(rigid, bool):
        raise InputError(f"{origin}.rigid = {rigid!r} is invalid: expected true or false")
    joint = quantity(
        origin,
        "tool_joint_od",
        table.get("tool_joint_od", 0.0),
        "length",
        strict=False,
        maximum=RANGES["hole"].high,
        why="no tubular is wider than the widest hole",
    )
    if joint and joint < od:
        raise InputError(
            f"{origin}.tool_joint_od = {table['tool_joint_od']!r} is invalid: "
            f"must be at least od = {od:g} m"
        )
    E = RANGES["modulus"].of(origin, "E", table.get("E", STEEL["E"]), "modulus")
    G = RANGES["modulus"].of(origin, "G", table.get("G", STEEL["G"]), "modulus")
    return Section(
        kind=kind,
        length=RANGES["length"].of(origin, "length", _need(origin, table, "length"), "length"),
        od=od,
        id=id_,
        E=E,
        G=G,
        density=RANGES["density"].of(
            origin, "density", table.get("density", STEEL["density"]), "density"
        ),
        tool_joint_od=joint,
        tool_joint_spacing=quantity(
            origin,
            "tool_joint_spacing",
            table.get("tool_joint_spacing", 0.0),
            "length",
            strict=False,
            maximum=MAX_DEPTH,
        ),
        friction=quantity(
            origin, "friction", table.get("friction", 0.25), "ratio", strict=False, maximum=2.0
        ),
        rigid=rigid,
        bha=bha,
    )


def _body(origin: str, key: str, value: Any, kind: str) -> float:
    """An optional lumped mass [kg] or inertia [kg m^2] (``kind``): >= 0 and in `RANGES`."""
    limit = RANGES[kind]
    return quantity(origin, key, value, kind, strict=False, maximum=limit.high, why=limit.why)


def _stabilizer(origin: str, t: dict[str, Any]) -> Stabilizer:
    return Stabilizer(
        position=quantity(origin, "position", _need(origin, t, "position"), "length", strict=False),
        blade_diameter=RANGES["od"].of(
            origin, "blade_diameter", _need(origin, t, "blade_diameter"), "length"
        ),
        friction=quantity(
            origin, "friction", t.get("friction", 0.3), "ratio", strict=False, maximum=2.0
        ),
        mass=_body(origin, "mass", t.get("mass", 0.0), "mass"),
        inertia=_body(origin, "inertia", t.get("inertia", 0.0), "inertia"),
    )


def _ast(origin: str, t: dict[str, Any]) -> AntiStallTool:
    def q(key: str, kind: str, default: Any = None, limit: str = "", **kw: Any) -> float:
        if default is not None and key not in t:
            return float(default)
        if limit:
            kw.update(maximum=RANGES[limit].high, why=RANGES[limit].why)
        return quantity(origin, key, _need(origin, t, key), kind, **kw)

    tool = AntiStallTool(
        position=q("position", "length", strict=False),
        lead_angle=RANGES["lead_angle"].of(
            origin, "lead_angle", _need(origin, t, "lead_angle"), "angle"
        ),
        r_spline=RANGES["spline"].of(origin, "r_spline", _need(origin, t, "r_spline"), "length"),
        K_b=q("spring_stiffness", "stiffness", limit="stiffness"),
        D_b=q("damping", "damping", 0.0, limit="damping", strict=False),
        upper_mass=RANGES["tool_mass"].of(
            origin, "upper_mass", _need(origin, t, "upper_mass"), "mass"
        ),
        lower_mass=RANGES["tool_mass"].of(
            origin, "lower_mass", _need(origin, t, "lower_mass"), "mass"
        ),
        upper_inertia=RANGES["tool_inertia"].of(
            origin, "upper_inertia", _need(origin, t, "upper_inertia"), "inertia"
        ),
        lower_inertia=RANGES["tool_inertia"].of(
            origin, "lower_inertia", _need(origin, t, "lower_inertia"), "inertia"
        ),
        stroke_closed=q("stroke_closed", "length", math.inf, limit="stroke"),
        stroke_open=q("stroke_open", "length", math.inf, limit="stroke"),
        preload=q("preload", "force", 0.0, limit="force", strict=False),
        restitution=q("restitution", "ratio", 0.0, strict=False, maximum=1.0),
    )
    if tool.preload > 0.0 and not math.isfinite(tool.stroke_closed):
        raise InputError(
            f"{origin}.preload = {t['preload']!r} is invalid: a preload needs the closed stop "
            "it pushes the tool against; give stroke_closed (a finite travel > 0 m)"
        )
    return tool


def _inclination(origin: str, value: Any) -> float:
    """A station's inclination [deg] in [0, 180): 0 is vertical, 90 horizontal."""
    inclination = quantity(origin, "inclination", value, "angle", strict=False)
    if inclination >= 180.0:
        raise InputError(
            f"{origin}.inclination = {value!r} is invalid: must lie in [0, 180) deg (0 is "
            "vertical, 90 horizontal; 180 would point the well straight up)"
        )
    return inclination


def _survey(origin: str, t: dict[str, Any]) -> Survey:
    _table(origin, t, ("stations", "md_unit"))
    unit = t.get("md_unit", "m")
    if unit not in UNITS["length"]:
        raise InputError(
            f"{origin}.md_unit = {unit!r} is invalid: expected one of {', '.join(UNITS['length'])}"
        )
    stations = _need(origin, t, "stations")
    if (
        not isinstance(stations, list)
        or len(stations) < 2
        or not all(isinstance(s, list) and len(s) == 3 for s in stations)
    ):
        raise InputError(
            f"{origin}.stations is invalid: expected a list of at least two "
            "[md, inclination_deg, azimuth_deg] triples"
        )
    rows = []
    scale = UNITS["length"][unit]
    for k, station in enumerate(stations):
        where = f"{origin}.stations[{k}]"
        depth = station[0]
        rows.append(
            [
                quantity(where, "md", depth, "length", strict=False, maximum=MAX_DEPTH)
                if isinstance(depth, str)
                else quantity(
                    where,
                    "md",
                    depth,
                    "ratio",
                    strict=False,
                    maximum=MAX_DEPTH / scale,
                    why=f"in {unit}: {RANGES['length'].why}",
                )
                * scale,
                _inclination(where, station[1]),
                quantity(where, "azimuth", station[2], "angle", minimum=None),
            ]
        )
    data = np.array(rows)
    md = data[:, 0]
    if md[0] != 0.0 or np.any(np.diff(md) <= 0):
        raise InputError(
            f"{origin}.stations is invalid: measured depths must start at 0 and "
            f"increase strictly, got {data[:, 0].tolist()}"
        )
    return Survey(md=md, inclination=data[:, 1], azimuth=np.mod(data[:, 2], 360.0))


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


def parse_rig(document: dict[str, Any], origin: str = "rig") -> Rig:
    """Validate a rig document (the parsed TOML) and return a `Rig`."""
    _table(origin, document, _TOP)
    meta = _table("meta", document.get("meta", {}), ("name", "description", "reference"))
    strings = document.get("string", [])
    if not isinstance(strings, list) or not strings:
        raise InputError(
            f"{origin}: missing [[string]] sections (at least one drill-pipe section from the top)"
        )
    sections = [
        _section(f"string[{k}]", _table(f"string[{k}]", s, _SECTION_KEYS), False)
        for k, s in enumerate(strings)
    ]
    for k, s in enumerate(strings):
        if "name" in s:
            _name(f"string[{k}].name", s["name"])
    if sections[0].rigid:
        raise InputError(
            "string[0].rigid = true is invalid: the top section must be elastic "
            "(it is the pipe spring of the top drive)"
        )
    stabilizers: list[Stabilizer] = []
    tool: AntiStallTool | None = None
    bha = document.get("bha", [])
    if not isinstance(bha, list):
        raise InputError(f"bha = {bha!r} is invalid: expected [[bha]] tables")
    for k, item in enumerate(bha):
        where = f"bha[{k}]"
        if not isinstance(item, dict):
            raise InputError(f"{where} = {item!r} is invalid: expected a table")
        kind = item.get("type")
        if kind == "stabilizer":
            stabilizers.append(_stabilizer(where, _table(where, item, _STAB_KEYS)))
        elif kind == "ast":
            if tool is not None:
                raise InputError(f"{where}.type = 'ast' is invalid: one AST per rig")
            tool = _ast(where, _table(where, item, _AST_KEYS))
        else:
            sections.append(_section(where, _table(where, item, _SECTION_KEYS), True))
        if "name" in item:
            _name(f"{where}.name", item["name"])
    bit_t = _table("bit", _need(origin, document, "bit"), _BIT_KEYS)
    if ("radius" in bit_t) == ("diameter" in bit_t):
        raise InputError("bit: give exactly one of 'radius' and 'diameter'")
    hole = RANGES["hole"]
    radius = (
        Range(0.5 * hole.low, 0.5 * hole.high, hole.why).of(
            "bit", "radius", bit_t["radius"], "length"
        )
        if "radius" in bit_t
        else 0.5 * hole.of("bit", "diameter", bit_t["diameter"], "length")
    )
    blades = _need("bit", bit_t, "blades")
    if not isinstance(blades, int) or isinstance(blades, bool) or not 1 <= blades <= MAX_BLADES:
        raise InputError(
            f"bit.blades = {blades!r} is invalid: expected an integer from 1 to {MAX_BLADES} "
            "(PDC bits have 3 to about 12 blades)"
        )

    def law(key: str, kind: str, limit: str) -> float:
        return RANGES[limit].of("bit", key, _need("bit", bit_t, key), kind)

    bit = Bit(
        radius=radius,
        blades=blades,
        epsilon=law("epsilon", "modulus", "stress"),
        zeta=law("zeta", "ratio", "coefficient"),
        sigma=law("sigma", "modulus", "stress"),
        l=Range(0.0, radius, "a wearflat is shorter than the bit's radius").of(
            "bit", "l", _need("bit", bit_t, "l"), "length"
        ),
        mu=law("mu", "ratio", "coefficient"),
        xi=law("xi", "ratio", "coefficient"),
        mass=_body("bit", "mass", bit_t.get("mass", 0.0), "mass"),
        inertia=_body("bit", "inertia", bit_t.get("inertia", 0.0), "inertia"),
        axial_damping=RANGES["damping"].of(
            "bit", "axial_damping", bit_t.get("axial_damping", 0.0), "damping"
        ),
        torsional_damping=RANGES["torsional_damping"].of(
            "bit", "torsional_damping", bit_t.get("torsional_damping", 0.0), "torsional_damping"
        ),
    )
    mud = _table("mud", _need(origin, document, "mud"), ("density",))
    mud_density = RANGES["mud"].of("mud", "density", _need("mud", mud, "density"), "density")
    top = _table("top_drive", _need(origin, document, "top_drive"), ("rpm", "wob", "hook_load"))
    speed = RANGES["rpm"]
    Omega0 = (
        Range(speed.low / RPM, speed.high / RPM, speed.why, False).of(
            "top_drive", "rpm", top["rpm"], "ratio"
        )
        * RPM
        if isinstance(_need("top_drive", top, "rpm"), (int, float))  # a bare number is RPM
        else speed.of("top_drive", "rpm", top["rpm"], "speed")
    )
    if ("wob" in top) == ("hook_load" in top):
        raise InputError("top_drive: give exactly one of 'wob' (W0 [N]) and 'hook_load' (H0 [N])")
    force = RANGES["force"]
    W0 = force.of("top_drive", "wob", top["wob"], "force") if "wob" in top else None
    hook = (
        Range(0.0, force.high, force.why, open_low=False).of(
            "top_drive", "hook_load", top["hook_load"], "force"
        )
        if "hook_load" in top
        else None
    )
    damping = _table(
        "damping", document.get("damping", {}), ("axial", "torsional", "stiffness_proportional")
    )
    well = _table("well", document.get("well", {}), ("g",))
    disc = _table(
        "discretisation",
        document.get("discretisation", {}),
        ("element_length", "elements_per_section"),
    )
    per_section = disc.get("elements_per_section")
    if per_section is not None and (
        not isinstance(per_section, int) or per_section < 1 or isinstance(per_section, bool)
    ):
        raise InputError(
            f"discretisation.elements_per_section = {per_section!r} is invalid: "
            "expected an integer >= 1"
        )
    element_length = (
        quantity("discretisation", "element_length", disc["element_length"], "length")
        if "element_length" in disc
        else None
    )
    name = _name("meta.name", meta["name"]) if "name" in meta else origin
    rig = Rig(
        name=name,
        sections=tuple(sections),
        stabilizers=tuple(stabilizers),
        ast=tool,
        bit=bit,
        mud_density=mud_density,
        Omega0=Omega0,
        W0=W0,
        hook_load=hook,
        survey=_survey("survey", _need(origin, document, "survey")),
        axial_damping=RANGES["mud_axial"].of(
            "damping", "axial", damping.get("axial", 0.0), "axial_damping_per_length"
        ),
        torsional_damping=RANGES["mud_torsional"].of(
            "damping", "torsional", damping.get("torsional", 0.0), "torsional_damping_per_length"
        ),
        g=RANGES["g"].of("well", "g", well.get("g", 9.81), "acceleration"),
        stiffness_damping=RANGES["retardation"].of(
            "damping",
            "stiffness_proportional",
            damping.get("stiffness_proportional", 0.0),
            "time",
        ),
        element_length=element_length,
        elements_per_section=per_section,
        description=str(meta.get("description", "")),
        source=origin,
    )
    _check_geometry(rig)
    if element_length is not None or per_section is not None:  # the table's own values
        check_discretisation(rig, element_length, per_section, FILE_DISCRETISATION)
    tables = [(f"string[{k}]", t) for k, t in enumerate(strings)]
    ordered = [(f"bha[{k}]", t) for k, t in enumerate(bha)]
    tables += [(k, t) for k, t in ordered if t.get("type") not in POINTS]
    tables += [(k, t) for k, t in ordered if t.get("type") == "stabilizer"]
    tables += [(k, t) for k, t in ordered if t.get("type") == "ast"]
    _check_hole(rig, tables)
    if rig.length > MAX_DEPTH:
        raise InputError(
            f"{origin}: the string is {rig.length:g} m long: at most {MAX_DEPTH:g} m "
            f"({RANGES['length'].why})"
        )
    _check_weight(rig, document)
    return rig


def _check_hole(rig: Rig, tables: list[tuple[str, dict[str, Any]]]) -> None:
    """`InputError` naming the key unless every body fits the hole that the bit drills (its
    diameter 2a along the whole well: no casing is modelled): each tubular's outer diameter and
    tool joints below it, each stabilizer's blades at most equal to it (full gauge), the AST's
    spline diameter 2 r_spline below it. ``tables``: (key, table) of each tubular, stabilizer and
    the AST as in the file, in the order of ``rig.sections``, ``rig.stabilizers``, ``rig.ast``."""
    hole = 2.0 * rig.bit.radius
    bodies: list[tuple[str, float, bool]] = []  # (key, diameter [m], may equal the hole)
    for section in rig.sections:
        bodies += [("od", section.od, False), ("tool_joint_od", section.tool_joint_od, False)]
    bodies += [("blade_diameter", s.blade_diameter, True) for s in rig.stabilizers]
    if rig.ast is not None:
        bodies.append(("r_spline", 2.0 * rig.ast.r_spline, False))
    rows = [(key, table) for key, table in tables for _ in range(2 if "od" in table else 1)]
    for (where, table), (key, diameter, gauge) in zip(rows, bodies, strict=True):
        if diameter > hole + 1e-12 or (not gauge and diameter >= hole):
            what = "the spline's diameter 2 r_spline" if key == "r_spline" else "it"
            raise InputError(
                f"{where}.{key} = {table.get(key)!r} is invalid: the body must fit the hole: "
                f"{what} must be {'at most' if gauge else 'below'} the bit diameter {hole:g} m"
            )


def _check_weight(rig: Rig, document: dict[str, Any]) -> None:
    """`InputError` naming the survey or the top drive's key unless the string's buoyed weight
    along the well W_s [N] is > 0 (the string hangs downhole: the models need the weight that
    the top drive holds back, W0 = W_s - H0, eq. 53) and a hook load H0 lies in [0, W_s) (W0 >
    0). A weight on bit above W_s is allowed: the top drive then pushes (H0 < 0)."""
    # (they import this module)
    from drillstring.physics.contacts import buoyed_weight
    from drillstring.physics.discretisation import Discretisation, discretise

    structure = discretise(rig, Discretisation(elements_per_section=1))
    W_s = buoyed_weight(structure)
    if not W_s > 0.0:
        raise InputError(
            f"survey.stations is invalid for rig '{rig.name}': the string's buoyed weight along "
            f"the well is W_s = {W_s / 1e3:.6g} kN; it must be > 0 (the weight must point "
            "downhole: inclinations beyond 90 deg turn it upward)"
        )
    if rig.hook_load is not None and not rig.hook_load < W_s:
        given = document["top_drive"]["hook_load"]
        raise InputError(
            f"top_drive.hook_load = {given!r} is invalid for rig '{rig.name}': the hook load"
            " must be below the string's buoyed weight along the well W_s = "
            f"{W_s / 1e3:.6g} kN (the weight on bit W0 = W_s - H0 must be > 0)"
        )


def _check_geometry(rig: Rig) -> None:
    bha_length = sum(s.length for s in rig.sections if s.bha)
    points: list[tuple[float, str]] = [
        (s.position, f"stabilizer at {s.position:g} m") for s in rig.stabilizers
    ]
    if rig.ast is not None:
        points.append((rig.ast.position, f"ast at {rig.ast.position:g} m"))
    for position, what in points:
        if position > bha_length + 1e-9 and position > 0:
            raise InputError(
                f"bha: {what} above the bit is invalid: the BHA tubulars are "
                f"{bha_length:g} m long; positions are measured up from the bit"
            )
    positions = sorted(p for p, _ in points)
    if any(b - a < 1e-6 for a, b in pairwise(positions)):
        raise InputError(
            f"bha: point components must sit at distinct positions, got {positions} m above the bit"
        )
    for k, section in enumerate(rig.sections):
        if section.density <= rig.mud_density:
            raise InputError(
                f"section {k} ({section.kind}): density = {section.density:g} "
                f"kg/m^3 is invalid: must exceed the mud density "
                f"{rig.mud_density:g} kg/m^3"
            )
    if rig.survey.md[-1] < rig.length - 1e-6:
        raise InputError(
            f"survey: the last station at md = {rig.survey.md[-1]:g} m is "
            f"invalid: the survey must reach the bit at md = {rig.length:g} m"
        )


def rig_hash(rig: Rig) -> str:
    """SHA-256 of the parsed, normalised rig (every value in SI units, the file's path left
    out): two files that describe the same rig share it, a changed value changes it."""

    def plain(value: Any) -> Any:
        if isinstance(value, np.ndarray):
            return value.tolist()
        if isinstance(value, float) and not math.isfinite(value):
            return repr(value)
        return value

    content = {k: v for k, v in asdict(rig).items() if k != "source"}
    text = json.dumps(content, sort_keys=True, default=plain)
    return hashlib.sha256(text.encode()).hexdigest()


def bha_length(rig: Rig) -> float:
    """Length of the BHA tubulars [m]: the range of positions above the bit."""
    return float(sum(s.length for s in rig.sections if s.bha))


def with_ast(
    rig: Rig,
    *,
    lead_angle: float | None = None,
    K_b: float | None = None,
    position: float | None = None,
) -> Rig:
    """``rig`` with its AST's lead angle beta [deg], spring stiffness K_b [N/m] or position
    [m above the bit] changed (None: as in the file). `InputError` names the parameter, the
    value and the valid range: the rig must have an AST, beta in (0, 90) deg, K_b > 0, the
    position within the BHA tubulars [0, BHA length] and not at a stabilizer."""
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
        changes["lead_angle"] = quantity("", "lead_angle", lead_angle, "angle", maximum=89.999)
    if K_b is not None:
        changes["K_b"] = quantity("", "K_b", K_b, "stiffness")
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


#: most elements of a rig's string that a discretisation may ask for, from any source: the
#: options, the rig file's [discretisation] table or the default element length
#: (`check_discretisation`): the model data are dense matrices (docs/rigs.md, "Memory and time")
MAX_ELEMENTS = 1000
#: default target element length [m] of a rig whose file has no [discretisation] table
DEFAULT_ELEMENT_LENGTH = 50.0
#: how `check_discretisation` names the keys of a rig file's [discretisation] table
FILE_DISCRETISATION = ("discretisation.element_length", "discretisation.elements_per_section")


def check_discretisation(
    rig: Rig,
    element_length: object = None,
    elements_per_section: object = None,
    names: tuple[str, str] = ("element_length", "elements_per_section"),
) -> None:
    """`InputError` naming the option (``names``: of the target element length [m] and of the
    elements per section), the value and the valid range, unless at most one of the two is given
    (None: not given), the length is a finite number > 0 m, the count an integer >= 1, and the
    string of ``rig`` gets at most `MAX_ELEMENTS` elements (each elastic section may get one
    element more than its length asks for, each point component cut one more). Neither given:
    the rig's own discretisation is checked, its file's [discretisation] table (named by its keys
    and the file) or else the default `DEFAULT_ELEMENT_LENGTH` (named as the default)."""
    if element_length is None and elements_per_section is None:
        where = f" in '{rig.source}'" if rig.source else ""
        if rig.element_length is None and rig.elements_per_section is None:
            element_length = DEFAULT_ELEMENT_LENGTH
            names = (f"the default element length (no [discretisation]{where})", "")
        else:
            element_length, elements_per_section = rig.element_length, rig.elements_per_section
            names = (f"{FILE_DISCRETISATION[0]}{where}", f"{FILE_DISCRETISATION[1]}{where}")
    length_name, count_name = names
    if element_length is not None and elements_per_section is not None:
        raise InputError(
            f"{length_name} = {element_length!r} m is invalid with {count_name} = "
            f"{elements_per_section!r}: give one of the two"
        )
    lengths = [s.length for s in rig.sections if not s.rigid]
    cuts = len(rig.stabilizers) + (rig.ast is not None)
    if element_length is not None:
        shortest = sum(lengths) / (MAX_ELEMENTS - cuts - len(lengths))
        length = (
            float(element_length)
            if isinstance(element_length, (int, float)) and not isinstance(element_length, bool)
            else math.nan
        )
        if not (math.isfinite(length) and length > 0):
            raise InputError(
                f"{length_name} = {element_length!r} m is invalid: the target element length "
                f"must be a finite number > 0 m (at least {shortest:.4g} m for rig "
                f"'{rig.name}': at most {MAX_ELEMENTS} elements)"
            )
        if length < shortest:
            raise InputError(
                f"{length_name} = {element_length!r} m is invalid for rig '{rig.name}': it cuts "
                f"its {sum(lengths):g} m of elastic string into {sum(lengths) / length:.3g} "
                f"elements; at most {MAX_ELEMENTS} are allowed: give at least {shortest:.4g} m"
            )
    if elements_per_section is not None:
        most = max(1, (MAX_ELEMENTS - cuts) // max(1, len(lengths)))
        count = elements_per_section if isinstance(elements_per_section, int) else 0
        if isinstance(elements_per_section, bool) or not 1 <= count <= most:
            raise InputError(
                f"{count_name} = {elements_per_section!r} is invalid for rig '{rig.name}': give "
                f"an integer from 1 to {most} (its {len(lengths)} elastic sections, at most "
                f"{MAX_ELEMENTS} elements in all)"
            )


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
        ("paper_equivalent", "vertical_3000m", "deviated_ast", "deviated_stroke"; see
        `example_name`: a `Path` is always a file, and a bare name that is also a local file is
        refused as ambiguous).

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
    return parse_rig(document, origin)


#: built-in example rigs (src/drillstring/physics/data/rigs/NAME.toml)
EXAMPLES = ("paper_equivalent", "vertical_3000m", "deviated_ast", "deviated_stroke")
