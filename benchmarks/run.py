"""The benchmark suite: ``python benchmarks/run.py [--quick] [--out PATH]``.

Methods are compared through one door, `drillstring.solve(problem, method=...)`. Measures, in
one run on one machine: kernel time per step for each model; wall time per operating point; the
speed-up of the default method "moreau" over "moreau-python", the same kernel source run by the
Python interpreter without compiling it (per step), and over "regularised", the regularised model
integrated by solve_ivp's LSODA, at matched 1 % accuracy (per operating point); a profile of the
kernel step; peak memory against simulated duration; stop-when-settled against long
fixed-duration runs; the default AST design study; the cost of the first simulation in a fresh
process with a warm and a cold compilation cache. Ratios are the result; absolute times are for
context. ``--quick`` makes every measurement small (minutes).

Results go to benchmarks/out/results.json (ignored by git) unless ``--out`` says otherwise; the
tracked benchmarks/results.json is written only when named, and never by ``--quick``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import time
import tracemalloc
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.profile_kernel import profile  # noqa: E402
from drillstring import (__version__, Problem, Scenario, SimulationResult,  # noqa: E402
                         StoppingRule, simulate, solve)
from drillstring.numerics.integrator import Integrator  # noqa: E402
from drillstring.physics.conditions import RPM  # noqa: E402
from drillstring.physics.nominal import initial_state, nominal_solution  # noqa: E402
from drillstring.simulation import runner as simulation  # noqa: E402
from drillstring.simulation.analysis import Measures  # noqa: E402
from drillstring.simulation.problem import MAX_DURATION  # noqa: E402

TRACKED_RESULTS = ROOT / "benchmarks" / "results.json"
DEFAULT_OUT = ROOT / "benchmarks" / "out" / "results.json"


@dataclass(frozen=True)
class Case:
    """An operating point: a model and its scenario (keyword arguments of `Scenario`)."""

    model: str
    inputs: dict[str, float] = field(default_factory=dict)

    def problem(self, duration: float | None = None,
                max_duration: float = MAX_DURATION) -> Problem:
        return Problem(self.model, Scenario(**self.inputs),
                       stop=StoppingRule(duration=duration, max_duration=max_duration))

    def simulate(self, duration: float | None = None, method: str = "moreau",
                 **options: Any) -> SimulationResult:
        """`drillstring.solve` of this point with ``method`` (stop when settled, or after
        ``duration`` [s])."""
        return solve(self.problem(duration), method, **options)

    def integrator(self) -> Integrator:
        """The default method's stepper at t = 0 (for the kernel's per-step profile)."""
        model = self.problem().build()
        nominal = nominal_solution(model)
        return Integrator(model, nominal, *initial_state(model, nominal))


DESIGN_POINT = {"W0": 201e3, "Omega0": 50 * RPM, "inclination": 45.0, "Delta": 1.0}
CASES = {
    "benchmark headline": Case("benchmark"),
    "AST headline": Case("ast"),
    "AST lead 10 deg": Case("ast", {**DESIGN_POINT, "lead_angle": 10.0}),
}
#: cases of the regularised baseline (the issue's headline case and design-study point)
REGULARISED_CASES = ("benchmark headline", "AST lead 10 deg")
#: design-study sample for stop-when-settled vs fixed duration: (lead angle, K_b, RPM)
DESIGN_SAMPLE = ((10.0, 1522.5e3, 50), (30.0, 50e3, 50), (45.0, 1522.5e3, 50),
                 (70.0, 11133e3, 50), (10.0, 1522.5e3, 120), (30.0, 50e3, 120),
                 (45.0, 1522.5e3, 120), (70.0, 11133e3, 120))


@dataclass(frozen=True)
class Sizes:
    """How much each measurement does."""

    warmup: float  #: simulated seconds before timing the kernel [s]
    kernel_seconds: float  #: simulated seconds per timed kernel chunk [s]
    repeats: int  #: best of this many (kernel chunks, operating points)
    plain_steps: int
    regularised_duration: float  #: fixed simulated span of the regularised comparison [s]
    regularised_budget: float  #: wall-time budget of the tightening per case [s]
    memory_durations: tuple[float, ...]
    fixed_duration: float  #: the long fixed-duration run of the settling check [s]
    unsettled_duration: float  #: run length of the analysis-cost check [s]
    design_sample: tuple[tuple[float, float, float], ...]
    full_design_study: bool


FULL = Sizes(warmup=30.0, kernel_seconds=2.0, repeats=10, plain_steps=20000,
             regularised_duration=100.0, regularised_budget=600.0,
             memory_durations=(100.0, 300.0, 1000.0), fixed_duration=1000.0,
             unsettled_duration=600.0,
             design_sample=DESIGN_SAMPLE, full_design_study=True)
QUICK = Sizes(warmup=10.0, kernel_seconds=1.0, repeats=3, plain_steps=2000,
              regularised_duration=30.0, regularised_budget=60.0,
              memory_durations=(50.0, 100.0, 200.0), fixed_duration=300.0,
              unsettled_duration=100.0,
              design_sample=DESIGN_SAMPLE[:1] + DESIGN_SAMPLE[4:5], full_design_study=False)


def log(text: str) -> None:
    print(text, file=sys.stderr, flush=True)


def relative_difference(a: float, b: float) -> float:
    return abs(a / b - 1.0)


# ------------------------------------------------------------------------------------------
# measurements


def kernel_and_plain(sizes: Sizes) -> dict[str, Any]:
    """Kernel ns/step and its profile (past the transient), and the "moreau-python" method per
    step, both solved through `drillstring.solve` over the same ``plain_steps`` steps, with the
    deviation of its trajectory from the default method's."""
    out = {}
    for name, case in CASES.items():
        log(f"kernel: {name}")
        integrator = case.integrator()
        integrator.advance(sizes.warmup)
        parts = profile(integrator, sizes.kernel_seconds, sizes.repeats)
        duration = sizes.plain_steps * integrator.dt
        reference = case.simulate(duration=duration)
        plain = case.simulate(duration=duration, method="moreau-python")
        plain_ns = plain.wall_time / plain.counters["steps"] * 1e9
        rows, kernel_rows = plain.trajectory.records, reference.trajectory.records
        scale = np.max(np.abs(kernel_rows), axis=0)
        error = np.abs(rows - kernel_rows) / np.where(scale > 0, scale, 1.0)
        out[name] = {**parts, "dt_s": integrator.dt, "plain_ns_per_step": plain_ns,
                     "plain_steps": plain.counters["steps"],
                     "plain_over_kernel": plain_ns / parts["kernel_ns_per_step"],
                     "plain_max_relative_deviation": float(np.nanmax(error))}
    return out


