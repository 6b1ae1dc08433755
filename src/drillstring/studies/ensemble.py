"""Irregular motion averaged in parallel (docs/theory.md §5, "Ensembles of replicas"): a study
point whose irregular motion passes every settling test but its interval's goes on, when that
is predicted to take less simulated time than its single run, as an ensemble of `REPLICAS`
replicas, perturbed copies of the point's run (the paper's initial perturbation times 2, 3,
...), run as tasks of their own on the study's workers (local processes or Dask), in rounds,
until the combined interval (`drillstring.simulation.statistics.ensemble_interval`) meets the
tolerance or the point's simulated-time budget is spent. Replicas that settle on different
motions are reported as coexisting motions, each with its share and measures
(`drillstring.simulation.statistics.coexisting_motions`).

A replica starts at t = 0, not from the handed-over run's late state: the state of a delayed
system is its whole last delay interval, and a run starts from the nominal motion as its
history (eq. 8), which a late state's stick-slip twist lies outside of (the delay lookup then
misses). Every other point is its single run to the bit (`solve`'s ``hand_over`` only reads).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, ClassVar

import numpy as np

from drillstring.numerics.integrator import SolverSettings
from drillstring.physics.parameters import Parameters
from drillstring.simulation.measures import MOTIONS, Measures
from drillstring.simulation.problem import CHUNK, Problem, StoppingRule
from drillstring.simulation.runner import SimulationResult, solve
from drillstring.simulation.statistics import (
    MIN_EFFECTIVE_SAMPLES,
    MIN_INTERVAL_SAMPLES,
    coexisting_motions,
    ensemble_interval,
)

#: simulated time [s] after which a point whose irregular motion has not settled goes on as an
#: ensemble: a check time of the stopping rule (CHUNK-long chunks up to 10 CHUNK), so that the
#: runs settled by then stop where the single run stops
ENSEMBLE_AFTER = 10 * CHUNK
#: a point goes on as an ensemble when its single run is predicted to need at least this many
#: times the ensemble's simulated time (`solve_or_spread`): 1, never more work in all
ENSEMBLE_GAIN = 1.0
#: replicas of an ensemble (fixed, so that a point's result never depends on the workers)
REPLICAS = 8
#: shortest window planned for a replica [s] (beyond the transient it repeats)
MIN_SEGMENT = 100.0
#: a round of replicas is planned for this share of the tolerance (the estimate of the
#: spread needed is itself noisy)
PLAN_SHARE = 0.8
#: the measures of a point that an ensemble reports beside those of a single run
ENSEMBLE_MEASURES: dict[str, tuple[str, str]] = {
    "replicas": ("1", "replicas of the ensemble that averaged the point (0: a single run)"),
    "motions": ("1", "coexisting motions the replicas settled on (1: one motion)"),
    "motion_share": (
        "1",
        "share of the ensemble's members (its first run and the replicas) on the reported "
        "motion, the first run's",
    ),
}


@dataclass(frozen=True)
class Segment:
    """What a run contributes to an ensemble: its window's measures (those of `Measures`
    named in ``fields``, and ``motion``, SI units), its simulated time, wall time, counters and
    status."""

    measures: dict[str, float]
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
    def of(cls, result: SimulationResult) -> Segment:
        m = result.measures
        values = {name: float(getattr(m, name)) for name in cls.fields}
        values["motion"] = m.motion_index
        return cls(
            values,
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


@dataclass(frozen=True)
class Replica:
    """A worker task of an ensemble (called like a point function, ``(point, params)``, both
    unused): ``problem`` with the initial ``perturbation`` [L*] for exactly ``duration`` [s]."""

    problem: Problem
    settings: SolverSettings
    perturbation: float
    duration: float

    def __call__(self, point: Any, params: Parameters) -> Segment:
        problem = replace(
            self.problem,
            perturbation=self.perturbation,
            stop=StoppingRule(duration=self.duration, accuracy=self.problem.stop.accuracy),
        )
        return Segment.of(solve(problem, settings=self.settings))


@dataclass(frozen=True)
class Ensemble:
    """A point going on as an ensemble: its ``problem`` and ``settings``, the handed-over run's
    segment (``parent``), the replicas' segments so far (``members``), the replicas of the next
    round (``next_round``), and the tolerance ``rtol`` and simulated-time budget ``budget`` [s]
    of the point."""

    problem: Problem
    settings: SolverSettings
    parent: Segment
    rtol: float
    budget: float
    members: tuple[Segment, ...] = ()
    next_round: tuple[Replica, ...] = field(default=())

    @property
    def simulated(self) -> float:
        """Simulated time so far [s]."""
        return self.parent.duration + sum(s.duration for s in self.members)

    def round(self, length: float) -> Ensemble:
        """This ensemble with a next round of `REPLICAS` replicas of ``length`` [s], perturbed
        by the next multiples of the problem's initial perturbation."""
        done = len(self.members)
        replicas = tuple(
            Replica(
                self.problem,
                self.settings,
                (done + r + 2) * self.problem.perturbation,
                length,
            )
            for r in range(REPLICAS)
        )
        return replace(self, next_round=replicas)


