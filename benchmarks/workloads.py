"""Workloads of the benchmark suite that run in a fresh process against any code version, and
the fixed calibration workload that makes their timings machine-independent.

``python -m benchmarks.workloads WORKLOAD JSON-ARGUMENTS`` (in the repository root) runs one
workload with whatever `drillstring` the interpreter imports (``benchmarks/run.py --against
REV`` points PYTHONPATH at the ``src`` of a worktree of REV) and prints one JSON object. The
workloads use only calls that the package has had since the code before the speed work of 0.2.0
(``--against pre-speed``):
`drillstring.solve` of a `Problem`, the result's measures and counters, and
`Integrator.advance`; newer counters are read where they exist. Every timing comes with wall
time and process time, the threads that ran and the calibration measured in the same process.

Calibration: `reference_loop` is a fixed piece of floating-point arithmetic (a semi-implicit
Euler step of a damped oscillator with a velocity clamp, 13 operations in one dependency chain
per iteration) that does not change between code versions. Compiled by numba it measures the
machine's speed for compiled code (ns per iteration); its own source run by the interpreter
(``reference_loop.py_func``) measures the speed of interpreted Python. Ratios of a timing to
these are what another machine reproduces.
"""

from __future__ import annotations

import json
import math
import os
import sys
import threading
import time
from collections.abc import Callable
from typing import Any

from numba import njit

#: iterations of the compiled calibration loop (about 20 ms)
COMPILED_ITERATIONS = 2_000_000
#: iterations of the interpreted calibration loop (about 10 ms)
PYTHON_ITERATIONS = 20_000
#: repeats of each calibration loop (the shortest counts: short repeats find a slice of time
#: in which a shared core was not taken by another process)
CALIBRATION_REPEATS = 10
#: pause before a rig's timed chunks [s]: the BLAS threads of its set-up (the eigenvalue problem
#: of the default step) spin for a while after their last call, and their process time would
#: count as the kernel's (process time above wall time at N = 50)
BLAS_REST_S = 0.5


@njit(cache=True)
def reference_loop(n: int) -> float:
    """The calibration arithmetic: ``n`` semi-implicit Euler steps of x'' = -x - 0.1 x' with
    step 1e-3 and |x'| clamped at 2 (returns the final x + x', so nothing is optimised away)."""
    x, v = 1.0, 0.0
    h = 1e-3
    for _ in range(n):
        v = v + h * (-x - 0.1 * v)
        v = min(max(v, -2.0), 2.0)
        x = x + h * v
        x = x * 0.9999999 + 1e-9
    return x + v


def threads() -> dict[str, int]:
    """Threads of this process: numba's thread pool size, Python threads, OS threads."""
    import numba

    with open("/proc/self/status") as status:
        os_threads = next(
            (int(line.split()[1]) for line in status if line.startswith("Threads:")), -1
        )
    return {
        "numba": int(numba.get_num_threads()),
        "python": threading.active_count(),
        "os": os_threads,
    }


def timed(function: Callable[[], Any]) -> tuple[dict[str, float], Any]:
    """({"wall_s", "process_s"}, result) of one call of ``function``."""
    wall, cpu = time.perf_counter(), time.process_time()
    result = function()
    return {"wall_s": time.perf_counter() - wall, "process_s": time.process_time() - cpu}, result


def best(function: Callable[[], Any], repeats: int) -> tuple[dict[str, float], Any]:
    """The shortest wall time of ``repeats`` calls (with its process time), and its result."""
    runs = [timed(function) for _ in range(max(1, repeats))]
    return min(runs, key=lambda run: run[0]["wall_s"])


def calibration() -> dict[str, Any]:
    """ns per iteration of `reference_loop`, compiled and interpreted: the shortest wall time
    and, separately, the shortest process time of `CALIBRATION_REPEATS` runs."""
    reference_loop(10)  # compile or load from the cache before timing
    out = {}
    for name, function, n in (
        ("compiled", reference_loop, COMPILED_ITERATIONS),
        ("python", reference_loop.py_func, PYTHON_ITERATIONS),
    ):
        runs = [timed(lambda f=function, n=n: f(n))[0] for _ in range(CALIBRATION_REPEATS)]
        wall = min(run["wall_s"] for run in runs)
        cpu = min(run["process_s"] for run in runs)
        out[name] = {
            "iterations": n,
            "wall_s": wall,
            "process_s": cpu,
            "ns_per_iteration": wall / n * 1e9,
            "process_ns_per_iteration": cpu / n * 1e9,
        }
    return out


