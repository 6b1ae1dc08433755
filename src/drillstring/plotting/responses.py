"""Plots of simulation results (matplotlib, Agg backend; nothing here needs a screen)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from drillstring import interrupt
from drillstring.physics.conditions import RPM
from drillstring.physics.drive import SpeedSchedule
from drillstring.physics.top_drive import drive_series
from drillstring.simulation.drive import motor_offset
from drillstring.simulation.operation import Phase
from drillstring.simulation.runner import SimulationResult

#: colours per model, shared by every plot of the package
MODEL_COLOURS = {"benchmark": "tab:blue", "ast": "tab:red"}
#: cycles shown in the zoomed column (and seconds when the motion has no cycles)
ZOOM_CYCLES = 3
ZOOM_SECONDS = 10.0
#: label of the shaded averaging window
WINDOW_LABEL = "averaging window"
#: longest legend text that fits half the figure's width (longer ones: one legend column)
LEGEND_COLUMN_CHARACTERS = 100


def label_of(result: SimulationResult) -> str:
    """Legend text: model, operating point (a speed schedule's speeds) and, for the AST, the
    design (lead angle, K_b)."""
    c = result.model.conditions
    setpoint = result.model.top_drive
    speed = (
        "speed schedule "
        + " → ".join(f"{w / RPM:.4g}" for w in _distinct(setpoint.speeds))
        + " RPM"
        if isinstance(setpoint, SpeedSchedule)
        else f"{c.rpm:.0f} RPM"
    )
    text = f"{result.model.name}, W0 = {c.W0 / 1e3:.0f} kN, {speed}, Θ = {c.inclination:g}°"
    if result.model.name == "ast":
        p = result.model.params
        text += f", Δ = {c.Delta:g}, β = {p.lead_angle:g}°, K_b = {p.K_b / 1e3:.6g} kN/m"
    drive = result.model.controller
    if drive is not None:
        text += (
            f", PI drive J_td = {drive.J_td:.4g} kg m², k_p = {drive.k_p / 1e3:.4g} kN m s/rad, "
            f"k_i = {drive.k_i / 1e3:.4g} kN m/rad"
        )
    return text + f" [{result.status}, {result.measures.motion}]"


def _distinct(values: Sequence[float]) -> list[float]:
    """``values`` without consecutive repeats."""
    return [v for k, v in enumerate(values) if k == 0 or v != values[k - 1]]


def zoom_span(t_end: float, period: float) -> float:
    """Seconds shown in a zoom on the last cycles: ZOOM_CYCLES periods [s], or ZOOM_SECONDS."""
    return ZOOM_CYCLES * period if math.isfinite(period) and period > 0 else ZOOM_SECONDS


#: bands of a whole-run panel: its samples cut into this many runs, each drawn as its range
ENVELOPE_BANDS = 400
#: opacity of the band between a run's minimum and maximum
BAND_ALPHA = 0.2


def band(
    t: np.ndarray, y: np.ndarray, bands: int = ENVELOPE_BANDS
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(t, low, high, mean) of ``y`` cut into ``bands`` runs of equal length (the last one
    longer by the leftover samples): each run's mean time, minimum, maximum and mean. The
    whole run of a long simulation (4645 s: 9.3e5 samples) holds many cycles per pixel, so that
    a line through every sample is a solid block; the band between the minima and the maxima
    shows the growth of the oscillation and its irregularity, the mean line the drift. A series
    of at most 2 ``bands`` samples is its own band (low = high = mean = y)."""
    n = y.shape[0]
    if n <= 2 * bands:
        return t, y, y, y
    edges = np.linspace(0, n, bands + 1).astype(np.int64)[:-1]
    count = np.diff(np.append(edges, n))
    return (
        np.add.reduceat(t, edges) / count,
        np.minimum.reduceat(y, edges),
        np.maximum.reduceat(y, edges),
        np.add.reduceat(y, edges) / count,
    )


def draw_envelope(
    ax: Axes, t: np.ndarray, y: np.ndarray, colour: str | None, label: str | None
) -> None:
    """A whole-run panel's series on ``ax``: the `band` between the minima and maxima, shaded,
    and the mean line over it (``label``: the legend entry of the mean line)."""
    t_mid, low, high, mean = band(t, y)
    ax.fill_between(t_mid, low, high, color=colour, alpha=BAND_ALPHA, lw=0)
    ax.plot(t_mid, mean, lw=0.8, color=colour, label=label, zorder=3)


def draw_window(ax: Axes, start: float, end: float, colour: str | None, label: str | None) -> None:
    """The averaging window from ``start`` to ``end`` (s) on a whole-run panel: hatched in the
    run's colour, so that it stands apart from the shaded envelope band (`draw_envelope`)."""
    ax.axvspan(
        start, end, facecolor="none", edgecolor=colour, hatch="///", alpha=0.45, lw=0, label=label
    )


#: the phases of an operation (`drillstring.simulation.phases`) on the whole-run panels:
#: alternate constant phases shaded grey, ramps hatched, formation changes as brown lines and
#: the stalls as bars along the bottom of the bit-speed panel
PHASE_SHADE: dict[str, Any] = {"facecolor": "0.5", "alpha": 0.12, "lw": 0}
RAMP_SHADE: dict[str, Any] = {
    "facecolor": "none",
    "edgecolor": "0.55",
    "hatch": "..",
    "alpha": 0.5,
    "lw": 0,
}
FORMATION_LINE: dict[str, Any] = {"color": "saddlebrown", "ls": "--", "lw": 1.1}
#: shortest phase whose label is written, as a share of the run (shorter ones would overlap)
LABELLED_SHARE = 0.08
#: height of the stall bars of successive runs, in fractions of the bit-speed panel's height
STALL_ROWS = 0.035
STALL_BAR: dict[str, Any] = {"lw": 5, "solid_capstyle": "butt", "alpha": 0.8}


def draw_phases(ax: Axes, phases: Sequence[Phase], named: bool) -> None:
    """The ``phases`` on a whole-run panel: of the set-point phases every other constant one
    shaded and every ramp hatched; of the formation phases a dashed line at each change of
    formation. ``named``: the label of each phase of at least LABELLED_SHARE of the run written
    at the top of the panel (a set-point phase's) or at its bottom (a formation's), and the
    legend entries given."""
    shaded = False
    held = 0  # the constant set-point phases so far
    span = max(p.t_end for p in phases) - min(p.t_start for p in phases)
    start = min(p.t_start for p in phases)
    changed = False
    for phase in phases:
        if phase.kind == "ramp":
            ax.axvspan(phase.t_start, phase.t_end, **RAMP_SHADE, label="ramp" if named else None)
        elif phase.kind == "constant":
            if held % 2:
                ax.axvspan(phase.t_start, phase.t_end, **PHASE_SHADE)
                shaded = True
            held += 1
        elif phase.t_start > start:  # a formation entered
            label = "formation change" if named and not changed else None
            ax.axvline(phase.t_start, **FORMATION_LINE, label=label)
            changed = True
        if named and phase.kind != "ramp" and phase.t_end - phase.t_start >= LABELLED_SHARE * span:
            formation = phase.kind == "formation"
            ax.text(
                0.5 * (phase.t_start + phase.t_end),
                0.03 if formation else 0.97,
                phase.label,
                transform=ax.get_xaxis_transform(),
                ha="center",
                va="bottom" if formation else "top",
                fontsize=7,
                color=FORMATION_LINE["color"] if formation else "0.25",
                clip_on=True,
            )
    if named and shaded:
        ax.axvspan(0, 0, **PHASE_SHADE, label="phases (every other shaded)")


def draw_stalls(
    ax: Axes,
    stalls: Sequence[tuple[float, float]],
    colour: str | None,
    label: str | None,
    row: int = 0,
) -> None:
    """The ``stalls`` (start, end) [s] as bars along the bottom of a bit-speed panel, those of
    the ``row``-th run of a figure above those of the ones before (STALL_ROWS apart)."""
    height = STALL_ROWS * (row + 1)
    for k, (start, end) in enumerate(stalls):
        ax.plot(
            [start, end],
            [height, height],
            color=colour,
            transform=ax.get_xaxis_transform(),  # (x in seconds, y in axes fractions)
            **STALL_BAR,
            label=label if k == 0 else None,
        )


def averaging_windows(result: SimulationResult) -> list[tuple[float, float]]:
    """The averaging windows [s] of a result: its run's, or for an operation of several phases
    those of the phases that settled (the run's own window spans phases and means little)."""
    phases = result.operation_measures.phases
    if len(phases) > 1:
        return [(p.measures.t_start, p.measures.t_end) for p in phases if p.settle_time is not None]
    m = result.measures
    return [(m.t_start, m.t_end)] if math.isfinite(m.t_start) else []


#: the bit's channels: (trajectory attribute, scale, axis label)
CHANNELS = (
    ("bit_axial_speed", 1e3, "axial bit velocity\n$\\dot U_b$ [mm/s]"),
    ("bit_speed", 1.0 / RPM, "bit speed\n$\\dot\\Phi_b$ [RPM]"),
    ("wob", 1e-3, "weight on bit\n$W^c + W^f$ [kN]"),
    ("tob", 1e-3, "torque on bit\n$T^c + T^f$ [kN m]"),
)
#: the top drive's channels (`drillstring.physics.top_drive.drive_series`): (series, scale, axis
#: label); the surface torque of every run, the others in a figure with a controlled drive
DRIVE_CHANNELS = (
    ("surface_torque", 1e-3, "surface torque\n$T_s$ [kN m]"),
    ("top_drive_speed", 1.0 / RPM, "top-drive speed\n$\\Omega_{td}$ [RPM]"),
    ("motor_torque", 1e-3, "motor torque\n$T_m$ [kN m]"),
)


def response_channels(
    results: Sequence[SimulationResult],
) -> tuple[tuple[str, float, str], ...]:
    """The channels of `time_response` for ``results``: the bit's (`CHANNELS`), the surface
    torque and, when a result has a controlled drive, the top-drive speed and the motor torque
    (`DRIVE_CHANNELS`)."""
    controlled = any(r.model.controller is not None for r in results)
    return (*CHANNELS, *(DRIVE_CHANNELS if controlled else DRIVE_CHANNELS[:1]))


def response_series(result: SimulationResult) -> dict[str, np.ndarray]:
    """Every channel of `CHANNELS` and `DRIVE_CHANNELS` of ``result`` at its records (SI)."""
    tr = result.trajectory
    series = {name: np.asarray(getattr(tr, name)) for name, _, _ in CHANNELS}
    offset = motor_offset(result.model, tr, result.dt)  # a limited motor's (0 without)
    series.update(drive_series(result.model, tr.t, tr.q, tr.u, offset))
    return series


def time_response(results: Sequence[SimulationResult]) -> Figure:
    """Axial bit velocity, bit angular velocity, weight and torque on bit (the paper's Figs. 7
    and 11 channels) and the surface torque against time for each result, with the top-drive
    speed and the motor torque when a result has a controlled drive (`response_channels`; an
    ideal drive's top turns at its set-point and its motor torque is the surface torque): the
    whole run on the left as an envelope
    (`draw_envelope`: the range of each short run of samples shaded, its mean as a line) with
    the averaging window shaded, the last few cycles (`zoom_span`) on the right, where single
    cycles show (time counted from the end of each run, so that runs of different length
    overlay). The stalls of each run (`drillstring.simulation.phases`) are bars along the
    bottom of the bit-speed panel and, for an operation of several phases, the whole-run panels
    shade its phases and mark its formation changes (`draw_phases`) and hatch the averaging
    windows of the phases that settled (`averaging_windows`). The legend sits above the
    panels, outside the data.

    Parameters
    ----------
    results
        One or more results of `drillstring.simulate` or `drillstring.solve` (e.g. the
        benchmark and the AST model at one operating point).

    Returns
    -------
    matplotlib.figure.Figure
        Rows (axial bit velocity [mm/s], bit speed [RPM], WOB [kN], TOB [kN m], surface
        torque [kN m]; with a controlled drive also top-drive speed [RPM] and motor torque
        [kN m]) of two panels (whole run, last cycles) against time [s]; write it with `save`.
    """
    channels = response_channels(results)
    fig, axes = plt.subplots(
        len(channels),
        2,
        figsize=(12, 2.25 * len(channels)),
        sharex="col",
        gridspec_kw={"width_ratios": (2.2, 1)},
        constrained_layout=True,
    )
    zoom = max(zoom_span(float(r.trajectory.t[-1]), r.measures.period) for r in results)
    for index, result in enumerate(results):
        tr = result.trajectory
        t = tr.t
        last = t >= t[-1] - zoom
        colour = MODEL_COLOURS.get(result.model.name)
        operation = result.operation_measures
        series = response_series(result)
        for row, (name, scale, _) in enumerate(channels):
            y = series[name] * scale
            draw_envelope(axes[row, 0], t, y, colour, label_of(result) if row == 0 else None)
            axes[row, 1].plot(t[last] - t[-1], y[last], lw=0.9, color=colour)
            for k, (start, end) in enumerate(averaging_windows(result)):
                label = WINDOW_LABEL if row == 0 and k == 0 else None
                draw_window(axes[row, 0], start, end, colour, label)
        stall_row = [name for name, _, _ in channels].index("bit_speed")
        rule = operation.rules
        draw_stalls(
            axes[stall_row, 0],
            operation.stalls,
            colour,
            f"{result.model.name}: stalls (bit < {rule.stall_speed / RPM:g} RPM for "
            f"> {rule.stall_time:g} s)",
            row=index,
        )
    phases = [p.phase for p in results[0].operation_measures.phases]
    if len(phases) > 1:  # an operation: the phases of the first run (one schedule for all)
        for row in range(len(channels)):
            draw_phases(axes[row, 0], phases, named=row == 0)
    for row, (_, _, label) in enumerate(channels):
        axes[row, 0].set_ylabel(label)
        for ax in axes[row]:
            ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("time t [s]  (whole run)")
    axes[-1, 1].set_xlabel("time before the end of each run, t − t_end [s]")
    axes[0, 0].set_title("whole run", loc="left", fontsize=10)
    axes[0, 1].set_title("last cycles", loc="left", fontsize=10)
    handles, labels = axes[0, 0].get_legend_handles_labels()  # (one window per run)
    for ax in axes[1:, 0]:  # and the other panels' entries (the stalls), each once
        for handle, text in zip(*ax.get_legend_handles_labels(), strict=True):
            if text not in labels:
                handles.append(handle)
                labels.append(text)
    wide = max(len(text) for text in labels) > LEGEND_COLUMN_CHARACTERS
    fig.legend(handles, labels, loc="outside upper left", fontsize=7.5, ncols=1 if wide else 2)
    return fig


def save(fig: Figure, path: str | Path) -> Path:
    """Write ``fig`` as PNG to ``path`` (creating its folder), whole or not at all
    (`drillstring.interrupt.write_whole`), and close it.

    Parameters
    ----------
    fig
        The figure.
    path
        The PNG file to write.

    Returns
    -------
    pathlib.Path
        The path written.
    """
    try:
        return interrupt.write_whole(path, lambda part: fig.savefig(part, dpi=130))
    finally:
        plt.close(fig)


def limit_cycle_arrival(t: np.ndarray, bit_speed: np.ndarray) -> float:
    """Time [s] at which the bit speed first swings by 90 % of its limit-cycle half-range (the
    range over the second half of the record) around its median there: the end of the growth
    of the oscillation (the statement of Fig. 7); nan without an oscillation."""
    keep = np.isfinite(bit_speed)
    t, w = t[keep], bit_speed[keep]
    tail = w[len(w) // 2 :]
    if tail.size < 2 or np.ptp(tail) <= 0:
        return math.nan
    reached = np.flatnonzero(np.abs(w - np.median(tail)) >= 0.45 * np.ptp(tail))
    return float(t[reached[0]]) if reached.size else math.nan