def start(
    problem: Problem, result: SimulationResult, settings: SolverSettings, budget: float
) -> Ensemble:
    """The ensemble of the run ``result`` (handed over unsettled, its window irregular): its
    first round replicas as long as the run plus the planned window of each."""
    parent = Segment.of(result)
    ensemble = Ensemble(problem, settings, parent, problem.stop.accuracy.interval_rtol, budget)
    return ensemble.round(_segment_length(ensemble, _width(result.measures), parent.window))


def _planned(width: float, window: float, rtol: float) -> float:
    """Length [s] of each replica's next segment: the window that a relative half-width
    ``width`` on a window of ``window`` s predicts for PLAN_SHARE of the tolerance ``rtol``
    (the half-width falls like the root of the window), shared among the replicas, and at
    least MIN_SEGMENT (a segment's own transient, cut by its MSER truncation, plus cycles)."""
    wanted = (
        window * (width / (PLAN_SHARE * rtol)) ** 2
        if math.isfinite(width) and window > 0.0
        else REPLICAS * ENSEMBLE_AFTER
    )
    return max(MIN_SEGMENT, (wanted - window) / REPLICAS)


def _segment_length(ensemble: Ensemble, width: float, window: float) -> float:
    """Duration [s] of each replica of the next round: the handed-over run's transient (its
    window's start) plus `_planned`, within what is left of the ensemble's budget."""
    left = (ensemble.budget - ensemble.simulated) / REPLICAS
    transient = ensemble.parent.measures["t_start"]
    return max(min(transient + _planned(width, window, ensemble.rtol), left), 0.0)


def _width(measures: Measures) -> float:
    """The larger relative 95 % half-width of ROP and efficiency of ``measures`` (nan: none)."""
    return max(
        abs(measures.rop_ci / measures.rop), abs(measures.efficiency_ci / measures.efficiency)
    )


def single_remaining(measures: Measures, rtol: float) -> float:
    """Simulated time [s] the single run is predicted to need beyond the window of
    ``measures`` (irregular, passing every test but the interval's) to settle: the half-width
    falls like the root of the window (to ``rtol``) and the effective samples grow like it (to
    `MIN_EFFECTIVE_SAMPLES`; an interval not available counts by its samples alone)."""
    window = measures.t_end - measures.t_start
    width = _width(measures)
    growth = max(
        (width / rtol) ** 2 if math.isfinite(width) else 1.0,
        MIN_EFFECTIVE_SAMPLES / measures.effective_samples,
    )
    return window * max(growth - 1.0, 0.0)


def ensemble_cost(measures: Measures, rtol: float) -> float:
    """Simulated time [s] the first round of an ensemble from the window of ``measures`` is
    planned to take (`_segment_length`, without the budget): `REPLICAS` replicas, each with
    the transient before the window."""
    window = measures.t_end - measures.t_start
    return REPLICAS * (measures.t_start + _planned(_width(measures), window, rtol))


@dataclass(frozen=True)
class Combined:
    """The measures (names of `Segment.fields`, ``motion`` and `ENSEMBLE_MEASURES`), status,
    counters and message of a finished ensemble."""

    status: str
    measures: dict[str, float]
    counters: dict[str, int | float]
    message: str