def operating_points(sizes: Sizes) -> dict[str, Any]:
    """Wall time of `simulate` (stop when settled) after warm-up, best of ``repeats``, and the
    share of it outside `Integrator.advance` (setup, Python analysis between chunks)."""
    out = {}
    advance = Integrator.advance
    in_kernel = [0.0]

    def timed_advance(self: Integrator, duration: float, *args: Any, **kwargs: Any) -> np.ndarray:
        start = time.perf_counter()
        try:
            return advance(self, duration, *args, **kwargs)
        finally:
            in_kernel[0] += time.perf_counter() - start

    Integrator.advance = timed_advance  # type: ignore[method-assign]
    try:
        for name, case in CASES.items():
            log(f"operating point: {name}")
            runs = []
            for _ in range(sizes.repeats):
                in_kernel[0] = 0.0
                result = case.simulate()
                runs.append((result.wall_time, in_kernel[0], result))
            wall, kernel_s, best = min(runs, key=lambda r: r[0])
            m = best.measures
            out[name] = {"wall_s": wall, "status": best.status, "simulated_s": best.duration,
                         "steps": best.counters["steps"], "cycles": m.cycles,
                         "period_s": m.period, "rop": m.rop, "efficiency": m.efficiency,
                         "kernel_s": kernel_s, "kernel_ns_per_step_in_run":
                             kernel_s / best.counters["steps"] * 1e9,
                         "outside_kernel_share": 1.0 - kernel_s / wall,
                         **{key: best.counters[key] for key in (
                             "uncertified_steps", "max_residual", "solver_iterations_mean",
                             "solver_iterations_max")}}
    finally:
        Integrator.advance = advance  # type: ignore[method-assign]
    return out


def relative_errors(measures: Measures, reference: Measures) -> dict[str, float]:
    """|regularised / set-valued - 1| of ROP and drilling efficiency."""
    return {"rop": relative_difference(measures.rop, reference.rop),
            "efficiency": relative_difference(measures.efficiency, reference.efficiency)}


#: the tightening ladder of the "regularised" method: (eps, rtol) tightened together
LADDER = ((1e-1, 1e-4), (3e-2, 1e-5), (1e-2, 1e-6), (3e-3, 1e-7), (1e-3, 1e-8), (3e-4, 1e-9))


