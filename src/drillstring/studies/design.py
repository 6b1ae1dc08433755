"""Optimum search on an AST design dataset: the best design of each panel, the set of designs
that are as good within their error bars (the plateau), and the robust design."""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass
from typing import Any

import numpy as np
import xarray as xr


def _interval(dataset: xr.Dataset) -> xr.DataArray:
    """95 % half-width of the efficiency: zero for datasets written without intervals and for a
    point whose interval is not available (too few effective samples): such a point does not
    widen a plateau."""
    if "efficiency_ci" in dataset:
        return dataset["efficiency_ci"].fillna(0.0)
    return xr.zeros_like(dataset["efficiency"])


def plateau_mask(
    efficiency: np.ndarray, interval: np.ndarray, best: tuple[int | np.integer[Any], ...]
) -> np.ndarray:
    """Designs as good as the best one ``best`` (an index) within the error bars: their 95 %
    interval overlaps the best's, eta + ci >= eta_best - ci_best (the combined interval), nan
    (failed) never."""
    threshold = efficiency[best] - interval[best]
    with np.errstate(invalid="ignore"):
        mask: np.ndarray = np.isfinite(efficiency) & (efficiency + interval >= threshold)
    return mask


#: the design variables a design dataset may have as dimensions (two of them)
DESIGN_VARIABLES = ("ast_position", "lead_angle", "K_b")
#: the panels of a design dataset
PANELS = ("Omega0", "inclination")


def design_dims(dataset: xr.Dataset) -> tuple[str, ...]:
    """The design variables of ``dataset``: its dimensions other than the panels, in order
    (lead_angle, K_b for the paper's study; ast_position and one of them for a rig's)."""
    return tuple(str(d) for d in dataset["status"].dims if d not in PANELS)


def current_design(dataset: xr.Dataset) -> dict[str, float]:
    """The current design [SI] of ``dataset``: ``current_<variable>`` of every design variable
    (those that are no dimension hold this value throughout)."""
    return {
        name: float(dataset.attrs[f"current_{name}"])
        for name in DESIGN_VARIABLES
        if f"current_{name}" in dataset.attrs
    }


@dataclass(frozen=True)
class Design:
    """Best design of one panel (Omega0 [rad/s], inclination [deg]) of a design study."""

    Omega0: float
    inclination: float
    lead_angle: float | None  #: [deg]; None when no point of the panel is ok
    K_b: float | None  #: [N/m]
    efficiency: float
    rop: float  #: [m/s]
    current_efficiency: float  #: of the current design (nan when it failed)
    gain: float  #: efficiency gain over the current design, best / current - 1
    ignored: int  #: failed points left out of the search
    efficiency_ci: float = math.nan  #: 95 % half-width of the best efficiency
    #: designs as good: values of the `dims`, e.g. (lead angle [deg], K_b [N/m])
    plateau: tuple[tuple[float, ...], ...] = ()
    failures: tuple[tuple[str, int], ...] = ()  #: (status, count) of the failed points
    ast_position: float | None = None  #: [m above the bit] (a rig's; None: no rig)
    dims: tuple[str, ...] = ("lead_angle", "K_b")  #: the design variables of the study

    @property
    def plateau_lead_angles(self) -> tuple[float, float] | None:
        """Range [deg] of the lead angles on the plateau (None: none, or no lead-angle axis)."""
        if not self.plateau or "lead_angle" not in self.dims:
            return None
        leads = [values[self.dims.index("lead_angle")] for values in self.plateau]
        return min(leads), max(leads)


