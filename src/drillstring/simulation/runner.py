"""One simulation: nominal solution, initial state, time-stepping until the limit cycle has
settled (or for a fixed duration), measures and status. `simulate` is the public entry point."""

from __future__ import annotations

import hashlib
import json
import math
import time as wallclock
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np

from drillstring._version import __version__
from drillstring.simulation.analysis import Measures, Trajectory
from drillstring.errors import InputError, require, require_number
from drillstring.physics.models import MODELS, Model
from drillstring.physics.nominal import PAPER_PERTURBATION, NominalSolution, initial_state, nominal_solution
from drillstring.physics.parameters import Parameters, load_parameters
from drillstring.physics.conditions import RPM, OperatingConditions
from drillstring.numerics.integrator import Integrator, SolverSettings, default_dt, stability_limit

#: automatic stop: check after CHUNK seconds and then every max(CHUNK, CHUNK_GROWTH t), give up
#: after MAX_DURATION
CHUNK = 20.0
CHUNK_GROWTH = 0.1
MAX_DURATION = 1500.0
#: refuse runs longer than this many steps (about an hour of kernel time), or storing more
#: records or delay-history samples than this (about 1 GB)
MAX_STEPS = 1e10
MAX_RECORDS = 5e6

#: statuses in order of precedence (see `status_of`); "ok" is the only valid one
STATUSES = ("diverged", "nonconverged", "bit_bouncing", "backward_rotation", "unsettled", "ok")

#: values of the paper at its headline case (section 3.3), by model
PAPER_HEADLINE = {"benchmark": {"rop": 3.94e-3, "efficiency": 0.28},
                  "ast": {"rop": 6.08e-3, "efficiency": 0.37}}


@dataclass
class SimulationResult:
    """Time series, measures and status of one run (SI units)."""

    model: Model
    nominal: NominalSolution
    settings: SolverSettings
    dt: float
    trajectory: Trajectory
    measures: Measures
    status: str
    counters: dict[str, int | float]  #: see `Integrator.counters`
    diverged_at: float | None
    duration: float
    wall_time: float
    history_capacity: int  #: delay-history samples held at the end [-]
    duration_request: float | None  #: the requested fixed duration (None: stop when settled)

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def rop(self) -> float:
        return self.measures.rop

    @property
    def efficiency(self) -> float:
        return self.measures.efficiency

    def summary(self) -> dict[str, Any]:
        """A JSON-ready dict of the inputs, measures, status and provenance."""
        c = self.model.conditions
        p = self.model.params
        values = {
            "model": self.model.name, "status": self.status,
            "rop_m_per_s": self.measures.rop, "rop_m_per_h": self.measures.rop * 3600.0,
            "efficiency": self.measures.efficiency,
            "efficiency_paper": self.measures.efficiency_paper,
            "stick_fraction": self.measures.stick_fraction,
            "bit_speed_min_rpm": self.measures.bit_speed_min / RPM,
            "bit_speed_max_rpm": self.measures.bit_speed_max / RPM,
            "mean_wob_kN": self.measures.mean_wob / 1e3,
            "mean_tob_kN_m": self.measures.mean_tob / 1e3,
            "nominal_rop_m_per_s": self.nominal.V0, "cycles": self.measures.cycles,
            "period_s": self.measures.period, "settled": self.measures.settled,
            "window_s": [self.measures.t_start, self.measures.t_end],
            "dt_s": self.dt, "duration_s": self.duration,
            "wob_kN": c.W0 / 1e3, "rpm": c.rpm, "inclination_deg": c.inclination,
            "delta": c.Delta, "lead_angle_deg": p.lead_angle, "spring_stiffness_kN_per_m":
                p.K_b / 1e3,
            "counters": self.counters, "diverged_at_s": self.diverged_at,
            "settings": asdict(self.settings),
            "parameters": p.name, "version": __version__, "input_hash": input_hash(
                self.model, self.settings, self.duration_request),
            "wall_time_s": self.wall_time,
        }
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                for k, v in values.items()}