def combine(ensemble: Ensemble) -> Combined:
    """The measures of an ensemble whose rounds are done: the handed-over run and the replicas
    as members, clustered into motions (`coexisting_motions` on ROP and efficiency), the
    reported motion the handed-over run's, its members combined by
    `ensemble_interval` (window-weighted), its share the members' on it."""
    segments = [ensemble.parent, *ensemble.members]
    values = np.array([[s.measures["rop"], s.measures["efficiency"]] for s in segments])
    widths = np.array([[s.measures["rop_ci"], s.measures["efficiency_ci"]] for s in segments])
    labels = coexisting_motions(values, widths)
    motions = [
        _motion([s for s, k in zip(segments, labels, strict=True) if k == label], len(segments))
        for label in range(int(labels.max()) + 1)
    ]
    reported = dict(motions[0])
    on = [s for s, k in zip(segments, labels, strict=True) if k == 0]
    measures = {
        **reported,
        "bit_speed_min": min(s.measures["bit_speed_min"] for s in on),
        "bit_speed_max": max(s.measures["bit_speed_max"] for s in on),
        "axial_speed_min": min(s.measures["axial_speed_min"] for s in on),
        "axial_speed_max": max(s.measures["axial_speed_max"] for s in on),
        "period": float(np.nanmean([s.measures["period"] for s in on])),
        "cycles": float(sum(s.measures["cycles"] for s in on)),
        "super_period": 0.0,
        "change": math.nan,
        "duration": ensemble.simulated,
        "wall_time": sum(s.wall_time for s in segments),
        "replicas": float(len(ensemble.members)),
        "motions": float(len(motions)),
        "motion_share": reported.pop("share"),
    }
    settled = measures["effective_samples"] >= MIN_INTERVAL_SAMPLES and all(
        measures[f"{n}_ci"] <= ensemble.rtol * abs(measures[n]) for n in ("rop", "efficiency")
    )
    failed = [s.status for s in ensemble.members if s.status != "ok"]
    status = failed[0] if failed else ("ok" if settled else "unsettled")
    message = ""
    if len(motions) > 1:
        message = f"{len(motions)} coexisting motions: " + "; ".join(
            f"{MOTIONS[int(m['motion'])] if m['motion'] >= 0 else 'none'} share "
            f"{m['share']:.3g}, ROP {m['rop']:.6g} m/s, efficiency {m['efficiency']:.5g}"
            for m in motions
        )
    return Combined(status, measures, _counters(segments), message)


def _motion(members: list[Segment], total: int) -> dict[str, float]:
    """The measures of one motion from its ``members``, and its share of all ``total``."""
    w = np.array([s.window for s in members])
    out: dict[str, float] = {"motion": members[0].measures["motion"]}
    samples = []
    for name in ("rop", "efficiency"):
        estimate = ensemble_interval(
            np.array([s.measures[name] for s in members]),
            np.array([s.measures[f"{name}_ci"] for s in members]),
            np.array([s.measures["effective_samples"] for s in members]),
            w,
        )
        out[name], out[f"{name}_ci"] = estimate.mean, estimate.half_width
        samples.append(estimate.effective_samples)
    out["effective_samples"] = min(samples)
    for name in ("efficiency_paper", "stick_fraction"):
        out[name] = float(np.sum(w * np.array([s.measures[name] for s in members])) / w.sum())
    out["share"] = len(members) / total
    return out


def _counters(segments: list[Segment]) -> dict[str, int | float]:
    """The counters of all runs: sums, the largest of the maxima, the step-weighted mean of
    the mean iterations."""
    out: dict[str, int | float] = {}
    steps = [float(s.counters.get("steps", 0)) for s in segments]
    for key in sorted({k for s in segments for k in s.counters}):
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
    """The ensemble after a round's ``segments``: the next round when the combined interval
    misses the tolerance and budget is left for one, else `Combined`."""
    done = replace(ensemble, members=(*ensemble.members, *segments), next_round=())
    combined = combine(done)
    m = combined.measures
    width = max(abs(m["rop_ci"] / m["rop"]), abs(m["efficiency_ci"] / m["efficiency"]))
    window = sum(s.window for s in (done.parent, *done.members))
    length = _segment_length(done, width, window)
    if combined.status != "unsettled" or length < done.parent.measures["t_start"] + MIN_SEGMENT:
        return combined
    return done.round(length)


def solve_or_spread(
    problem: Problem, settings: SolverSettings, gain: float = ENSEMBLE_GAIN
) -> SimulationResult | Ensemble:
    """``problem`` solved as a single run, or the `Ensemble` it goes on as: a run that stops
    when settled is handed over (`solve`'s ``hand_over``) at the first check after
    `ENSEMBLE_AFTER` s whose window is irregular and passes every test that needs no interval
    (past its transient, not growing, enough cycles:
    `drillstring.simulation.analysis.Trajectory.steady_measures`) but not the interval's, when
    the single run's predicted remaining simulated time (`single_remaining`) is at least
    ``gain`` times the ensemble's first round (`ensemble_cost`; 0: at every such check, inf:
    never), and goes on as an ensemble within the problem's ``max_duration``. Every other run
    is the single run, to the bit."""
    stop = problem.stop
    if stop.fixed or stop.max_duration <= ENSEMBLE_AFTER or gain == math.inf:
        return solve(problem, settings=settings)
    rtol = stop.accuracy.interval_rtol

    def spread(t: float, measures: Measures) -> bool:
        return (
            t >= ENSEMBLE_AFTER - 0.5 * CHUNK
            and measures.motion == "irregular"
            and single_remaining(measures, rtol) >= gain * ensemble_cost(measures, rtol)
        )

    result = solve(problem, settings=settings, hand_over=spread)
    handed = (
        not result.measures.settled
        and result.diverged_at is None
        and result.duration < stop.max_duration - 0.5 * result.dt
        and result.measures.motion == "irregular"
    )
    if not handed:
        return result
    return start(problem, result, settings, stop.max_duration)
