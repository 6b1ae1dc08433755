"""Optimum search on an AST design dataset: the best design of each panel and the robust design."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import xarray as xr





# ------------------------------------------------------------------------------------------
# Optimum search on a design dataset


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


def best_designs(dataset: xr.Dataset) -> list[Design]:
    """Best design (highest efficiency among ok points) of every panel of a design dataset."""
    current = (dataset.attrs["current_lead_angle"], dataset.attrs["current_K_b"])
    designs = []
    for Omega0 in dataset["Omega0"].values:
        for inclination in dataset["inclination"].values:
            panel = dataset.sel(Omega0=Omega0, inclination=inclination)
            ok = (panel["status"] == "ok").values
            eff = np.where(ok, panel["efficiency"].values, np.nan)
            here = panel.sel(lead_angle=current[0], K_b=current[1])
            current_eff = float(here["efficiency"]) if str(here["status"].values) == "ok" \
                else math.nan
            if not ok.any():
                designs.append(Design(float(Omega0), float(inclination), None, None, math.nan,
                                      math.nan, current_eff, math.nan, int(ok.size)))
                continue
            i, j = np.unravel_index(int(np.nanargmax(eff)), eff.shape)
            best = float(eff[i, j])
            designs.append(Design(
                float(Omega0), float(inclination), float(panel["lead_angle"][i]),
                float(panel["K_b"][j]), best, float(panel["rop"].values[i, j]), current_eff,
                best / current_eff - 1.0, int(ok.size - ok.sum())))
    return designs


@dataclass(frozen=True)
class RobustDesign:
    """The design that maximises the worst-case efficiency relative to each panel's best."""

    lead_angle: float | None  #: [deg]
    K_b: float | None  #: [N/m]
    worst_relative: float  #: min over panels of efficiency / panel's best efficiency
    ignored: int  #: designs left out because they failed in at least one panel


def robust_design(dataset: xr.Dataset) -> RobustDesign:
    """The design that maximises the worst-case efficiency relative to each panel's best, among
    designs that are ok in every panel."""
    ok = dataset["status"] == "ok"
    eff = dataset["efficiency"].where(ok)
    relative = eff / eff.max(dim=("lead_angle", "K_b"))
    everywhere = ok.all(dim=("Omega0", "inclination")).values
    worst = relative.min(dim=("Omega0", "inclination")).values
    ignored = int(everywhere.size - everywhere.sum())
    if not everywhere.any():
        return RobustDesign(None, None, math.nan, ignored)
    worst = np.where(everywhere, worst, -np.inf)
    i, j = np.unravel_index(int(np.argmax(worst)), worst.shape)
    return RobustDesign(float(dataset["lead_angle"][i]), float(dataset["K_b"][j]),
                        float(worst[i, j]), ignored)
