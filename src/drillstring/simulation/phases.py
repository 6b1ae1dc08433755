"""Measures of a drilling operation over time (docs/theory.md §5.1): the measures of each phase
of a run (`drillstring.simulation.operation.Phase`: each constant or ramp segment of its
set-points, each formation; `PhaseMeasures`: those of `drillstring.simulation.measures.Measures`
with their 95 % intervals once the phase has settled after its start, else the reason why not),
and those of the whole run (`OperationMeasures`: peak surface torque, peak weight on bit, the
stalls of the bit, the time to settle after each change). `PHASE_MEASURES` and
`OPERATION_MEASURES` are their registries.

The rules (`OperationRules`, defaults stated at their constants):

- a stall: the bit speed below ``stall_speed`` for longer than ``stall_time`` (`stalls`: the
  crossing times interpolated between records; a stall at either end of the run runs to it);
- the time to settle after a change (`settle_time`): from the start of the phase to the first
  time after which the bit speed's running envelope (its minimum and its maximum over a window
  of about one and a half oscillation periods ahead, `envelope_window`) stays inside its
  settled band (the range each takes over the phase's last REFERENCE_SHARE, widened by
  ``settle_rtol`` times the largest speed there) to the end of the phase; the phase has settled
  when that time lies in its first half, and is too short to settle when it is shorter than
  MIN_PHASE_WINDOWS envelope windows;
- the measures of a settled phase: the analysis of a run of fixed duration
  (`drillstring.simulation.analysis.Trajectory.steady_measures`) on the phase's records after
  its settle time; of any other phase: the averages over the whole phase, without intervals.

Works on plain records, so stalls and settle times are tested on synthetic signals with known
answers (tests/test_phases.py)."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.ndimage import maximum_filter1d, minimum_filter1d

from drillstring.errors import as_float, require
from drillstring.physics.conditions import RPM
from drillstring.physics.models import Model
from drillstring.physics.top_drive import drive_series
from drillstring.simulation.analysis import Trajectory
from drillstring.simulation.cycles import cycle_starts
from drillstring.simulation.drive import DRIVE_MEASURES, drive_measures, motor_offset
from drillstring.simulation.measures import Measures
from drillstring.simulation.operation import Phase
from drillstring.simulation.statistics import MIN_INTERVAL_SAMPLES

#: default stall rule: the bit slower than 1 RPM for longer than 1 s (the stick phases of
#: torsional stick-slip longer than that count, each one a stall)
STALL_SPEED = 1.0 * RPM
STALL_TIME = 1.0
#: default settling tolerance: within 5 % of the largest speed of the settled band
SETTLE_RTOL = 0.05
#: share of a phase, at its end, whose bit-speed range is the phase's settled band
REFERENCE_SHARE = 0.25
#: the running envelope's window in periods of the motion (`envelope_window`): longer than one
#: cycle, so that every window holds a whole one of a motion whose cycles vary in length
ENVELOPE_PERIODS = 1.5
#: shortest phase that can settle, in envelope windows (`envelope_window`): its reference part
#: then holds one window, and its first half two
MIN_PHASE_WINDOWS = 4
#: reasons why a phase has no intervals
TOO_SHORT = "too short to settle"
RAMP = "ramp: the set-point changes throughout the phase"
FEW_SAMPLES = f"interval not available: fewer than {MIN_INTERVAL_SAMPLES} effective samples"


@dataclass(frozen=True)
class OperationRules:
    """The rules of the operation's measures (module docstring): a stall is the bit slower
    than ``stall_speed`` [rad/s] (> 0) for longer than ``stall_time`` [s] (>= 0); a phase has
    settled once the bit speed's running envelope stays within ``settle_rtol`` (in (0, 1)) of
    the largest speed of its settled band. `InputError` names a value out of range."""

    stall_speed: float = STALL_SPEED
    stall_time: float = STALL_TIME
    settle_rtol: float = SETTLE_RTOL

    def __post_init__(self) -> None:
        speed = as_float("stall_speed", self.stall_speed, "rad/s")
        time = as_float("stall_time", self.stall_time, "s")
        rtol = as_float("settle_rtol", self.settle_rtol)
        require(math.isfinite(speed) and speed > 0, "stall_speed", speed, "rad/s", "must be > 0")
        require(math.isfinite(time) and time >= 0, "stall_time", time, "s", "must be >= 0")
        require(0 < rtol < 1, "settle_rtol", rtol, "", "must lie in (0, 1)")
        for name, value in (("stall_speed", speed), ("stall_time", time), ("settle_rtol", rtol)):
            object.__setattr__(self, name, value)


def stalls(
    t: np.ndarray, speed: np.ndarray, stall_speed: float, stall_time: float
) -> list[tuple[float, float]]:
    """The stalls (start, end) [s] of a bit ``speed`` [rad/s] at times ``t``: each stretch of
    it below ``stall_speed`` longer than ``stall_time`` [s], from the downward crossing to the
    upward one (interpolated linearly between the records; a stretch at either end of the
    record starts or ends there)."""
    below = np.asarray(speed) < stall_speed
    if not below.any():
        return []
    change = np.diff(below.astype(np.int8))
    first = np.flatnonzero(change == 1) + 1  # below from these records
    last = np.flatnonzero(change == -1)  # below up to these records
    if below[0]:
        first = np.concatenate(([0], first))
    if below[-1]:
        last = np.concatenate((last, [below.size - 1]))

    def crossing(i: int, j: int) -> float:  # the threshold between records i and j
        return float(t[i] + (stall_speed - speed[i]) / (speed[j] - speed[i]) * (t[j] - t[i]))

    found = []
    for i, j in zip(first.tolist(), last.tolist(), strict=True):
        start = float(t[0]) if i == 0 else crossing(i - 1, i)
        end = float(t[-1]) if j == below.size - 1 else crossing(j, j + 1)
        if end - start > stall_time:
            found.append((start, end))
    return found


def _records(trajectory: Trajectory, t_start: float, t_end: float) -> slice:
    """The records of ``trajectory`` with t_start <= t <= t_end."""
    t = trajectory.t
    return slice(int(np.searchsorted(t, t_start, "left")), int(np.searchsorted(t, t_end, "right")))


def torsional_period(model: Model) -> float:
    """The lumped string's torsional natural period 2 pi sqrt(I_tot / C_p) [s]."""
    p = model.params
    return 2.0 * math.pi * math.sqrt(p.I_tot / p.C_p)


