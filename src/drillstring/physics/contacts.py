"""Soft-string contacts of a discretised rig at the nominal drilling state (docs/rigs.md).

Every node where the soft-string normal force (`drillstring.physics.well`) is positive carries an
isotropic Coulomb disc with bound mu F_N (eqs. 18, 25); `contacts` lumps the forces onto those
nodes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drillstring.physics.discretisation import Structure, _buoyancy
from drillstring.physics.rig_data import Rig, Section, Stabilizer
from drillstring.physics.well import SoftString, WellPath, soft_string

#: a contact is active when its normal force exceeds this share of the buoyed string weight
ACTIVE_CONTACT = 1e-9


# Soft-string contacts ---------------------------------------------------------------------------
@dataclass(frozen=True)
class Contacts:
    """Soft-string state at the nominal drilling state and the contacts it activates."""

    soft: SoftString  #: per piece, top to bottom
    W0: float  #: nominal weight on bit [N]
    buoyed_weight: float  #: W_s, axial buoyed weight of the whole string [N]
    node: np.ndarray  #: contact node of each active contact (node 0 merged into node 1)
    normal_force: np.ndarray  #: F_N [N]
    friction: np.ndarray  #: effective mu [-] (kinetic)
    static_friction: np.ndarray  #: effective static mu_s [-] (the stiction law)
    radius: np.ndarray  #: effective contact radius [m]
    md: np.ndarray  #: depth of each contact [m]

    @property
    def bounds(self) -> np.ndarray:
        """Disc radii mu F_N [N] (eq. 18)."""
        bounds: np.ndarray = self.friction * self.normal_force
        return bounds

    @property
    def static_bounds(self) -> np.ndarray:
        """Static disc radii mu_s F_N [N] (the stiction law; equal to `bounds` where the rig
        gives no static friction)."""
        bounds: np.ndarray = self.static_friction * self.normal_force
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
    muF_static = np.zeros(n)
    muFr = np.zeros(n)
    stab_md = np.array([structure.md[k] for k in structure.stabilizer_nodes])
    top_down = sorted(rig.stabilizers, key=lambda s: -s.position)  # the order they were placed
    stabs = dict(zip(structure.stabilizer_nodes, top_down, strict=True))

    def add(node: int, force: float, body: Section | Stabilizer, r: float) -> None:
        F[node] += force
        muF[node] += body.friction * force
        muF_static[node] += body.static * force
        muFr[node] += body.friction * force * r

    def to_stabilizer(depth: float, force: float) -> None:
        node = structure.stabilizer_nodes[int(np.argmin(np.abs(stab_md - depth)))]
        add(node, force, stabs[node], 0.5 * stabs[node].blade_diameter)

    # below the top stabilizer the BHA rests on its stabilizers; above it, on its nodes
    top_stabilizer = stab_md.min() if stab_md.size else math.inf
    for piece, force in zip(pieces, soft.normal_force, strict=True):
        mid = 0.5 * (piece.md_top + piece.md_bottom)
        if mid > top_stabilizer:
            to_stabilizer(mid, force)
        elif piece.top == piece.bottom:
            add(piece.top, force, piece.section, piece.section.contact_radius)
        else:
            for node in (piece.top, piece.bottom):
                add(node, 0.5 * force, piece.section, piece.section.contact_radius)
    for k, (node, depth, weight) in enumerate(structure.point_loads):
        tangent = path.tangent_at(np.array([depth]))[0]
        force = weight * float(np.linalg.norm(tangent[:2]))  # m g B_F sin(theta)
        if depth >= top_stabilizer:
            to_stabilizer(depth, force)
        else:
            section = pieces[holder[k]].section
            add(node, force, section, section.contact_radius)
    for a in (F, muF, muF_static, muFr):  # the top drive's node counts as node 1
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
        static_friction=muF_static[active] / F[active],
        radius=radius,
        md=np.array(structure.md)[active],
    )
