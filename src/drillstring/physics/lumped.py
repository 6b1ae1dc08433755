"""The lumped reduction of a rig: its equivalent paper `Parameters` set (docs/rigs.md)."""

from __future__ import annotations

from drillstring.physics.discretisation import Discretisation, Structure, discretise
from drillstring.physics.parameters import Parameters, load_parameters
from drillstring.physics.rig_data import Bit, Rig


def bit_law(bit: Bit) -> dict[str, float]:
    """The combinations of the bit's constants that enter the dynamics (eqs. 6-13; the parameter
    set's names): a eps zeta [N/m], eps a^2 [N], W_f = n a sigma l_n [N] and the wearflat arm
    c = a mu xi / 2 [m]."""
    return {
        "a_eps_zeta": bit.radius * bit.epsilon * bit.zeta,
        "eps_a2": bit.epsilon * bit.radius**2,
        "W_f": bit.blades * bit.radius * bit.sigma * bit.l,
        "wearflat_arm": 0.5 * bit.radius * bit.mu * bit.xi,
    }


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
        **bit_law(bit),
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