def match_accuracy(case: Case, reference: Measures, duration: float, budget: float,
                   target: float = 0.01) -> tuple[SimulationResult | None, list[dict]]:
    """Tighten eps and rtol of the "regularised" method along `LADDER` until ROP and
    efficiency over a fixed ``duration`` [s] agree with the default method's ``reference``
    measures over the same duration within ``target``, within ``budget`` seconds of wall time
    in all. Returns (the first matching run or None, a log of every attempt)."""
    start = time.perf_counter()
    attempts = []
    for eps, rtol in LADDER:
        left = budget - (time.perf_counter() - start)
        if left <= 0.0:
            break
        result = case.simulate(duration=duration, method="regularised", eps=eps, rtol=rtol,
                               wall_limit=left)
        errors = relative_errors(result.measures, reference)
        timed_out = result.status == "timed_out"
        matched = not timed_out and max(errors.values()) <= target
        attempts.append({"eps": eps, "rtol": rtol, "method": result.options.solver,
                         "rop_error": errors["rop"], "efficiency_error": errors["efficiency"],
                         "settled": result.measures.settled, "timed_out": timed_out,
                         "duration_s": result.duration, "wall_s": result.wall_time,
                         "steps": result.counters["steps"],
                         "rhs_calls": result.counters["rhs_calls"], "matched": matched})
        if matched:
            return result, attempts
    return None, attempts


def regularised(sizes: Sizes) -> dict[str, Any]:
    """Per operating point over the same fixed span: the default method vs "regularised" at
    the first setting of the tightening ladder that agrees within 1 %."""
    out = {}
    for name in REGULARISED_CASES:
        case = CASES[name]
        log(f"regularised baseline: {name}")
        runs = [case.simulate(duration=sizes.regularised_duration) for _ in range(sizes.repeats)]
        reference = min(runs, key=lambda r: r.wall_time)
        matched, attempts = match_accuracy(case, reference.measures,
                                           sizes.regularised_duration, sizes.regularised_budget)
        spent = sum(a["wall_s"] for a in attempts)
        entry = {"duration_s": sizes.regularised_duration, "budget_s": sizes.regularised_budget,
                 "drillstring_wall_s": reference.wall_time, "drillstring_rop": reference.rop,
                 "drillstring_efficiency": reference.efficiency, "attempts": attempts,
                 "matched": matched is not None, "search_wall_s": spent}
        if matched is not None:
            options = matched.options
            entry.update(eps=options.eps, rtol=options.rtol, method=options.solver,
                         regularised_wall_s=matched.wall_time,
                         speedup=matched.wall_time / reference.wall_time)
            # as a user runs a point: both stop when settled (the same test)
            log(f"regularised baseline, stop when settled: {name}")
            default = min((case.simulate() for _ in range(sizes.repeats)),
                          key=lambda r: r.wall_time)
            settled = case.simulate(method="regularised", eps=options.eps, rtol=options.rtol,
                                    wall_limit=0.5 * sizes.regularised_budget)
            entry["stop_when_settled"] = {
                "drillstring_wall_s": default.wall_time, "drillstring_duration_s": default.duration,
                "regularised_wall_s": settled.wall_time, "regularised_duration_s": settled.duration,
                "regularised_settled": settled.measures.settled,
                "timed_out": settled.status == "timed_out",
                **{f"{k}_error": v for k, v in
                   relative_errors(settled.measures, default.measures).items()},
                "speedup": settled.wall_time / default.wall_time}
        else:  # a lower bound: the tightest attempt was still not within 1 %
            entry.update(speedup_lower_bound=max(a["wall_s"] for a in attempts)
                         / reference.wall_time)
        out[name] = entry
    return out


def analysis_cost(sizes: Sizes) -> dict[str, Any]:
    """Python analysis between chunks for a point that never settles (runs to the study's
    maximum duration): the records of one fixed run are cut at the chunk boundaries of the
    automatic stop and analysed as `simulation.run` does after every chunk."""
    case = CASES["AST lead 10 deg"]
    duration = sizes.unsettled_duration
    result = case.simulate(duration=duration)
    records = result.trajectory.records
    t = records[:, 0]
    growth = getattr(simulation, "CHUNK_GROWTH", 0.0)
    ends, now = [], 0.0
    while now < duration - 1e-9:
        now += min(max(simulation.CHUNK, growth * now), duration - now)
        ends.append(int(np.searchsorted(t, now - 1e-9)) + 1)
    start = time.perf_counter()
    for end in ends:
        simulation._analyse(result.model, records[:end], fixed_duration=False,
                             rtol=result.accuracy.rtol)
    spent = time.perf_counter() - start
    return {"duration_s": duration, "chunks": len(ends), "analysis_s": spent,
            "fixed_run_wall_s": result.wall_time,
            "analysis_over_fixed_run": spent / result.wall_time}


