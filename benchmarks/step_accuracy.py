"""Step-size convergence table behind `drillstring.numerics.integrator.default_dt`:
``python benchmarks/step_accuracy.py [--quick] [--out PATH]``.

For the headline cases (both models, W0 = 192 kN, 80 RPM, Theta = 0) and the corners of the
design range (AST: lead angle 10/70 deg x K_b 50/11133 kN/m x Theta 0/90 deg x Omega0 30/150 RPM
at the design study's W0 = 201 kN and Delta = 1; benchmark: Theta 0/90 deg x 30/150 RPM at the
same W0), each point runs at the steps h0, h0/2, h0/4 and h0/8, h0 = `accurate_dt` (20 steps per
natural time scale tau = min(shortest natural period, blade delay), the coarsest step a user may
give), every run for the same fixed duration with the same settings and initial state. ROP and
efficiency give the observed order p = log2((m(h/2) - m(h/4)) / (m(h/4) - m(h/8))) from the
three coarsest and the three finest steps, and, by Richardson extrapolation with the scheme's
order 2 (the midpoint rule's) from h0 and h0/8, the converged value m_inf and the error
constant C = |m(h0)/m_inf - 1| / (h0/tau)^2 of |m(dt)/m_inf - 1| = C (dt/tau)^2 (`analyse`).
Irregular motion has a statistical interval: the 95 % half-widths are reported next to the
discretisation difference m(h0) - m(h0/8), and where the interval is the larger the
statistical error dominates and C is only bounded (by the difference plus the interval).

Writes benchmarks/step_accuracy.json and benchmarks/step_accuracy.md (docs/theory.md §4 quotes
the table). Takes about 2 minutes of one core (``--quick``: the two headline cases only).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from itertools import product
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import drillstring as ds  # noqa: E402
from drillstring.numerics.integrator import accurate_dt, natural_time_scale  # noqa: E402
from drillstring.physics.conditions import RPM  # noqa: E402
from drillstring.physics.models import stiffest_frequency  # noqa: E402

#: fixed duration of every run [s] (identical settings at every step, so that the averages
#: cover the same simulated time)
DURATION = 1000.0
#: step levels h0 / 2^k
LEVELS = (1, 2, 4, 8)
MEASURES = ("rop", "efficiency")


def old_default_dt(model: Any) -> float:
    """The default step before this table: 1/400 of the shortest natural period, at most 2e-4 s."""
    return min(2e-4, 2.0 * math.pi / stiffest_frequency(model) / 400)


def points(quick: bool) -> list[dict[str, Any]]:
    """The operating points of the table: (label, model, scenario fields in SI units)."""
    table = [
        {"label": "benchmark headline", "model": "benchmark", "scenario": {}},
        {"label": "AST headline", "model": "ast", "scenario": {}},
    ]
    if quick:
        return table
    for theta, rpm in product((0.0, 90.0), (30.0, 150.0)):
        table.append(
            {
                "label": f"benchmark Theta {theta:g} {rpm:g} RPM",
                "model": "benchmark",
                "scenario": {"W0": 201e3, "Omega0": rpm * RPM, "inclination": theta},
            }
        )
    for lead, K_b, theta, rpm in product((10.0, 70.0), (50e3, 11133e3), (0.0, 90.0), (30.0, 150.0)):
        table.append(
            {
                "label": f"AST {lead:g} deg {K_b / 1e3:g} kN/m Theta {theta:g} {rpm:g} RPM",
                "model": "ast",
                "scenario": {
                    "W0": 201e3,
                    "Omega0": rpm * RPM,
                    "inclination": theta,
                    "Delta": 1.0,
                    "lead_angle": lead,
                    "K_b": K_b,
                },
            }
        )
    return table


def run(problem_of: Any, dt: float, duration: float | None) -> dict[str, Any]:
    """One run at step ``dt`` [s]: its measures, intervals, status and cost."""
    start = time.perf_counter()
    stop = ds.StoppingRule(duration=duration)
    result = ds.solve(problem_of(stop), settings={"dt": dt})
    m = result.measures
    return {
        "dt_s": dt,
        "status": result.status,
        "motion": m.motion,
        "rop": m.rop,
        "efficiency": m.efficiency,
        "rop_ci": m.rop_ci,
        "efficiency_ci": m.efficiency_ci,
        "duration_s": result.duration,
        "steps": round(result.duration / dt),
        "wall_s": time.perf_counter() - start,
    }


def richardson(values: list[float]) -> tuple[float, float]:
    """Observed order p and extrapolated value of three values at h, h/2, h/4 (p = nan and the
    finest value when the differences do not shrink monotonically)."""
    d1, d2 = values[0] - values[1], values[1] - values[2]
    if d2 == 0.0 or d1 / d2 <= 1.0:
        return math.nan, values[2]
    p = math.log2(d1 / d2)
    return p, values[2] - d2 / (2.0**p - 1.0)


def analyse(point: dict[str, Any], runs: list[dict[str, Any]], tau: float) -> dict[str, Any]:
    """Observed orders and error constant of one point. The constant is the Richardson estimate
    with the scheme's order 2 from the coarsest and the finest step: m_inf = m(h8) + (m(h8) -
    m(h0)) / ((h0/h8)^2 - 1), C = |m(h0)/m_inf - 1| / (h0/tau)^2. It is measured where the
    difference m(h0) - m(h8) exceeds its combined 95 % interval; elsewhere the statistical error
    dominates and C is only bounded, by the difference plus the interval."""
    out: dict[str, Any] = {**point, "tau_s": tau, "runs": runs}
    ratio = (runs[0]["dt_s"] / runs[-1]["dt_s"]) ** 2
    h0 = runs[0]["dt_s"] / tau
    for key in MEASURES:
        values = [r[key] for r in runs]
        p_coarse, _ = richardson(values[:3])
        p_fine, _ = richardson(values[1:])
        ci = [r[f"{key}_ci"] / abs(r[key]) if r[key] else math.inf for r in runs]
        combined = math.hypot(ci[0], ci[-1])  # interval of m(h0) - m(h0/8)
        difference = abs(values[0] / values[-1] - 1.0)
        extrapolated = values[-1] + (values[-1] - values[0]) / (ratio - 1.0)
        measured = difference > combined
        bound = difference if measured else difference + combined
        out[key] = {
            "order_coarse": p_coarse,
            "order_fine": p_fine,
            "rel_ci": ci,
            "difference_h0_vs_finest": difference,
            "combined_ci": combined,
            "extrapolated": extrapolated,
            "rel_error": [abs(v / extrapolated - 1.0) for v in values],
            "measured": measured,
            "error_constant": bound * ratio / (ratio - 1.0) / h0**2,
        }
    return out


def markdown(rows: list[dict[str, Any]]) -> str:
    """The table of docs/theory.md §4: per point tau, the motion at the finest step, per
    measure the observed order p (finest triple) and the error constant C (or its bound, in
    brackets, where the statistical error dominates), and the difference between h0 and h0/8
    next to its combined 95 % interval."""
    lines = [
        "| point | tau [s] | motion | p ROP | p eff | C ROP | C eff | "
        "ROP: h0 vs h0/8 (95 % CI) | eff: h0 vs h0/8 (95 % CI) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]

    def constant(entry: dict[str, Any]) -> str:
        value = f"{entry['error_constant']:.2f}"
        return value if entry["measured"] else f"(< {value})"

    def order(entry: dict[str, Any]) -> str:
        p = (entry["order_coarse"], entry["order_fine"])
        return " / ".join("-" if math.isnan(x) else f"{x:.1f}" for x in p)

    for row in rows:
        rop, eff = row["rop"], row["efficiency"]
        lines.append(
            f"| {row['label']} | {row['tau_s']:.3g} | {row['runs'][-1]['motion']} | "
            f"{order(rop)} | {order(eff)} | {constant(rop)} | {constant(eff)} | "
            f"{rop['difference_h0_vs_finest']:.3%} ({rop['combined_ci']:.3%}) | "
            f"{eff['difference_h0_vs_finest']:.3%} ({eff['combined_ci']:.3%}) |"
        )
    measured = [
        (row[key]["error_constant"], row["label"], key)
        for row in rows
        for key in MEASURES
        if row[key]["measured"]
    ]
    if measured:
        worst = max(measured)
        lines.append(
            f"\nWorst measured error constant: C = {worst[0]:.2f} ({worst[2]}, {worst[1]})."
        )
    return "\n".join(lines) + "\n"


def headline_timing(repeats: int = 3) -> list[dict[str, Any]]:
    """One settled headline point per model (default stopping rule), side by side in one
    process: the old default step min(2e-4 s, 2 pi/omega_max / 400) (`old_default_dt`) given
    explicitly, the new default step and a reference at 5e-5 s; steps, wall and process time
    (fastest of ``repeats``) and ROP and efficiency against the reference (for the AST's
    irregular motion with the 95 % intervals, which dominate there)."""
    rows = []
    for name in ("benchmark", "ast"):
        problem = ds.Problem(model=name)
        old_dt = old_default_dt(problem.build())
        cases = {"old default": {"dt": old_dt}, "new default": {}, "reference 5e-5 s": {"dt": 5e-5}}
        out: dict[str, Any] = {"model": name}
        for label, settings in cases.items():
            best = (math.inf, math.inf)
            for _ in range(repeats if "reference" not in label else 1):
                wall, cpu = time.perf_counter(), time.process_time()
                result = ds.solve(problem, settings=settings)
                best = min(best, (time.perf_counter() - wall, time.process_time() - cpu))
            m = result.measures
            out[label] = {
                "dt_s": result.dt,
                "steps": round(result.duration / result.dt),
                "duration_s": result.duration,
                "wall_s": best[0],
                "process_s": best[1],
                "rop": m.rop,
                "efficiency": m.efficiency,
                "rop_ci": m.rop_ci,
                "efficiency_ci": m.efficiency_ci,
                "status": result.status,
                "motion": m.motion,
            }
        reference = out["reference 5e-5 s"]
        for label in ("old default", "new default"):
            for key in MEASURES:
                out[label][f"{key}_rel_error"] = out[label][key] / reference[key] - 1.0
        old, new = out["old default"], out["new default"]
        out["step_ratio"] = old["steps"] / new["steps"]
        out["wall_ratio"] = old["wall_s"] / new["wall_s"]
        out["process_ratio"] = old["process_s"] / new["process_s"]
        rows.append(out)
        print(json.dumps(out, indent=1), flush=True)
    return rows


def strict(value: Any) -> Any:
    """``value`` with every NaN and infinity replaced by None (strict JSON)."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: strict(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [strict(v) for v in value]
    return value


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="the two headline cases only")
    parser.add_argument(
        "--timing", action="store_true", help="only the side-by-side headline timing"
    )
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "step_accuracy.json")
    args = parser.parse_args(argv)
    if args.timing:
        timing = headline_timing()
        args.out.with_name("step_timing.json").write_text(
            json.dumps(strict(timing), indent=1) + "\n"
        )
        return 0
    rows = []
    for point in points(args.quick):

        def problem_of(stop: Any, point: dict[str, Any] = point) -> Any:
            return ds.Problem(
                model=point["model"], scenario=ds.Scenario(**point["scenario"]), stop=stop
            )

        model = problem_of(ds.StoppingRule()).build()
        tau = natural_time_scale(model)
        h0 = accurate_dt(model)
        runs = [run(problem_of, h0 / k, DURATION) for k in LEVELS]
        row = analyse(point, runs, tau)
        rows.append(row)
        print(
            f"{point['label']}: {runs[-1]['motion']}, C = "
            f"{row['rop'].get('error_constant', math.nan):.3g} / "
            f"{row['efficiency'].get('error_constant', math.nan):.3g}, "
            f"{sum(r['wall_s'] for r in runs):.1f} s",
            flush=True,
        )
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(strict({"levels": LEVELS, "points": rows}), indent=1) + "\n")
    args.out.with_suffix(".md").write_text(markdown(rows))
    print(markdown(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
