"""Plots of simulation results (matplotlib, Agg backend; nothing here needs a screen)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from drillstring.physics.conditions import RPM  # noqa: E402
from drillstring.simulation.runner import SimulationResult  # noqa: E402

#: colours per model, shared by every plot of the package
MODEL_COLOURS = {"benchmark": "tab:blue", "ast": "tab:red"}


def label_of(result: SimulationResult) -> str:
    """Legend label of a result: model, W0 [kN], RPM, inclination (and Delta for the AST)."""
    c = result.model.conditions
    text = f"{result.model.name}, W0 = {c.W0 / 1e3:.0f} kN, {c.rpm:.0f} RPM, Θ = {c.inclination:g}°"
    if result.model.name == "ast":
        text += f", Δ = {c.Delta:g}"
    return text


def time_response(results: Sequence[SimulationResult], last: float | None = None) -> Figure:
    """Figure with axial bit velocity, bit angular velocity, weight and torque on bit against
    time for each result (as in the paper's Figs. 7 and 11), the averaging window shaded.

    ``last`` [s] limits the time axis to the end of the run."""
    fig, axes = plt.subplots(4, 1, figsize=(9, 9), sharex=True, constrained_layout=True)
    for result in results:
        tr = result.trajectory
        t = tr.t
        keep = slice(None) if last is None else t >= t[-1] - last
        colour = MODEL_COLOURS.get(result.model.name)
        label = label_of(result)
        axes[0].plot(t[keep], tr.bit_axial_speed[keep] * 1e3, lw=0.6, color=colour, label=label)
        axes[1].plot(t[keep], tr.bit_speed[keep] / RPM, lw=0.6, color=colour)
        axes[2].plot(t[keep], tr.wob[keep] / 1e3, lw=0.6, color=colour)
        axes[3].plot(t[keep], tr.tob[keep] / 1e3, lw=0.6, color=colour)
        m = result.measures
        if m.cycles:
            for ax in axes:
                ax.axvspan(m.t_start, m.t_end, color=colour, alpha=0.08, lw=0)
    axes[0].set_ylabel("axial bit velocity\n$\\dot U_b$ [mm/s]")
    axes[1].set_ylabel("bit speed\n$\\dot\\Phi_b$ [RPM]")
    axes[2].set_ylabel("weight on bit\n$W^c + W^f$ [kN]")
    axes[3].set_ylabel("torque on bit\n$T^c + T^f$ [kN m]")
    axes[3].set_xlabel("time t [s]  (shaded: averaging window of whole limit cycles)")
    axes[0].legend(loc="upper left", fontsize=8)
    for ax in axes:
        ax.grid(alpha=0.3)
    return fig


def save(fig: Figure, path: str | Path) -> Path:
    """Write ``fig`` as PNG to ``path`` (creating its folder), close it and return the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path