def memory(sizes: Sizes) -> dict[str, Any]:
    """Peak traced memory of fixed-duration AST runs against the simulated duration, and of
    the default (stop when settled) run; the stored output and the delay history for scale."""
    case = CASES["AST headline"]
    case.simulate(duration=1.0)
    rows = []
    for duration in (*sizes.memory_durations, None):
        log(f"memory: {duration}")
        tracemalloc.start()
        result = case.simulate(duration=duration)
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        output = result.trajectory.records.nbytes
        history = 2 * 8 * result.history_capacity
        rows.append({"duration_s": result.duration, "requested": duration, "peak_MB": peak / 1e6,
                     "output_MB": output / 1e6, "history_MB": history / 1e6,
                     "peak_over_output": peak / output,
                     "peak_minus_output_MB": (peak - output) / 1e6})
    fixed = rows[:-1]
    slope = np.polyfit([r["duration_s"] for r in fixed], [r["peak_MB"] for r in fixed], 1)[0]
    output_slope = np.polyfit([r["duration_s"] for r in fixed], [r["output_MB"] for r in fixed],
                              1)[0]
    return {"runs": rows, "peak_MB_per_simulated_s": slope,
            "output_MB_per_simulated_s": output_slope}


def settled_vs_fixed(sizes: Sizes) -> dict[str, Any]:
    """Stop-when-settled against one long fixed-duration run: measures and wall time."""
    points = {name: case for name, case in CASES.items() if name != "AST lead 10 deg"}
    for lead, K_b, rpm in sizes.design_sample:
        points[f"design {lead:g} deg {K_b / 1e3:g} kN/m {rpm} RPM"] = Case(
            "ast", {**DESIGN_POINT, "Omega0": rpm * RPM, "lead_angle": lead, "K_b": K_b})
    rows = {}
    for name, case in points.items():
        log(f"settled vs fixed: {name}")
        settled = case.simulate()
        fixed = case.simulate(duration=sizes.fixed_duration)
        rows[name] = {
            "status": settled.status, "fixed_status": fixed.status,
            "settled_duration_s": settled.duration, "fixed_duration_s": fixed.duration,
            "settled_wall_s": settled.wall_time, "fixed_wall_s": fixed.wall_time,
            "rop_difference": relative_difference(settled.rop, fixed.rop),
            "efficiency_difference": relative_difference(settled.efficiency, fixed.efficiency),
            "settled_cycles": settled.measures.cycles, "period_s": settled.measures.period,
            "fixed_change": fixed.measures.change,
            "speedup": fixed.wall_time / settled.wall_time}
    settled_rows = [r for r in rows.values() if r["status"] == "ok"]
    return {"points": rows, "fixed_duration_s": sizes.fixed_duration,
            "max_difference_settled_points": max(
                (max(r["rop_difference"], r["efficiency_difference"]) for r in settled_rows),
                default=math.nan),
            "total_speedup": sum(r["fixed_wall_s"] for r in rows.values())
            / sum(r["settled_wall_s"] for r in rows.values())}


def design_study(sizes: Sizes, sample: dict[str, Any]) -> dict[str, Any]:
    """The default AST design study (all cores, no store): wall time, statuses, and the
    simulated time against running every point for the study's maximum duration. With
    ``--quick`` only an estimate from the design sample's per-point wall time."""
    import drillstring.studies as studies

    study = studies.design_study()
    n_points = sum(math.prod(len(values) for _, values in grid.dims) for grid in study.grids)
    jobs = studies.default_jobs()
    design_rows = [r for k, r in sample["points"].items() if k.startswith("design")]
    per_point = float(np.mean([r["settled_wall_s"] for r in design_rows]))
    out = {"points": n_points, "jobs": jobs, "max_duration_s": study.function.max_duration,
           "estimated_wall_s_from_sample": per_point * n_points / jobs}
    if not sizes.full_design_study:
        return out
    log(f"design study: {n_points} points on {jobs} processes")
    outcome = studies.run_studies([study], jobs=jobs)
    data = outcome.datasets[0]
    duration = data["duration"].values.ravel()
    wall = data["wall_time"].values.ravel()
    status = data["status"].values.ravel()
    statuses, counts = np.unique(status, return_counts=True)
    fixed_cost = np.nansum(wall * study.function.max_duration / duration)
    out.update(wall_s=outcome.wall_time, point_wall_s_sum=float(np.nansum(wall)),
               simulated_s_sum=float(np.nansum(duration)),
               statuses={str(s): int(c) for s, c in zip(statuses, counts)},
               fixed_max_duration_estimate_s=float(fixed_cost),
               settling_speedup_estimate=float(fixed_cost / np.nansum(wall)),
               simulated_time_ratio=float(study.function.max_duration * duration.size / np.nansum(duration)))
    return out


