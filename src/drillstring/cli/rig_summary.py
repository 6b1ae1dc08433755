"""The JSON summary of a built rig that `drillstring rig describe` prints (SI units)."""

from __future__ import annotations

import math

from drillstring.physics.frequencies import natural_frequencies
from drillstring.physics.string_model import RigModel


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