# ------------------------------------------------------------------------------------------
# workloads (each returns a JSON-ready dict)


def _problem(
    model: str,
    inputs: dict[str, float],
    duration: float | None = None,
    max_duration: float | None = None,
) -> Any:
    """The operating point as a `Problem`: a fixed ``duration`` [s], or stop when settled (at
    most ``max_duration`` [s]; None: the package's default)."""
    from drillstring import Problem, Scenario, StoppingRule

    cap = {} if max_duration is None else {"max_duration": max_duration}
    return Problem(model, Scenario(**inputs), stop=StoppingRule(duration=duration, **cap))


def _counted(counters: Any) -> dict[str, Any]:
    """The counters by name: a `Counters` (its ``as_dict``) or, before it, a dict."""
    return counters.as_dict() if hasattr(counters, "as_dict") else dict(counters)


def _iterations(counters: dict[str, Any]) -> dict[str, Any]:
    """Per-step solver work from the result's counters (mean and max sweeps per step, and the
    certificate), under whatever names this code version has."""
    keys = [k for k in counters if "iteration" in k or "sweep" in k or "residual" in k]
    keys += [k for k in ("steps", "uncertified_steps", "nonconverged_steps") if k in counters]
    return {k: counters[k] for k in keys}


def point(
    model: str, inputs: dict[str, float], repeats: int = 1, max_duration: float | None = None
) -> dict[str, Any]:
    """One operating point, stop when settled (the default tolerance, at most
    ``max_duration`` [s]), after a warm-up: the best of ``repeats`` (wall and process time of
    `drillstring.solve`, model build included), steps taken, simulated time, and the measures
    with their 95 % intervals."""
    from drillstring import solve

    solve(_problem(model, inputs, duration=1.0))  # load the compiled kernel
    times, result = best(lambda: solve(_problem(model, inputs, None, max_duration)), repeats)
    m = result.measures
    steps = _counted(result.counters).get("steps", result.duration / result.dt)
    return {
        **times,
        "status": str(result.status),
        "simulated_s": float(result.duration),
        "dt_s": float(result.dt),
        "steps": int(steps),
        "ns_per_step_in_run": times["wall_s"] / steps * 1e9,
        "rop": float(m.rop),
        "rop_ci": float(getattr(m, "rop_ci", math.nan)),
        "efficiency": float(m.efficiency),
        "efficiency_ci": float(getattr(m, "efficiency_ci", math.nan)),
        "motion": str(getattr(m, "motion", "")),
        "solver": _iterations(_counted(result.counters)),
    }


def kernel(
    model: str, inputs: dict[str, float], warmup: float, seconds: float, repeats: int
) -> dict[str, Any]:
    """Kernel time per step at the operating point, past a ``warmup`` [s] transient: the best
    of ``repeats`` chunks of ``seconds`` of `Integrator.advance` (wall and process time). Where
    the integrator cannot be built as at 0.2.0, the time of a fixed-duration solve per step
    (``"via": "solve"``, which includes the analysis)."""
    try:
        from drillstring.numerics.integrator import Integrator
        from drillstring.numerics.nominal import initial_state, nominal_solution

        built = _problem(model, inputs).build()
        nominal = nominal_solution(built)
        integrator = Integrator(built, nominal, *initial_state(built, nominal))
    except (ImportError, TypeError, AttributeError) as error:
        return _kernel_via_solve(model, inputs, warmup, seconds, repeats, repr(error))
    integrator.advance(warmup)
    steps = round(seconds / integrator.dt)
    runs = []
    for _ in range(max(1, repeats)):
        before = _counted(integrator.counters).get("steps", 0)
        times, _ = timed(lambda: integrator.advance(seconds))
        taken = _counted(integrator.counters).get("steps", 0) - before or steps
        runs.append((times, taken))
    times, taken = min(runs, key=lambda run: run[0]["wall_s"] / run[1])
    counters = _counted(integrator.counters)
    return {
        "via": "integrator",
        "dt_s": float(integrator.dt),
        "steps_timed": int(taken),
        "ns_per_step": times["wall_s"] / taken * 1e9,
        "process_ns_per_step": times["process_s"] / taken * 1e9,
        "solver": _iterations(counters),
    }


