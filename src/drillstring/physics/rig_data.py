"""A drilling rig as data: string sections, BHA components, bit, mud, top drive and well survey
(`Rig`, what a rig file parses into), its content hash and the limits of its discretisation.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from drillstring.errors import InputError
from drillstring.physics.controllers import ImpedanceDrive, PIDrive, SoftSpeed
from drillstring.physics.rig_values import STEEL

if TYPE_CHECKING:  # (the schedule's formations read a rig's Bit: no import at run time)
    from drillstring.physics.schedule import Schedule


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
    friction: float = 0.25  #: wall friction coefficient of this tubular [-] (kinetic)
    rigid: bool = False  #: treat as one rigid body (no elements)
    bha: bool = False  #: listed in [[bha]]
    #: static wall friction coefficient [-] (the stiction law, docs/theory.md §4.4); None: friction
    static_friction: float | None = None

    @property
    def static(self) -> float:
        """The static friction coefficient mu_s [-] (``friction`` unless given)."""
        return self.friction if self.static_friction is None else self.static_friction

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
    friction: float = 0.3  #: mu_w [-] (kinetic)
    mass: float = 0.0  #: extra lumped mass [kg]
    inertia: float = 0.0  #: extra lumped inertia [kg m^2]
    #: static wall friction coefficient [-] (the stiction law, docs/theory.md §4.4); None: friction
    static_friction: float | None = None

    @property
    def static(self) -> float:
        """The static friction coefficient mu_s [-] (``friction`` unless given)."""
        return self.friction if self.static_friction is None else self.static_friction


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
    #: the top drive's control (`drillstring.physics.controllers`); None: the ideal drive
    drive: PIDrive | SoftSpeed | ImpedanceDrive | None = None
    #: the operation of its [schedule] and [[formation]] tables (`drillstring.physics.schedule.
    #: Schedule`); None: one operating point in one rock
    schedule: Schedule | None = None
    element_length: float | None = None  #: discretisation default (target length) [m]
    elements_per_section: int | None = None
    description: str = ""
    source: str = field(default="", compare=False, repr=False)  #: the file (not content)

    @property
    def length(self) -> float:
        """Measured depth of the bit [m]."""
        return float(sum(s.length for s in self.sections))


def rig_hash(rig: Rig) -> str:
    """SHA-256 of the parsed, normalised rig (every value in SI units, the file's path left
    out): two files that describe the same rig share it, a changed value changes it."""

    def plain(value: Any) -> Any:
        if isinstance(value, np.ndarray):
            return value.tolist()
        if isinstance(value, float) and not math.isfinite(value):
            return repr(value)
        return value

    content = {  # (an ideal drive and no schedule left out: the hashes of rigs before them stay)
        k: v
        for k, v in asdict(rig).items()
        if k != "source" and not (k in ("drive", "schedule") and v is None)
    }
    text = json.dumps(content, sort_keys=True, default=plain)
    return hashlib.sha256(text.encode()).hexdigest()


def bha_length(rig: Rig) -> float:
    """Length of the BHA tubulars [m]: the range of positions above the bit."""
    return float(sum(s.length for s in rig.sections if s.bha))


#: most elements of a rig's string that a discretisation may ask for, from any source: the
#: options, the rig file's [discretisation] table or the default element length
#: (`check_discretisation`): a settled run's time grows like its square, its memory linearly
#: (docs/rigs.md §6, "Memory and set-up time")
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
