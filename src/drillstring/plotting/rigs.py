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


def rig_profile(built: RigModel) -> Figure:
    """The well path with the string's nodes and contacts (horizontal displacement and true
    vertical depth [m]), the axial tension [kN] at the top of every element and the soft-string
    normal force per length [N/m] (docs/rigs.md, eqs. 18 and 25 of the paper), all at the nominal
    drilling state, against measured depth [m]."""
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
    axes[0].plot(*plan(np.array(built.structure.md)), "k.", ms=3, label="nodes")
    if c.md.size:
        axes[0].plot(*plan(c.md), "rv", ms=5, label="contacts")
    axes[0].invert_yaxis()
    axes[0].set(xlabel="horizontal displacement [m]", ylabel="TVD [m]", title=rig.name)
    axes[0].set_aspect("equal", adjustable="datalim")
    axes[0].legend(fontsize=8)
    axes[1].plot(c.soft.tension_top / 1e3, md_top)
    axes[1].axvline(0.0, color="0.7", lw=0.8)
    axes[1].invert_yaxis()
    axes[1].set(xlabel="axial tension [kN]", ylabel="MD [m]", title="tension at the nominal state")
    axes[2].plot(c.soft.normal_force / (md_bottom - md_top), 0.5 * (md_top + md_bottom))
    axes[2].invert_yaxis()
    axes[2].set(
        xlabel="normal force per length [N/m]", ylabel="MD [m]", title="soft-string normal force"
    )
    return fig
