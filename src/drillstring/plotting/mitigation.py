"""Figures of a mitigation study (`drillstring.studies.mitigation`, docs/studies.md): the maps of
the stick-slip severity per strategy over (Omega0, W0), and the strategies' means side by side."""

from __future__ import annotations

import math

import numpy as np
import xarray as xr
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from drillstring.physics.conditions import RPM
from drillstring.plotting.responses import plt
from drillstring.plotting.studies import FAILED_LABEL, FAILED_STYLE
from drillstring.studies import STRATEGY_LABELS, strategy_summaries

#: panels per row of the severity maps
COLUMNS = 3
#: colour map of the severity: light for smooth rotation, dark for stick-slip
SEVERITY_MAP = "magma_r"
#: the colour scale's upper end at least this severity (1: the bit just stops once a cycle)
SEVERITY_SCALE = 1.0


def _title(dataset: xr.Dataset) -> str:
    return f"rig {dataset.attrs['rig']}, {float(dataset.attrs['duration_s']):g} s per point"


def severity_maps(dataset: xr.Dataset) -> Figure:
    """The stick-slip severity (omega_max - omega_min) / (2 omega_mean) of the bit speed over
    Omega0 [RPM] x W0 [kN], one panel per strategy on one colour scale (0 to the largest
    severity, at least 1), each cell labelled with its value; failed points grey and hatched.

    Parameters
    ----------
    dataset
        A mitigation dataset (`drillstring.studies.mitigation`).

    Returns
    -------
    matplotlib.figure.Figure
        One panel per strategy; write it with `drillstring.plotting.responses.save`.
    """
    names = [str(s) for s in dataset["strategy"].values]
    rows = math.ceil(len(names) / COLUMNS)
    columns = min(COLUMNS, len(names))
    fig, axes = plt.subplots(
        rows,
        columns,
        figsize=(4.2 * columns + 1.2, 3.6 * rows + 0.6),
        sharex=True,
        sharey=True,
        squeeze=False,
        constrained_layout=True,
    )
    rpm = dataset["Omega0"].values / RPM
    kN = dataset["W0"].values / 1e3
    ok = dataset["status"] == "ok"
    severity = dataset["stick_slip_severity"].where(ok).transpose("strategy", "W0", "Omega0")
    finite = np.isfinite(severity.values)
    top = max(SEVERITY_SCALE, float(np.max(severity.values[finite])) if finite.any() else 0.0)
    norm = Normalize(0.0, top)
    mesh = None
    for k, ax in enumerate(axes.flat):
        if k >= len(names):
            ax.set_visible(False)
            continue
        values = severity.sel(strategy=names[k]).values
        failed = ~np.isfinite(values)
        if failed.any():
            ax.pcolormesh(rpm, kN, np.where(failed, 1.0, np.nan), shading="nearest", **FAILED_STYLE)
        mesh = ax.pcolormesh(rpm, kN, values, shading="nearest", cmap=SEVERITY_MAP, norm=norm)
        for i, w in enumerate(kN):
            for j, r in enumerate(rpm):
                if np.isfinite(values[i, j]):
                    dark = values[i, j] > 0.55 * top
                    ax.text(
                        r,
                        w,
                        f"{values[i, j]:.2f}",
                        ha="center",
                        va="center",
                        fontsize=7.5,
                        color="white" if dark else "black",
                    )
        ax.set_title(STRATEGY_LABELS.get(names[k], names[k]), fontsize=10)
        ax.set_xticks(rpm)
        ax.set_yticks(kN)
    for ax in axes[-1, :]:
        ax.set_xlabel("rotary speed Ω0 [RPM]")
    for ax in axes[:, 0]:
        ax.set_ylabel("weight on bit W0 [kN]")
    if mesh is not None:
        fig.colorbar(mesh, ax=axes, label="stick-slip severity (ω_max − ω_min) / (2 ω_mean)")
    if (~ok).any():
        fig.legend(
            handles=[Patch(label=FAILED_LABEL, **FAILED_STYLE)],
            loc="outside lower left",
            fontsize=8,
        )
    fig.suptitle(f"Stick-slip severity of the bit per strategy: {_title(dataset)}", fontsize=11)
    return fig


def has_operation(dataset: xr.Dataset) -> bool:
    """Whether a mitigation dataset's strategies went through an operation (a speed schedule or
    formations, `drillstring.studies.mitigation_study`)."""
    return any(dataset.attrs.get(key, "[]") != "[]" for key in ("speed_schedule", "formations"))


def strategy_bars(dataset: xr.Dataset) -> Figure:
    """The strategies side by side (`drillstring.studies.strategy_summaries`, means over each
    strategy's ok points): ROP [m/h], efficiency, stick-slip severity (the bar its mean, the
    line its largest value) and surface-torque range [kN m]; for a study over an operation
    (`has_operation`) also the largest surface torque over the runs [kN m] and the mean number
    of stalls (the line: their mean total length [s]).

    Parameters
    ----------
    dataset
        A mitigation dataset (`drillstring.studies.mitigation`).

    Returns
    -------
    matplotlib.figure.Figure
        Four (over an operation six) bar panels, one bar per strategy.
    """
    summaries = strategy_summaries(dataset)
    labels = [STRATEGY_LABELS.get(s.strategy, s.strategy) for s in summaries]
    y = np.arange(len(summaries))
    panels: tuple[tuple[str, list[float], list[float] | None], ...] = (
        ("mean ROP [m/h]", [3600 * s.rop for s in summaries], None),
        ("mean efficiency η", [s.efficiency for s in summaries], None),
        (
            "stick-slip severity (bar: mean, |: largest)",
            [s.severity for s in summaries],
            [s.severity_max for s in summaries],
        ),
        ("mean surface-torque range [kN m]", [s.torque_range / 1e3 for s in summaries], None),
    )
    operation = has_operation(dataset)
    if operation:  # the whole run's measures of the operation (theory §5.1)
        panels += (
            (
                "largest surface torque over the run [kN m]",
                [s.run_torque_peak / 1e3 for s in summaries],
                None,
            ),
            (
                "mean stalls per point (their mean length in all)",
                [s.stalls for s in summaries],
                None,
            ),
        )
    fig, axes = plt.subplots(
        1,
        len(panels),
        figsize=(3.75 * len(panels), 0.5 * len(summaries) + 2.2),
        sharey=True,
        layout="constrained",
    )
    colours = plt.get_cmap("tab10")(np.arange(len(summaries)) % 10)
    for ax, (title, values, largest) in zip(axes, panels, strict=True):
        ax.barh(y, values, color=colours)
        if largest is not None:
            ax.scatter(largest, y, marker="|", s=200, color="black", zorder=3)
        ax.set_title(title, fontsize=10)
        ax.grid(axis="x", alpha=0.3)
    if operation:  # each strategy's stalled time beside its bar
        most = max((s.stalls for s in summaries if math.isfinite(s.stalls)), default=0.0)
        axes[-1].set_xlim(0.0, 1.4 * most if most > 0 else 1.0)  # (room for the text)
        for k, summary in enumerate(summaries):
            axes[-1].annotate(
                f" {summary.stall_time:.3g} s",
                (summary.stalls, k),
                va="center",
                fontsize=8,
                annotation_clip=False,
            )
    axes[0].set_yticks(y, labels)
    axes[0].invert_yaxis()
    through = " through the same operation" if operation else ""
    fig.suptitle(f"Strategies over the grid{through}: {_title(dataset)}", fontsize=11)
    return fig
