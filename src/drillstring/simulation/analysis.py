"""Classification of the motion after the transient and the performance measures of eq. (52)
with their 95 % confidence intervals (docs/theory.md §5): `Trajectory`, the records of a run
(`drillstring.simulation.records`) with their steady measures (`Trajectory.steady_measures`).

Torsional cycle starts are found by `drillstring.simulation.cycles.cycle_starts`; averages are
exact over the window (`drillstring.simulation.records`). Before a run's last chunk only the
decision is wanted: an irregular window that fails a test needing no interval is not given its
intervals (`Trajectory.steady_measures`, ``decision_only``).

Three kinds of motion (`measures.MOTIONS`):

- steady: the bit speed no longer varies over the second half of the run (the nominal solution
  is stable, or the bit is stuck: a range below STEADY_RANGE Omega0), or it varies by less than
  STEADY_FRACTION of its mean there and by less than over the first half (a residual
  oscillation dying out); settled. The window is the
  second half of the run; the half-widths are the drift of the averages between its halves (0
  for a motion that no longer varies).
- periodic: the per-cycle (period, ROP, efficiency, torsional amplitude) repeat with a
  super-period of p <= MAX_SUPER_PERIOD cycles (`statistics.super_period`). The window holds the
  whole super-periods that start in the second half of the run (at least MIN_CYCLES cycles); its
  interval comes from the averages of its successive super-periods as batch means
  (`statistics.batch_means_interval`: their correlation and a drift between the window's halves
  widen it), and it is settled when its first and last super-periods agree within PERIODIC_RTOL
  (which catches a cycle still growing or converging; not at the time cap) and the interval is
  within the tolerance. (The last MIN_CYCLES cycles with their super-periods as independent
  blocks missed slow transients and modulations of the cycle: docs/theory.md §5.)
- irregular: anything else (quasi-periodic, beating, chaotic, slowly modulated). The run is cut
  into batches: its torsional cycles (when there are more than MIN_IRREGULAR_CYCLES and they
  last to the end of the run), else RUN_BATCHES equal batches. The transient ends at the latest
  MSER truncation point (`statistics.mser_truncation`, no periodicity needed) of the batch series
  of ROP, efficiency and torsional amplitude, and the window is every batch after it. The interval
  comes from BATCHES batch means of the window with an autocorrelation-based effective sample
  size, widened by any drift between the window's halves beyond their noise
  (`statistics.batch_means_interval`). It is settled when the truncation lies in the first half
  of the batches, the window holds no torsional cycle or at least MIN_IRREGULAR_CYCLES of them
  (however it is batched: a few slow cycles cut into equal batches give strongly correlated
  batches and can hide an oscillation that still grows),
  the effective sample size is at least MIN_EFFECTIVE_SAMPLES, both half-widths are below the
  relative tolerance, and the mean torsional amplitude grows by at most AMPLITUDE_TREND_RTOL from
  the first half of the window to the second and does not rise steadily through
  AMPLITUDE_SEGMENTS equal segments of it (by more than AMPLITUDE_STEADY_RTOL in all): an
  oscillation growing out of the initial perturbation or out of an unstable state moves ROP
  slowly while it grows, and its amplitude gives it away. At the time cap the amplitude tests are
  dropped (the truncation uses ROP and efficiency alone; a remaining slow saturation moves ROP and
  efficiency only within the drift term of their intervals) and MIN_EFFECTIVE_SAMPLES_AT_CAP
  effective samples suffice (a modulation over hundreds of cycles; the Student t quantile widens
  the interval).

An interval that rests on fewer than MIN_INTERVAL_SAMPLES effective samples (periodic motion: the
window's super-periods) is reported as not available (nan, `statistics.available`); whether a
window settled is decided before that, on the half-widths as computed.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from drillstring.simulation.cycles import cycle_starts
from drillstring.simulation.measures import Measures, reported
from drillstring.simulation.records import RecordViews
from drillstring.simulation.statistics import (
    INTERVAL_RTOL,
    MIN_EFFECTIVE_SAMPLES,
    MIN_EFFECTIVE_SAMPLES_AT_CAP,
    PERIODIC_RTOL,
    batch_means_interval,
    mser_truncation,
    super_period,
)

#: fewest whole torsional cycles averaged for periodic motion
MIN_CYCLES = 10
#: equal batches of the whole run for the transient rule and the interval of irregular motion
RUN_BATCHES = 200
#: largest growth of the mean torsional amplitude from the first half of an irregular window to
#: the second: catches an oscillation still growing out of the initial perturbation (its ROP
#: stays near nominal while it is small)
AMPLITUDE_TREND_RTOL = 0.25
#: the irregular window is also cut into this many equal segments: a torsional amplitude (range
#: of Phi_b - Omega0 t) that grows from each segment to the next by AMPLITUDE_STEADY_RTOL in all
#: is still growing, however slowly (an oscillation growing out of an unstable state: AST, lead
#: 30 deg, K_b 50 kN/m, Theta 45 deg, 120 RPM grows for 1000 s while its ROP falls by 3 %)
AMPLITUDE_SEGMENTS = 4
#: growth of the segment amplitudes, first to last, above which a steady rise counts as growth
AMPLITUDE_STEADY_RTOL = 0.01
#: fewest torsional cycles in an irregular window that has any (a window of a few slow cycles
#: settled early: AST, 45 deg, K_b 50 kN/m, Theta 90 deg, 120 RPM stopped at 20 s after 3 cycles
#: with its ROP 5.3 % above the final motion's, outside its 0.17 % interval)
MIN_IRREGULAR_CYCLES = 20
#: bit-speed range (relative to Omega0) below which the motion counts as steady whatever its
#: trend (a bit that no longer varies, or a stuck bit: its mean speed is zero)
STEADY_RANGE = 1e-6
#: largest bit-speed range over the second half of the run, relative to its mean there, of a
#: steady motion whose range does not grow, (max - min) / mean < STEADY_FRACTION [-]: such a
#: residual oscillation changes the averages of ROP and efficiency by far less than the default
#: 0.5 % tolerance (the locked `deviated_ast` rig turns at 79.998-80.002 RPM, a range of 5e-5 of
#: its mean, and was called irregular with 5 cycles of 6.18 s). The perturbation of the paper's
#: initial state gives ranges of 0.1-0.5 of the mean in the first 20 s (the headline cases, the
#: slowly growing soft-spring AST points), so a growing oscillation is not taken for steady
STEADY_FRACTION = 1e-3


class Trajectory(RecordViews):
    """The records of one run (`RecordViews`: named channels, exact averages) and the
    classification of their motion with the measures of its steady window (see the module
    notes)."""

    def steady_measures(
        self,
        interval_rtol: float = INTERVAL_RTOL,
        at_cap: bool = False,
        decision_only: bool = False,
    ) -> Measures:
        """Measures over the steady window with their intervals (see the module notes);
        ``interval_rtol``: relative 95 % half-width of ROP and efficiency required to settle;
        ``at_cap``: the run reached its time cap (`runner.solve`): irregular motion is then
        judged without the amplitude-growth test and with MIN_EFFECTIVE_SAMPLES_AT_CAP, periodic
        motion without the comparison of its first and last super-periods;
        ``decision_only``: only whether the window settled is wanted (the check after a chunk
        that is not the run's last): an irregular window that fails a test needing no interval
        (transient, growth, too few cycles) gives `Measures.invalid()` (not settled) without
        its intervals, the costliest part of the analysis. Settled windows, and every window
        without ``decision_only``, get their measures in full.

        The window of periodic motion holds every cycle that starts in the second half of the
        run (at least MIN_CYCLES, a whole number of super-periods), whether the run stops when
        settled or at a fixed duration."""
        omega0 = self.model.conditions.Omega0
        t = self.t
        half_time = 0.5 * (t[0] + t[-1])  # (records of a phase start later than t = 0)
        tail = int(np.searchsorted(t, half_time, "left"))
        low, high = (
            self.extremes("bit_speed").range(tail, t.size) if t.size - tail > 1 else (0, math.inf)
        )
        if high - low <= STEADY_RANGE * omega0 or self._nearly_steady(tail, high - low):
            return self._steady(half_time)
        starts = cycle_starts(t, self.detrended_angle, self.extremes("detrended_angle"))
        cycles = None
        if starts.size > MIN_CYCLES:
            cycles = self._cycles(starts)
            values = self._per_cycle_rows(cycles)
            period = super_period(values)
            if period:
                return reported(self._periodic(starts, values, period, interval_rtol, at_cap))
        return reported(self._irregular(starts, interval_rtol, at_cap, cycles, decision_only))

    def _nearly_steady(self, tail: int, speed_range: float) -> bool:
        """The bit speed over the records from ``tail`` (the second half of the run) varies by
        less than STEADY_FRACTION of its mean there (range ``speed_range`` [rad/s]) and by less
        than over the first half (a residual oscillation that has decayed since the perturbed
        start; halves, not shorter pieces: a piece shorter than the oscillation's period can
        miss its extremes)."""
        t = self.t
        if tail < 2 or t.size - tail < 2:
            return False
        y = self.detrended_angle
        # (the drive's speed at the end: Omega0 for the ideal drive, a schedule's after its
        # last change when the records are a phase of it)
        mean = self.model.top_drive.speed(float(t[-1])) + (y[-1] - y[tail]) / (t[-1] - t[tail])
        if not speed_range < STEADY_FRACTION * mean:
            return False
        low, high = self.extremes("bit_speed").range(0, tail)
        return bool(speed_range < high - low)

    def _steady(self, t_start: float) -> Measures:
        """Measures of steady motion over [t_start, end of the run]; the half-width of ROP and
        efficiency is the difference of their averages over the window's two halves (a bound on
        the drift of a motion without cycles to average over; 0 when it no longer varies)."""
        t_end = float(self.t[-1])
        halves = self._averages(
            np.array([t_start, 0.5 * (t_start + t_end), t_end]), ("rop", "efficiency")
        )
        return self.window_measures(
            t_start,
            t_end,
            cycles=0,
            settled=True,
            change=0.0,
            motion="steady",
            rop_ci=float(abs(halves["rop"][1] - halves["rop"][0])),
            efficiency_ci=float(abs(halves["efficiency"][1] - halves["efficiency"][0])),
            effective_samples=math.inf,
        )

    def _periodic(
        self, starts: np.ndarray, values: np.ndarray, period: int, rtol: float, at_cap: bool
    ) -> Measures:
        """Window of the whole super-periods that start in the second half of the run (at least
        MIN_CYCLES cycles); interval from the batch means of the super-periods' averages
        (`batch_means_interval`: their correlation and any drift between the window's halves
        widen it). Settled when the first and last super-periods agree within PERIODIC_RTOL
        (a cycle still growing or converging) and both half-widths are within ``rtol``; at the
        time cap (``at_cap``) on the half-widths alone, as irregular motion is judged there."""
        whole = starts.size - 1
        late = int(np.count_nonzero(starts[:-1] >= 0.5 * (self.t[0] + self.t[-1])))
        wanted = max(MIN_CYCLES, late)
        cycles = min(period * -(-wanted // period), period * (whole // period))
        window = values[-cycles:]
        # a slowly growing (or decaying) cycle repeats within the tolerance from one cycle to
        # the next, but not from the first super-period of the window to the last
        change = float(
            np.max(
                np.abs(window[-period:].mean(axis=0) - window[:period].mean(axis=0))
                / np.abs(window.mean(axis=0))
            )
        )
        blocks = self._averages(starts[-cycles - 1 :: period], ("rop", "efficiency"))
        span = blocks["span"]
        T_c = span * blocks["T_c"]
        rop = batch_means_interval(span * blocks["rop"], span)
        efficiency = batch_means_interval(T_c, T_c + span * blocks["T_f"])
        measures = self.window_measures(
            float(starts[-cycles - 1]),
            float(starts[-1]),
            cycles=cycles,
            settled=False,
            change=change,
            motion="periodic",
            rop_ci=rop.half_width,
            efficiency_ci=efficiency.half_width,
            effective_samples=min(rop.effective_samples, efficiency.effective_samples),
            super_period=period,
        )
        settled = (
            (at_cap or change <= PERIODIC_RTOL)
            and measures.rop_ci <= rtol * abs(measures.rop)
            and measures.efficiency_ci <= rtol * abs(measures.efficiency)
        )
        return replace(measures, settled=settled)

    def _rising(self, t_start: float, t_end: float) -> bool:
        """Whether the torsional amplitude over AMPLITUDE_SEGMENTS equal segments of [t_start,
        t_end] rises from each segment to the next and by more than AMPLITUDE_STEADY_RTOL in
        all (an oscillation still growing)."""
        segments = self._amplitude(np.linspace(t_start, t_end, AMPLITUDE_SEGMENTS + 1))
        return bool(
            np.all(np.diff(segments) > 0.0)
            and segments[-1] > (1.0 + AMPLITUDE_STEADY_RTOL) * segments[0]
        )

    def _irregular(
        self,
        starts: np.ndarray,
        rtol: float,
        at_cap: bool,
        cycle_batches: dict[str, np.ndarray] | None = None,
        decision_only: bool = False,
    ) -> Measures:
        """Window after the MSER truncation of a batch series: the torsional cycles when there
        are more than MIN_IRREGULAR_CYCLES of them (whole cycles keep the phase within a cycle
        out of the batch-to-batch spread), else RUN_BATCHES equal batches of the run; interval
        from the batch series with an effective sample size. ``cycle_batches``: the `_cycles`
        of ``starts`` when they were made; ``decision_only``: see `steady_measures`."""
        t = self.t
        by_cycles = starts.size > MIN_IRREGULAR_CYCLES and t[-1] - starts[-1] <= 3.0 * np.mean(
            np.diff(starts[-10:])
        )
        edges = starts if by_cycles else np.linspace(float(t[0]), float(t[-1]), RUN_BATCHES + 1)
        batches = (
            cycle_batches
            if by_cycles and cycle_batches is not None
            else self._averages(edges, ("rop", "efficiency", "T_c", "T_f"))
            | {"amplitude": self._amplitude(edges)}
        )
        amplitude = batches["amplitude"]
        # the transient ends where ROP, efficiency and (before the cap) the torsional amplitude
        # stop drifting: an oscillation still growing keeps ROP near its early value for a while
        series = (
            (batches["rop"], batches["efficiency"])
            if at_cap
            else (batches["rop"], batches["efficiency"], amplitude)
        )
        first = mser_truncation(*series)
        tail = amplitude[first:]
        half = tail.size // 2
        # growth only: a decaying oscillation moves ROP and efficiency (if at all) within the
        # drift term of the interval
        change = float(
            (tail[half:].mean() - tail[:half].mean())
            / max(abs(tail[:half].mean()), np.finfo(float).tiny)
        )
        t_start, t_end = float(edges[first]), float(edges[-1])
        inside = starts[(starts >= t_start) & (starts <= t_end)]
        cycles = max(inside.size - 1, 0)
        period = float((inside[-1] - inside[0]) / cycles) if cycles else math.nan
        enough = cycles >= MIN_IRREGULAR_CYCLES or cycles == 0
        # the tests that need no interval: a short transient, enough cycles and (before the
        # cap) no growth, the amplitude's segments looked at only where the rest pass
        passing = (
            first < (edges.size - 1) // 2
            and enough
            and (at_cap or not (change > AMPLITUDE_TREND_RTOL or self._rising(t_start, t_end)))
        )
        if decision_only and not passing:
            return Measures.invalid()
        span = batches["span"][first:]
        T_c = span * batches["T_c"][first:]
        rop = batch_means_interval(span * batches["rop"][first:], span)
        efficiency = batch_means_interval(T_c, T_c + span * batches["T_f"][first:])
        measures = self.window_measures(
            t_start,
            t_end,
            cycles=cycles,
            settled=False,
            change=change,
            motion="irregular",
            rop_ci=rop.half_width,
            efficiency_ci=efficiency.half_width,
            effective_samples=min(rop.effective_samples, efficiency.effective_samples),
            period=period,
        )
        fewest = MIN_EFFECTIVE_SAMPLES_AT_CAP if at_cap else MIN_EFFECTIVE_SAMPLES
        settled = (
            passing
            and measures.effective_samples >= fewest
            and measures.rop_ci <= rtol * abs(measures.rop)
            and measures.efficiency_ci <= rtol * abs(measures.efficiency)
        )
        return replace(measures, settled=settled)
