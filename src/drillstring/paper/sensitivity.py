"""Sensitivity of the two statements the model does not reproduce (Fig. 11 amplitude ratio,
Fig. 13 best lead angle) to the parameters the paper does not print: the blade count n (with
n a eps zeta, n eps a^2 and W_f fixed, so that Table 1 stays the same and only the time between
two blades 2 pi/(n Omega0) changes), the stabilizer friction coefficient mu_w and the BHA mass
M_BHA (both enter only through the stabilizer friction, so only at Theta > 0)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from drillstring.physics.conditions import RPM
from drillstring.physics.parameters import Parameters, load_parameters
from drillstring.simulation.runner import SimulationResult, simulate
from drillstring.studies.execution import parallel_map

#: parameter -> values tried (the paper's silence, docs/theory.md §6)
VARIED: dict[str, tuple[float, ...]] = {
    "n": (4, 5, 7, 8),
    "mu_w": (0.2, 0.4),
    "M_BHA": (10e3, 30e3),
}
#: lead angles compared at 120 RPM (the paper's ~30 deg against the model's 40 deg) [deg]
LEAD_ANGLES = (30.0, 40.0)
#: spring stiffness of the comparison [N/m] (in the design grid; the plateau holds it)
LEAD_K_B = 500e3


def varied(params: Parameters, name: str, value: float) -> Parameters:
    """``params`` with ``name`` set to ``value``; n keeps the Table 1 groups fixed."""
    if name != "n":
        return params.with_values(**{name: value})
    scale = params.n / value
    return params.with_values(
        n=int(value), a_eps_zeta=params.a_eps_zeta * scale, eps_a2=params.eps_a2 * scale
    )


@dataclass(frozen=True)
class SensitivityRow:
    """One row of the sensitivity study: the Fig. 11 amplitude ratio, the Fig. 13 efficiencies
    per lead angle and the headline ROPs recomputed with one parameter the paper does not print
    (n, mu_w or M_BHA, `VARIED`) set to ``value``, or the baseline, at one inclination Theta."""

    parameter: str  #: "baseline", "n", "mu_w" or "M_BHA"
    value: float
    inclination: float  #: [deg]
    amplitude_ratio: float  #: axial bit velocity range AST / benchmark over the windows [-]
    statuses: tuple[str, ...]  #: of the Fig. 11, Fig. 13 and headline runs
    efficiency: tuple[tuple[float, float], ...]  #: (eta, 95 % half-width) per LEAD_ANGLES
    headline: tuple[float, float]  #: (benchmark, AST) ROP at 192 kN, 80 RPM, Theta [m/s]

    @property
    def best_lead_angle(self) -> float:
        return LEAD_ANGLES[max(range(len(LEAD_ANGLES)), key=lambda i: self.efficiency[i][0])]

    @property
    def within_error_bars(self) -> bool:
        """The two lead angles' efficiencies overlap within their 95 % intervals."""
        (a, ha), (b, hb) = self.efficiency
        return abs(a - b) <= ha + hb


def _range(result: SimulationResult) -> float:
    return result.measures.axial_speed_max - result.measures.axial_speed_min


def sensitivity_row(
    params: Parameters, parameter: str, value: float, inclination: float, max_duration: float
) -> SensitivityRow:
    """Fig. 11 (171 kN, 80 RPM, Delta = 1), Fig. 13 (192 kN, 120 RPM, K_b = LEAD_K_B) and
    headline (192 kN, 80 RPM) measures for one parameter choice at one inclination [deg]."""
    common: dict[str, Any] = dict(
        inclination=inclination, Delta=1.0, params=params, max_duration=max_duration
    )
    bench = simulate("benchmark", W0=171e3, Omega0=80 * RPM, **common)
    ast = simulate("ast", W0=171e3, Omega0=80 * RPM, **common)
    leads = [
        simulate("ast", W0=192e3, Omega0=120 * RPM, lead_angle=lead, K_b=LEAD_K_B, **common)
        for lead in LEAD_ANGLES
    ]
    headline = [
        simulate(model, W0=192e3, Omega0=80 * RPM, **common) for model in ("benchmark", "ast")
    ]
    return SensitivityRow(
        parameter,
        value,
        inclination,
        _range(ast) / _range(bench),
        tuple(r.status for r in (bench, ast, *leads, *headline)),
        tuple((r.efficiency, r.measures.efficiency_ci) for r in leads),
        (headline[0].rop, headline[1].rop),
    )


def sensitivity(
    params: Parameters | None = None, max_duration: float = 1500.0, jobs: int | None = None
) -> list[SensitivityRow]:
    """The baseline (Theta = 0 and 90 deg), each n at Theta = 0 and each mu_w and M_BHA at
    Theta = 90 deg (where the stabilizer friction acts); the rows run on ``jobs`` local worker
    processes (`drillstring.studies.execution.parallel_map`; default: all cores)."""
    params = params if params is not None else load_parameters()
    rows: list[tuple[Any, ...]] = [
        (params, "baseline", 0.0, inclination, max_duration) for inclination in (0.0, 90.0)
    ]
    for name, values in VARIED.items():
        inclination = 0.0 if name == "n" else 90.0
        rows += [
            (varied(params, name, value), name, value, inclination, max_duration)
            for value in values
        ]
    return parallel_map(sensitivity_row, rows, jobs)