def _rig_row(setup: Any, warmup: float, steps: int, repeats: int) -> dict[str, Any]:
    """Kernel time per step of the rig ``setup`` (a `RigSetup`) at its file's operating point
    with the default step: past a ``warmup`` [s] transient, the best of ``repeats`` chunks of
    ``steps`` steps of `Integrator.advance` (wall and process time), with the model's size
    (n_dof, n_laws, its contact discs), the time to build the model, to make the integrator
    (default step included) and, where the code has them, to prepare the step's matrices
    (`step_operators`)."""
    from drillstring import Problem
    from drillstring.numerics import integrator as integrator_module
    from drillstring.numerics.integrator import Integrator
    from drillstring.numerics.nominal import initial_state, nominal_solution

    built, model = timed(lambda s=setup: Problem(s).build())
    nominal = nominal_solution(model)
    start = initial_state(model, nominal)
    prepared, integrator = timed(lambda m=model, n=nominal, s=start: Integrator(m, n, *s))
    operators = getattr(integrator_module, "step_operators", None)  # the step's matrices
    operators_s = (
        timed(lambda f=operators, m=model, dt=integrator.dt: f(m, dt))[0]["wall_s"]
        if operators is not None
        else math.nan
    )
    integrator.advance(warmup)
    time.sleep(BLAS_REST_S)  # (the set-up's BLAS threads stop spinning: process time)
    chunk = steps * integrator.dt
    runs = [timed(lambda i=integrator, d=chunk: i.advance(d)) for _ in range(repeats)]
    times = min((run[0] for run in runs), key=lambda t: t["wall_s"])
    factor = getattr(integrator.operators, "factor", None)
    return {
        "n_dof": int(model.n_dof),
        "n_laws": int(model.n_laws),
        "contacts": int((model.disc_bounds > 0.0).sum()),
        "dt_s": float(integrator.dt),
        "build_s": built["wall_s"],
        "integrator_s": prepared["wall_s"],
        "step_operators_s": operators_s,
        # the step's linear algebra (`StepOperators`: block path or factorised path)
        "path": "factorised" if factor else "block",
        "factor_entries": factor.entries if factor else 0,
        "G_entries": int((integrator.G != 0.0).sum()),
        "steps_timed": steps,
        "ns_per_step": times["wall_s"] / steps * 1e9,
        "process_ns_per_step": times["process_s"] / steps * 1e9,
        "solver": _iterations(_counted(integrator.counters)),
    }


def rig_cost(
    rig: str, elements: list[int], warmup: float, steps: int, repeats: int
) -> dict[str, Any]:
    """Kernel time per step of the built-in example ``rig`` against the elements per section N
    (each of ``elements``; `_rig_row`). Needs a code version with rigs
    (`drillstring.simulation.rigs`)."""
    from drillstring.physics.discretisation import Discretisation
    from drillstring.physics.rig import load_rig
    from drillstring.simulation.rigs import RigSetup

    rows = []
    for n_elements in elements:
        setup = RigSetup(load_rig(rig), Discretisation(elements_per_section=n_elements))
        rows.append({"elements_per_section": n_elements, **_rig_row(setup, warmup, steps, repeats)})
    return {"rig": rig, "rows": rows}


def contact_cost(
    rig: str, element_lengths: list[float], warmup: float, steps: int, repeats: int
) -> dict[str, Any]:
    """Kernel time per step of the built-in example ``rig`` meshed with elements of each of
    ``element_lengths`` [m] (one contact disc per node along the deviated well: their number
    set by the length; `_rig_row`)."""
    from drillstring.physics.discretisation import Discretisation
    from drillstring.physics.rig import load_rig
    from drillstring.simulation.rigs import RigSetup

    rows = []
    for length in element_lengths:
        setup = RigSetup(load_rig(rig), Discretisation(element_length=length))
        rows.append({"element_length_m": length, **_rig_row(setup, warmup, steps, repeats)})
    return {"rig": rig, "rows": rows}


