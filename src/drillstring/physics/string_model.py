"""Multi-element axial-torsional string model built from a `Rig` (docs/rigs.md).

Discretisation. The tubulars are cut at section ends and at point components (stabilizers, AST)
and every piece into elements of about the target length (or N per section). Each elastic element
of length h has axial stiffness E A / h and torsional stiffness G J / h between its end nodes and
its steel mass rho A h, inertia rho J h, mud damping c_a h, c_t h and buoyed weight split half to
each end node (lumped mass). A ``rigid`` tubular adds all of these to one node. Point bodies (bit,
stabilizer, the AST's two bodies) add to their node. The top node is not a degree of freedom: the
top drive holds its angle at Omega0 t (the top element is the pipe spring, K v_d t in eq. 2) and
imposes the hook load H0 axially, so the top element's axial spring carries exactly H0 and drops
out; the top node's half-element shares go to the node below. Both changes alter the energy only
at O(h^3) (zero amplitude or zero slope at the top), so the frequencies still converge like 1/N^2,
and with one element the model is exactly the paper's lumped model (total mass M_tot, total
inertia I_tot, C_p = G J / L).

The AST sits between an upper and a lower node at the same depth: spring K_b and damper D_b act
on U_u - U_l and the helical spline (4), U_u - U_l = alpha (Phi_u - Phi_l), eliminates Phi_u as in
Appendix A (x = T q). Every node where the soft-string normal force (`drillstring.physics.well`)
is positive carries an isotropic Coulomb disc with bound mu F_N (eqs. 18, 25), sliding velocity
[U', R Phi'] at the node.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, replace
from itertools import pairwise

import numpy as np
from scipy.sparse import coo_array, diags_array

from drillstring.errors import InputError, require
from drillstring.physics.conditions import OperatingConditions
from drillstring.physics.matrices import SparseMatrix, lowest_modes, sparse
from drillstring.physics.models import Model, StopLaw
from drillstring.physics.parameters import Parameters, load_parameters
from drillstring.physics.rig import (
    DEFAULT_ELEMENT_LENGTH,
    AntiStallTool,
    Rig,
    Section,
    Stabilizer,
    check_discretisation,
)
from drillstring.physics.well import SoftString, WellPath, soft_string

#: a contact is active when its normal force exceeds this share of the buoyed string weight
ACTIVE_CONTACT = 1e-9


@dataclass(frozen=True)
class Discretisation:
    """Element length target [m] or elements per section (one of the two; default: the rig
    file's choice, else `DEFAULT_ELEMENT_LENGTH`)."""

    element_length: float | None = None
    elements_per_section: int | None = None

    def __post_init__(self) -> None:
        if self.element_length is not None and self.elements_per_section is not None:
            raise InputError("give either element_length or elements_per_section, not both")
        if self.element_length is not None:
            require(
                math.isfinite(self.element_length) and self.element_length > 0,
                "element_length",
                self.element_length,
                "m",
                "must be a finite number > 0",
            )
        if self.elements_per_section is not None:
            require(
                isinstance(self.elements_per_section, int) and self.elements_per_section >= 1,
                "elements_per_section",
                self.elements_per_section,
                "",
                "must be an integer >= 1",
            )

    def resolved(self, rig: Rig) -> Discretisation:
        """This discretisation, or where it gives neither value the rig file's, else the
        default; checked against `drillstring.physics.rig.MAX_ELEMENTS` for ``rig`` first
        (`InputError` naming the source, before any work)."""
        check_discretisation(rig, self.element_length, self.elements_per_section)
        if self.element_length is not None or self.elements_per_section is not None:
            return self
        if rig.elements_per_section is not None:
            return Discretisation(elements_per_section=rig.elements_per_section)
        return Discretisation(element_length=rig.element_length or DEFAULT_ELEMENT_LENGTH)

    def count(self, piece: float, section: float) -> int:
        if self.elements_per_section is not None:
            return max(1, round(self.elements_per_section * piece / section))
        assert self.element_length is not None, "`resolved` sets one of the two"
        return max(1, math.ceil(piece / self.element_length - 1e-9))


@dataclass(frozen=True)
class Piece:
    """A tubular piece between two depths: one elastic element or one rigid body."""

    section: Section
    md_top: float
    md_bottom: float
    top: int  #: upper node
    bottom: int  #: lower node (== top for a rigid piece)


@dataclass
class Structure:
    """Nodes, pieces, point bodies and contacts of a discretised rig (physical coordinates)."""

    rig: Rig
    md: list[float]  #: node depths, node 0 = top drive
    pieces: list[Piece]
    mass: np.ndarray
    inertia: np.ndarray
    c_axial: np.ndarray
    c_torsion: np.ndarray
    weight: np.ndarray  #: axial buoyed weight component on each node [N]
    ast: tuple[int, int] | None  #: (upper, lower) node of the AST link
    stabilizer_nodes: list[int]
    point_loads: list[tuple[int, float, float]]  #: (node, md, buoyed weight m g B_F) of bodies

    @property
    def n_nodes(self) -> int:
        return len(self.md)

    @property
    def bit(self) -> int:
        return self.n_nodes - 1


def _buoyancy(rig: Rig, density: float) -> float:
    """B_F = 1 - rho_m / rho, eq. (20)."""
    return 1.0 - rig.mud_density / density


def discretise(rig: Rig, disc: Discretisation = Discretisation(), tool: bool = True) -> Structure:
    """Nodes and lumped properties of ``rig``; ``tool = False`` locks the AST (its bodies on one
    node, no spring: the benchmark variant of a rig with a tool)."""
    disc = disc.resolved(rig)
    path = WellPath(rig.survey)
    L = rig.length
    points: list[tuple[float, Stabilizer | AntiStallTool]] = [
        (L - s.position, s) for s in rig.stabilizers
    ]
    if rig.ast is not None:
        points.append((L - rig.ast.position, rig.ast))
    points.sort(key=lambda p: p[0])
    md = [0.0]
    props: dict[str, list[float]] = {k: [0.0] for k in ("m", "i", "ca", "ct", "w")}
    pieces: list[Piece] = []
    ast_link: tuple[int, int] | None = None
    stabilizer_nodes: list[int] = []
    point_loads: list[tuple[int, float, float]] = []
    current = 0
    pending = list(points)

    def new_node(depth: float) -> int:
        md.append(depth)
        for values in props.values():
            values.append(0.0)
        return len(md) - 1

    def add_body(node: int, depth: float, mass: float, inertia: float, density: float) -> None:
        props["m"][node] += mass
        props["i"][node] += inertia
        weight = mass * rig.g * _buoyancy(rig, density)
        props["w"][node] += weight * float(path.tangent_at(np.array([depth]))[0, 2])
        if weight:
            point_loads.append((node, depth, weight))

    def place(depth: float) -> None:
        nonlocal current, ast_link
        while pending and pending[0][0] <= depth + 1e-9:
            at, item = pending.pop(0)
            if isinstance(item, Stabilizer):
                stabilizer_nodes.append(current)
                add_body(current, at, item.mass, item.inertia, 7850.0)
                continue
            add_body(current, at, item.upper_mass, item.upper_inertia, 7850.0)
            if tool:
                upper = current
                current = new_node(at)
                ast_link = (upper, current)
            add_body(current, at, item.lower_mass, item.lower_inertia, 7850.0)

    top = 0.0
    for section in rig.sections:
        bottom = top + section.length
        cuts = [top] + [p[0] for p in points if top + 1e-9 < p[0] < bottom - 1e-9] + [bottom]
        for a, b in pairwise(cuts):
            n = 1 if section.rigid else disc.count(b - a, section.length)
            edges = np.linspace(a, b, n + 1)
            for e0, e1 in pairwise(edges):
                place(e0)
                h = e1 - e0
                tvd = float(
                    path.position_at(np.array([e1]))[0, 2] - path.position_at(np.array([e0]))[0, 2]
                )
                w = section.density * rig.g * section.area * _buoyancy(rig, section.density)
                share = {
                    "m": section.density * section.area * h,
                    "i": section.density * section.polar_moment * h,
                    "ca": rig.axial_damping * h,
                    "ct": rig.torsional_damping * h,
                    "w": w * tvd,
                }
                if section.rigid:
                    for key, value in share.items():
                        props[key][current] += value
                    pieces.append(Piece(section, e0, e1, current, current))
                    continue
                node = new_node(e1)
                for key, value in share.items():
                    props[key][current] += 0.5 * value
                    props[key][node] += 0.5 * value
                pieces.append(Piece(section, e0, e1, current, node))
                current = node
        top = bottom
    place(L + 1.0)
    bit = rig.bit
    props["ca"][current] += bit.axial_damping
    props["ct"][current] += bit.torsional_damping
    add_body(current, L, bit.mass, bit.inertia, 7850.0)
    arrays = {k: np.array(v) for k, v in props.items()}
    return Structure(
        rig=rig,
        md=md,
        pieces=pieces,
        mass=arrays["m"],
        inertia=arrays["i"],
        c_axial=arrays["ca"],
        c_torsion=arrays["ct"],
        weight=arrays["w"],
        ast=ast_link,
        stabilizer_nodes=stabilizer_nodes,
        point_loads=point_loads,
    )


# Soft-string contacts ---------------------------------------------------------------------------
@dataclass(frozen=True)
class Contacts:
    """Soft-string state at the nominal drilling state and the contacts it activates."""

    soft: SoftString  #: per piece, top to bottom
    W0: float  #: nominal weight on bit [N]
    buoyed_weight: float  #: W_s, axial buoyed weight of the whole string [N]
    node: np.ndarray  #: contact node of each active contact (node 0 merged into node 1)
    normal_force: np.ndarray  #: F_N [N]
    friction: np.ndarray  #: effective mu [-]
    radius: np.ndarray  #: effective contact radius [m]
    md: np.ndarray  #: depth of each contact [m]

    @property
    def bounds(self) -> np.ndarray:
        """Disc radii mu F_N [N] (eq. 18)."""
        bounds: np.ndarray = self.friction * self.normal_force
        return bounds


def buoyed_weight(structure: Structure) -> float:
    """W_s: the buoyed weight of the string along the well axis [N]."""
    return float(structure.weight.sum())


def nominal_wob(rig: Rig, W_s: float) -> float:
    """W0 = W_s - H0 (eq. 53) from the top drive's wob or hook load [N]."""
    if rig.W0 is not None:
        return rig.W0
    assert rig.hook_load is not None, "a rig gives exactly one of W0 and the hook load"
    return W_s - float(rig.hook_load)


def contacts(structure: Structure) -> Contacts:
    """Soft-string normal forces at the nominal drilling state (tension -W0 at the bit, a
    rotating string without axial drag) lumped onto the contacts: below the top stabilizer every
    force goes to the nearest stabilizer, elsewhere half to each end node of an element (tool
    joints or collar body), point bodies to their node; node 0 (top drive) counts as node 1."""
    rig = structure.rig
    path = WellPath(rig.survey)
    W_s = buoyed_weight(structure)
    W0 = nominal_wob(rig, W_s)
    pieces = structure.pieces
    top = np.array([p.md_top for p in pieces])
    bottom = np.array([p.md_bottom for p in pieces])
    w = np.array(
        [
            p.section.density * rig.g * p.section.area * _buoyancy(rig, p.section.density)
            for p in pieces
        ]
    )
    loads = np.zeros(len(pieces))
    holder = {}  # piece whose lower end carries each point body
    for k, (_, depth, weight) in enumerate(structure.point_loads):
        holder[k] = min(int(np.searchsorted(bottom, depth - 1e-9)), len(pieces) - 1)
        loads[holder[k]] += weight * float(path.tangent_at(np.array([depth]))[0, 2])
    soft = soft_string(path, top, bottom, w, -W0, loads)
    n = structure.n_nodes
    F = np.zeros(n)
    muF = np.zeros(n)
    muFr = np.zeros(n)
    stab_md = np.array([structure.md[k] for k in structure.stabilizer_nodes])
    top_down = sorted(rig.stabilizers, key=lambda s: -s.position)  # the order they were placed
    stabs = dict(zip(structure.stabilizer_nodes, top_down, strict=True))

    def add(node: int, force: float, mu: float, r: float) -> None:
        F[node] += force
        muF[node] += mu * force
        muFr[node] += mu * force * r

    def to_stabilizer(depth: float, force: float) -> None:
        node = structure.stabilizer_nodes[int(np.argmin(np.abs(stab_md - depth)))]
        add(node, force, stabs[node].friction, 0.5 * stabs[node].blade_diameter)

    # below the top stabilizer the BHA rests on its stabilizers; above it, on its nodes
    top_stabilizer = stab_md.min() if stab_md.size else math.inf
    for piece, force in zip(pieces, soft.normal_force, strict=True):
        mid = 0.5 * (piece.md_top + piece.md_bottom)
        if mid > top_stabilizer:
            to_stabilizer(mid, force)
        elif piece.top == piece.bottom:
            add(piece.top, force, piece.section.friction, piece.section.contact_radius)
        else:
            for node in (piece.top, piece.bottom):
                add(node, 0.5 * force, piece.section.friction, piece.section.contact_radius)
    for k, (node, depth, weight) in enumerate(structure.point_loads):
        tangent = path.tangent_at(np.array([depth]))[0]
        force = weight * float(np.linalg.norm(tangent[:2]))  # m g B_F sin(theta)
        if depth >= top_stabilizer:
            to_stabilizer(depth, force)
        else:
            section = pieces[holder[k]].section
            add(node, force, section.friction, section.contact_radius)
    for a in (F, muF, muFr):  # the top drive's node counts as node 1
        a[1] += a[0]
        a[0] = 0.0
    active = np.flatnonzero(F > ACTIVE_CONTACT * max(abs(W_s), 1.0))
    mu = muF[active] / F[active]
    radius = muFr[active] / np.where(muF[active] > 0, muF[active], 1.0)
    return Contacts(
        soft=soft,
        W0=W0,
        buoyed_weight=W_s,
        node=active,
        normal_force=F[active],
        friction=mu,
        radius=radius,
        md=np.array(structure.md)[active],
    )


# Matrices ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Assembly:
    """Physical-coordinate matrices (x = [U_1..U_n, Phi_1..Phi_n]) and the reduction x = T q,
    sparse (`drillstring.physics.matrices.SparseMatrix`: O(n) entries, docs/rigs.md §6)."""

    M: SparseMatrix  #: diagonal: masses [kg] and inertias [kg m^2]
    K: SparseMatrix  #: tridiagonal per axis (plus the AST's spring) [N/m, N m/rad]
    C: SparseMatrix  #: mud, bit and AST damping plus beta K_e (`stiffness_damping`)
    T: SparseMatrix  #: the spline reduction (the identity but for the AST's upper angle)
    q_names: tuple[str, ...]
    n: int  #: physical nodes (node 1 .. n of the structure)


def assemble(structure: Structure, axial_top: str = "free") -> Assembly:
    """Physical M, K, C and the spline reduction T; ``axial_top`` 'free' (imposed hook load, the
    dynamic model) or 'held' (for natural frequencies with the top drive held)."""
    n = structure.n_nodes - 1  # node 0 is merged into node 1
    mass = structure.mass.copy()
    inertia = structure.inertia.copy()
    ca = structure.c_axial.copy()
    ct = structure.c_torsion.copy()
    for a in (mass, inertia, ca, ct):
        a[1] += a[0]

    def ax(k: int) -> int:  # index of U_k in x
        return k - 1

    def tw(k: int) -> int:  # index of Phi_k in x
        return n + k - 1

    size = 2 * n
    M = sparse(diags_array(np.concatenate([mass[1:], inertia[1:]])))
    # K by its diagonal and its off-diagonal entries, summed in the order of the pieces (the
    # numbers of a dense assembly); a spring adds 4 entries: O(n) memory and time
    diagonal = np.zeros(size)
    off: dict[tuple[int, int], float] = {}

    def spring(i: int | None, j: int, k: float) -> None:
        diagonal[j] += k
        if i is not None:
            diagonal[i] += k
            off[i, j] = off.get((i, j), 0.0) - k
            off[j, i] = off.get((j, i), 0.0) - k

    def matrix() -> SparseMatrix:
        rows = np.concatenate([np.arange(size), np.array([i for i, _ in off], dtype=np.int64)])
        columns = np.concatenate([np.arange(size), np.array([j for _, j in off], dtype=np.int64)])
        values = np.concatenate([diagonal, np.array(list(off.values()), dtype=float)])
        return sparse(coo_array((values, (rows, columns)), shape=(size, size)))

    for piece in structure.pieces:
        if piece.top == piece.bottom:
            continue
        h = piece.md_bottom - piece.md_top
        s = piece.section
        if piece.top == 0:
            spring(None, tw(piece.bottom), s.G * s.polar_moment / h)
            if axial_top == "held":
                spring(None, ax(piece.bottom), s.E * s.area / h)
            continue
        spring(ax(piece.top), ax(piece.bottom), s.E * s.area / h)
        spring(tw(piece.top), tw(piece.bottom), s.G * s.polar_moment / h)
    # the tubulars' springs only: before the AST's
    C = sparse(
        diags_array(np.concatenate([ca[1:], ct[1:]])) + stiffness_damping(structure.rig, matrix())
    )
    keep = np.arange(size)
    reduction: list[tuple[int, int, float]] = []  # T's entries (row, column of x) off identity
    names = [f"U_{k}" for k in range(1, n + 1)] + [f"Phi_{k}" for k in range(1, n + 1)]
    tool = structure.rig.ast
    if structure.ast is not None and tool is not None:  # an AST link only with the rig's tool
        upper, lower = structure.ast
        spring(ax(upper), ax(lower), tool.K_b)
        u, v = ax(upper), ax(lower)
        damper = coo_array(
            ([tool.D_b, tool.D_b, -tool.D_b, -tool.D_b], ([u, v, u, v], [u, v, v, u])),
            shape=(size, size),
        )
        C = sparse(C + damper)
        alpha = tool.alpha
        # Phi_u = Phi_l + (U_u - U_l) / alpha, eq. (4)
        reduction = [
            (tw(upper), tw(lower), 1.0),
            (tw(upper), ax(upper), 1.0 / alpha),
            (tw(upper), ax(lower), -1.0 / alpha),
        ]
        keep = keep[keep != tw(upper)]
        names = [names[k] for k in keep]
    K = matrix()
    # T: the identity's columns ``keep`` and the spline's row of Phi_u (not among them)
    entries = [(int(k), int(k), 1.0) for k in keep] + reduction
    column_of = np.full(size, -1, dtype=np.int64)
    column_of[keep] = np.arange(keep.size)
    T = sparse(
        coo_array(
            (
                np.array([v for _, _, v in entries]),
                (
                    np.array([r for r, _, _ in entries], dtype=np.int64),
                    column_of[np.array([c for _, c, _ in entries], dtype=np.int64)],
                ),
            ),
            shape=(size, keep.size),
        )
    )
    return Assembly(M=M, K=K, C=C, T=T, q_names=tuple(names), n=n)


def stiffness_damping(rig: Rig, K_e: SparseMatrix) -> SparseMatrix:
    """Kelvin-Voigt damping beta K_e of the tubulars (docs/rigs.md §2): each element's axial
    force E A/h (Delta U + beta Delta U') and torque G J/h (Delta Phi + beta Delta Phi'), beta =
    ``rig.stiffness_damping`` [s], K_e the elements' stiffness in physical coordinates. Its
    modal damping ratio beta omega/2 grows with the frequency: the string's slow modes keep the
    mud's light damping, the element-scale ones (omega ~ 2 c/h) are damped. Zero for beta = 0
    (the paper's lumped models have none)."""
    return sparse(rig.stiffness_damping * K_e)


def equivalent_parameters(rig: Rig, structure: Structure | None = None) -> Parameters:
    """The rig's lumped reduction as a paper `Parameters` set (docs/rigs.md): M_tot, I_tot the
    total steel mass and inertia, C_p = 1 / sum(h / (G J)) the series pipe stiffness, D and D_Phi
    the distributed mud damping of the whole string plus the bit's lumped axial damping, D_Phib the
    bit's lumped torsional damping, m* and iota the shares above the AST; bit, AST, stabilizer (the
    lowest: R, mu_w), mud and BHA mass as given. A rig without an AST gets the built-in set's AST
    values (they do not enter its model)."""
    structure = (
        structure
        if structure is not None
        else discretise(rig, Discretisation(elements_per_section=1))
    )
    base = load_parameters()
    M_tot = float(structure.mass.sum())
    I_tot = float(structure.inertia.sum())
    compliance = sum(
        (p.md_bottom - p.md_top) / (p.section.G * p.section.polar_moment)
        for p in structure.pieces
        if p.top != p.bottom
    )
    values: dict = {
        "M_tot": M_tot,
        "I_tot": I_tot,
        "C_p": 1.0 / compliance,
        "D": float(structure.c_axial.sum()),
        "D_Phi": float(structure.c_torsion.sum()) - rig.bit.torsional_damping,
        "D_Phib": rig.bit.torsional_damping,
    }
    tool = rig.ast
    if tool is not None and structure.ast is not None:
        upper = structure.ast[0]
        values.update(
            mass_ratio=float(structure.mass[: upper + 1].sum()) / M_tot,
            inertia_ratio=float(structure.inertia[: upper + 1].sum()) / I_tot,
            K_b=tool.K_b,
            D_b=tool.D_b,
            r_spline=tool.r_spline,
            lead_angle=tool.lead_angle,
        )
    else:
        values.update(
            mass_ratio=base.mass_ratio,
            inertia_ratio=base.inertia_ratio,
            K_b=base.K_b,
            D_b=base.D_b,
            r_spline=base.r_spline,
            lead_angle=base.lead_angle,
        )
    bit = rig.bit
    lowest = min(rig.stabilizers, key=lambda s: s.position) if rig.stabilizers else None
    bha_mass = sum(s.density * s.area * s.length for s in rig.sections if s.bha)
    bha_mass += sum(s.mass for s in rig.stabilizers) + bit.mass
    if tool is not None:
        bha_mass += tool.upper_mass + tool.lower_mass
    bottom = rig.sections[-1]
    values.update(
        a_eps_zeta=bit.radius * bit.epsilon * bit.zeta,
        eps_a2=bit.epsilon * bit.radius**2,
        W_f=bit.blades * bit.radius * bit.sigma * bit.l,
        wearflat_arm=0.5 * bit.radius * bit.mu * bit.xi,
        R=0.5 * lowest.blade_diameter if lowest else bit.radius,
        n=bit.blades,
        mu_w=lowest.friction if lowest else base.mu_w,
        static_friction_ratio=base.static_friction_ratio,
        M_BHA=bha_mass if bha_mass > 0 else M_tot,
        rho=bottom.density,
        rho_m=rig.mud_density,
        g=rig.g,
    )
    return Parameters(**values, name=f"rig:{rig.name}", units=base.units)


# The dynamic model -------------------------------------------------------------------------------
@dataclass(frozen=True)
class RigModel:
    """A built rig: the `Model` for the kernel and what it was built from."""

    model: Model
    structure: Structure
    assembly: Assembly
    contacts: Contacts
    discretisation: Discretisation


def build(
    rig: Rig,
    disc: Discretisation = Discretisation(),
    tool: bool = True,
    W0: float | None = None,
    Omega0: float | None = None,
) -> RigModel:
    """The multi-element `Model` of ``rig`` (docs/rigs.md); ``W0`` [N] and ``Omega0`` [rad/s]
    override the top drive; ``tool = False`` locks the AST."""
    if W0 is not None or Omega0 is not None:
        rig = replace(
            rig,
            W0=W0 if W0 is not None else rig.W0,
            hook_load=None if W0 is not None else rig.hook_load,
            Omega0=Omega0 if Omega0 is not None else rig.Omega0,
        )
    disc = disc.resolved(rig)
    structure = discretise(rig, disc, tool)
    assembly = assemble(structure)
    found = contacts(structure)
    params = equivalent_parameters(rig)
    n = assembly.n
    T = assembly.T
    f_phys = np.zeros(2 * n)
    weight = structure.weight.copy()
    weight[1] += weight[0]
    f_phys[:n] = weight[1:]
    f_phys[0] -= found.buoyed_weight - found.W0  # hook load H0 = W_s - W0 on node 1
    # the top element's Kelvin-Voigt damper acts on Phi_1' - Omega0: its drive part is constant
    rotation = np.concatenate([np.zeros(n), np.full(n, rig.Omega0)])
    f_phys += stiffness_damping(rig, assembly.K) @ rotation
    bit = structure.bit
    # the laws' columns in physical coordinates as (row, column, value) entries: O(1) memory a
    # column (a dense column of 2n entries each would make W 2n x m, n^2 with the contacts)
    entries: list[tuple[int, int, float]] = [(bit - 1, 0, 1.0), (n + bit - 1, 1, 1.0)]
    names = ["lambda_ba", "lambda_bt"]
    for k, (node, radius) in enumerate(zip(found.node, found.radius, strict=True)):
        entries += [(int(node) - 1, 2 + 2 * k, 1.0), (n + int(node) - 1, 3 + 2 * k, float(radius))]
        names += [f"lambda_T{k}a", f"lambda_T{k}t"]
    stop = None
    if structure.ast is not None and rig.ast is not None:
        tool_law = rig.ast
        upper, lower = structure.ast
        if tool_law.preload > 0.0:  # spring force F_p + K_b x, towards the closed stop
            f_phys[upper - 1] -= tool_law.preload  # x = U_u - U_l
            f_phys[lower - 1] += tool_law.preload
        if math.isfinite(tool_law.stroke_closed) or math.isfinite(tool_law.stroke_open):
            column = len(names)  # the stop law, last column: Lambda_s > 0 opens x
            entries += [(upper - 1, column, 1.0), (lower - 1, column, -1.0)]
            names.append("lambda_s")
            stop = StopLaw(
                closed=-tool_law.stroke_closed,
                open=tool_law.stroke_open,
                restitution=tool_law.restitution,
                preload=tool_law.preload,
            )
    rows, columns, values = zip(*entries, strict=True)
    W_phys = coo_array((values, (rows, columns)), shape=(2 * n, len(names)))
    W = sparse(T.T @ W_phys)
    n_q = T.shape[1]
    is_angle = np.array([name.startswith("Phi") for name in assembly.q_names])
    inclination = float(WellPath(rig.survey).inclination_at(np.array([rig.length]))[0])
    conditions = OperatingConditions(
        W0=found.W0, Omega0=rig.Omega0, inclination=min(max(inclination, 0.0), 90.0)
    )
    digest = hashlib.sha256(repr((rig, disc, tool)).encode()).hexdigest()[:12]
    model = Model(
        name=f"rig:{rig.name}:{'ast' if structure.ast else 'locked' if rig.ast else 'string'}"
        f":{n_q}dof:{digest}",
        dof_names=assembly.q_names,
        M=sparse(T.T @ assembly.M @ T),
        K=sparse(T.T @ assembly.K @ T),
        C=sparse(T.T @ assembly.C @ T),
        f0=T.T @ f_phys,
        drive_velocity=np.where(is_angle, rig.Omega0, 0.0),
        axial_pattern=np.where(is_angle, 0.0, 1.0),
        W=W,
        law_names=tuple(names),
        disc_bounds=found.bounds,
        params=params,
        conditions=conditions,
        stop=stop,
    )
    return RigModel(
        model=model, structure=structure, assembly=assembly, contacts=found, discretisation=disc
    )


def natural_frequencies(
    rig: Rig,
    disc: Discretisation = Discretisation(),
    tool: bool = True,
    count: int = 3,
    axial_top: str = "held",
) -> dict[str, np.ndarray]:
    """First ``count`` natural frequencies [rad/s] of the string off bottom, top drive held
    (torsion always; axially ``axial_top`` 'held' or 'free'), split into axial and torsional
    modes by their kinetic-energy share (the AST couples them)."""
    structure = discretise(rig, disc.resolved(rig), tool)
    a = assemble(structure, axial_top)
    M = a.T.T @ a.M @ a.T
    K = a.T.T @ a.K @ a.T

    def split(values: np.ndarray, shapes: np.ndarray) -> dict[str, np.ndarray]:
        modes = a.T @ shapes
        inertia = a.M @ modes  # (M is diagonal in x: no axial-torsional entries)
        energy = np.sum(modes * inertia, axis=0)
        axial_energy = np.sum(modes[: a.n] * inertia[: a.n], axis=0)
        omega = np.sqrt(np.clip(values, 0.0, None))
        axial = axial_energy / energy > 0.5
        keep = omega > 1e-6 * max(omega.max(), 1.0)  # drop the rigid axial mode of a free top
        return {"axial": omega[axial & keep][:count], "torsional": omega[~axial & keep][:count]}

    def enough(values: np.ndarray, shapes: np.ndarray) -> bool:
        return all(v.size >= count for v in split(values, shapes).values())

    return split(*lowest_modes(K, M, enough, start=2 * count + 2))


def node_velocities(built: RigModel, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Axial and angular speeds of every physical node (1..n, top to bit) from generalized
    velocities ``u`` (last axis): x' = T u."""
    x = u @ built.assembly.T.T
    n = built.assembly.n
    return x[..., :n], x[..., n:]


def bha_top_node(built: RigModel) -> int:
    """Physical node (1-based) at the top of the BHA (the bit node if the rig has no BHA)."""
    rig = built.structure.rig
    depth = sum(s.length for s in rig.sections if not s.bha)
    md = np.array(built.structure.md)
    return max(1, int(np.argmin(np.abs(md - depth))))


def describe(built: RigModel, count: int = 3) -> dict:
    """JSON-ready summary of a built rig (SI units): weights, the lumped reduction with the
    paper's Table 1, the natural frequencies (top drive held), the contacts, the discretisation."""
    from drillstring.physics.parameters import table1

    rig = built.structure.rig
    model = built.model
    p = model.params
    c = built.contacts
    frequencies = natural_frequencies(
        rig, built.discretisation, built.structure.ast is not None, count
    )
    groups = table1(p)
    if rig.ast is None:  # the AST groups describe the built-in tool, not this rig
        groups = [
            g
            for g in groups
            if g["symbol"] not in ("m*", "iota", "kappa", "nu", "eta_b", "gamma_b")
        ]
    return {
        "name": rig.name,
        "description": rig.description,
        "measured_depth_m": rig.length,
        "weight_in_air_N": float(built.structure.mass.sum() * rig.g),
        "buoyed_weight_N": c.buoyed_weight,
        "W0_N": c.W0,
        "hook_load_N": c.buoyed_weight - c.W0,
        "rpm": rig.Omega0 * 60.0 / (2.0 * math.pi),
        "M_tot_kg": p.M_tot,
        "I_tot_kg_m2": p.I_tot,
        "C_p_N_m_per_rad": p.C_p,
        "M_BHA_kg": p.M_BHA,
        "W_f_N": p.W_f,
        "table1": [
            {"symbol": g["symbol"], "definition": g["definition"], "value": float(g["value"])}
            for g in groups
        ],
        "natural_frequencies_rad_per_s": {k: v.tolist() for k, v in frequencies.items()},
        "contacts": [
            {
                "md_m": float(m),
                "normal_force_N": float(f),
                "friction": float(mu),
                "radius_m": float(r),
                "bound_N": float(mu * f),
            }
            for m, f, mu, r in zip(c.md, c.normal_force, c.friction, c.radius, strict=True)
        ],
        "profile": {
            "md_top_m": [pc.md_top for pc in built.structure.pieces],
            "md_bottom_m": [pc.md_bottom for pc in built.structure.pieces],
            "tension_top_N": c.soft.tension_top.tolist(),
            "normal_force_N": c.soft.normal_force.tolist(),
        },
        "discretisation": {
            "element_length_m": built.discretisation.element_length,
            "elements_per_section": built.discretisation.elements_per_section,
            "nodes": built.assembly.n,
            "n_dof": model.n_dof,
            "discs": int(model.disc_bounds.size),
        },
        "model": model.name,
    }
