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
    """95 % half-width of the efficiency (zero for datasets written without intervals)."""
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
    plateau: tuple[tuple[float, float], ...] = ()  #: (lead angle [deg], K_b [N/m]) as good
    failures: tuple[tuple[str, int], ...] = ()  #: (status, count) of the failed points

    @property
    def plateau_lead_angles(self) -> tuple[float, float] | None:
        """Range [deg] of the lead angles on the plateau."""
        if not self.plateau:
            return None
        leads = [lead for lead, _ in self.plateau]
        return min(leads), max(leads)


def best_designs(dataset: xr.Dataset) -> list[Design]:
    """Best design (highest efficiency among ok points) of every panel of a design dataset and
    its plateau (`plateau_mask`)."""
    current = (dataset.attrs["current_lead_angle"], dataset.attrs["current_K_b"])
    interval_all = _interval(dataset)
    designs = []
    for Omega0 in dataset["Omega0"].values:
        for inclination in dataset["inclination"].values:
            panel = dataset.sel(Omega0=Omega0, inclination=inclination)
            status = panel["status"].values
            ok = status == "ok"
            failures = tuple(sorted(Counter(str(s) for s in status[~ok]).items()))
            eff = np.where(ok, panel["efficiency"].values, np.nan)
            ci = np.where(
                ok, interval_all.sel(Omega0=Omega0, inclination=inclination).values, np.nan
            )
            here = panel.sel(lead_angle=current[0], K_b=current[1])
            current_eff = (
                float(here["efficiency"]) if str(here["status"].values) == "ok" else math.nan
            )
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
                    )
                )
                continue
            i, j = np.unravel_index(int(np.nanargmax(eff)), eff.shape)
            best = float(eff[i, j])
            lead, stiff = panel["lead_angle"].values, panel["K_b"].values
            rows, columns = np.nonzero(plateau_mask(eff, ci, (i, j)))
            plateau = tuple(
                (float(lead[a]), float(stiff[b])) for a, b in zip(rows, columns, strict=True)
            )
            designs.append(
                Design(
                    float(Omega0),
                    float(inclination),
                    float(lead[i]),
                    float(stiff[j]),
                    best,
                    float(panel["rop"].values[i, j]),
                    current_eff,
                    best / current_eff - 1.0,
                    int(ok.size - ok.sum()),
                    float(ci[i, j]),
                    plateau,
                    failures,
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
    plateau: tuple[tuple[float, float], ...] = ()  #: designs as robust within the error bars


def robust_design(dataset: xr.Dataset) -> RobustDesign:
    """The design that maximises the worst-case efficiency relative to each panel's best, among
    designs that are ok in every panel, and the designs as robust within the error bars (the
    same rule as `plateau_mask`, on the relative efficiency of each design's worst panel)."""
    ok = dataset["status"] == "ok"
    eff = dataset["efficiency"].where(ok)
    best = eff.max(dim=("lead_angle", "K_b"))
    relative = eff / best
    relative_ci = _interval(dataset).where(ok) / best
    everywhere = ok.all(dim=("Omega0", "inclination")).values
    ignored = int(everywhere.size - everywhere.sum())
    if not everywhere.any():
        return RobustDesign(None, None, math.nan, ignored)
    stacked = relative.stack(panel=("Omega0", "inclination")).transpose(
        "lead_angle", "K_b", "panel"
    )
    stacked_ci = relative_ci.stack(panel=("Omega0", "inclination")).transpose(
        "lead_angle", "K_b", "panel"
    )
    values = np.where(everywhere[..., None], stacked.values, np.nan)
    worst_panel = np.argmin(np.where(np.isfinite(values), values, np.inf), axis=-1)
    worst = np.take_along_axis(values, worst_panel[..., None], axis=-1)[..., 0]
    worst_ci = np.take_along_axis(stacked_ci.values, worst_panel[..., None], axis=-1)[..., 0]
    i, j = np.unravel_index(int(np.nanargmax(worst)), worst.shape)
    lead, stiff = dataset["lead_angle"].values, dataset["K_b"].values
    rows, columns = np.nonzero(plateau_mask(worst, worst_ci, (i, j)))
    plateau = tuple((float(lead[a]), float(stiff[b])) for a, b in zip(rows, columns, strict=True))
    return RobustDesign(float(lead[i]), float(stiff[j]), float(worst[i, j]), ignored, plateau)