def _resident_bytes() -> int:
    """This process's resident memory now [B] (/proc/self/statm)."""
    with open("/proc/self/statm") as statm:
        return int(statm.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def rig_setup(rig: str, elements_per_section: int) -> dict[str, Any]:
    """Memory and time of setting up the built-in example ``rig`` at ``elements_per_section``,
    in this (fresh) process: building the model (`RigSetup.build` at the file's operating point:
    discretisation, assembly, contacts, the `Model`), then the integrator's set-up, all a run
    does before its first step (the nominal solution and initial state, the default step, an
    eigenvalue problem of the model, `step_operators`, the `Integrator`: the compressed Delassus
    matrix, the kernel's arrays, the delay history). Wall and process time of each, the traced
    peak (tracemalloc: numpy's arrays) of each, and the process's peak resident memory
    (``ru_maxrss``) above its peak before the build (the base: imports, and the kernel loaded by
    a one-element-per-section set-up first; 0 where the set-up stays below it)."""
    import resource
    import tracemalloc

    from drillstring.numerics.integrator import Integrator
    from drillstring.numerics.nominal import initial_state, nominal_solution
    from drillstring.physics.discretisation import Discretisation
    from drillstring.physics.rig import load_rig
    from drillstring.simulation.rigs import RigSetup

    def integrator(model: Any) -> Any:
        nominal = nominal_solution(model)
        return Integrator(model, nominal, *initial_state(model, nominal))

    setup = RigSetup(load_rig(rig), Discretisation(elements_per_section=elements_per_section))
    scenario = setup.scenario()
    small = RigSetup(load_rig(rig), Discretisation(elements_per_section=1)).build(scenario).model
    integrator(small)  # (the kernel loaded: not part of the set-up)
    resident = _resident_bytes()
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024  # the peak so far
    tracemalloc.start()
    build_times, built = timed(lambda: setup.build(scenario))
    build_traced = tracemalloc.get_traced_memory()[1]
    build_rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    tracemalloc.reset_peak()
    model = built.model
    step_times, run = timed(lambda: integrator(model))
    step_traced = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    step_rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    elements = sum(piece.top != piece.bottom for piece in built.structure.pieces)
    return {
        "rig": rig,
        "elements_per_section": elements_per_section,
        "elements": int(elements),
        "n_dof": int(model.n_dof),
        "n_laws": int(model.n_laws),
        "resident_before_MB": resident / 1e6,
        "base_peak_rss_MB": before / 1e6,
        "build_wall_s": build_times["wall_s"],
        "build_process_s": build_times["process_s"],
        "build_traced_peak_MB": build_traced / 1e6,
        "build_peak_rss_above_base_MB": (build_rss - before) / 1e6,
        "peak_rss_MB": step_rss / 1e6,
        "integrator_setup_wall_s": step_times["wall_s"],
        "integrator_setup_process_s": step_times["process_s"],
        "integrator_setup_traced_peak_MB": step_traced / 1e6,
        "peak_rss_above_base_MB": (step_rss - before) / 1e6,
        "G_entries": int(run.G.nnz if hasattr(run.G, "nnz") else (run.G != 0.0).sum()),
        "G_MB": float(
            run.G.data.nbytes + run.G.indices.nbytes + run.G.indptr.nbytes
            if hasattr(run.G, "indptr")
            else run.G.nbytes
        )
        / 1e6,
        "model_matrices_MB": sum(
            a.data.nbytes + a.indices.nbytes + a.indptr.nbytes if hasattr(a, "indptr") else a.nbytes
            for a in (model.M, model.K, model.C, model.W)
        )
        / 1e6,
    }


def _kernel_via_solve(
    model: str, inputs: dict[str, float], warmup: float, seconds: float, repeats: int, why: str
) -> dict[str, Any]:
    from drillstring import solve

    solve(_problem(model, inputs, duration=1.0))
    times, result = best(lambda: solve(_problem(model, inputs, duration=warmup + seconds)), repeats)
    steps = _counted(result.counters)["steps"]
    return {
        "via": "solve",
        "why": why,
        "dt_s": float(result.dt),
        "steps_timed": int(steps),
        "ns_per_step": times["wall_s"] / steps * 1e9,
        "process_ns_per_step": times["process_s"] / steps * 1e9,
        "solver": _iterations(_counted(result.counters)),
    }


def plain(model: str, inputs: dict[str, float], steps: int) -> dict[str, Any]:
    """The "moreau-python" method (the kernel's source run by the interpreter) over a fixed
    number of ``steps`` of the operating point: ns per step, wall and process time."""
    from drillstring import solve

    probe = solve(_problem(model, inputs, duration=1e-3))
    problem = _problem(model, inputs, duration=steps * probe.dt)
    times, result = timed(lambda: solve(problem, "moreau-python"))
    taken = _counted(result.counters).get("steps", steps)
    return {
        **times,
        "steps": int(taken),
        "ns_per_step": times["wall_s"] / taken * 1e9,
        "process_ns_per_step": times["process_s"] / taken * 1e9,
    }


def warmup() -> dict[str, Any]:
    """Load (or compile) the kernel for both models; the time this takes."""
    from drillstring import solve

    times, _ = timed(
        lambda: [solve(_problem(model, {}, duration=0.1)) for model in ("benchmark", "ast")]
    )
    return times


def fixed_cost(model: str, inputs: dict[str, float], repeats: int = 20) -> dict[str, Any]:
    """The fixed cost of one stop-when-settled `drillstring.solve` at the operating point: its
    wall (and process) time less the time spent in the compiled kernel's ``advance`` (timed by
    wrapping it: building the model, the step's operators, the nominal solution, the analysis
    of each chunk, the records), the best of ``repeats`` after a warm-up."""
    from drillstring import solve
    from drillstring.numerics import kernel as compiled

    inside = {"wall_s": 0.0, "process_s": 0.0}
    advance = compiled.advance

    def timed_advance(*args: Any, **kwargs: Any) -> Any:
        times, out = timed(lambda: advance(*args, **kwargs))
        inside["wall_s"] += times["wall_s"]
        inside["process_s"] += times["process_s"]
        return out

    solve(_problem(model, inputs))  # load the compiled kernel, build the caches
    compiled.advance = timed_advance
    try:
        runs = []
        for _ in range(max(1, repeats)):
            inside.update(wall_s=0.0, process_s=0.0)
            times, result = timed(lambda: solve(_problem(model, inputs)))
            runs.append({k: times[k] - inside[k] for k in times} | {"kernel_s": inside["wall_s"]})
    finally:
        compiled.advance = advance
    best_run = min(runs, key=lambda run: run["wall_s"])
    return {**best_run, "simulated_s": float(result.duration), "status": str(result.status)}


def ensemble_point(
    model: str, inputs: dict[str, float], jobs: int, gain: float | None
) -> dict[str, Any]:
    """One design point as a study on ``jobs`` local workers (no store): with ``gain`` (the
    point function's ``ensemble``, `drillstring.studies.ensemble`; 0: an ensemble wherever the
    point is eligible) where the code has ensembles, else the single run. Wall and process
    time (this process and its workers), the measures and the replicas used."""
    import resource
    from dataclasses import fields, replace

    from drillstring import studies
    from drillstring.physics.parameters import load_parameters
    from drillstring.studies.points import Simulation

    design = {k: inputs[k] for k in ("lead_angle", "K_b") if k in inputs}
    study = studies.sweep_study(
        W0=(inputs["W0"],),
        Omega0=(inputs["Omega0"],),
        W0_fixed=inputs["W0"],
        Omega0_fixed=inputs["Omega0"],
        inclinations=(inputs.get("inclination", 0.0),),
        cases=("ast_delta1" if model == "ast" else "benchmark",),
        params=load_parameters(**design),
    )
    has_ensemble = "ensemble" in {f.name for f in fields(Simulation)}
    if has_ensemble and gain is not None:
        study = replace(study, function=Simulation(ensemble=gain))

    def used() -> float:
        own = resource.getrusage(resource.RUSAGE_SELF)
        children = resource.getrusage(resource.RUSAGE_CHILDREN)
        return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime

    before = used()
    times, outcome = timed(lambda: studies.run_studies([study], jobs=jobs))
    data = outcome.datasets[0]

    def value(name: str) -> float:
        variable = f"{name}_vs_W0"
        return float(data[variable].values.ravel()[0]) if variable in data else math.nan

    return {
        "wall_s": times["wall_s"],
        "process_s": used() - before,
        "ensemble": has_ensemble and gain is not None,
        **{n: value(n) for n in ("rop", "rop_ci", "efficiency", "efficiency_ci", "duration")},
        "replicas": value("replicas"),
    }


WORKLOADS: dict[str, Callable[..., dict[str, Any]]] = {
    "fixed_cost": fixed_cost,
    "ensemble_point": ensemble_point,
    "point": point,
    "kernel": kernel,
    "plain": plain,
    "rig_cost": rig_cost,
    "contact_cost": contact_cost,
    "rig_setup": rig_setup,
    "warmup": warmup,
}


def main(argv: list[str]) -> int:
    """Run the workload ``argv[0]`` with the keyword arguments of the JSON object ``argv[1]``
    and print its result, the calibration and the threads as one JSON object."""
    import drillstring

    name, arguments = argv[0], json.loads(argv[1]) if len(argv) > 1 else {}
    load_before = os.getloadavg()
    result = WORKLOADS[name](**arguments)
    print(
        json.dumps(
            {
                "workload": name,
                "result": result,
                "threads": threads(),
                "calibration": calibration(),
                "load_average": [load_before, os.getloadavg()],
                "drillstring": {
                    "version": getattr(drillstring, "__version__", "?"),
                    "file": drillstring.__file__,
                },
            }
        )
    )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
