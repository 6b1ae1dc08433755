"""Plots of a rig's multi-element string model (docs/rigs.md; matplotlib, Agg backend)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from drillstring.physics.string_model import RigModel
from drillstring.physics.well import WellPath

#: points along the well path drawn in the well panel
PATH_POINTS = 400


#: marker styles of the BHA's components (every panel), and their legend labels
STABILIZER_STYLE = {"marker": "s", "color": "tab:green", "ms": 7, "ls": "none"}
AST_STYLE = {"marker": "*", "color": "tab:red", "ms": 12, "ls": "none"}
STABILIZER_LABEL = "stabilizers"
AST_LABEL = "anti-stall tool"


def component_depths(built: RigModel) -> dict[str, np.ndarray]:
    """Measured depths [m] of the stabilizers and the AST (their positions are given as
    distances above the bit)."""
    rig = built.structure.rig
    return {
        STABILIZER_LABEL: np.array([rig.length - s.position for s in rig.stabilizers]),
        AST_LABEL: np.array([] if rig.ast is None else [rig.length - rig.ast.position]),
    }


def rig_profile(built: RigModel) -> Figure:
    """The well path with the string's nodes, its contact nodes (soft-string and stabilizer
    contacts, lumped at nodes), the stabilizers and the AST (horizontal displacement and true
    vertical depth [m]), the axial tension [kN] at the top of every element and the soft-string
    normal force per length [N/m] (docs/rigs.md, eqs. 18 and 25 of the paper), all at the nominal
    drilling state, against measured depth [m]; the stabilizers' and the AST's depths are
    marked in every panel, and the legend sits below the panels, outside the data.

    Parameters
    ----------
    built
        A built rig model (`drillstring.physics.string_model.build` of a `load_rig` rig).

    Returns
    -------
    matplotlib.figure.Figure
        Three panels against measured depth [m].
    """
    rig = built.structure.rig
    path = WellPath(rig.survey)
    c = built.contacts
    pieces = built.structure.pieces
    md_top = np.array([p.md_top for p in pieces])
    md_bottom = np.array([p.md_bottom for p in pieces])

    def plan(md: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        xyz = path.position_at(md)
        return np.hypot(xyz[:, 0], xyz[:, 1]), xyz[:, 2]

    fig, axes = plt.subplots(1, 3, figsize=(13, 6), constrained_layout=True)
    axes[0].plot(*plan(np.linspace(0.0, rig.length, PATH_POINTS)), color="0.6", lw=4, label="well")
    nodes = np.array(built.structure.md)
    axes[0].plot(*plan(nodes), "k.", ms=3, label=f"nodes ({nodes.size})")
    if c.md.size:
        axes[0].plot(
            *plan(c.md), "v", color="tab:orange", ms=5, label=f"contact nodes ({c.md.size})"
        )
    tension = c.soft.tension_top / 1e3
    axes[1].plot(tension, md_top, color="tab:blue")
    axes[1].axvline(0.0, color="0.7", lw=0.8)
    per_length = c.soft.normal_force / (md_bottom - md_top)
    md_middle = 0.5 * (md_top + md_bottom)
    axes[2].plot(per_length, md_middle, color="tab:blue")
    for (label, md), style in zip(
        component_depths(built).items(), (STABILIZER_STYLE, AST_STYLE), strict=True
    ):
        if md.size:
            count = f" ({md.size})" if label == STABILIZER_LABEL else ""
            axes[0].plot(*plan(md), **style, label=label + count)
            axes[1].plot(np.interp(md, md_top, tension), md, **style)
            axes[2].plot(np.interp(md, md_middle, per_length), md, **style)
    for ax in axes:
        ax.invert_yaxis()
        ax.grid(alpha=0.3)
    axes[0].set(xlabel="horizontal displacement [m]", ylabel="TVD [m]", title=rig.name)
    axes[0].set_aspect("equal", adjustable="datalim")
    axes[1].set(xlabel="axial tension [kN]", ylabel="MD [m]", title="tension at the nominal state")
    axes[2].set(
        xlabel="normal force per length [N/m]", ylabel="MD [m]", title="soft-string normal force"
    )
    fig.legend(
        *axes[0].get_legend_handles_labels(), loc="outside lower center", ncols=5, fontsize=8
    )
    return fig