def input_hash(model: Model, settings: SolverSettings, duration: float | None) -> str:
    """SHA-256 of everything that determines a result: model, parameters, scenario, solver
    settings, requested duration and package version."""
    p = model.params
    payload = {
        "model": model.name, "parameters": {k: v for k, v in asdict(p).items() if k != "units"},
        "conditions": asdict(model.conditions), "settings": asdict(settings),
        "duration": duration, "version": __version__,
    }
    text = json.dumps(payload, sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()


def status_of(counters: dict[str, int | float], diverged: bool, settled: bool) -> str:
    """The one-word status of a run (first of STATUSES that applies). ``nonconverged`` means
    uncertified steps (the per-step certificate failed, `Integrator.counters`); a delay-history
    miss can only follow the bit turning back past the kept history, so it counts as
    ``backward_rotation``."""
    if diverged:
        return "diverged"
    if counters["nonconverged_steps"]:
        return "nonconverged"
    if counters["bouncing_steps"]:
        return "bit_bouncing"
    if counters["backward_steps"] or counters.get("history_misses", 0):
        return "backward_rotation"
    if not settled:
        return "unsettled"
    return "ok"


def build_model(model: str = "benchmark", conditions: OperatingConditions | None = None,
                params: Parameters | None = None, lead_angle: float | None = None,
                K_b: float | None = None) -> Model:
    """Model ``model`` ("benchmark" or "ast") for ``conditions`` and ``params`` with the AST
    design inputs (lead angle [deg], spring stiffness [N/m]) overridden where given."""
    if model not in MODELS:
        raise InputError(f"model = {model!r} is invalid: choose one of {', '.join(MODELS)}")
    params = params if params is not None else load_parameters()
    design = {k: v for k, v in (("lead_angle", lead_angle), ("K_b", K_b)) if v is not None}
    if design:
        params = params.with_values(**design)
    return MODELS[model](params, conditions if conditions is not None else OperatingConditions())


def simulate(model: str = "benchmark", *, W0: float = 192e3, Omega0: float = 80 * RPM,
             inclination: float = 0.0, Delta: float = 1.0, lead_angle: float | None = None,
             K_b: float | None = None, params: Parameters | None = None,
             duration: float | None = None, dt: float | None = None,
             max_duration: float = MAX_DURATION, settings: SolverSettings | None = None,
             perturbation: float = PAPER_PERTURBATION) -> SimulationResult:
    """Simulate ``model`` ("benchmark" or "ast") from the paper's initial condition.

    W0 [N], Omega0 [rad/s], inclination [deg], Delta [-], lead_angle [deg], K_b [N/m].
    With ``duration`` [s] the run lasts exactly that long; otherwise it stops as soon as the
    torsional limit cycle has settled, after at most ``max_duration`` [s]. ``dt`` [s] overrides
    the automatic step. Bad input raises `InputError` before any work starts.
    """
    conditions = OperatingConditions(W0=W0, Omega0=Omega0, inclination=inclination, Delta=Delta)
    built = build_model(model, conditions, params, lead_angle, K_b)
    settings = settings if settings is not None else SolverSettings()
    if dt is not None:
        settings = replace(settings, dt=dt)
    return run(built, settings, duration=duration, max_duration=max_duration,
               perturbation=perturbation)


class RecordBuffer:
    """Records of one run in one growing array (no copies of earlier chunks per analysis)."""

    def __init__(self, first: np.ndarray, capacity: int) -> None:
        self.data = np.empty((max(capacity, 1), first.shape[1]))
        self.data[:1] = first
        self.size = 1

    def room(self, rows: int) -> np.ndarray:
        """A view of at least ``rows`` free rows at the end (grows by 25 % when needed)."""
        if self.size + rows > self.data.shape[0]:
            grown = np.empty((int(1.25 * (self.size + rows)), self.data.shape[1]))
            grown[:self.size] = self.data[:self.size]
            self.data = grown
        return self.data[self.size:]

    def commit(self, rows: int) -> None:
        self.size += rows

    @property
    def records(self) -> np.ndarray:
        return self.data[:self.size]


def _analyse(model: Model, records: np.ndarray,
             fixed_duration: bool) -> tuple[Trajectory, Measures]:
    """Trajectory of the finite records so far and its steady measures."""
    if not np.isfinite(records[-1, 1:]).all():  # diverged: analyse what was finite
        records = records[np.isfinite(records[:, 1:]).all(axis=1)]
    trajectory = Trajectory(model, records)
    if len(records) < 4:
        return trajectory, Measures.invalid()
    return trajectory, trajectory.steady_measures(fixed_duration=fixed_duration)


def run(model: Model, settings: SolverSettings, duration: float | None = None,
        max_duration: float = MAX_DURATION,
        perturbation: float = PAPER_PERTURBATION) -> SimulationResult:
    """Simulate a built model (see `simulate`)."""
    if duration is not None:
        require_number("duration", duration, "s")
        require(math.isfinite(duration) and duration > 0, "duration", duration, "s",
                "must be a finite number > 0")
    require_number("max_duration", max_duration, "s")
    require_number("perturbation", perturbation)
    require(math.isfinite(max_duration) and max_duration > 0, "max_duration", max_duration, "s",
            "must be a finite number > 0")
    require(math.isfinite(perturbation), "perturbation", perturbation, "", "must be finite")
    condition = np.linalg.cond(model.M)
    require(condition < 1e12, "mass matrix", f"cond = {condition:.2g}", "",
            f"the mass matrix of the '{model.name}' model is singular to working precision; "
            f"check the masses, inertias and the lead angle (now {model.params.lead_angle} deg)")
    if settings.dt is not None:
        limit = stability_limit(model)
        require(settings.dt < limit, "dt", settings.dt, "s",
                f"must be below the explicit stability limit 2/omega_max = {limit:.4g} s of the "
                f"'{model.name}' model")
    dt = settings.dt if settings.dt is not None else default_dt(model)
    longest = duration if duration is not None else max_duration
    require(longest / dt <= MAX_STEPS, "duration", longest, "s",
            f"needs {longest / dt:.3g} steps of dt = {dt:.3g} s; at most {MAX_STEPS:.0e} steps "
            f"are allowed (shorten the run or enlarge dt)")
    require(longest / settings.record_interval <= MAX_RECORDS, "duration", longest, "s",
            f"would store {longest / settings.record_interval:.3g} records; at most "
            f"{MAX_RECORDS:.0e} are allowed (shorten the run or enlarge record_interval)")
    delay = model.params.blade_delay(model.conditions.Omega0)
    require(delay / dt <= MAX_RECORDS, "Omega0", model.conditions.Omega0, "rad/s",
            f"the time between two blades, 2 pi/(n Omega0) = {delay:.3g} s, would need "
            f"{delay / dt:.3g} history steps; at most {MAX_RECORDS:.0e} are allowed")
    nominal = nominal_solution(model)
    start = wallclock.perf_counter()
    q0, u0 = initial_state(model, nominal, perturbation)
    integrator = Integrator(model, nominal, q0, u0, settings)
    buffer = RecordBuffer(integrator.initial_record(),
                          1 + integrator.records_needed(duration or CHUNK))
    while True:
        # geometric chunks keep the repeated analysis linear in the simulated time
        step = (duration if duration is not None
                else min(max(CHUNK, CHUNK_GROWTH * integrator.t), max_duration - integrator.t))
        written = integrator.advance(step, out=buffer.room(integrator.records_needed(step)))
        buffer.commit(len(written))
        trajectory, measures = _analyse(model, buffer.records, duration is not None)
        if (duration is not None or measures.settled or integrator.diverged_at is not None
                or integrator.t >= max_duration - 0.5 * integrator.dt):
            break
    counters = integrator.counters
    status = status_of(counters, integrator.diverged_at is not None, measures.settled)
    return SimulationResult(
        model=model, nominal=nominal, settings=settings, dt=integrator.dt,
        trajectory=trajectory, measures=measures, status=status, counters=counters,
        diverged_at=integrator.diverged_at, duration=integrator.t,
        wall_time=wallclock.perf_counter() - start,
        history_capacity=integrator.history_capacity, duration_request=duration)
