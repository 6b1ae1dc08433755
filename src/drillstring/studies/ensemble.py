"""Irregular motion averaged in parallel (docs/theory.md §5, "Ensembles of replicas"): a study
point whose irregular motion has not settled after `ENSEMBLE_AFTER` s goes on as an ensemble of
`REPLICAS` replicas, started from perturbed copies of its state at times spread over its
window and run as tasks of their own on the study's workers (local processes or Dask), in
rounds, until the combined interval (`drillstring.simulation.statistics.ensemble_interval`)
meets the tolerance or the point's simulated-time budget is spent. Replicas that settle on
different motions are reported as coexisting motions, each with its share and measures
(`drillstring.simulation.statistics.coexisting_motions`).

A point settled by `ENSEMBLE_AFTER` s (a check time of the stopping rule) is the single run's to
the bit; one whose motion then is not irregular (a slowly settling limit cycle) runs on as a
single trajectory. The parent run and every replica are plain `drillstring.solve` runs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, ClassVar

import numpy as np

from drillstring.numerics.integrator import SolverSettings
from drillstring.numerics.nominal import INITIAL_PERTURBATION, initial_state
from drillstring.physics.parameters import Parameters
from drillstring.simulation.measures import MOTIONS
from drillstring.simulation.problem import CHUNK, Problem, StoppingRule
from drillstring.simulation.runner import SimulationResult, solve
from drillstring.simulation.statistics import (
    MIN_INTERVAL_SAMPLES,
    coexisting_motions,
    ensemble_interval,
)

#: simulated time [s] after which a point whose irregular motion has not settled goes on as an
#: ensemble: a check time of the stopping rule (CHUNK-long chunks up to 10 CHUNK), so that the
#: runs settled by then stop where the single run stops
ENSEMBLE_AFTER = 10 * CHUNK
#: replicas of an ensemble (fixed, so that a point's result never depends on the workers)
REPLICAS = 8
#: shortest replica segment [s] (its own transient, cut by its MSER truncation, plus cycles)
MIN_SEGMENT = 100.0
#: a round of replicas is planned for this share of the tolerance (the estimate of the
#: spread needed is itself noisy)
PLAN_SHARE = 0.8
#: the measures of a point that an ensemble reports beside those of a single run
ENSEMBLE_MEASURES: dict[str, tuple[str, str]] = {
    "replicas": ("1", "replicas of the ensemble that averaged the point (0: a single run)"),
    "motions": ("1", "coexisting motions the replicas settled on (1: one motion)"),
    "motion_share": ("1", "share of the replicas on the reported motion (the first run's)"),
}


@dataclass(frozen=True)
class Segment:
    """What a run contributes to an ensemble: its window's measures (those of `Measures`
    named in `SEGMENT_FIELDS`, SI units), its end state shifted to t = 0 for the next
    segment of its chain, its simulated time, wall time and counters."""

    measures: dict[str, float]
    state: tuple[tuple[float, ...], tuple[float, ...]]
    duration: float
    wall_time: float
    counters: dict[str, int | float]
    status: str

    fields: ClassVar[tuple[str, ...]] = (
        "rop",
        "rop_ci",
        "efficiency",
        "efficiency_ci",
        "effective_samples",
        "efficiency_paper",
        "stick_fraction",
        "bit_speed_min",
        "bit_speed_max",
        "axial_speed_min",
        "axial_speed_max",
        "period",
        "cycles",
        "t_start",
        "t_end",
    )

    @classmethod
    def of(cls, result: SimulationResult, state: tuple[np.ndarray, np.ndarray]) -> Segment:
        m = result.measures
        values = {name: float(getattr(m, name)) for name in cls.fields}
        values["motion"] = m.motion_index
        q, u = state
        return cls(
            values,
            (tuple(q.tolist()), tuple(u.tolist())),
            float(result.duration),
            result.wall_time,
            result.counters.as_dict(),
            str(result.status),
        )

    @property
    def window(self) -> float:
        """Length of the averaging window [s] (0 without one)."""
        span = self.measures["t_end"] - self.measures["t_start"]
        return span if math.isfinite(span) else 0.0


def shifted_state(result: SimulationResult, index: int) -> tuple[np.ndarray, np.ndarray]:
    """The state of record ``index`` of ``result`` moved to t = 0, where the run's successor
    starts with the nominal motion as its delay history (eq. 8): the nominal drift q0'(t) t off
    the positions (the drive's angle then is the run's), and the axial translation (a gauge:
    the weight on bit is a force) set so that the depth of cut against that history is the
    run's at that record (the drift alone would leave (ROP - V0) t of it)."""
    trajectory = result.trajectory
    model, nominal = result.model, result.nominal
    t = float(trajectory.t[index])
    q = trajectory.q[index] - nominal.velocity * t
    past = (
        float(model.bit_angle(q))
        - 2.0 * math.pi / model.params.n
        - float(model.bit_angle(nominal.q_offset))
    ) / model.top_drive.speed(0.0)
    depth = float(model.bit_axial(q)) - float(model.bit_axial(nominal.position(past)))
    q = q + (float(trajectory.depth_of_cut[index]) - depth) * model.axial_pattern
    return q, trajectory.u[index].copy()


