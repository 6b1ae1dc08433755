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

import numpy as np
from scipy.sparse import coo_array

from drillstring.physics.assembly import Assembly, assemble, stiffness_damping
from drillstring.physics.conditions import Scenario
from drillstring.physics.contacts import Contacts, contacts, nominal_wob
from drillstring.physics.discretisation import Discretisation, Structure, discretise
from drillstring.physics.lumped import equivalent_parameters
from drillstring.physics.matrices import sparse
from drillstring.physics.models import Model, StopLaw
from drillstring.physics.rig_data import Rig
from drillstring.physics.well import WellPath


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
    on_bottom: bool = True,
) -> RigModel:
    """The multi-element `Model` of ``rig`` (docs/rigs.md); ``W0`` [N] and ``Omega0`` [rad/s]
    override the top drive; ``tool = False`` locks the AST. ``on_bottom = False`` lifts the bit
    off bottom: the hook carries the whole buoyed string (no weight on bit, the contacts' normal
    forces from that tension), no bit-rock law (`Model.on_bottom`); the model's scenario keeps
    the W0 it drills with on bottom."""
    if W0 is not None or Omega0 is not None:
        rig = replace(
            rig,
            W0=W0 if W0 is not None else rig.W0,
            hook_load=None if W0 is not None else rig.hook_load,
            Omega0=Omega0 if Omega0 is not None else rig.Omega0,
        )
    drilling = rig
    if not on_bottom:
        rig = replace(rig, W0=0.0, hook_load=None)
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
    top_force = stiffness_damping(rig, assembly.K) @ rotation
    f_phys += top_force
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
    W_drilling = found.W0 if on_bottom else nominal_wob(drilling, found.buoyed_weight)
    conditions = Scenario(
        W0=W_drilling, Omega0=rig.Omega0, inclination=min(max(inclination, 0.0), 90.0)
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
        static_bounds=found.static_bounds,
        params=params,
        conditions=conditions,
        stop=stop,
        top_damping=T.T @ top_force / rig.Omega0 if rig.stiffness_damping > 0.0 else None,
        on_bottom=on_bottom,
        buoyed_weight=found.buoyed_weight,
    )
    return RigModel(
        model=model, structure=structure, assembly=assembly, contacts=found, discretisation=disc
    )


def node_velocities(built: RigModel, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Axial and angular speeds of every physical node (1..n, top to bit) from generalized
    velocities ``u`` (last axis): x' = T u."""
    T = built.assembly.T
    x = u[..., : T.shape[1]] @ T.T  # (a controlled drive's angle, last in u, left out)
    n = built.assembly.n
    return x[..., :n], x[..., n:]


def bha_top_node(built: RigModel) -> int:
    """Physical node (1-based) at the top of the BHA (the bit node if the rig has no BHA)."""
    rig = built.structure.rig
    depth = sum(s.length for s in rig.sections if not s.bha)
    md = np.array(built.structure.md)
    return max(1, int(np.argmin(np.abs(md - depth))))