def envelope_window(trajectory: Trajectory, t_start: float, t_end: float) -> float:
    """Length [s] of the running envelope's window over [t_start, t_end]: ENVELOPE_PERIODS
    times the longer of the torsional natural period and the mean period of the torsional
    cycles in the phase's reference part (its last REFERENCE_SHARE; a stick-slip cycle outlasts
    the natural period)."""
    natural = torsional_period(trajectory.model)
    inside = _records(trajectory, t_end - REFERENCE_SHARE * (t_end - t_start), t_end)
    part = Trajectory(trajectory.model, trajectory.records[inside])
    starts = cycle_starts(part.t, part.detrended_angle) if part.t.size >= 8 else np.empty(0)
    period = max(natural, float(np.mean(np.diff(starts)))) if starts.size > 1 else natural
    return ENVELOPE_PERIODS * period


def settle_time(
    t: np.ndarray, speed: np.ndarray, window: float, settle_rtol: float = SETTLE_RTOL
) -> float | None:
    """Time [s] from t[0] to the first record after which the running envelope of ``speed``
    (its minimum and its maximum over [t, t + ``window``]) stays inside its settled band, to the
    last full window: the range each of the two takes over the last REFERENCE_SHARE of the
    records, widened by settle_rtol times the largest speed there. None when that time is not
    in the first half of the record (not settled), or the record is shorter than
    MIN_PHASE_WINDOWS windows (too short). The records are equally spaced."""
    span = float(t[-1] - t[0])
    if span < MIN_PHASE_WINDOWS * window or t.size < 2 * MIN_PHASE_WINDOWS:
        return None
    reference = t >= t[-1] - REFERENCE_SHARE * span
    tolerance = settle_rtol * float(np.max(np.abs(speed[reference])))
    width = max(round(window / (span / (t.size - 1))), 1)
    full = t.size - width + 1  # records with a whole window ahead
    origin = -(width // 2)  # the window [i, i + width - 1]
    outside = np.zeros(full, dtype=bool)
    for envelope in (maximum_filter1d, minimum_filter1d):
        values = envelope(speed, width, origin=origin)[:full]
        band = values[reference[:full]]  # the envelope's range over the reference part
        outside |= (values < band.min() - tolerance) | (values > band.max() + tolerance)
    last = np.flatnonzero(outside)
    settled = 0 if last.size == 0 else int(last[-1]) + 1
    if settled >= full or t[settled] - t[0] > 0.5 * span:
        return None
    return float(t[settled] - t[0])


#: the measures of a phase: name -> (unit, long name, value from its `Measures`)
PHASE_MEASURES: dict[str, tuple[str, str, Callable[[Measures], Any]]] = {
    "rop_m_per_s": ("m/s", "rate of penetration <U_b'> over the phase's window", lambda m: m.rop),
    "rop_ci_m_per_s": ("m/s", "95 % half-width of rop (null: none)", lambda m: m.rop_ci),
    "efficiency": ("1", "drilling efficiency, exact T^f", lambda m: m.efficiency),
    "efficiency_ci": ("1", "95 % half-width of efficiency (null: none)", lambda m: m.efficiency_ci),
    "stick_fraction": ("1", "share of the window with the bit stuck", lambda m: m.stick_fraction),
    "bit_speed_min_rpm": ("RPM", "slowest bit speed", lambda m: m.bit_speed_min / RPM),
    "bit_speed_max_rpm": ("RPM", "fastest bit speed", lambda m: m.bit_speed_max / RPM),
    "mean_wob_kN": ("kN", "mean weight on bit <W^c + W^f>", lambda m: m.mean_wob / 1e3),
    "mean_tob_kN_m": ("kN m", "mean torque on bit <T^c + T^f>", lambda m: m.mean_tob / 1e3),
    "motion": ("", "steady, periodic, irregular (none: not analysed)", lambda m: m.motion),
    "period_s": ("s", "mean period of the bit-angle oscillation", lambda m: m.period),
    "effective_samples": (
        "1",
        "effective samples behind the intervals",
        lambda m: m.effective_samples,
    ),
    "window_s": ("s", "the averaging window [start, end]", lambda m: [m.t_start, m.t_end]),
}
#: the measures of the whole run: name -> (unit, long name)
OPERATION_MEASURES: dict[str, tuple[str, str]] = {
    "peak_surface_torque_N_m": ("N m", "largest surface torque over the run (at the records)"),
    "peak_wob_N": ("N", "largest weight on bit W^c + W^f over the run (at the records)"),
    "stall_count": ("1", "stalls: the bit slower than stall_speed for longer than stall_time"),
    "stall_time_s": ("s", "total length of the stalls"),
}


@dataclass(frozen=True)
class PhaseMeasures:
    """The measures of one phase: its `Measures` over its window (after its settle time when
    it settled, else the whole phase) and the top drive's (`DRIVE_MEASURES` over the same
    window), the time it took to settle after its start [s] (None: did not), and why its
    intervals are missing (None: they are there)."""

    phase: Phase
    measures: Measures
    drive: dict[str, float]
    settle_time: float | None
    reason: str | None

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready (SI but for the units the names state; NaN as None)."""
        p = self.phase
        values: dict[str, Any] = {
            "t_start_s": p.t_start,
            "t_end_s": p.t_end,
            "kind": p.kind,
            "label": p.label,
            "settled": self.settle_time is not None,
            "settle_time_s": self.settle_time,
            "reason": self.reason,
        }
        values.update({k: get(self.measures) for k, (_, _, get) in PHASE_MEASURES.items()})
        values.update(self.drive)
        return finite(values)


@dataclass(frozen=True)
class OperationMeasures:
    """The measures of a run over its phases (module docstring; SI units)."""

    phases: tuple[PhaseMeasures, ...]
    peak_surface_torque: float  #: [N m]
    peak_wob: float  #: [N]
    stalls: tuple[tuple[float, float], ...]  #: (start, end) [s] of each stall
    rules: OperationRules = field(default_factory=OperationRules)

    @property
    def stall_time(self) -> float:
        """Total length of the stalls [s]."""
        return float(sum(end - start for start, end in self.stalls))

    def values(self) -> dict[str, float]:
        """The whole run's entries of `OPERATION_MEASURES` (SI)."""
        return {
            "peak_surface_torque_N_m": self.peak_surface_torque,
            "peak_wob_N": self.peak_wob,
            "stall_count": len(self.stalls),
            "stall_time_s": self.stall_time,
        }

    def as_dict(self) -> dict[str, Any]:
        """The whole run's entries (`OPERATION_MEASURES`), the stalls, the settle time after
        each change ([start of the phase, settle time or None] of each phase but the ramps),
        the rules and the phases (`PhaseMeasures.as_dict`), JSON-ready."""
        return finite(
            {
                **self.values(),
                "stalls_s": [list(s) for s in self.stalls],
                "settle_times_s": [
                    [p.phase.t_start, p.settle_time] for p in self.phases if p.phase.kind != "ramp"
                ],
                "operation_rules": {
                    "stall_speed_rpm": self.rules.stall_speed / RPM,
                    "stall_time_s": self.rules.stall_time,
                    "settle_rtol": self.rules.settle_rtol,
                },
                "phases": [p.as_dict() for p in self.phases],
            }
        )


def finite(value: dict[str, Any]) -> dict[str, Any]:
    """``value`` with every float that is not finite as None, inside lists and dicts too."""
    cleaned: dict[str, Any] = _finite(value)
    return cleaned


def _finite(value: Any) -> Any:
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    return value


def phase_measures(
    trajectory: Trajectory, phase: Phase, dt: float, rules: OperationRules
) -> PhaseMeasures:
    """`PhaseMeasures` of ``phase`` of a run (module docstring; ``dt`` the step [s])."""
    model = trajectory.model
    inside = _records(trajectory, phase.t_start, phase.t_end)
    t, speed = trajectory.t[inside], trajectory.bit_speed[inside]
    settle = None
    if t.size < 2:  # (a phase between two records)
        return PhaseMeasures(
            phase, Measures.invalid(), dict.fromkeys(DRIVE_MEASURES, math.nan), None, TOO_SHORT
        )
    if phase.kind != "ramp":
        window = envelope_window(trajectory, phase.t_start, phase.t_end)
        settle = settle_time(t, speed, window, rules.settle_rtol)
    if settle is None:
        measures = trajectory.window_measures(
            float(t[0]), float(t[-1]), cycles=0, settled=False, change=math.nan
        )
        reason: str | None = RAMP if phase.kind == "ramp" else TOO_SHORT
    else:
        start = float(t[0]) + settle
        part = Trajectory(model, trajectory.records[_records(trajectory, start, phase.t_end)])
        measures = part.steady_measures()
        missing = not (math.isfinite(measures.rop_ci) and math.isfinite(measures.efficiency_ci))
        reason = FEW_SAMPLES if missing and model.on_bottom else None
    return PhaseMeasures(
        phase, measures, drive_measures(model, trajectory, measures, dt), settle, reason
    )


def operation_measures(
    trajectory: Trajectory,
    dt: float,
    phases: Sequence[Phase] | None = None,
    rules: OperationRules | None = None,
) -> OperationMeasures:
    """`OperationMeasures` of the records ``trajectory`` of a run (step ``dt`` [s]) cut into
    ``phases`` (`drillstring.simulation.operation.Phase`: the run's, `SimulationResult.
    operation`; None: one constant phase, the whole run); each phase is cut at the end of the
    records and one that starts after it is left out. `InputError` for a phase that does not
    end after its start."""
    rules = rules if rules is not None else OperationRules()
    model = trajectory.model
    t = trajectory.t
    end = float(t[-1])
    if end <= t[0]:  # (no time at all: a run that diverged at once)
        chosen: Sequence[Phase] = ()
    else:
        chosen = phases if phases is not None else (Phase(float(t[0]), end, "constant", ""),)
    for phase in chosen:
        require(
            phase.t_end > phase.t_start,
            "phase",
            phase,
            "",
            "a phase must end after its start (t_end > t_start)",
        )
    kept = [Phase(p.t_start, min(p.t_end, end), p.kind, p.label) for p in chosen if p.t_start < end]
    offset = motor_offset(model, trajectory, dt)
    torque = drive_series(model, t, trajectory.q, trajectory.u, offset)["surface_torque"]
    return OperationMeasures(
        tuple(phase_measures(trajectory, p, dt, rules) for p in kept),
        float(np.max(torque)),
        float(np.max(trajectory.wob)),
        tuple(stalls(t, trajectory.bit_speed, rules.stall_speed, rules.stall_time)),
        rules,
    )