def _perturbed(
    result: SimulationResult, state: tuple[np.ndarray, np.ndarray], size: float
) -> tuple[np.ndarray, np.ndarray]:
    """``state`` with the paper's initial perturbation scaled by ``size`` (section 2.4)."""
    q0, _ = initial_state(result.model, result.nominal, size)
    return state[0] + (q0 - result.nominal.q_offset), state[1]


@dataclass(frozen=True)
class Replica:
    """A worker task of an ensemble (called like a point function, ``(point, params)``, both
    unused): one segment of ``duration`` [s] of ``problem`` from ``state``."""

    problem: Problem
    settings: SolverSettings
    state: tuple[tuple[float, ...], tuple[float, ...]]
    duration: float

    def __call__(self, point: Any, params: Parameters) -> Segment:
        problem = replace(
            self.problem, initial_state=self.state, stop=StoppingRule(duration=self.duration)
        )
        result = solve(problem, settings=self.settings)
        return Segment.of(result, shifted_state(result, -1))


@dataclass(frozen=True)
class Ensemble:
    """A point going on as an ensemble: its ``problem`` and ``settings``, the first run's
    segment (``parent``), the segments of each replica's chain so far (``chains``), the
    replicas of the next round (``next_round``) and the tolerance ``rtol`` and simulated-time
    budget ``budget`` [s] of the point."""

    problem: Problem
    settings: SolverSettings
    parent: Segment
    rtol: float
    budget: float
    chains: tuple[tuple[Segment, ...], ...] = ()
    next_round: tuple[Replica, ...] = field(default=())

    @property
    def simulated(self) -> float:
        """Simulated time so far [s]."""
        return self.parent.duration + sum(s.duration for c in self.chains for s in c)


def start(
    problem: Problem, result: SimulationResult, settings: SolverSettings, budget: float
) -> Ensemble:
    """The ensemble of the run ``result`` (stopped unsettled at `ENSEMBLE_AFTER` s, irregular):
    `REPLICAS` replicas from its states at times spread evenly over its window, each perturbed
    by a multiple of the paper's initial perturbation."""
    trajectory = result.trajectory
    m = result.measures
    times = m.t_end - (m.t_end - m.t_start) * np.arange(REPLICAS) / REPLICAS
    indices = np.minimum(np.searchsorted(trajectory.t, times), trajectory.t.size - 1)
    states = [
        _perturbed(result, shifted_state(result, int(i)), (r + 1) * INITIAL_PERTURBATION)
        for r, i in enumerate(indices)
    ]
    parent = Segment.of(result, states[0])
    ensemble = Ensemble(problem, settings, parent, problem.stop.accuracy.interval_rtol, budget)
    length = _segment_length(ensemble, _relative_width([parent]), parent.window)
    replicas = tuple(
        Replica(problem, settings, (tuple(q.tolist()), tuple(u.tolist())), length)
        for q, u in states
    )
    return replace(ensemble, next_round=replicas)


def _relative_width(segments: list[Segment]) -> float:
    """The larger relative half-width of ROP and efficiency of ``segments`` (nan: none)."""
    widths = [
        abs(s.measures[f"{name}_ci"] / s.measures[name])
        for s in segments
        for name in ("rop", "efficiency")
    ]
    return max(widths) if widths and all(math.isfinite(w) for w in widths) else math.nan


