"""Physical parameter sets (data, with units and sources).

A parameter set is a TOML file with one table per symbol (``value``, ``unit``, ``meaning``,
``source``); the built-in set ``wildemans2019`` is docs/theory.md §6. `load_parameters` reads a set
and optionally a user file that overrides any subset of its values. Only the combinations listed
here enter the dynamics: a*eps*zeta, eps*a^2, W_f = n a sigma l_n and c = a mu xi / 2 replace the
individual bit constants of the paper.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import numbers
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, fields
from importlib import resources
from pathlib import Path
from typing import Any

from drillstring.errors import InputError, as_float, closest_key_hint, require
from drillstring.physics.conditions import DESIGN_FIELDS, SCENARIO, Scenario, design_parameters
from drillstring.physics.rig_values import MAX_BLADES, RANGES
from drillstring.tomlfile import parse_toml, read_toml

BUILTIN_SETS = ("wildemans2019",)
#: lead angles of the paper's design study [deg]; outside them a warning is given
STUDIED_LEAD_ANGLES = (10.0, 70.0)


@dataclass(frozen=True)
class Parameters:
    """Dimensional parameters of the drilling system, SI units (angles of the tool in degrees).

    The built-in set "wildemans2019" holds the paper's values (Table 1, with their sources);
    `load_parameters` reads it and any TOML file overriding a subset. Every value is checked on
    creation: `InputError` names the symbol, its value, unit and valid range; a quantity that a
    rig file gives too has the rig file's range (`RIG_RANGES`, `drillstring.physics.rig_values.
    RANGES`; lead_angle and K_b the scenario's, which are the rig's too).

    Parameters
    ----------
    M_tot
        Lumped mass [kg]; > 0.
    I_tot
        Lumped inertia [kg m^2]; > 0.
    mass_ratio
        m* = M_a / M_tot [-]; in (0, 1).
    inertia_ratio
        iota = I_a / I_tot [-]; in (0, 1).
    C_p
        Torsional stiffness of the drill pipes [N m/rad]; > 0.
    D
        Axial damping [N s/m]; in [0, 1e9].
    D_Phi
        Torsional damping above the tool [N m s/rad]; in [0, 1e7].
    D_Phib
        Torsional damping below the tool [N m s/rad]; in [0, 1e7].
    K_b
        AST spring stiffness [N/m]; in (0, 1e12].
    D_b
        AST axial damping [N s/m]; in [0, 1e9].
    r_spline
        Spline radius [m]; in [0.01, 1].
    lead_angle
        AST lead angle beta [deg]; in [0.1, 89.999] (a warning outside the 10-70 deg the paper
        studies).
    a_eps_zeta
        Cutting force per unit depth and blade [N/m]; > 0.
    eps_a2
        Cutting torque coefficient eps a^2 [N]; > 0.
    W_f
        Full wearflat force [N]; > 0.
    wearflat_arm
        Wearflat arm c = a mu xi / 2 [m]; > 0.
    R
        Stabilizer radius [m]; in [0.005, 1].
    n
        Number of blades [-]; an integer from 1 to 32.
    mu_w
        Stabilizer-borehole friction coefficient [-] (the kinetic one, while sliding); in
        [0, 2].
    static_friction_ratio
        Static over kinetic stabilizer friction mu_s / mu_w [-] (the stiction law,
        docs/theory.md §4.4); >= 1, 1 for Coulomb friction (the paper's).
    M_BHA
        BHA mass [kg]; > 0.
    rho
        BHA density [kg/m^3]; in [1e3, 2e4].
    rho_m
        Mud density [kg/m^3]; in (0, 3e3] and < rho.
    g
        Gravitational acceleration [m/s^2]; in [1, 30].
    name
        Name of the set (provenance).
    units
        (symbol, unit) pairs as read from the file.
    """

    M_tot: float
    I_tot: float
    mass_ratio: float
    inertia_ratio: float
    C_p: float
    D: float
    D_Phi: float
    D_Phib: float
    K_b: float
    D_b: float
    r_spline: float
    lead_angle: float
    a_eps_zeta: float
    eps_a2: float
    W_f: float
    wearflat_arm: float
    R: float
    n: int
    mu_w: float
    static_friction_ratio: float
    M_BHA: float
    rho: float
    rho_m: float
    g: float
    name: str = "wildemans2019"
    units: tuple[tuple[str, str], ...] = ()

    def __post_init__(self) -> None:
        for name in PARAMETER_NAMES:  # NumPy scalars become Python numbers
            value = getattr(self, name)
            if name == "n":
                require(
                    isinstance(value, numbers.Integral)
                    and not isinstance(value, bool)
                    and 1 <= int(value) <= MAX_BLADES,
                    "n",
                    value,
                    "",
                    f"the blade count must be an integer from 1 to {MAX_BLADES} (PDC bits have 3 "
                    "to about 12 blades)",
                )
                object.__setattr__(self, name, int(value))
            else:
                object.__setattr__(self, name, as_float(name, value, self.unit(name)))
        for name in ("lead_angle", "K_b"):  # the scenario's range of the design inputs
            SCENARIO[name].check(getattr(self, name))
        for name, kind in RIG_RANGES.items():  # a rig file's range of the same quantity
            RANGES[kind].check(name, getattr(self, name), self.unit(name))
        for name in POSITIVE:
            value = getattr(self, name)
            require(
                math.isfinite(value) and value > 0,
                name,
                value,
                self.unit(name),
                "must be a finite number > 0",
            )
        for name in ("mass_ratio", "inertia_ratio"):
            value = getattr(self, name)
            require(0 < value < 1, name, value, "", "must lie strictly between 0 and 1")
        require(
            math.isfinite(self.static_friction_ratio) and self.static_friction_ratio >= 1.0,
            "static_friction_ratio",
            self.static_friction_ratio,
            "",
            "the static friction is at least the kinetic one: must be a finite number >= 1",
        )
        require(
            self.rho > self.rho_m,
            "rho_m",
            self.rho_m,
            "kg/m^3",
            f"the mud must be lighter than the BHA (rho = {self.rho} kg/m^3)",
        )
        if not STUDIED_LEAD_ANGLES[0] <= self.lead_angle <= STUDIED_LEAD_ANGLES[1]:
            warnings.warn(
                f"lead_angle = {self.lead_angle} deg lies outside the range studied in "
                f"the paper ({STUDIED_LEAD_ANGLES[0]:g}-{STUDIED_LEAD_ANGLES[1]:g} deg)",
                UserWarning,
                stacklevel=3,
            )

    def unit(self, name: str) -> str:
        """Unit of the parameter ``name`` as given in its data file ("" if none)."""
        return dict(self.units).get(name, "")

    # Derived quantities -------------------------------------------------------------------
    @property
    def M_a(self) -> float:
        """Mass above the tool [kg]."""
        return self.mass_ratio * self.M_tot

    @property
    def M_b(self) -> float:
        """Mass below the tool [kg]."""
        return (1.0 - self.mass_ratio) * self.M_tot

    @property
    def I_a(self) -> float:
        """Inertia above the tool [kg m^2]."""
        return self.inertia_ratio * self.I_tot

    @property
    def I_b(self) -> float:
        """Inertia below the tool [kg m^2]."""
        return (1.0 - self.inertia_ratio) * self.I_tot

    @property
    def alpha(self) -> float:
        """Spline lead per radian, alpha = p / 2 pi = r_spline tan(beta) [m/rad], eq. (4)."""
        return self.r_spline * math.tan(math.radians(self.lead_angle))

    @property
    def buoyancy_factor(self) -> float:
        """B_F = (rho - rho_m) / rho, eq. (20)."""
        return (self.rho - self.rho_m) / self.rho

    def normal_force(self, inclination_deg: float) -> float:
        """F_N = B_F M_BHA g sin(Theta) [N], eq. (19)."""
        return self.buoyancy_factor * self.M_BHA * self.g * math.sin(math.radians(inclination_deg))

    @property
    def k_cut(self) -> float:
        """Cutting force per unit depth of cut of the whole bit, W^c = k_cut d_n [N/m], eq. (6)."""
        return self.n * self.a_eps_zeta

    @property
    def k_torque(self) -> float:
        """Cutting torque per unit depth of cut, T^c = k_torque d_n [N], eq. (6)."""
        return 0.5 * self.n * self.eps_a2

    def blade_delay(self, Omega0: float) -> float:
        """Nominal time between two blades t_n0 = 2 pi / (n Omega0) [s], eq. (33)."""
        return 2.0 * math.pi / (self.n * Omega0)

    @property
    def t_star(self) -> float:
        """Characteristic time t* = sqrt(I_tot / C_p) [s], eq. (27)."""
        return math.sqrt(self.I_tot / self.C_p)

    @property
    def L_star(self) -> float:
        """Characteristic length L* = 2 C_p / (eps a^2) [m], eq. (27)."""
        return 2.0 * self.C_p / self.eps_a2

    def with_values(self, **values: Any) -> Parameters:
        """Return a copy with some values replaced (validated like the original)."""
        unknown = [k for k in values if k not in PARAMETER_NAMES]
        if unknown:
            raise InputError(
                f"unknown parameter '{unknown[0]}'" + closest_key_hint(unknown[0], PARAMETER_NAMES)
            )
        return dataclasses.replace(self, **values)


PARAMETER_NAMES: tuple[str, ...] = tuple(
    f.name for f in fields(Parameters) if f.name not in ("name", "units")
)
#: the lumped quantities without a rig file's counterpart: each a finite number > 0
POSITIVE = ("M_tot", "I_tot", "C_p", "a_eps_zeta", "eps_a2", "W_f", "wearflat_arm", "M_BHA")
#: the parameters that a rig file gives too (its dampings, the AST's spline, the stabilizer's
#: radius and friction, the densities, g) -> their range in `RANGES`, the rig file's: the lumped
#: models and the rigs refuse the same values with the same reason (values outside them made
#: singular matrices or NaN nominal solutions: D_Phi = 1e100, R = 1e-300)
RIG_RANGES = {
    "D": "damping",
    "D_Phi": "torsional_damping",
    "D_Phib": "torsional_damping",
    "D_b": "damping",
    "r_spline": "spline",
    "R": "radius",
    "mu_w": "friction",
    "rho": "density",
    "rho_m": "mud",
    "g": "g",
}
ENTRY_KEYS = ("value", "unit", "meaning", "source")


def _entries(document: dict[str, Any], origin: str) -> dict[str, dict[str, Any]]:
    """Validate the structure of a parameter document and return its ``parameters`` table."""
    unknown = [k for k in document if k not in ("meta", "parameters")]
    if unknown:
        raise InputError(
            f"{origin}: unknown top-level table '{unknown[0]}'"
            + closest_key_hint(unknown[0], ["meta", "parameters"])
        )
    table = document.get("parameters", {})
    if not isinstance(table, dict):
        raise InputError(f"{origin}: 'parameters' must be a table of [parameters.SYMBOL] entries")
    entries: dict[str, dict[str, Any]] = {}
    for key, entry in table.items():
        if key not in PARAMETER_NAMES:
            raise InputError(
                f"{origin}: unknown parameter '{key}'" + closest_key_hint(key, PARAMETER_NAMES)
            )
        if not isinstance(entry, dict):  # shorthand ``K_b = 1.0e6`` is accepted
            entry = {"value": entry}
        bad = [k for k in entry if k not in ENTRY_KEYS]
        if bad:
            raise InputError(
                f"{origin}: parameter '{key}' has unknown field '{bad[0]}'"
                + closest_key_hint(bad[0], ENTRY_KEYS)
            )
        if "value" not in entry:
            raise InputError(f"{origin}: parameter '{key}' has no 'value'")
        value = entry["value"]
        expected = int if key == "n" else float
        if (
            isinstance(value, bool)
            or not isinstance(value, (int, float))
            or (expected is int and not isinstance(value, int))
        ):
            kind = "an integer" if expected is int else "a number"
            raise InputError(
                f"{origin}: parameter '{key}' must be {kind} in "
                f"{_BUILTIN_UNITS.get(key, 'SI units')}, got {value!r}"
            )
        builtin_unit = _BUILTIN_UNITS.get(key)
        if "unit" in entry and builtin_unit is not None and entry["unit"] != builtin_unit:
            raise InputError(
                f"{origin}: parameter '{key}' must be given in '{builtin_unit}', "
                f"got unit '{entry['unit']}'"
            )
        entries[key] = entry
    return entries


@functools.cache
def _builtin_document(name: str) -> dict[str, Any]:
    """The parsed built-in file ``name``: read and parsed once per process (every caller only
    reads it)."""
    if name not in BUILTIN_SETS:
        raise InputError(
            f"unknown parameter set '{name}'; built-in sets: {', '.join(BUILTIN_SETS)}"
        )
    return parse_toml(
        resources.files("drillstring.physics").joinpath(f"data/{name}.toml").read_bytes()
    )


_BUILTIN_UNITS: dict[str, str] = {
    key: entry["unit"] for key, entry in _builtin_document("wildemans2019")["parameters"].items()
}


def load_parameters(
    path: str | Path | None = None, base: str = "wildemans2019", **overrides: Any
) -> Parameters:
    """Load the built-in set ``base``, then the values of the TOML file ``path`` (any subset),
    then keyword ``overrides``; validate and return a `Parameters`.

    Parameters
    ----------
    path
        A TOML parameter file overriding any subset of the built-in set (each entry a value
        with its unit, as in the built-in file); None: none.
    base
        The built-in set to start from ("wildemans2019", the paper's Table 1).
    **overrides
        Symbol -> SI value, applied last (e.g. ``K_b=5e5`` [N/m], ``lead_angle=30.0`` [deg]).

    Returns
    -------
    Parameters
        The validated parameter set (its ``name`` records the base and the file).

    Raises
    ------
    InputError
        For a missing or malformed file, an unknown key (with the closest valid key
        suggested), a wrong type or unit, or a value outside its valid range.
    """
    if path is None and not overrides:
        return _builtin_parameters(base)  # (parsed once per process: the set is immutable)
    return _load(path, base, overrides)


def _load(path: str | Path | None, base: str, overrides: dict[str, Any]) -> Parameters:
    """`load_parameters`' work: the built-in set, the file, the overrides, validated."""
    base_entries = _entries(_builtin_document(base), f"built-in set '{base}'")
    values = {k: e["value"] for k, e in base_entries.items()}
    units = {k: e["unit"] for k, e in base_entries.items()}
    name = base
    if path is not None:
        path = Path(path)
        user = _entries(read_toml(path, "parameter file"), str(path))
        values.update({k: e["value"] for k, e in user.items()})
        name = f"{base}+{path.name}"
        try:  # a value of the file outside its range: the message names the file
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                Parameters(**values, name=name, units=tuple(units.items()))
        except InputError as error:
            raise InputError(f"{path}: {error}") from None
    unknown = [k for k in overrides if k not in PARAMETER_NAMES]
    if unknown:
        raise InputError(
            f"unknown parameter '{unknown[0]}'" + closest_key_hint(unknown[0], PARAMETER_NAMES)
        )
    values.update(overrides)
    missing = [k for k in PARAMETER_NAMES if k not in values]
    if missing:
        raise InputError(f"parameter set '{name}' lacks '{missing[0]}'")
    return Parameters(**values, name=name, units=tuple(units.items()))


@functools.cache
def _builtin_parameters(base: str) -> Parameters:
    """The built-in set ``base`` (`load_parameters` without a file or overrides), parsed once."""
    return _load(None, base, {})


def resolve_parameters(params: object) -> Parameters:
    """The parameter set meant by ``params``.

    Parameters
    ----------
    params
        None (the built-in set), a `Parameters` (returned as it is), the path (str or Path) of
        a TOML file overriding any subset of the built-in set, or a mapping of overrides
        (symbol -> SI value).

    Returns
    -------
    Parameters
        The validated parameter set.

    Raises
    ------
    InputError
        Naming ``params`` for anything else, or as `load_parameters` for a bad file or value.
    """
    if params is None:
        return load_parameters()
    if isinstance(params, Parameters):
        return params
    if isinstance(params, (str, Path)):
        return load_parameters(params)
    if isinstance(params, Mapping):
        bad = [k for k in params if not isinstance(k, str)]
        if bad:
            raise InputError(f"params key {bad[0]!r} is invalid: keys are parameter symbols")
        return load_parameters(**params)
    raise InputError(
        f"params = {params!r} is invalid: give a Parameters, the path of a TOML "
        f"parameter file or a mapping of overrides (symbol -> SI value)"
    )


def with_design(params: Parameters, scenario: Scenario) -> Parameters:
    """``params`` with the AST design inputs (lead_angle [deg], K_b [N/m]) that ``scenario``
    gives, by the precedence rule of `Scenario`: the scenario's value replaces the parameter
    set's; None keeps it.

    Raises
    ------
    InputError
        If ``params`` changes a design input from its built-in base (the set its ``name``
        starts with, else the paper's) and ``scenario`` gives a different value: the message
        names both (`drillstring.physics.conditions.design_parameters`).
    """
    if not scenario.design:
        return params
    base = params.name.split("+")[0]
    builtin = _builtin_design(base if base in BUILTIN_SETS else BUILTIN_SETS[0])
    values = {k: getattr(params, k) for k in DESIGN_FIELDS}
    return params.with_values(**design_parameters(scenario, values, builtin, params.name))


@functools.cache
def _builtin_design(base: str) -> dict[str, float]:
    """lead_angle [deg] and K_b [N/m] of the built-in set ``base``."""
    document = _builtin_document(base)["parameters"]
    return {k: document[k]["value"] for k in DESIGN_FIELDS}


def parameter_table(params: Parameters, path: str | Path | None = None) -> list[dict[str, str]]:
    """Rows (symbol, value, unit, meaning, source) describing ``params`` for display."""
    document = _builtin_document("wildemans2019")["parameters"]
    return [
        {
            "symbol": key,
            "value": f"{getattr(params, key):.6g}",
            "unit": document[key]["unit"],
            "meaning": document[key]["meaning"],
            "source": document[key]["source"],
        }
        for key in PARAMETER_NAMES
    ]


# Table 1 of the paper: dimensionless groups -------------------------------------------------
#: (symbol, definition, printed value, function of the parameters)
TABLE1: tuple[tuple[str, str, str, Any], ...] = (
    ("L*", "2 C_p / (eps a^2) [m]", "7.13e-4", lambda p: p.L_star),
    ("t*", "sqrt(I_tot / C_p) [s]", "0.45", lambda p: p.t_star),
    ("m*", "M_a / M_tot", "0.92", lambda p: p.mass_ratio),
    ("iota", "I_a / I_tot", "0.86", lambda p: p.inertia_ratio),
    ("gamma", "D t* / M_tot", "6.43e-3", lambda p: p.D * p.t_star / p.M_tot),
    (
        "gamma_phi1",
        "D_Phi / sqrt(I_tot C_p)",
        "2.05e-4",
        lambda p: p.D_Phi / math.sqrt(p.I_tot * p.C_p),
    ),
    (
        "gamma_phi2",
        "D_Phib / sqrt(I_tot C_p)",
        "7.39e-6",
        lambda p: p.D_Phib / math.sqrt(p.I_tot * p.C_p),
    ),
    (
        "psi",
        "I_tot a eps zeta / (M_tot C_p)",
        "37.5",
        lambda p: p.I_tot * p.a_eps_zeta / (p.M_tot * p.C_p),
    ),
    ("chi", "2 zeta R / a", "0.96", lambda p: 2.0 * p.R * p.a_eps_zeta / p.eps_a2),
    (
        "lambda",
        "a^2 sigma l / (2 zeta C_p) = W_f / F*",
        "16.15",
        lambda p: p.W_f / (p.a_eps_zeta * p.L_star),
    ),
    ("beta_bit", "mu xi zeta", "0.81", lambda p: 2.0 * p.wearflat_arm * p.a_eps_zeta / p.eps_a2),
    ("kappa", "I_tot / (alpha^2 M_tot)", "0.56", lambda p: p.I_tot / (p.alpha**2 * p.M_tot)),
    (
        "nu",
        "alpha kappa / L*",
        "50.64",
        lambda p: p.alpha * p.I_tot / (p.alpha**2 * p.M_tot) / p.L_star,
    ),
    (
        "eta_b",
        "sqrt(K_b I_tot / (M_tot C_p))",
        "2.06",
        lambda p: math.sqrt(p.K_b * p.I_tot / (p.M_tot * p.C_p)),
    ),
    ("gamma_b", "D_b t* / M_tot", "0.45", lambda p: p.D_b * p.t_star / p.M_tot),
)


def round_like(value: float, printed: str) -> str:
    """Format ``value`` with the same number of significant digits as the string ``printed``."""
    mantissa = printed.lower().split("e")[0].replace("-", "").replace(".", "").lstrip("0")
    digits = max(len(mantissa), 1)
    text = f"{value:.{digits - 1}e}"
    return f"{float(text):.{digits}g}" if "e" not in printed.lower() else text


def table1(params: Parameters) -> list[dict[str, str | bool]]:
    """Table 1 recomputed from ``params``, next to the printed values, rounded alike."""
    rows: list[dict[str, str | bool]] = []
    for symbol, definition, printed, function in TABLE1:
        value = function(params)
        rows.append(
            {
                "symbol": symbol,
                "definition": definition,
                "value": f"{value:.6g}",
                "rounded": round_like(value, printed),
                "printed": printed,
                "match": _same_printed(value, printed),
            }
        )
    return rows


def _same_printed(value: float, printed: str) -> bool:
    """True if ``value`` rounded to the printed number of significant digits equals ``printed``."""
    return math.isclose(float(round_like(value, printed)), float(printed), rel_tol=1e-12)
