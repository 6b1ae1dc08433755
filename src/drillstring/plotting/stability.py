"""Figure of a stability map: growth rate of the rightmost root over (Omega0, W0), the stability
boundary (zero contour), and optionally simulated measures of a sweep at the same conditions."""

from __future__ import annotations

import numpy as np
import xarray as xr
from matplotlib.artist import Artist
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from drillstring.errors import InputError
from drillstring.physics.conditions import RPM
from drillstring.plotting.responses import plt
from drillstring.stability.maps import map_classes
from drillstring.stability.spectrum import MARGINAL_RTOL, STABILITY_CLASSES, class_counts
from drillstring.studies import CASES

#: legend text of the marginal class
MARGINAL_TEXT = f"|Re s| ≤ {MARGINAL_RTOL:g} |s|"

#: measures of a sweep dataset that can be drawn over a map
OVERLAYS = ("stick_fraction", "rop")


def _case_name(model: str, Delta: float) -> str | None:
    """The sweep case (`drillstring.studies.CASES`) of a map's model and Delta."""
    for name, (case_model, case_delta) in CASES.items():
        if case_model == model and (model == "benchmark" or case_delta == Delta):
            return name
    return None


def overlay_points(
    sweep: xr.Dataset, variable: str, stability: xr.Dataset
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(W0 [N], Omega0 [rad/s], value) of every finite, status "ok" ``variable`` point of a
    sweep dataset (`drillstring.studies.sweep`: variables ``<variable>_vs_W0`` / ``_vs_Omega0``
    at the fixed other coordinate, or any variable over both W0 and Omega0) at the map's
    inclination and model/Delta case."""
    attrs = stability.attrs
    return overlay_values(
        sweep, variable, str(attrs["model"]), float(attrs["Delta"]), float(attrs["inclination_deg"])
    )


def overlay_values(
    sweep: xr.Dataset, variable: str, model: str, Delta: float, inclination: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """`overlay_points` of a map of ``model`` at ``Delta`` [-] and ``inclination`` [deg], known
    before the map is computed (so that the command checks ``--overlay`` before any work);
    `InputError` if the sweep has no such points, or a variable outside `OVERLAYS`."""
    if variable not in OVERLAYS:
        raise InputError(
            f"overlay variable = {variable!r} is invalid: choose from {', '.join(OVERLAYS)}"
        )
    case = _case_name(model, Delta)
    W0s, Omega0s, values = [], [], []
    for key, data in sweep.data_vars.items():
        name = str(key)
        if not (name == variable or name.startswith(variable + "_vs_")):
            continue
        status = "status" + name[len(variable) :]
        if status in sweep:  # only points whose simulation succeeded
            data = data.where(sweep[status] == "ok")
        if "inclination" in data.dims:
            if not np.any(np.isclose(data["inclination"].values, inclination)):
                continue
            data = data.sel(inclination=inclination, method="nearest")
        if "case" in data.dims:
            if case not in data["case"].values:
                continue
            data = data.sel(case=case)
        if not set(data.dims) <= {"W0", "Omega0"}:
            continue
        if "W0" not in data.dims:
            data = data.expand_dims(W0=[float(sweep.attrs["W0_fixed"])])
        if "Omega0" not in data.dims:
            data = data.expand_dims(Omega0=[float(sweep.attrs["Omega0_fixed"])])
        data = data.transpose("W0", "Omega0")
        W, Omega = np.meshgrid(data["W0"].values, data["Omega0"].values, indexing="ij")
        keep = np.isfinite(data.values)
        W0s.append(W[keep])
        Omega0s.append(Omega[keep])
        values.append(data.values[keep])
    if not values:
        raise InputError(
            f"the overlay dataset has no '{variable}' over W0 or Omega0 at "
            f"inclination {inclination:g} deg for case {case}"
        )
    return np.concatenate(W0s), np.concatenate(Omega0s), np.concatenate(values)


def growth_rate_map(
    stability: xr.Dataset, sweep: xr.Dataset | None = None, overlay: str = "stick_fraction"
) -> Figure:
    """Coloured map of the growth rate Re s [1/s] of the rightmost root over Omega0 [RPM] and
    W0 [kN] with the stability boundary Re s = 0; ``sweep`` adds the simulated ``overlay``
    measure (stick fraction or ROP) as coloured markers at its points.

    Parameters
    ----------
    stability
        A stability map (`drillstring.stability.maps.stability_map`).
    sweep
        A sweep dataset at the same inclination to overlay (None: none).
    overlay
        The measure of ``sweep`` to show: "stick_fraction" [-] or "rop" [m/h on the figure].

    Returns
    -------
    matplotlib.figure.Figure
        The map on a diverging colour scale centred on zero, with the labelled boundary.
    """
    rpm = stability["Omega0"].values / RPM
    wob = stability["W0"].values / 1e3
    growth = stability["growth_rate"].values
    fig, ax = plt.subplots(figsize=(8, 6), constrained_layout=True)
    low, high = float(np.nanmin(growth)), float(np.nanmax(growth))
    limit = max(abs(low), abs(high)) or 1.0
    norm = Normalize(-limit, limit)  # white at Re s = 0, red unstable, blue stable
    mesh: ScalarMappable  # a colour mesh over a grid, coloured markers otherwise
    if rpm.size > 1 and wob.size > 1:
        mesh = ax.pcolormesh(rpm, wob, growth, shading="nearest", cmap="RdBu_r", norm=norm)
        classes = map_classes(stability)
        counts = class_counts(classes)
        if counts["marginal"]:  # hatched: within the growth rate's tolerance of zero
            ax.contourf(
                rpm,
                wob,
                (classes == "marginal").astype(float),
                levels=[0.5, 1.5],
                colors="none",
                hatches=["...."],
            )
        handles: list[Artist] = []
        if counts["marginal"]:
            handles.append(
                Patch(facecolor="none", hatch="....", label=f"marginal: {MARGINAL_TEXT}")
            )
        if counts["unstable"] and counts["unstable"] < classes.size:
            # the boundary of the unstable class (its roots beyond the marginal tolerance)
            ax.contour(
                rpm,
                wob,
                (classes == "unstable").astype(float),
                levels=[0.5],
                colors="k",
                linewidths=1.6,
            )
            handles.append(Line2D([], [], color="k", lw=1.6, label="stability boundary (Re s = 0)"))
        if handles:
            fig.legend(handles=handles, loc="outside lower center", ncols=2, fontsize=8)
        if not (counts["unstable"] and counts["unstable"] < classes.size):
            everywhere = [name for name in STABILITY_CLASSES if counts[name]]
            ax.text(
                0.02,
                0.02,
                "no stability boundary in this range: steady drilling is "
                + " or ".join(everywhere)
                + " everywhere",
                transform=ax.transAxes,
                fontsize=8,
                bbox={"facecolor": "white", "alpha": 0.8, "lw": 0},
            )
    else:
        rpm_points, wob_points = np.meshgrid(rpm, wob)
        mesh = ax.scatter(rpm_points, wob_points, c=growth, cmap="RdBu_r", norm=norm, s=80)
    fig.colorbar(mesh, ax=ax, label="growth rate Re s of the rightmost root [1/s]")
    if sweep is not None:
        W0, Omega0, values = overlay_points(sweep, overlay, stability)
        scale = 1e3 if overlay == "rop" else 1.0
        dots = ax.scatter(
            Omega0 / RPM,
            W0 / 1e3,
            c=values * scale,
            cmap="viridis",
            s=45,
            edgecolors="k",
            linewidths=0.6,
            zorder=3,
        )
        fig.colorbar(
            dots,
            ax=ax,
            label=(
                "simulated stick fraction [-]"
                if overlay == "stick_fraction"
                else "simulated ROP [mm/s]"
            ),
        )
    attrs = stability.attrs
    title = f"{attrs['model']}, Θ = {float(attrs['inclination_deg']):g}°"
    if attrs["model"] == "ast":
        title += (
            f", Δ = {float(attrs['Delta']):g}, β = {float(attrs['lead_angle_deg']):g}°, "
            f"K_b = {float(attrs['spring_stiffness_N_per_m']) / 1e3:g} kN/m"
        )
    ax.set_title("linear stability of steady drilling: " + title, fontsize=10)
    ax.set_xlabel("top-drive speed Ω0 [RPM]")
    ax.set_ylabel("weight on bit W0 [kN]")
    return fig