def best_designs(dataset: xr.Dataset) -> list[Design]:
    """Best design (highest efficiency among ok points) of every panel of a design dataset and
    its plateau (`plateau_mask`), over its two design variables (`design_dims`)."""
    dims = design_dims(dataset)
    current = current_design(dataset)
    interval_all = _interval(dataset)
    designs = []
    for Omega0 in dataset["Omega0"].values:
        for inclination in dataset["inclination"].values:
            panel = dataset.sel(Omega0=Omega0, inclination=inclination).transpose(*dims)
            status = panel["status"].values
            ok = status == "ok"
            failures = tuple(sorted(Counter(str(s) for s in status[~ok]).items()))
            eff = np.where(ok, panel["efficiency"].values, np.nan)
            ci = np.where(
                ok,
                interval_all.sel(Omega0=Omega0, inclination=inclination).transpose(*dims).values,
                np.nan,
            )
            here = panel.sel({d: current[d] for d in dims})
            current_eff = (
                float(here["efficiency"]) if str(here["status"].values) == "ok" else math.nan
            )
            fixed = {k: v for k, v in current.items() if k not in dims}
            if not ok.any():
                designs.append(
                    Design(
                        float(Omega0),
                        float(inclination),
                        None,
                        None,
                        math.nan,
                        math.nan,
                        current_eff,
                        math.nan,
                        int(ok.size),
                        failures=failures,
                        dims=dims,
                    )
                )
                continue
            best_index = np.unravel_index(int(np.nanargmax(eff)), eff.shape)
            best = float(eff[best_index])
            axes = [panel[d].values for d in dims]
            chosen = {d: float(axes[k][best_index[k]]) for k, d in enumerate(dims)} | fixed
            plateau = tuple(
                tuple(float(axes[k][index[k]]) for k in range(len(dims)))
                for index in zip(*np.nonzero(plateau_mask(eff, ci, best_index)), strict=True)
            )
            designs.append(
                Design(
                    float(Omega0),
                    float(inclination),
                    chosen.get("lead_angle"),
                    chosen.get("K_b"),
                    best,
                    float(panel["rop"].values[best_index]),
                    current_eff,
                    best / current_eff - 1.0,
                    int(ok.size - ok.sum()),
                    float(ci[best_index]),
                    plateau,
                    failures,
                    chosen.get("ast_position"),
                    dims,
                )
            )
    return designs


@dataclass(frozen=True)
class RobustDesign:
    """The design that maximises the worst-case efficiency relative to each panel's best."""

    lead_angle: float | None  #: [deg]
    K_b: float | None  #: [N/m]
    worst_relative: float  #: min over panels of efficiency / panel's best efficiency
    ignored: int  #: designs left out because they failed in at least one panel
    #: designs as robust within the error bars: values of the `dims`
    plateau: tuple[tuple[float, ...], ...] = ()
    ast_position: float | None = None  #: [m above the bit] (a rig's; None: no rig)
    dims: tuple[str, ...] = ("lead_angle", "K_b")  #: the design variables of the study


def robust_design(dataset: xr.Dataset) -> RobustDesign:
    """The design that maximises the worst-case efficiency relative to each panel's best, among
    designs that are ok in every panel, and the designs as robust within the error bars (the
    same rule as `plateau_mask`, on the relative efficiency of each design's worst panel)."""
    dims = design_dims(dataset)
    fixed = {k: v for k, v in current_design(dataset).items() if k not in dims}
    ok = dataset["status"] == "ok"
    eff = dataset["efficiency"].where(ok)
    best = eff.max(dim=dims)
    relative = eff / best
    relative_ci = _interval(dataset).where(ok) / best
    everywhere = ok.all(dim=PANELS).transpose(*dims).values
    ignored = int(everywhere.size - everywhere.sum())
    if not everywhere.any():
        return RobustDesign(None, None, math.nan, ignored, dims=dims)
    stacked = relative.stack(panel=PANELS).transpose(*dims, "panel")
    stacked_ci = relative_ci.stack(panel=PANELS).transpose(*dims, "panel")
    values = np.where(everywhere[..., None], stacked.values, np.nan)
    worst_panel = np.argmin(np.where(np.isfinite(values), values, np.inf), axis=-1)
    worst = np.take_along_axis(values, worst_panel[..., None], axis=-1)[..., 0]
    worst_ci = np.take_along_axis(stacked_ci.values, worst_panel[..., None], axis=-1)[..., 0]
    best_index = np.unravel_index(int(np.nanargmax(worst)), worst.shape)
    axes = [dataset[d].values for d in dims]
    chosen = {d: float(axes[k][best_index[k]]) for k, d in enumerate(dims)} | fixed
    plateau = tuple(
        tuple(float(axes[k][index[k]]) for k in range(len(dims)))
        for index in zip(*np.nonzero(plateau_mask(worst, worst_ci, best_index)), strict=True)
    )
    return RobustDesign(
        chosen.get("lead_angle"),
        chosen.get("K_b"),
        float(worst[best_index]),
        ignored,
        plateau,
        chosen.get("ast_position"),
        dims,
    )