CACHE_SCRIPT = """
import json, time
start = time.perf_counter()
from drillstring import simulate
imported = time.perf_counter()
simulate("ast", duration=1.0)
done = time.perf_counter()
print(json.dumps({"import_s": imported - start, "first_simulate_s": done - imported}))
"""


def compile_cache() -> dict[str, Any]:
    """First simulate in a fresh process: warm on-disk cache vs an empty cache directory."""
    simulate("ast", duration=1.0)  # make sure the default cache is warm

    def fresh(env: dict[str, str]) -> dict[str, float]:
        done = subprocess.run([sys.executable, "-c", CACHE_SCRIPT], env=env, check=True,
                              capture_output=True, text=True)
        return json.loads(done.stdout.strip().splitlines()[-1])

    log("compile cache")
    warm = fresh(dict(os.environ))
    with tempfile.TemporaryDirectory() as empty:
        cold = fresh({**os.environ, "NUMBA_CACHE_DIR": empty})
    return {"warm": warm, "cold": cold,
            "cold_over_warm": cold["first_simulate_s"] / warm["first_simulate_s"]}


# ------------------------------------------------------------------------------------------
# report


def table(results: dict[str, Any]) -> str:
    """The results as a plain-text table (absolute times for context, ratios are the result)."""
    lines = []

    def add(label: str, value: str) -> None:
        lines.append(f"  {label:<58} {value}")

    k, ops = results["kernel"], results["operating_points"]
    lines.append("Kernel and plain-Python stepper (per step)")
    for name, r in k.items():
        add(f"{name}: kernel ns/step (target <= 300)", f"{r['kernel_ns_per_step']:.0f}")
        add(f"{name}: plain Python us/step", f"{r['plain_ns_per_step'] / 1e3:.1f}")
        add(f"{name}: speed-up over plain Python (target >= 50)",
            f"{r['plain_over_kernel']:.0f}x  (trajectory deviation "
            f"{r['plain_max_relative_deviation']:.1e})")
    lines.append("Profile (ns per step): solver / delay lookup / history push / records / rest")
    for name, r in k.items():
        add(name, f"{r['solver_ns']:.0f} / {r['delay_lookup_ns']:.0f} / "
                  f"{r['history_push_ns']:.0f} / {r['records_ns_per_step']:.0f} / "
                  f"{r['rest_ns']:.0f}  (record row {r['record_row_ns']:.0f} ns)")
    lines.append("Operating point (simulate, stop when settled; target < 0.5 s)")
    for name, r in ops.items():
        add(name, f"{r['wall_s']:.3f} s, {r['status']}, {r['simulated_s']:.0f} s simulated, "
                  f"{r['cycles']} cycles, {r['kernel_ns_per_step_in_run']:.0f} ns/step, "
                  f"{100 * r['outside_kernel_share']:.0f} % outside kernel")
    a = results["analysis_cost"]
    add(f"analysis between chunks, unsettled {a['duration_s']:g} s point ({a['chunks']} chunks)",
        f"{a['analysis_s']:.2f} s = {100 * a['analysis_over_fixed_run']:.0f} % of the "
        f"fixed run ({a['fixed_run_wall_s']:.2f} s)")
    lines.append("Regularised solve_ivp baseline at matched 1 % accuracy (per operating point)")
    for name, r in results["regularised"].items():
        if r["matched"]:
            add(f"{name} ({r['duration_s']:g} s)",
                f"{r['speedup']:.0f}x  (eps {r['eps']:g}, rtol {r['rtol']:g}, {r['method']}: "
                f"{r['regularised_wall_s']:.1f} s vs {r['drillstring_wall_s']:.3f} s)")
            if "stop_when_settled" in r:
                w = r["stop_when_settled"]
                timed_out = ", regularised timed out: lower bound" if w["timed_out"] else ""
                add(f"{name}, both stop when settled", f"{w['speedup']:.0f}x  "
                    f"({w['regularised_wall_s']:.1f} s, {w['regularised_duration_s']:.0f} s "
                    f"simulated vs {w['drillstring_wall_s']:.3f} s, "
                    f"{w['drillstring_duration_s']:.0f} s; ROP/eta off by "
                    f"{100 * w['rop_error']:.2f}/{100 * w['efficiency_error']:.2f} %{timed_out})")
        else:
            add(f"{name} ({r['duration_s']:g} s)",
                f">= {r['speedup_lower_bound']:.0f}x  (no setting reached 1 % within "
                f"{r['budget_s']:g} s)")
    mem = results["memory"]
    lines.append("Memory (AST, tracemalloc peak)")
    for r in mem["runs"]:
        label = f"{r['duration_s']:.0f} s " + ("fixed" if r["requested"] else "settled")
        add(label, f"peak {r['peak_MB']:.1f} MB = {r['peak_over_output']:.2f} x output "
                   f"({r['output_MB']:.1f} MB), history {r['history_MB']:.3f} MB")
    add("growth: peak vs output [MB per simulated s]",
        f"{mem['peak_MB_per_simulated_s']:.3f} vs {mem['output_MB_per_simulated_s']:.3f}")
    sf = results["settled_vs_fixed"]
    lines.append(f"Stop when settled vs fixed {sf['fixed_duration_s']:g} s "
                 "(relative differences; target < 0.5 %)")
    for name, r in sf["points"].items():
        add(name, f"ROP {100 * r['rop_difference']:.2f} %, eta "
                  f"{100 * r['efficiency_difference']:.2f} %, {r['status']} at "
                  f"{r['settled_duration_s']:.0f} s, {r['speedup']:.1f}x faster")
    add("total speed-up of the sample", f"{sf['total_speedup']:.1f}x")
    ds = results["design_study"]
    lines.append(f"Default AST design study ({ds['points']} points, {ds['jobs']} processes)")
    if "wall_s" in ds:
        add("wall time", f"{ds['wall_s']:.0f} s; statuses {ds['statuses']}")
        add("speed-up of stopping when settled (est. vs fixed max_duration)",
            f"{ds['settling_speedup_estimate']:.1f}x")
    add("estimate from the sample's per-point time", f"{ds['estimated_wall_s_from_sample']:.0f} s")
    cache = results["compile_cache"]
    lines.append("First simulate in a fresh process")
    add("warm cache / cold cache [s]", f"{cache['warm']['first_simulate_s']:.2f} / "
                                       f"{cache['cold']['first_simulate_s']:.2f} "
                                       f"({cache['cold_over_warm']:.0f}x)")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small sizes (development)")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT,
                        help="results file (default benchmarks/out/results.json; name "
                             "benchmarks/results.json to update the tracked results)")
    args = parser.parse_args(argv)
    if args.quick and args.out.resolve() == TRACKED_RESULTS.resolve():
        parser.error("--quick never overwrites the tracked benchmarks/results.json: choose "
                     "another --out")
    sizes = QUICK if args.quick else FULL
    start = time.perf_counter()
    results: dict[str, Any] = {
        "machine": {"platform": platform.platform(), "python": platform.python_version(),
                    "cpus": os.cpu_count(), "drillstring": __version__,
                    "load_average": os.getloadavg()},
        "quick": args.quick, "sizes": sizes.__dict__,
        "compile_cache": compile_cache()}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    sections = (("kernel", lambda: kernel_and_plain(sizes)),
                ("operating_points", lambda: operating_points(sizes)),
                ("analysis_cost", lambda: analysis_cost(sizes)),
                ("memory", lambda: memory(sizes)),
                ("settled_vs_fixed", lambda: settled_vs_fixed(sizes)),
                ("regularised", lambda: regularised(sizes)),
                ("design_study", lambda: design_study(sizes, results["settled_vs_fixed"])))
    for name, measure in sections:
        results[name] = measure()
        results["wall_s"] = time.perf_counter() - start
        args.out.write_text(json.dumps(results, indent=1, default=float))  # partial results
    print(table(results))
    print(f"results written to {args.out} ({results['wall_s']:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
