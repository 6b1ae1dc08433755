"""The benchmark suite: ``python benchmarks/run.py [--quick] [--against REV] [--out PATH]``.

Methods are compared through one door, `drillstring.solve(problem, method=...)`. Measures, in
one run on one machine: kernel time per step for each model; wall time per operating point; the
speed-up of the default method "moreau" over "moreau-python", the same kernel source run by the
Python interpreter without compiling it (per step), and over "regularised", the regularised model
integrated by solve_ivp's LSODA, at matched 1 % accuracy (per operating point); a profile of the
kernel step; peak memory against simulated duration; stop-when-settled against long
fixed-duration runs; the default AST design study; the cost of the first simulation in a fresh
process with a warm and a cold compilation cache; the kernel's cost per step of the vertical and the
deviated rig examples against their elements per section N (``--only rig_cost``; side by side
with ``--against``) and of the deviated rig against its contacts, about 10, 50 and 200
(``--only contact_cost``; side by side with ``--against``); the memory and set-up time of building the deviated rig's model at about
10, 100 and 1000 elements (``--only rig_setup``); the mitigation study of a shipped rig at its
default mesh, 5 x 5 grid and six strategies (``--only mitigation``, not in the default run).
Ratios are the result; absolute times are for
context. ``--quick`` makes every measurement small (minutes).

Machine-independent figures: every run measures the fixed calibration workload of
`benchmarks.workloads` (a compiled reference loop and its source run by the interpreter) and
the "moreau-python" stepper over a fixed number of steps, and gives the side-by-side timings
also as multiples of them; the machine (CPU model, cores, load average before and after, the
threads that ran) is described in the JSON.

Side by side (``--against REV``): the workloads of `benchmarks.workloads` (one settled
operating point per case with its accuracy, the kernel per step, the per-step solver sweeps)
and the command-line studies (the default design study, ``reproduce --figures all``; with
``--quick`` small stand-ins, labelled so) run in fresh processes for the current code and for
a temporary ``git worktree`` of REV (PYTHONPATH pointing at its ``src``), interleaved, so that
both see the same machine state; the report gives current / REV ratios with both sides'
accuracy. Without ``--against`` the same workloads run for the current code alone. The
worktree is removed at the end, also on Ctrl-C or SIGTERM. ``--only studies`` runs the two
studies side by side without the workloads, ``--studies design`` (or ``reproduce``) one of them.

Results go to benchmarks/out/results.json (ignored by git) unless ``--out`` says otherwise; the
tracked benchmarks/results.json is written only when named, and never by ``--quick``.
"""

from __future__ import annotations

import argparse
import inspect
import json
import math
import os
import platform
import resource
import signal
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

from benchmarks import workloads  # noqa: E402
from benchmarks.profile_kernel import profile  # noqa: E402
from benchmarks.side_by_side import (  # noqa: E402
    BenchmarkError,
    Side,
    batch,
    calibrated,
    ratio,
    ratios,
    resolve_revision,
    revision_worktree,
    study,
    workload,
)
from drillstring import (  # noqa: E402
    Problem,
    Scenario,
    SimulationResult,
    StoppingRule,
    __version__,
    simulate,
    solve,
)
from drillstring.numerics.integrator import Integrator  # noqa: E402
from drillstring.numerics.nominal import initial_state, nominal_solution  # noqa: E402
from drillstring.physics.conditions import RPM  # noqa: E402
from drillstring.simulation import runner as simulation  # noqa: E402
from drillstring.simulation.measures import Measures  # noqa: E402
from drillstring.simulation.problem import MAX_DURATION  # noqa: E402
from drillstring.studies.points import STUDY_MAX_DURATION  # noqa: E402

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
#: side by side: one settled point per case (the Fig. 11 AST point is irregular), and the
#: kernel per step also with both AST friction discs active
SIDE_POINTS = {**CASES, "Fig. 11 AST (171 kN, 80 RPM, vertical)": Case(
    "ast", {"W0": 171e3, "Omega0": 80 * RPM})}
#: the slowest point of the default design study (irregular, ~5000 s simulated to meet the
#: 0.5 % tolerance at 0.2.0, within the study's cap): full mode only, one run per side
SLOWEST_DESIGN_POINT = {"slowest design point (60 deg, 193 kN/m, 50 RPM, 90 deg)": Case(
    "ast", {**DESIGN_POINT, "inclination": 90.0, "lead_angle": 60.0,
            "K_b": 50e3 * (11133e3 / 50e3) ** 0.25})}
#: side by side: the ensemble of the studies (docs/theory.md §5, "Ensembles of replicas") on
#: two workers, every eligible point handed over (gain 0) against the single run, on the slowest
#: point of today's default design study (6000 s; never eligible: its motion still changes) and
#: on a noise-limited one (handed over at 220 s)
ENSEMBLE_POINTS = {
    "slowest design point (60 deg, 1522.5 kN/m, 50 RPM, 90 deg)": Case(
        "ast", {**DESIGN_POINT, "inclination": 90.0, "lead_angle": 60.0}),
    "noise-limited design point (45 deg, 50 kN/m, 50 RPM, 0 deg)": Case(
        "ast", {**DESIGN_POINT, "inclination": 0.0, "K_b": 50e3})}
#: side by side: the fixed cost of a point (solve less its kernel time)
FIXED_COST_CASES = {k: CASES[k] for k in ("benchmark headline", "AST headline")}
KERNEL_CASES = {**CASES, "AST lead 10 deg, both discs (Delta 0.5, 90 deg)": Case(
    "ast", {**DESIGN_POINT, "lead_angle": 10.0, "Delta": 0.5, "inclination": 90.0})}
#: worker processes of the side-by-side studies
JOBS = 2
#: the default design study and the reproduction, and their --quick stand-ins
DESIGN_STUDY = ("design", "--jobs", str(JOBS), "--no-plot", "--quiet")
#: the command-line studies of the side-by-side sections (``--studies`` picks some)
STUDIES = ("design", "reproduce")
REPRODUCE_ALL = ("reproduce", "--figures", "all", "--jobs", str(JOBS), "--quiet")
DESIGN_STAND_IN = ("design", "--lead-angle-axis", "30,45,70", "--spring-stiffness-axis",
                   "1522.5,11133",
                   "--rpms", "50", "--inclinations", "0", "--jobs", str(JOBS), "--no-plot",
                   "--quiet")
