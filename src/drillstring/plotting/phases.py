"""The figure of an operation's measures per phase (`drillstring.simulation.phases`,
docs/theory.md §5.1): ROP, efficiency, stick fraction, stick-slip severity and settle time of
each phase against time or the bit's depth."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure

from drillstring.errors import InputError
from drillstring.plotting.responses import LABELLED_SHARE, MODEL_COLOURS, plt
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


def _drilled(result: SimulationResult) -> np.ndarray:
    """The depth the bit drilled since the start of the run [m] at its records."""
    position = result.trajectory.bit_position
    drilled: np.ndarray = position - position[0]
    return drilled


def phase_measures(results: Sequence[SimulationResult], axis: str = "time") -> Figure:
    """The measures of each phase of each result (`SimulationResult.operation_measures`)
    against time or the bit's depth drilled (``axis``: "time" or "depth"): a point at the
    middle of the phase's averaging window with its 95 % interval as a vertical bar (where there
    is one) and the window as a horizontal bar; filled for a phase that settled, open for one
    that did not (a ramp or too short, averaged over the whole phase); circles for the
    set-point phases, squares for the formations; each phase's boundaries as dotted lines; the
    settle time spans the phase's start to the time it settled, a cross at its start where it
    did not.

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
        drilled = _drilled(result)

        def where(t: float) -> float:
            return float(np.interp(t, tr.t, drilled)) if axis == "depth" else t  # noqa: B023

        phases = result.operation_measures.phases
        for p in phases:
            m = p.measures
            settled = p.settle_time is not None
            for ax, (_, name, half, scale) in zip(axes, PANELS, strict=True):
                # the settle time spans the phase's start to its end; the others the window
                ends = (
                    (p.phase.t_start, p.phase.t_start + _value(p, name))
                    if name == "settle_time"
                    else (m.t_start, m.t_end)
                )
                a, b = where(ends[0]), where(ends[1]) if math.isfinite(ends[1]) else math.nan
                y = _value(p, name) * scale
                error = _value(p, half) * scale if half is not None else np.nan
                ax.errorbar(
                    0.5 * (a + b),
                    y,
                    xerr=0.5 * (b - a),
                    yerr=error if np.isfinite(error) else None,
                    fmt="s" if p.phase.kind == "formation" else "o",
                    ms=5,
                    color=colour,
                    mfc=colour if settled else "white",
                    capsize=3,
                    lw=1.2,
                )
        for ax in axes:
            for p in phases[1:]:
                ax.axvline(where(p.phase.t_start), color="0.6", ls=":", lw=0.9)
        axes[0].plot([], [], "o", color=colour, label=f"{result.model.name} (filled: settled)")
        unsettled = [
            where(p.phase.t_start)
            for p in phases
            if p.settle_time is None and p.phase.kind != "ramp"
        ]
        axes[-1].plot(unsettled, np.zeros(len(unsettled)), "x", color=colour, clip_on=False)
    axes[0].plot([], [], "o", color="0.4", mfc="white", label="ramp or not settled: whole phase")
    axes[-1].plot([], [], "x", color="0.4", label="did not settle (at its start)")
    if any(p.phase.kind == "formation" for r in results for p in r.operation_measures.phases):
        axes[0].plot([], [], "s", color="0.4", label="a formation (squares)")
    for ax, (title, name, _, _) in zip(axes, PANELS, strict=True):
        ax.set_ylabel(title, fontsize=8.5)
        ax.grid(alpha=0.3)
        if name == "stick_fraction":
            ax.set_ylim(bottom=0.0)
        if name == "settle_time":  # (at least 1 s: a phase settled at once is a point at 0)
            ax.set_ylim(0.0, max(1.0, ax.get_ylim()[1]))
    first = results[0]
    named = [p.phase for p in first.operation_measures.phases]
    span = named[-1].t_end - named[0].t_start if named else 0.0
    for phase in named:  # the names of the phases (long enough to write) above the top panel
        if phase.kind != "ramp" and phase.t_end - phase.t_start >= LABELLED_SHARE * span:
            ax = axes[0]
            middle = 0.5 * (phase.t_start + phase.t_end)
            x = (
                float(np.interp(middle, first.trajectory.t, _drilled(first)))
                if axis == "depth"
                else middle
            )
            ax.text(
                x,
                1.09 if phase.kind == "formation" else 1.02,
                phase.label,
                transform=ax.get_xaxis_transform(),
                ha="center",
                va="bottom",
                fontsize=7.5,
                color="saddlebrown" if phase.kind == "formation" else "0.3",
            )
    axes[-1].set_xlabel(AXES[axis])
    fig.legend(loc="outside upper left", ncols=2, fontsize=8)
    return fig
