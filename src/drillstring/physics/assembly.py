"""Physical-coordinate matrices M, K, C of a discretised rig and the AST's spline reduction x = T q
(docs/rigs.md).

The top node is not a degree of freedom: the top drive holds its angle (the top element is the
pipe spring) and imposes the hook load axially, so the top element's axial spring drops out and
the top node's shares go to the node below. The AST's spring K_b and damper D_b act on U_u - U_l
and the helical spline (4), U_u - U_l = alpha (Phi_u - Phi_l), eliminates Phi_u as in Appendix A.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_array, diags_array

from drillstring.physics.discretisation import Structure
from drillstring.physics.matrices import SparseMatrix, sparse
from drillstring.physics.rig_data import Rig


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