REPRODUCE_STAND_IN = ("reproduce", "--figures", "7", "--jobs", str(JOBS), "--quiet")
#: the mitigation study on a shipped rig at its default mesh (issue 26: 5 x 5 grid, six
#: strategies, under 10 minutes on 2 cores), and its --quick stand-in (two strategies, one point)
MITIGATION_STUDY = ("mitigate", "--rig", "deviated_ast", "--jobs", str(JOBS), "--quiet")
MITIGATION_STAND_IN = ("mitigate", "--rig", "deviated_ast", "--wob-axis", "230", "--rpm-axis",
                       "60", "--strategies", "ideal,soft_speed", "--duration", "10", "--jobs",
                       str(JOBS), "--quiet")
#: cases of the regularised baseline (the headline case and a design-study point)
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
    rounds: int  #: side by side: fresh processes per workload and side (the fastest counts)
    point_repeats: int  #: side by side: best of this many settled runs of a point
    kernel_repeats: int  #: side by side: best of this many kernel chunks (short: ~1-3 ms each)
    slowest_point: bool  #: side by side: also the slowest design point (once per side)
    design: tuple[str, ...]  #: side by side: the design study's command line
    reproduce: tuple[str, ...]  #: side by side: the reproduction's command line
    mitigation: tuple[str, ...]  #: the mitigation study's command line


FULL = Sizes(warmup=30.0, kernel_seconds=2.0, repeats=10, plain_steps=20000,
             regularised_duration=100.0, regularised_budget=600.0,
             memory_durations=(100.0, 300.0, 1000.0), fixed_duration=1000.0,
             unsettled_duration=600.0,
             design_sample=DESIGN_SAMPLE, rounds=3, point_repeats=5, kernel_repeats=50,
             slowest_point=True,
             design=DESIGN_STUDY,
             reproduce=REPRODUCE_ALL, mitigation=MITIGATION_STUDY)
