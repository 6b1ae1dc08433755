"""The figure of an operation's measures per phase (`drillstring.simulation.phases`,
docs/theory.md §5.1): ROP, efficiency, stick fraction, stick-slip severity and settle time of
each phase against time or the bit's depth."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure

from drillstring.errors import InputError
from drillstring.plotting.responses import MODEL_COLOURS, plt
from drillstring.simulation.phases import PhaseMeasures
from drillstring.simulation.runner import SimulationResult

#: the panels: (title, value of a phase, its 95 % half-width or None, scale)
PANELS = (
    ("ROP [m/h]", "rop", "rop_ci", 3600.0),
    ("efficiency η", "efficiency", "efficiency_ci", 1.0),
    ("stick fraction", "stick_fraction", None, 1.0),
    ("stick-slip severity", "stick_slip_severity", None, 1.0),
    ("settle time [s]", "settle_time", None, 1.0),
)
#: the x axes of `phase_measures`
AXES = {"time": "time t [s]", "depth": "bit depth drilled U_b − U_b(0) [m]"}


def _value(phase: PhaseMeasures, name: str) -> float:
    """A phase's measure ``name`` (of its `Measures`, its drive's or its settle time); nan where
    it has none."""
    if name == "settle_time":
        return np.nan if phase.settle_time is None else phase.settle_time
    if name == "stick_slip_severity":
        return phase.drive.get(name, np.nan)
    return float(getattr(phase.measures, name))


def phase_measures(results: Sequence[SimulationResult], axis: str = "time") -> Figure:
    """The measures of each phase of each result (`SimulationResult.operation`) against time
    or the bit's depth drilled (``axis``: "time" or "depth"): a point at the middle of the
    phase's averaging window with its 95 % interval as a vertical bar (where there is one) and
    the window as a horizontal bar; filled for a phase that settled, open for one that did not
    (a ramp or too short, averaged over the whole phase), each phase's boundaries as dotted
    lines.

    Parameters
    ----------
    results
        Results of `drillstring.solve` or `drillstring.simulate` (e.g. the benchmark and the AST
        model over one operation).
    axis
        "time" [s] or "depth" [m]: the x axis.

    Returns
    -------
    matplotlib.figure.Figure
        One panel per measure (`PANELS`); write it with `drillstring.plotting.responses.save`.
    """
    if axis not in AXES:
        raise InputError(f"axis = {axis!r} is invalid: choose one of {', '.join(AXES)}")
    fig, axes = plt.subplots(
        len(PANELS), 1, figsize=(9, 1.9 * len(PANELS) + 0.8), sharex=True, layout="constrained"
    )
    for result in results:
        colour = MODEL_COLOURS.get(result.model.name)
        tr = result.trajectory
        drilled = tr.bit_position - tr.bit_position[0]

        def where(t: float) -> float:
            return float(np.interp(t, tr.t, drilled)) if axis == "depth" else t  # noqa: B023

        phases = result.operation.phases
        for p in phases:
            m = p.measures
            a, b = where(m.t_start), where(m.t_end)
            settled = p.settle_time is not None
            for ax, (_, name, half, scale) in zip(axes, PANELS, strict=True):
                y = _value(p, name) * scale
                error = _value(p, half) * scale if half is not None else np.nan
                ax.errorbar(
                    0.5 * (a + b),
                    y,
                    xerr=0.5 * (b - a),
                    yerr=error if np.isfinite(error) else None,
                    fmt="o",
                    ms=5,
                    color=colour,
                    mfc=colour if settled else "white",
                    capsize=3,
                    lw=1.2,
                )
        for ax in axes:
            for p in phases[1:]:
                ax.axvline(where(p.phase.t_start), color="0.6", ls=":", lw=0.9)
        axes[0].plot([], [], "o", color=colour, label=f"{result.model.name}: settled")
        axes[0].plot([], [], "o", color=colour, mfc="white", label="not settled (whole phase)")
    for ax, (title, _, _, _) in zip(axes, PANELS, strict=True):
        ax.set_ylabel(title, fontsize=8.5)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel(AXES[axis])
    fig.legend(loc="outside upper left", ncols=2, fontsize=8)
    return fig