def _segment_length(ensemble: Ensemble, width: float, window: float) -> float:
    """Length [s] of each replica's next segment: the window that a relative half-width
    ``width`` on a window of ``window`` s predicts for PLAN_SHARE of the tolerance (the
    half-width falls like the root of the window), shared among the replicas, at least
    MIN_SEGMENT and within the budget."""
    left = (ensemble.budget - ensemble.simulated) / REPLICAS
    wanted = (
        window * (width / (PLAN_SHARE * ensemble.rtol)) ** 2
        if math.isfinite(width) and window > 0.0
        else REPLICAS * ENSEMBLE_AFTER
    )
    length = max(MIN_SEGMENT, (wanted - window) / REPLICAS)
    return max(min(length, left), 0.0)


@dataclass(frozen=True)
class Combined:
    """The measures (names of `Segment.fields`, ``motion`` and `ENSEMBLE_MEASURES`), status,
    counters and message of a finished ensemble."""

    status: str
    measures: dict[str, float]
    counters: dict[str, int | float]
    message: str


def _chain(segments: tuple[Segment, ...]) -> dict[str, float]:
    """One replica's estimate from its chain of segments: window-weighted means, the
    variance of the mean of independent segments, the summed effective samples."""
    w = np.array([s.window for s in segments])
    total = float(w.sum())
    out: dict[str, float] = {"window": total}
    kinds = {s.measures["motion"] for s in segments}
    out["motion"] = kinds.pop() if len(kinds) == 1 else math.nan
    for name in ("rop", "efficiency", "efficiency_paper", "stick_fraction"):
        values = np.array([s.measures[name] for s in segments])
        out[name] = float(np.sum(w * values) / total) if total > 0 else math.nan
    for name in ("rop", "efficiency"):
        widths = np.array([s.measures[f"{name}_ci"] for s in segments])
        out[f"{name}_ci"] = (
            float(math.sqrt(np.sum((w * widths) ** 2)) / total) if total else math.nan
        )
    out["effective_samples"] = float(sum(s.measures["effective_samples"] for s in segments))
    return out


def combine(ensemble: Ensemble) -> Combined:
    """The measures of an ensemble whose rounds are done: the first run and each replica's
    chain as members, clustered into motions (`coexisting_motions` on ROP and efficiency), the
    reported motion the first run's, its members combined by `ensemble_interval`."""
    members = [_chain((ensemble.parent,)), *(_chain(chain) for chain in ensemble.chains)]
    values = np.array([[m["rop"], m["efficiency"]] for m in members])
    widths = np.array([[m["rop_ci"], m["efficiency_ci"]] for m in members])
    kinds = np.array([m["motion"] for m in members])
    labels = coexisting_motions(values, widths, np.nan_to_num(kinds, nan=-1.0))
    motions = [
        _motion([m for m, k in zip(members, labels, strict=True) if k == label], len(members))
        for label in range(int(labels.max()) + 1)
    ]
    reported = motions[0]
    segments = [ensemble.parent, *(s for chain in ensemble.chains for s in chain)]
    measures = {
        **reported,
        "bit_speed_min": min(s.measures["bit_speed_min"] for s in segments),
        "bit_speed_max": max(s.measures["bit_speed_max"] for s in segments),
        "axial_speed_min": min(s.measures["axial_speed_min"] for s in segments),
        "axial_speed_max": max(s.measures["axial_speed_max"] for s in segments),
        "period": float(np.nanmean([s.measures["period"] for s in segments])),
        "cycles": float(sum(s.measures["cycles"] for s in segments)),
        "duration": ensemble.simulated,
        "wall_time": sum(s.wall_time for s in segments),
        "replicas": float(len(ensemble.chains)),
        "motions": float(len(motions)),
        "motion_share": reported["share"],
    }
    measures.pop("share")
    settled = (
        all(
            math.isfinite(measures[f"{n}_ci"])
            and measures[f"{n}_ci"] <= ensemble.rtol * abs(measures[n])
            for n in ("rop", "efficiency")
        )
        and measures["effective_samples"] >= MIN_INTERVAL_SAMPLES
    )
    failed = [s.status for s in segments[1:] if s.status not in ("ok",)]
    status = failed[0] if failed else ("ok" if settled else "unsettled")
    message = ""
    if len(motions) > 1:
        message = f"{len(motions)} coexisting motions: " + "; ".join(
            f"{MOTIONS[int(m['motion'])] if math.isfinite(m['motion']) else 'mixed'} "
            f"share {m['share']:.2f}, ROP {m['rop']:.6g} m/s, efficiency {m['efficiency']:.4g}"
            for m in motions
        )
    return Combined(status, measures, _counters(segments), message)