QUICK = Sizes(warmup=10.0, kernel_seconds=1.0, repeats=3, plain_steps=2000,
              regularised_duration=30.0, regularised_budget=60.0,
              memory_durations=(50.0, 100.0, 200.0), fixed_duration=300.0,
              unsettled_duration=100.0,
              design_sample=DESIGN_SAMPLE[:1] + DESIGN_SAMPLE[4:5], rounds=2, point_repeats=5,
              kernel_repeats=30,
              slowest_point=False,
              design=DESIGN_STAND_IN, reproduce=REPRODUCE_STAND_IN,
              mitigation=MITIGATION_STAND_IN)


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
        plain_ns = plain.wall_time / plain.counters.steps * 1e9
        rows, kernel_rows = plain.trajectory.records, reference.trajectory.records
        scale = np.max(np.abs(kernel_rows), axis=0)
        error = np.abs(rows - kernel_rows) / np.where(scale > 0, scale, 1.0)
        out[name] = {**parts, "dt_s": integrator.dt, "plain_ns_per_step": plain_ns,
                     "plain_steps": plain.counters.steps,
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
                cpu = time.process_time()
                result = case.simulate()
                runs.append((result.wall_time, in_kernel[0], result, time.process_time() - cpu))
            wall, kernel_s, best, process = min(runs, key=lambda r: r[0])
            m = best.measures
            out[name] = {"wall_s": wall, "process_s_with_setup": process,
                         "status": best.status, "simulated_s": best.duration,
                         "steps": best.counters.steps, "cycles": m.cycles,
                         "period_s": m.period, "rop": m.rop, "efficiency": m.efficiency,
                         "kernel_s": kernel_s, "kernel_ns_per_step_in_run":
                             kernel_s / best.counters.steps * 1e9,
                         "outside_kernel_share": 1.0 - kernel_s / wall,
                         **{key: getattr(best.counters, key) for key in (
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
        result = case.simulate(duration=duration, method="regularised", eps=eps,
                               local_error_rtol=rtol,
                               wall_limit=left)
        errors = relative_errors(result.measures, reference)
        timed_out = result.status == "timed_out"
        matched = not timed_out and max(errors.values()) <= target
        attempts.append({"eps": eps, "rtol": rtol, "method": result.options.solver,
                         "rop_error": errors["rop"], "efficiency_error": errors["efficiency"],
                         "settled": result.measures.settled, "timed_out": timed_out,
                         "duration_s": result.duration, "wall_s": result.wall_time,
                         "steps": result.counters.steps,
                         "rhs_calls": result.counters.rhs_calls, "matched": matched})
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
            entry.update(eps=options.eps, rtol=options.local_error_rtol, method=options.solver,
                         regularised_wall_s=matched.wall_time,
                         speedup=matched.wall_time / reference.wall_time)
            # as a user runs a point: both stop when settled (the same test)
            log(f"regularised baseline, stop when settled: {name}")
            default = min((case.simulate() for _ in range(sizes.repeats)),
                          key=lambda r: r.wall_time)
            settled = case.simulate(method="regularised", eps=options.eps,
                                    local_error_rtol=options.local_error_rtol,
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
    # (revisions before 0.2.0's periodic window took whether the duration was fixed)
    older = {"fixed_duration": False} if "fixed_duration" in inspect.signature(
        simulation._analyse).parameters else {}
    start = time.perf_counter()
    for end in ends:
        simulation._analyse(result.model, records[:end],
                             interval_rtol=result.accuracy.interval_rtol, **older)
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


#: rig cost per step against N: the vertical and the deviated example at these elements per section
RIG_COST_RIGS = ("vertical_3000m", "deviated_ast")
RIG_COST_ELEMENTS = (1, 10, 50, 200)


#: fresh processes per side and example for the rig cost side by side (``--against``)
RIG_COST_ROUNDS = 3


def _calibrated_rows(run: dict[str, Any], size: str, per: str, growth: str
                     ) -> list[dict[str, Any]]:
    """The rows of one `workloads.rig_cost` or `workloads.contact_cost` process, each also as
    multiples of the calibration loop measured in that process, per unit of the row's ``size``
    (its key ``per``), and its growth over the row before against the growth of the size (its
    key ``growth``; 1: linear in the size)."""
    rows, previous = run["result"]["rows"], None
    for row in rows:
        row["calibrated"] = calibrated(row["ns_per_step"] * 1e-9, run["calibration"])
        row["calibrated_process"] = calibrated(row["process_ns_per_step"] * 1e-9,
                                               run["calibration"], "process_ns_per_iteration")
        row[per] = row["ns_per_step"] / row[size]
        if previous is not None:
            row[growth] = ((row["process_ns_per_step"] / previous["process_ns_per_step"])
                           / (row[size] / previous[size]))
        previous = row
    return rows


def _fastest_side_by_side(sides: list[Side], rounds: int, run: Any, key: str) -> dict[str, Any]:
    """``run(side)`` (one fresh process: its calibrated rows) ``rounds`` times per side, the
    sides alternating; the fastest process per row (wall time) counts, as interference only
    slows a run down; every run is kept (by ``key`` of its rows), and the ratios current /
    revision are of these fastest rows. Returns the section's entry."""
    runs: dict[str, list[dict[str, Any]]] = {side.label: [] for side in sides}
    for _ in range(rounds):
        for side in sides:
            runs[side.label].append(run(side))
    size = len(runs[sides[0].label][0]["rows"])
    best = {name: [min((r["rows"][k] for r in side_runs), key=lambda row: row["ns_per_step"])
                   for k in range(size)]
            for name, side_runs in runs.items()}
    first = runs[sides[0].label][0]
    entry: dict[str, Any] = {"rows": best[sides[0].label], "calibration": first["calibration"],
                             "load_average": first["load_average"], "threads": first["threads"]}
    if len(sides) > 1:
        revision = best[sides[1].label]
        entry["against"] = {"side": sides[1].label, "rows": revision, "ratios": [
            {key: mine[key], "wall": mine["ns_per_step"] / theirs["ns_per_step"],
             "process": mine["process_ns_per_step"] / theirs["process_ns_per_step"]}
            for mine, theirs in zip(best[sides[0].label], revision, strict=True)]}
        entry["runs"] = {name: [[{key: row[key], "ns_per_step": row["ns_per_step"],
                                  "process_ns_per_step": row["process_ns_per_step"]}
                                 for row in r["rows"]] for r in side_runs]
                         for name, side_runs in runs.items()}
    return entry


def rig_cost(sizes: Sizes, sides: list[Side]) -> dict[str, Any]:
    """Kernel cost per step of the examples against the elements per section N
    (`workloads.rig_cost` in a fresh process per example and side: best of 3 x ``repeats``
    chunks of a few thousand steps, past a 0.2 s transient; `_calibrated_rows`). With a second
    side (``--against``) each example runs RIG_COST_ROUNDS times per side
    (`_fastest_side_by_side`). (Process time can exceed wall time in a row: BLAS threads left
    spinning by the set-up's eigenvalue problem count as the process's.)"""
    out: dict[str, Any] = {"rigs": {}}
    rounds = RIG_COST_ROUNDS if len(sides) > 1 else 1

    def run(rig: str, side: Side) -> dict[str, Any]:
        log(f"rig cost per step against N ({rig}, {side.label})")
        done = workload(side, "rig_cost", rig=rig, elements=list(RIG_COST_ELEMENTS),
                        warmup=0.2, steps=5000 if sizes is FULL else 2000,
                        repeats=3 * sizes.repeats)
        return {**done, "rows": _calibrated_rows(done, "n_dof", "ns_per_step_per_dof",
                                                 "growth_over_dof_growth")}

    for rig in RIG_COST_RIGS:
        out["rigs"][rig] = _fastest_side_by_side(
            sides, rounds, lambda side, r=rig: run(r, side), "elements_per_section")
    return out


#: rig cost per step against the contacts: deviated_ast meshed with elements of these lengths
#: [m], one contact disc per node along the deviated well (10, 47 at the default 50 m, 51 and
#: 200 discs)
CONTACT_COST_RIG = "deviated_ast"
CONTACT_COST_LENGTHS = (400.0, 50.0, 46.0, 11.0)
#: the transient before timing [s]: past the contacts breaking loose (the first second) into
#: the bit's axial stick-slip of the long runs, in which every step's bit block changes
CONTACT_COST_WARMUP = 1.5


def _step_cost(r: dict[str, Any]) -> str:
    """A row's cost per step: wall and process ns and both in calibration-loop iterations."""
    return (f"{r['ns_per_step']:.0f} ns wall, {r['process_ns_per_step']:.0f} ns process = "
            f"{r['calibrated']['over_compiled_iteration']:.0f} / "
            f"{r['calibrated_process']['over_compiled_iteration']:.0f} ref. iterations")


def _against_rows(add: Any, entry: dict[str, Any], label: Any) -> None:
    """The table's rows of a revision side by side (`_fastest_side_by_side`), each named by
    ``label(row)``, with the ratios current / revision."""
    if "against" not in entry:
        return
    against = entry["against"]
    for r, r_ratio in zip(against["rows"], against["ratios"], strict=True):
        add(f"  {against['side']}, {label(r)}",
            f"{r['ns_per_step']:.0f} ns wall, {r['process_ns_per_step']:.0f} ns process; "
            f"ratio current / it {r_ratio['wall']:.3f} wall, {r_ratio['process']:.3f} process")


def contact_cost(sizes: Sizes, sides: list[Side]) -> dict[str, Any]:
    """Kernel cost per step of CONTACT_COST_RIG against its contacts (10, 47, 51, 200:
    `workloads.contact_cost` in a fresh process per side, best of 3 x ``repeats`` chunks of a
    few thousand steps past CONTACT_COST_WARMUP; `_calibrated_rows`), side by side with
    ``--against`` as `rig_cost` (`_fastest_side_by_side`)."""
    rounds = RIG_COST_ROUNDS if len(sides) > 1 else 1

    def run(side: Side) -> dict[str, Any]:
        log(f"rig cost per step against the contacts ({CONTACT_COST_RIG}, {side.label})")
        done = workload(side, "contact_cost", rig=CONTACT_COST_RIG,
                        element_lengths=list(CONTACT_COST_LENGTHS),
                        warmup=CONTACT_COST_WARMUP, steps=5000 if sizes is FULL else 2000,
                        repeats=3 * sizes.repeats)
        return {**done, "rows": _calibrated_rows(done, "contacts", "ns_per_step_per_contact",
                                                 "growth_over_contact_growth")}

    return {"rig": CONTACT_COST_RIG, "warmup_s": CONTACT_COST_WARMUP,
            **_fastest_side_by_side(sides, rounds, run, "contacts")}


#: rig set-up cost: deviated_ast at these elements per section (12, 99 and 997 elements)
RIG_SETUP_RIG = "deviated_ast"
RIG_SETUP_ELEMENTS = (3, 33, 332)


def rig_setup(sizes: Sizes) -> dict[str, Any]:
    """Memory and set-up time of the rig model at about 10, 100 and 1000 elements
    (`workloads.rig_setup`, a fresh process per size: the build, then the run's set-up;
    wall and process time, traced and resident peaks), with the traced peak's growth over the
    row before against the growth of the elements (1: linear; the dense model's matrices make
    it grow towards the elements' growth itself, a square)."""
    rows: list[dict[str, Any]] = []
    for per_section in RIG_SETUP_ELEMENTS:
        log(f"rig set-up ({RIG_SETUP_RIG}, {per_section} elements per section)")
        run = workload(Side("current", ROOT / "src"), "rig_setup", rig=RIG_SETUP_RIG,
                       elements_per_section=per_section)
        row = dict(run["result"])
        traced = max(row["build_traced_peak_MB"], row["integrator_setup_traced_peak_MB"])
        row["traced_peak_MB"] = traced
        row["traced_MB_per_element"] = traced / row["elements"]
        if rows:
            growth = row["elements"] / rows[-1]["elements"]
            row["traced_growth_over_element_growth"] = traced / rows[-1]["traced_peak_MB"] / growth
        row["load_average"] = run["load_average"]
        rows.append(row)
    return {"rig": RIG_SETUP_RIG, "rows": rows}


def machine() -> dict[str, Any]:
    """A short description of the machine: CPU model, cores, memory, Python, numba threads."""
    import numba

    cpu = "?"
    try:
        with open("/proc/cpuinfo") as info:
            cpu = next((line.split(":", 1)[1].strip() for line in info
                        if line.startswith("model name")), cpu)
    except OSError:
        cpu = platform.processor() or cpu
    memory_gb = math.nan
    try:
        with open("/proc/meminfo") as info:
            memory_gb = int(next(line.split()[1] for line in info
                                 if line.startswith("MemTotal"))) / 1e6
    except (OSError, StopIteration):
        pass
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return {"cpu": cpu, "cpus": os.cpu_count(), "cores_available": cores,
            "memory_GB": memory_gb, "platform": platform.platform(),
            "python": platform.python_version(), "numba": numba.__version__,
            "numba_threads": numba.get_num_threads(), "drillstring": __version__,
            "load_average": os.getloadavg()}


def calibration_section(sizes: Sizes) -> dict[str, Any]:
    """The calibration workload in this process: the compiled and interpreted reference loop
    and "moreau-python" over ``plain_steps`` steps of the benchmark headline."""
    log("calibration")
    out: dict[str, Any] = workloads.calibration()
    out["moreau_python_benchmark_headline"] = workloads.plain(
        "benchmark", {}, sizes.plain_steps)
    out["threads"] = workloads.threads()
    return out


def _interleaved(sides: list[Side], index: int, run: Any) -> dict[str, Any]:
    """``run(side)`` for every side, the order alternating with ``index`` (so that neither
    side always runs first); {label: result}."""
    order = sides if index % 2 == 0 else sides[::-1]
    done = {side.label: run(side) for side in order}
    return {side.label: done[side.label] for side in sides}


def _timing(result: dict[str, Any]) -> float:
    """The figure a workload is judged by: ns per step, else wall time [s]."""
    return result["ns_per_step"] if "ns_per_step" in result else result["wall_s"]


def _best_round(rounds: list[dict[str, dict[str, Any]]]) -> dict[str, dict[str, Any]]:
    """Per side, the fastest of the rounds' runs (each round a fresh process: the speed of a
    process varies more than that of chunks within one), with every round's figure."""
    best = {}
    for label in rounds[0]:
        runs = [r[label] for r in rounds]
        best[label] = {**min(runs, key=lambda run: _timing(run["result"])),
                       "rounds": [_timing(run["result"]) for run in runs]}
    return best


def _compare(runs: dict[str, dict[str, Any]], fields: str | None = "result") -> dict[str, Any]:
    """Current / revision ratios of the timings (and of the calibrated timings) of two runs."""
    current, revision = (r if fields is None else r[fields] for r in runs.values())
    out: dict[str, Any] = {"ratio": ratios(current, revision)}
    if fields is not None:
        for name, key, unit in (("calibrated_ratio", "wall_s", "ns_per_iteration"),
                                ("calibrated_process_ratio", "process_s",
                                 "process_ns_per_iteration")):
            if "ns_per_step" in current:  # a per-step figure
                key = key.replace("wall_s", "ns_per_step").replace("process_s",
                                                                   "process_ns_per_step")
            cal = [r["calibration"]["compiled"][unit] for r in runs.values()]
            out[name] = ratio(current.get(key, math.nan) / cal[0],
                              revision.get(key, math.nan) / cal[1])
    for name in ("rop", "efficiency"):
        if name in current:
            out[f"{name}_relative_difference"] = ratio(current[name], revision[name]) - 1.0
    return out


def side_by_side(sizes: Sizes, sides: list[Side], workloads_too: bool = True,
                 studies: tuple[str, ...] = STUDIES, study_rounds: int = 1) -> dict[str, Any]:
    """The workloads of `benchmarks.workloads` (unless not ``workloads_too``: the studies
    alone) and the command-line ``studies`` for each of ``sides`` (fresh processes,
    interleaved; ``study_rounds`` rounds of each study, the fastest per side counts), with
    current / revision ratios where there are two sides, the calibration
    of this process before and after, and the batch figures of the design study (points per
    second per core, busy share, lock-step bound)."""
    out: dict[str, Any] = {"sides": [side.label for side in sides],
                           "calibration_before": workloads.calibration()}
    log("side by side: load or compile the kernel of every side")
    out["warmup"] = {side.label: workload(side, "warmup") for side in sides}
    index = 0
    # (section, cases, workload, its arguments, rounds)
    groups: list[tuple[str, dict[str, Case], str, dict[str, Any], int]] = [
        ("points", SIDE_POINTS, "point", {"repeats": sizes.point_repeats}, sizes.rounds),
        ("points", SLOWEST_DESIGN_POINT if sizes.slowest_point else {}, "point",
         {"repeats": 1, "max_duration": STUDY_MAX_DURATION}, 1),
        ("kernel", KERNEL_CASES, "kernel", {"warmup": sizes.warmup,
                                            "seconds": sizes.kernel_seconds,
                                            "repeats": sizes.kernel_repeats}, sizes.rounds),
        ("plain", {"benchmark headline": CASES["benchmark headline"]}, "plain",
         {"steps": sizes.plain_steps}, sizes.rounds),
        ("fixed_cost", FIXED_COST_CASES, "fixed_cost", {"repeats": 20}, sizes.rounds),
        ("ensemble", ENSEMBLE_POINTS if sizes.slowest_point else {}, "ensemble_point",
         {"jobs": JOBS, "gain": 0.0}, 1),
        ("ensemble_single_run", ENSEMBLE_POINTS if sizes.slowest_point else {},
         "ensemble_point", {"jobs": JOBS, "gain": None}, 1)]
    for group, cases, name, arguments, n_rounds in groups:
        if not workloads_too:
            out.setdefault(group, {})
            continue
        out.setdefault(group, {})
        for label, case in cases.items():
            log(f"side by side: {name} {label}")
            rounds = [_interleaved(sides, index + k, lambda side, c=case, w=name, a=arguments:
                                   workload(side, w, model=c.model, inputs=c.inputs, **a))
                      for k in range(n_rounds)]
            index += n_rounds
            runs = _best_round(rounds)
            for run in runs.values():
                r = run["result"]
                per_step = "wall_s" not in r
                wall = r["ns_per_step"] * 1e-9 if per_step else r["wall_s"]
                cpu = r["process_ns_per_step"] * 1e-9 if per_step else r["process_s"]
                run["calibrated"] = calibrated(wall, run["calibration"])
                run["calibrated_process"] = calibrated(cpu, run["calibration"],
                                                       "process_ns_per_iteration")
            out[group][label] = {"runs": runs, **(_compare(runs) if len(sides) == 2 else {})}
    out["studies"] = {}
    for label, arguments in (("design", sizes.design), ("reproduce", sizes.reproduce)):
        if label not in studies:
            continue
        log(f"side by side: {' '.join(arguments)}")
        rounds = [_interleaved(sides, index + k, lambda side, a=arguments: study(side, a))
                  for k in range(study_rounds)]
        index += study_rounds
        # per side the fastest round (interference only slows a run down), with every round's
        # wall and process time
        runs = {label: {**min((r[label] for r in rounds), key=lambda run: run["wall_s"]),
                        "rounds": [{"wall_s": r[label]["wall_s"],
                                    "process_s": r[label]["process_s"]} for r in rounds]}
                for label in rounds[0]}
        entry: dict[str, Any] = {"command": "drillstring " + " ".join(arguments),
                                 "stand_in": arguments not in (DESIGN_STUDY, REPRODUCE_ALL),
                                 "runs": runs}
        if len(sides) == 2:
            entry.update(_compare(runs, fields=None))
        if label == "design":
            entry["batch"] = {side: batch(run, JOBS) for side, run in runs.items()}
        for run in runs.values():
            del run["per_point"]
            run["calibrated"] = calibrated(run["wall_s"], out["calibration_before"])
            run["calibrated_process"] = calibrated(run["process_s"], out["calibration_before"],
                                                   "process_ns_per_iteration")
        out["studies"][label] = entry
    out["calibration_after"] = workloads.calibration()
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


#: what a newcomer runs (README.md, docs/getting-started.md, CONTRIBUTING.md), each in a fresh
#: process from the repository folder: name -> (arguments, an empty numba cache)
NEWCOMER_COMMANDS = {
    "first drillstring simulate (empty numba cache: compiles the kernel)":
        (["-m", "drillstring.cli", "simulate"], True),
    "drillstring simulate (kernel cached)": (["-m", "drillstring.cli", "simulate"], False),
    "drillstring stability (30 x 30 map)": (["-m", "drillstring.cli", "stability"], False),
    "python -m pytest -q (the default suite, kernel cached)": (["-m", "pytest", "-q"], False),
    "python -m pytest -q (the default suite, empty numba cache: a fresh clone, as in CI)":
        (["-m", "pytest", "-q"], True),
}


def fresh_command(arguments: list[str], cold: bool = False,
                  cwd: Path | None = None) -> dict[str, Any]:
    """Wall and process time (the child's user + system time) of ``python ARGUMENTS`` in a
    fresh process with this checkout's ``src`` first (``cold``: an empty numba cache), its exit
    status and last line of output; it runs in ``cwd`` (None: a temporary folder, which holds
    its outputs)."""
    with tempfile.TemporaryDirectory() as folder:
        env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
        if cold:
            env["NUMBA_CACHE_DIR"] = str(Path(folder) / "numba-cache")
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        done = subprocess.run([sys.executable, *arguments], env=env,
                              cwd=cwd if cwd is not None else Path(folder), capture_output=True,
                              text=True)
        wall = time.perf_counter() - start
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return {"wall_s": wall, "process_s": (after.ru_utime - before.ru_utime)
            + (after.ru_stime - before.ru_stime), "exit_status": done.returncode,
            "last_line": (done.stdout.strip().splitlines() or [""])[-1]}


def newcomer(sizes: Sizes) -> dict[str, Any]:
    """`fresh_command` of each of `NEWCOMER_COMMANDS`, the figures that README.md,
    docs/getting-started.md and CONTRIBUTING.md quote; ``--quick`` leaves the test suite out.
    Outputs go to a temporary folder."""
    rows = {}
    for name, (arguments, cold) in NEWCOMER_COMMANDS.items():
        if sizes is QUICK and "pytest" in arguments:
            continue
        log(f"newcomer: {name}")
        rows[name] = fresh_command(arguments, cold, ROOT if "pytest" in arguments else None)
    return {"commands": rows, "load_average_after": os.getloadavg()}


def mitigation(sizes: Sizes) -> dict[str, Any]:
    """`fresh_command` of the mitigation study (``sizes.mitigation``: the default 5 x 5 grid and
    six strategies on deviated_ast; ``--quick`` a stand-in), an empty store, the kernel
    cached; with the load average before and after (other work slows it down)."""
    log("mitigation: drillstring " + " ".join(sizes.mitigation))
    load_before = os.getloadavg()
    run = fresh_command(["-m", "drillstring.cli", *sizes.mitigation])
    return {"command": "drillstring " + " ".join(sizes.mitigation),
            "stand_in": sizes.mitigation != MITIGATION_STUDY, **run,
            "load_average_before": load_before, "load_average_after": os.getloadavg()}


# ------------------------------------------------------------------------------------------
# report


def table(results: dict[str, Any]) -> str:
    """The results as a plain-text table (absolute times for context, ratios are the result)."""
    lines = []

    def add(label: str, value: str) -> None:
        lines.append(f"  {label:<58} {value}")

    if "calibration" in results:
        side_by_side_table(results, add, lines)
    if "newcomer" in results:
        lines.append("A newcomer's commands (fresh processes; wall / process time)")
        for name, r in results["newcomer"]["commands"].items():
            add(name, f"{r['wall_s']:.1f} / {r['process_s']:.1f} s, exit {r['exit_status']}")
    if "mitigation" in results:
        r = results["mitigation"]
        lines.append("Mitigation study (fresh process; wall / process time; target < 600 s wall)")
        add(r["command"] + (" (stand-in)" if r["stand_in"] else ""),
            f"{r['wall_s']:.0f} / {r['process_s']:.0f} s, exit {r['exit_status']}, load "
            f"{r['load_average_before'][0]:.1f} before")
    k = results.get("kernel", {})
    if k:
        lines.append("Kernel and plain-Python stepper (per step)")
    for name, r in k.items():
        add(f"{name}: kernel ns/step (target <= 300)", f"{r['kernel_ns_per_step']:.0f}")
        add(f"{name}: plain Python us/step", f"{r['plain_ns_per_step'] / 1e3:.1f}")
        add(f"{name}: speed-up over plain Python (target >= 50)",
            f"{r['plain_over_kernel']:.0f}x  (trajectory deviation "
            f"{r['plain_max_relative_deviation']:.1e})")
    if k:
        lines.append("Profile (ns per step): solver / delay lookup / history push / records / rest")
    for name, r in k.items():
        add(name, f"{r['solver_ns']:.0f} / {r['delay_lookup_ns']:.0f} / "
                  f"{r['history_push_ns']:.0f} / {r['records_ns_per_step']:.0f} / "
                  f"{r['rest_ns']:.0f}  (record row {r['record_row_ns']:.0f} ns)")
    ops = results.get("operating_points", {})
    if ops:
        lines.append("Operating point (simulate, stop when settled; target < 0.5 s)")
    for name, r in ops.items():
        add(name, f"{r['wall_s']:.3f} s, {r['status']}, {r['simulated_s']:.0f} s simulated, "
                  f"{r['cycles']} cycles, {r['kernel_ns_per_step_in_run']:.0f} ns/step, "
                  f"{100 * r['outside_kernel_share']:.0f} % outside kernel")
    if "analysis_cost" in results:
        a = results["analysis_cost"]
        add(f"analysis between chunks, unsettled {a['duration_s']:g} s point "
            f"({a['chunks']} chunks)",
            f"{a['analysis_s']:.2f} s = {100 * a['analysis_over_fixed_run']:.0f} % of the "
            f"fixed run ({a['fixed_run_wall_s']:.2f} s)")
    if "regularised" in results:
        lines.append("Regularised solve_ivp baseline at matched 1 % accuracy (per operating "
                     "point)")
    for name, r in results.get("regularised", {}).items():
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
    mem = results.get("memory", {"runs": []})
    if mem["runs"]:
        lines.append("Memory (AST, tracemalloc peak)")
    for r in mem["runs"]:
        label = f"{r['duration_s']:.0f} s " + ("fixed" if r["requested"] else "settled")
        add(label, f"peak {r['peak_MB']:.1f} MB = {r['peak_over_output']:.2f} x output "
                   f"({r['output_MB']:.1f} MB), history {r['history_MB']:.3f} MB")
    if mem["runs"]:
        add("growth: peak vs output [MB per simulated s]",
            f"{mem['peak_MB_per_simulated_s']:.3f} vs {mem['output_MB_per_simulated_s']:.3f}")
    for rig, rc in results.get("rig_cost", {}).get("rigs", {}).items():
        lines.append(f"Rig cost per step against N ({rig}, kernel, fresh process; target "
                     "<= 2 us at N = 50, linear in N)")
        for r in rc["rows"]:
            growth = r.get("growth_over_dof_growth")
            add(f"N = {r['elements_per_section']} (n {r['n_dof']}, m {r['n_laws']}, dt "
                f"{r['dt_s']:.3g} s, {r.get('path', '?')})",
                f"{_step_cost(r)}, {r['ns_per_step_per_dof']:.1f} ns per DOF, set-up "
                f"{r['integrator_s']:.2f} s"
                + ("" if growth is None else f", growth / n growth {growth:.2f}"))
        _against_rows(add, rc, lambda r: f"N = {r['elements_per_section']}")
    cc = results.get("contact_cost")
    if cc:
        lines.append(f"Rig cost per step against the contacts ({cc['rig']}, kernel, fresh "
                     f"process, past {cc['warmup_s']:g} s; target <= 2 us at the default mesh, "
                     "linear in the contacts)")
        for r in cc["rows"]:
            growth = r.get("growth_over_contact_growth")
            add(f"{r['contacts']} contacts (elements {r['element_length_m']:g} m, n {r['n_dof']}"
                f", sweeps {r['solver'].get('solver_iterations_mean', math.nan):.2f})",
                f"{_step_cost(r)}, {r['ns_per_step_per_contact']:.0f} ns per contact"
                + ("" if growth is None else f", growth / contact growth {growth:.2f}"))
        _against_rows(add, cc, lambda r: f"{r['contacts']} contacts")
    setup_rows = results.get("rig_setup", {}).get("rows", [])
    if setup_rows:
        lines.append(f"Rig set-up ({results['rig_setup']['rig']}, fresh process per size: "
                     "build, then the run's set-up (nominal solution, default step, step "
                     "operators, Integrator); traced and resident peaks)")
    for r in setup_rows:
        add(f"{r['elements']} elements (N = {r['elements_per_section']}, n {r['n_dof']}, "
            f"m {r['n_laws']})",
            f"build {r['build_wall_s']:.2f} s wall / {r['build_process_s']:.2f} s process, "
            f"run set-up {r['integrator_setup_wall_s']:.2f} / "
            f"{r['integrator_setup_process_s']:.2f} s; traced peak {r['traced_peak_MB']:.1f} MB "
            f"({1e3 * r['traced_MB_per_element']:.0f} kB per element), RSS {r['peak_rss_MB']:.0f}"
            f" MB (+{r['peak_rss_above_base_MB']:.0f}), model {r['model_matrices_MB']:.1f} MB")
    sf = results.get("settled_vs_fixed", {"points": {}})
    if sf["points"]:
        lines.append(f"Stop when settled vs fixed {sf['fixed_duration_s']:g} s "
                     "(relative differences; target < 0.5 %)")
    for name, r in sf["points"].items():
        add(name, f"ROP {100 * r['rop_difference']:.2f} %, eta "
                  f"{100 * r['efficiency_difference']:.2f} %, {r['status']} at "
                  f"{r['settled_duration_s']:.0f} s, {r['speedup']:.1f}x faster")
    if sf["points"]:
        add("total speed-up of the sample", f"{sf['total_speedup']:.1f}x")
    if "compile_cache" in results:
        cache = results["compile_cache"]
        lines.append("First simulate in a fresh process")
        add("warm cache / cold cache [s]", f"{cache['warm']['first_simulate_s']:.2f} / "
                                           f"{cache['cold']['first_simulate_s']:.2f} "
                                           f"({cache['cold_over_warm']:.0f}x)")
    return "\n".join(lines)


def _measure(r: dict[str, Any]) -> str:
    """ROP and efficiency with their 95 % half-widths."""
    return (f"ROP {r['rop']:.4e} ± {r['rop_ci']:.1e}, eta {r['efficiency']:.4f} ± "
            f"{r['efficiency_ci']:.1e}")


def side_by_side_table(results: dict[str, Any], add: Any, lines: list[str]) -> None:
    """The machine, the calibration and the side-by-side section of the table."""
    m, cal = results["machine"], results["calibration"]
    lines.append(f"Machine: {m['cpu']}, {m['cores_available']} cores, load average "
                 f"{m['load_average'][0]:.2f} before, {results['load_average_after'][0]:.2f} "
                 f"after; numba threads {cal['threads']['numba']}, OS threads "
                 f"{cal['threads']['os']}")
    plain = cal["moreau_python_benchmark_headline"]
    add("calibration: compiled reference loop [ns/iteration]",
        f"{cal['compiled']['ns_per_iteration']:.2f} (process "
        f"{cal['compiled']['process_ns_per_iteration']:.2f})")
    add("calibration: interpreted reference loop [ns/iteration]",
        f"{cal['python']['ns_per_iteration']:.0f} (process "
        f"{cal['python']['process_ns_per_iteration']:.0f})")
    add(f"calibration: moreau-python, benchmark headline, {plain['steps']} steps [us/step]",
        f"{plain['ns_per_step'] / 1e3:.1f} (process {plain['process_ns_per_step'] / 1e3:.1f})")
    sbs = results.get("side_by_side", results.get("studies"))
    if sbs is None:
        return
    sides = sbs["sides"]
    two = len(sides) == 2
    lines.append("Side by side, fresh processes: " + (f"{sides[0]} vs {sides[1]} (ratio "
                 "current / revision; c.r.: calibrated ratio)" if two else sides[0]))
    for label, e in sbs["points"].items():
        add(f"point {label}", "")
        for side in sides:
            x = e["runs"][side]["result"]
            solver = x["solver"]
            add(f"  {side}", f"{x['wall_s']:.3f} s wall, {x['process_s']:.3f} s process, "
                f"{x['steps']:.3g} steps, {x['simulated_s']:.0f} s simulated, {x['status']}")
            add("", f"{_measure(x)}; sweeps per step mean / max "
                    f"{solver.get('solver_iterations_mean', math.nan):.3f} / "
                    f"{solver.get('solver_iterations_max', math.nan)}, uncertified "
                    f"{solver.get('uncertified_steps', '?')}")
        if two:
            add("  ratio wall / process / steps / c.r. wall / c.r. process",
                f"{e['ratio']['wall_s']:.2f} / {e['ratio']['process_s']:.2f} / "
                f"{e['ratio']['steps']:.2f} / {e['calibrated_ratio']:.2f} / "
                f"{e['calibrated_process_ratio']:.2f}")
            add("  ROP and eta, current vs revision", f"{100 * e['rop_relative_difference']:+.3f}"
                f" / {100 * e['efficiency_relative_difference']:+.3f} %")
    for label, e in sbs["kernel"].items():
        r = [e["runs"][side] for side in sides]
        text = "; ".join(f"{x['result']['ns_per_step']:.0f} ns/step (process "
                         f"{x['result']['process_ns_per_step']:.0f}) = "
                         f"{x['calibrated']['over_compiled_iteration']:.1f} ref. iterations "
                         f"(process {x['calibrated_process']['over_compiled_iteration']:.1f}), "
                         f"dt {x['result']['dt_s']:.3g} s" for x in r)
        add(f"kernel {label}", text + (f"; ratio {e['ratio']['ns_per_step']:.2f}, c.r. "
                                       f"{e['calibrated_ratio']:.2f} (process "
                                       f"{e['calibrated_process_ratio']:.2f})" if two else ""))
    for label, e in sbs["plain"].items():
        r = [e["runs"][side]["result"] for side in sides]
        add(f"moreau-python {label} [us/step]", " vs ".join(
            f"{x['ns_per_step'] / 1e3:.1f}" for x in r))
    for label, e in sbs.get("fixed_cost", {}).items():
        r = [e["runs"][side] for side in sides]
        add(f"fixed cost {label} [ms]", "; ".join(
            f"{1e3 * x['result']['wall_s']:.2f} (process {1e3 * x['result']['process_s']:.2f}) = "
            f"{x['calibrated']['over_python_iteration']:.0f} interpreted ref. iterations"
            for x in r) + (f"; ratio {e['ratio']['wall_s']:.2f}, c.r. "
                           f"{e['calibrated_ratio']:.2f}" if two else ""))
    for label, e in sbs.get("ensemble", {}).items():
        single = sbs.get("ensemble_single_run", {}).get(label)
        for side in sides:
            x = e["runs"][side]["result"]
            y = single["runs"][side]["result"] if single else None
            add(f"ensemble {label}, {side}", f"{x['wall_s']:.2f} s wall, {x['process_s']:.2f} "
                f"s process, {x['replicas']:.0f} replicas, {x['duration']:.0f} s simulated"
                + (f"; single run {y['wall_s']:.2f} s wall, {y['process_s']:.2f} s process: "
                   f"gain {y['wall_s'] / x['wall_s']:.2f} wall, "
                   f"{y['process_s'] / x['process_s']:.2f} process" if y else ""))
    for label, e in sbs["studies"].items():
        tag = " (STAND-IN, not the full study)" if e["stand_in"] else ""
        add(f"{label}{tag}", e["command"])
        for side in sides:
            r = e["runs"][side]
            rounds = r.get("rounds", [])
            best = (f" (fastest of {len(rounds)} rounds: " + ", ".join(
                f"{x['wall_s']:.1f} / {x['process_s']:.1f} s" for x in rounds) + ")"
                if len(rounds) > 1 else "")
            add(f"  {side}", f"{r['wall_s']:.1f} s wall, {r['process_s']:.1f} s process, "
                             f"{r['points']} points, {r['statuses']}{best}")
        if two:
            add("  ratio wall / process", f"{e['ratio']['wall_s']:.2f} / "
                                          f"{e['ratio']['process_s']:.2f}")
        for side, b in e.get("batch", {}).items():
            add(f"  batch {side}", f"{b['points_per_s_per_core']:.3f} points/s/core "
                f"({b['points_per_process_s']:.3f} per process s), workers "
                f"busy {100 * b['busy_share']:.0f} %, lock-step of points sharing a model "
                f"would use {100 * b['lockstep_efficiency_same_model']:.0f} % of its steps")


#: the sections of a run, in order; "side_by_side" runs against ``--against`` when given
SECTIONS = ("calibration", "compile_cache", "side_by_side", "studies", "kernel",
            "operating_points", "analysis_cost", "memory", "settled_vs_fixed", "regularised",
            "rig_cost", "contact_cost", "rig_setup", "newcomer", "mitigation")
#: "studies" is the studies of "side_by_side" alone (their rows without the workloads);
#: "mitigation" (about 10 minutes) runs when named
DEFAULT_SECTIONS = tuple(name for name in SECTIONS if name not in ("studies", "mitigation"))


def _terminate(signum: int, frame: Any) -> None:
    """SIGTERM ends the run like Ctrl-C (the temporary worktree is removed on the way out)."""
    raise KeyboardInterrupt


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small sizes (development)")
    parser.add_argument("--against", metavar="REV", default=None,
                        help="git revision to run side by side with the current code "
                             "(a temporary worktree; default: the current code alone)")
    parser.add_argument("--only", default=",".join(DEFAULT_SECTIONS),
                        help="comma list of sections to run (default: all but studies, which "
                             "side_by_side includes): " + ", ".join(SECTIONS))
    parser.add_argument("--studies", default=",".join(STUDIES),
                        help="comma list of the studies that side_by_side and studies run "
                             "(default: " + ", ".join(STUDIES) + ")")
    parser.add_argument("--study-rounds", type=int, default=1, metavar="N",
                        help="rounds of each study per side, interleaved; the fastest per side "
                             "counts (default 1; the studies of 0.2.0 take about 10 minutes "
                             "per round)")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT,
                        help="results file (default benchmarks/out/results.json; name "
                             "benchmarks/results.json to update the tracked results)")
    args = parser.parse_args(argv)
    if args.quick and args.out.resolve() == TRACKED_RESULTS.resolve():
        parser.error("--quick never overwrites the tracked benchmarks/results.json: choose "
                     "another --out")
    chosen = [name.strip() for name in args.only.split(",") if name.strip()]
    unknown = sorted(set(chosen) - set(SECTIONS))
    if unknown or not chosen:
        parser.error(f"--only {args.only!r}: unknown section(s) {', '.join(unknown)}; choose "
                     f"from {', '.join(SECTIONS)}")
    if args.study_rounds < 1:
        parser.error(f"--study-rounds {args.study_rounds}: must be an integer >= 1")
    studies = tuple(name.strip() for name in args.studies.split(",") if name.strip())
    if not studies or set(studies) - set(STUDIES):
        parser.error(f"--studies {args.studies!r}: choose from {', '.join(STUDIES)}")
    if args.against is not None:
        try:
            resolve_revision(args.against)
        except BenchmarkError as error:
            parser.error(str(error))
    sizes = QUICK if args.quick else FULL
    signal.signal(signal.SIGTERM, _terminate)
    start = time.perf_counter()
    results: dict[str, Any] = {"machine": machine(), "quick": args.quick, "sizes": sizes.__dict__,
                               "against": args.against, "command": sys.argv}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    current = Side("current", ROOT / "src")

    def with_revision(measure: Any) -> dict[str, Any]:
        """``measure(sides)`` for the current code, and REV beside it with ``--against``."""
        if args.against is None:
            result: dict[str, Any] = measure([current])
            return result
        with revision_worktree(args.against) as revision:
            result = measure([current, revision])
            return result

    def compare(workloads_too: bool = True) -> dict[str, Any]:
        return with_revision(lambda sides: side_by_side(sizes, sides, workloads_too, studies,
                                                        args.study_rounds))

    measures = {"calibration": lambda: calibration_section(sizes),
                "compile_cache": compile_cache, "side_by_side": compare,
                "studies": lambda: compare(workloads_too=False),
                "kernel": lambda: kernel_and_plain(sizes),
                "operating_points": lambda: operating_points(sizes),
                "analysis_cost": lambda: analysis_cost(sizes), "memory": lambda: memory(sizes),
                "settled_vs_fixed": lambda: settled_vs_fixed(sizes),
                "regularised": lambda: regularised(sizes),
                "rig_cost": lambda: with_revision(lambda sides: rig_cost(sizes, sides)),
                "contact_cost": lambda: with_revision(lambda sides: contact_cost(sizes, sides)),
                "rig_setup": lambda: rig_setup(sizes),
                "newcomer": lambda: newcomer(sizes),
                "mitigation": lambda: mitigation(sizes)}
    try:
        for name in SECTIONS:
            if name in chosen or name == "calibration":
                results[name] = measures[name]()
                results["wall_s"] = time.perf_counter() - start
                results["load_average_after"] = os.getloadavg()
                args.out.write_text(json.dumps(results, indent=1, default=float))  # partial
    except BenchmarkError as error:
        log(f"error: {error}")
        return 1
    except KeyboardInterrupt:
        log(f"interrupted; partial results in {args.out}")
        return 1
    print(table(results))
    print(f"results written to {args.out} ({results['wall_s']:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