def _motion(members: list[dict[str, float]], total: int) -> dict[str, float]:
    """The measures of one motion from its members (`_chain`), its share of all ``total``."""
    w = np.array([m["window"] for m in members])
    out: dict[str, float] = {"motion": members[0]["motion"]}
    for name in ("rop", "efficiency"):
        estimate = ensemble_interval(
            np.array([m[name] for m in members]),
            np.array([m[f"{name}_ci"] for m in members]),
            np.array([m["effective_samples"] for m in members]),
            w,
        )
        out[name], out[f"{name}_ci"] = estimate.mean, estimate.half_width
        out.setdefault("effective_samples", estimate.effective_samples)
        out["effective_samples"] = min(out["effective_samples"], estimate.effective_samples)
    for name in ("efficiency_paper", "stick_fraction"):
        out[name] = float(np.sum(w * np.array([m[name] for m in members])) / w.sum())
    out["share"] = len(members) / total
    return out


def _counters(segments: list[Segment]) -> dict[str, int | float]:
    """The counters of all runs: sums, the largest of the maxima, the step-weighted mean of
    the mean iterations."""
    out: dict[str, int | float] = {}
    steps = [float(s.counters.get("steps", 0)) for s in segments]
    for key in {k for s in segments for k in s.counters}:
        values = [s.counters[key] for s in segments if key in s.counters]
        if key.startswith("max_") or key.endswith("_max") or key == "wall_limit_hit":
            out[key] = max(values)
        elif key.endswith("_mean"):
            weights = [w for s, w in zip(segments, steps, strict=True) if key in s.counters]
            out[key] = float(np.average(values, weights=weights)) if sum(weights) else values[0]
        else:
            out[key] = sum(values)
    return out


def advance(ensemble: Ensemble, segments: list[Segment]) -> Ensemble | Combined:
    """The ensemble after a round's ``segments`` (one per replica, in order): the next round
    when the combined interval misses the tolerance and budget is left, else `Combined`."""
    chains = (
        tuple((s,) for s in segments)
        if not ensemble.chains
        else tuple((*c, s) for c, s in zip(ensemble.chains, segments, strict=True))
    )
    done = replace(ensemble, chains=chains, next_round=())
    combined = combine(done)
    left = done.budget - done.simulated
    if combined.status != "unsettled" or left < REPLICAS * MIN_SEGMENT:
        return combined
    m = combined.measures
    width = max(abs(m["rop_ci"] / m["rop"]), abs(m["efficiency_ci"] / m["efficiency"]))
    window = sum(c["window"] for c in map(_chain, chains)) + ensemble.parent.window
    length = _segment_length(done, width, window)
    return replace(
        done,
        next_round=tuple(
            Replica(done.problem, done.settings, chain[-1].state, length) for chain in chains
        ),
    )


def solve_or_spread(problem: Problem, settings: SolverSettings) -> SimulationResult | Ensemble:
    """``problem`` solved as a single run, or the `Ensemble` it goes on as: a run that stops
    when settled is first run to `ENSEMBLE_AFTER` s (a check time of the stopping rule, so it
    is the single run's to there); settled by then, or stopped for another reason, it is the
    single run's result; irregular and unsettled only for the width of its interval (past its
    transient, not growing, with enough cycles: the tests of
    `drillstring.simulation.analysis.Trajectory.steady_measures` that need no interval), it
    goes on as an ensemble within the problem's ``max_duration``; else (a motion still
    growing or drifting, a limit cycle still settling) it runs again as the single run does."""
    stop = problem.stop
    if stop.fixed or stop.max_duration <= ENSEMBLE_AFTER:
        return solve(problem, settings=settings)
    first = solve(
        replace(problem, stop=replace(stop, max_duration=ENSEMBLE_AFTER)), settings=settings
    )
    if first.duration < ENSEMBLE_AFTER - 0.5 * first.dt or first.diverged_at is not None:
        return first  # (settled or stopped before the check at ENSEMBLE_AFTER: the single run)
    decision = first.trajectory.steady_measures(
        interval_rtol=stop.accuracy.interval_rtol, decision_only=True
    )
    if decision.settled:  # settled at the check: the single run stops there too
        return first
    # irregular, past its transient, not growing, enough cycles: only its interval is too wide
    if decision.motion == "irregular" and str(first.status) in ("ok", "unsettled"):
        return start(problem, replace(first, measures=decision), settings, stop.max_duration)
    return solve(problem, settings=settings)
