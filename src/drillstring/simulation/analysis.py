"""Limit-cycle detection and the performance measures of eq. (52).

Measures are averaged over whole torsional limit cycles after the transient. Cycle starts are
the upward crossings (with hysteresis) of the detrended bit angle Phi_b - Omega0 t through its
median, interpolated between records: this angle is the integral of the bit speed, so the fast
axial ripple does not create spurious crossings. Averages come from the kernel's running
integrals (interpolated at the cycle starts), so they are exact over the window up to the
interpolation of the window ends, whatever the record spacing.

Settling. The torsional limit cycle is often periodic only over several torsional cycles (the
benchmark headline case repeats every 5 cycles). The per-cycle measures (period, ROP, efficiency)
are therefore searched for a super-period p <= MAX_SUPER_PERIOD: when the last REPEATS periods of
p cycles repeat within PERIODIC_RTOL, the motion is periodic and the window is a whole number of
super-periods (at least MIN_CYCLES cycles), settled if its first and last super-periods also agree
within PERIODIC_RTOL (which catches slow growth). Otherwise the motion is taken as quasi-periodic or
chaotic: the window is the last max(QUASI_PERIODIC_CYCLES, K/2) of the K cycles, and it counts as
settled when the two halves of the window agree within TREND_RTOL in ROP and efficiency and
within AMPLITUDE_TREND_RTOL in torsional amplitude (which catches slow growth; beating motion may
need a long window to pass, and is reported `unsettled` until then).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from functools import cached_property

import numpy as np

from drillstring.physics.models import Model
from drillstring.numerics.integrator import Channels

#: fewest whole torsional cycles averaged
MIN_CYCLES = 10
#: longest super-period searched [cycles], repetitions required and their tolerance
MAX_SUPER_PERIOD = 8
REPEATS = 2
PERIODIC_RTOL = 2e-3
#: window of non-periodic motion [cycles] and the agreement required between its halves
QUASI_PERIODIC_CYCLES = 40
TREND_RTOL = 5e-3
#: and the agreement of the torsional amplitude between the halves (catches slow growth)
AMPLITUDE_TREND_RTOL = 5e-2
#: bit-speed range (relative to Omega0) below which the motion counts as steady drilling
STEADY_RANGE = 1e-6


@dataclass(frozen=True)
class Measures:
    """Performance over the steady window [t_start, t_end] (SI units)."""

    rop: float  #: <U_b'> [m/s]
    efficiency: float  #: <T^c> / (<T^c> + <T^f>), T^f = -lambda_bt exact [-]
    efficiency_paper: float  #: the paper's approximation T^f = c W^f, W^f = -lambda_ba [-]
    stick_fraction: float  #: share of the window with the bit stuck [-]
    bit_speed_min: float  #: [rad/s]
    bit_speed_max: float  #: [rad/s]
    axial_speed_min: float  #: [m/s]
    axial_speed_max: float  #: [m/s]
    mean_wob: float  #: <W^c + W^f> [N]
    mean_tob: float  #: <T^c + T^f> [N m]
    cycles: int  #: whole torsional cycles averaged (0: steady drilling, no limit cycle)
    period: float  #: mean torsional period [s] (nan without cycles)
    t_start: float  #: [s]
    t_end: float  #: [s]
    settled: bool  #: per-cycle measures passed the settling test (or steady drilling)
    change: float  #: measured deviation of the settling test (see the module notes) [-]

    def as_dict(self) -> dict[str, float | int | bool]:
        return asdict(self)

    @classmethod
    def invalid(cls) -> "Measures":
        """Measures of a run that produced no usable window (e.g. diverged at once)."""
        nan = float("nan")
        return cls(nan, nan, nan, nan, nan, nan, nan, nan, nan, nan, 0, nan, nan, nan, False, nan)


def cycle_starts(t: np.ndarray, phi: np.ndarray, Omega0: float) -> np.ndarray:
    """Times [s] at which torsional cycles start: upward crossings of Phi_b - Omega0 t through
    the median of its second half, each preceded by a dip below the median minus a hysteresis
    band of 20 % of the range; linearly interpolated between records."""
    y = phi - Omega0 * t
    tail = y[len(y) // 2:]
    if tail.size < 3:
        return np.empty(0)
    level = float(np.median(tail))
    band = 0.2 * float(np.max(tail) - np.min(tail))
    if band <= 0.0:
        return np.empty(0)
    up = np.flatnonzero((y[:-1] < level) & (y[1:] >= level)) + 1
    below = np.where(y < level - band, np.arange(y.size), -1)
    last_below = np.maximum.accumulate(below)
    kept: list[int] = []
    for index in up:
        if last_below[index] > (kept[-1] if kept else -1):
            kept.append(int(index))
    i = np.asarray(kept, dtype=int)
    fraction = (level - y[i - 1]) / (y[i] - y[i - 1])
    return t[i - 1] + fraction * (t[i] - t[i - 1])


class Trajectory:
    """Named views on a record array of ``model`` (time series of one run)."""

    def __init__(self, model: Model, records: np.ndarray) -> None:
        self.model = model
        self.records = records
        self.channels = Channels(model.n_dof, model.n_laws)

    def _column(self, index: int) -> np.ndarray:
        return self.records[:, index]

    @property
    def t(self) -> np.ndarray:
        return self._column(0)

    @property
    def q(self) -> np.ndarray:
        c = self.channels
        return self.records[:, c.q:c.q + self.model.n_dof]

    @property
    def u(self) -> np.ndarray:
        c = self.channels
        return self.records[:, c.u:c.u + self.model.n_dof]

    @property
    def lam(self) -> np.ndarray:
        c = self.channels
        return self.records[:, c.lam:c.lam + self.model.n_laws]

    @cached_property
    def bit_position(self) -> np.ndarray:
        return self.model.bit_axial(self.q)

    @cached_property
    def bit_angle(self) -> np.ndarray:
        return self.model.bit_angle(self.q)

    @cached_property
    def bit_axial_speed(self) -> np.ndarray:
        return self.model.bit_axial(self.u)

    @cached_property
    def bit_speed(self) -> np.ndarray:
        return self.model.bit_angle(self.u)

    @property
    def W_c(self) -> np.ndarray:
        return self._column(self.channels.W_c)

    @property
    def T_c(self) -> np.ndarray:
        return self._column(self.channels.T_c)

    @property
    def depth_of_cut(self) -> np.ndarray:
        return self._column(self.channels.depth)

    @property
    def wob(self) -> np.ndarray:
        """Weight on bit W = W^c + W^f [N]."""
        return self.W_c - self.lam[:, 0]

    @property
    def tob(self) -> np.ndarray:
        """Torque on bit T = T^c + T^f [N m]."""
        return self.T_c - self.lam[:, 1]

    def _at(self, times: np.ndarray, column: np.ndarray) -> np.ndarray:
        return np.interp(times, self.t, column)

    def _averages(self, times: np.ndarray) -> dict[str, np.ndarray]:
        """Exact averages over each interval between consecutive ``times``."""
        c = self.channels
        span = np.diff(times)

        def mean(column: np.ndarray) -> np.ndarray:
            return np.diff(self._at(times, column)) / span

        T_c = mean(self.records[:, c.cum_T_c])
        T_f = -mean(self.records[:, c.cum_lam + 1])
        W_f = -mean(self.records[:, c.cum_lam])
        return {"span": span, "rop": mean(self.bit_position), "T_c": T_c, "T_f": T_f,
                "W_f": W_f, "W_c": mean(self.records[:, c.cum_W_c]),
                "stick": mean(self.records[:, c.cum_stick]),
                "efficiency": T_c / (T_c + T_f)}

    def window_measures(self, t_start: float, t_end: float, cycles: int, settled: bool,
                        change: float) -> Measures:
        """Measures averaged over [t_start, t_end]."""
        a = {k: float(v[0]) for k, v in self._averages(np.array([t_start, t_end])).items()}
        inside = (self.t >= t_start) & (self.t <= t_end)
        speed = self.bit_speed[inside]
        axial = self.bit_axial_speed[inside]
        arm = self.model.params.wearflat_arm
        return Measures(
            rop=a["rop"], efficiency=a["efficiency"],
            efficiency_paper=a["T_c"] / (a["T_c"] + arm * a["W_f"]),
            stick_fraction=a["stick"], bit_speed_min=float(speed.min()),
            bit_speed_max=float(speed.max()), axial_speed_min=float(axial.min()),
            axial_speed_max=float(axial.max()), mean_wob=a["W_c"] + a["W_f"],
            mean_tob=a["T_c"] + a["T_f"], cycles=cycles,
            period=(t_end - t_start) / cycles if cycles else float("nan"),
            t_start=t_start, t_end=t_end, settled=bool(settled), change=float(change))

    def per_cycle(self, starts: np.ndarray) -> np.ndarray:
        """Per-cycle (period, ROP, efficiency, torsional amplitude), one row per interval between
        ``starts``; the amplitude is the range of Phi_b - Omega0 t over the cycle (smooth, so the
        record spacing hardly affects it, unlike the range of the bit speed)."""
        a = self._averages(starts)
        y = self.bit_angle - self.model.conditions.Omega0 * self.t
        edges = np.searchsorted(self.t, starts)
        # reduceat's last segment runs to the end of the array: drop it (after the last start)
        amplitude = (np.maximum.reduceat(y, edges)[:-1] - np.minimum.reduceat(y, edges)[:-1])
        return np.column_stack([a["span"], a["rop"], a["efficiency"], amplitude])

    def steady_measures(self, fixed_duration: bool = False) -> Measures:
        """Measures over the steady window of whole torsional cycles (see the module notes).

        For a fixed-duration run the window holds every cycle that starts in the second half of
        the run (at least MIN_CYCLES; for periodic motion a whole number of super-periods)."""
        omega0 = self.model.conditions.Omega0
        t = self.t
        half_time = 0.5 * t[-1]
        tail_speed = self.bit_speed[t >= half_time]
        if tail_speed.size > 1 and np.ptp(tail_speed) <= STEADY_RANGE * omega0:
            return self.window_measures(half_time, float(t[-1]), cycles=0, settled=True,
                                        change=0.0)
        starts = cycle_starts(t, self.bit_angle, omega0)
        whole = starts.size - 1
        if whole < MIN_CYCLES:
            return self.window_measures(half_time, float(t[-1]), cycles=0, settled=False,
                                        change=float("inf"))
        values = self.per_cycle(starts)
        late = int(np.count_nonzero(starts[:-1] >= half_time))
        period = super_period(values)
        if period:
            wanted = max(MIN_CYCLES, late) if fixed_duration else MIN_CYCLES
            cycles = min(period * -(-wanted // period), period * (whole // period))
            window = values[-cycles:]
            # a slowly growing (or decaying) cycle repeats within the tolerance from one cycle to
            # the next, but not from the first super-period of the window to the last
            change = float(np.max(np.abs(window[-period:].mean(axis=0)
                                         - window[:period].mean(axis=0))
                                  / np.abs(window.mean(axis=0))))
            settled = change <= PERIODIC_RTOL
        else:
            wanted = late if fixed_duration else whole // 2
            cycles = min(whole, max(QUASI_PERIODIC_CYCLES, wanted))
            window = values[-cycles:]
            half = cycles // 2
            trend = (np.abs(window[half:].mean(axis=0) - window[:half].mean(axis=0))
                     / np.abs(window.mean(axis=0)))
            change = float(max(trend[1], trend[2]))  # ROP and efficiency
            # a slowly growing oscillation keeps ROP and efficiency within TREND_RTOL over the
            # window for a while: its amplitude gives it away (seen at 30 deg, 50 kN/m, 120 RPM)
            settled = (cycles >= QUASI_PERIODIC_CYCLES and change <= TREND_RTOL
                       and trend[3] <= AMPLITUDE_TREND_RTOL)
        return self.window_measures(float(starts[-cycles - 1]), float(starts[-1]), cycles=cycles,
                                    settled=settled, change=change)


def super_period(values: np.ndarray) -> int:
    """Smallest p <= MAX_SUPER_PERIOD such that the per-cycle rows of the last REPEATS * p
    cycles equal those p cycles earlier within PERIODIC_RTOL (relative to their mean); 0 if
    there is none (quasi-periodic, chaotic or still transient)."""
    scale = np.abs(values.mean(axis=0))
    for p in range(1, MAX_SUPER_PERIOD + 1):
        n = REPEATS * p
        if values.shape[0] < n + p:
            break
        difference = np.abs(values[-n:] - values[-n - p:-p]) / scale
        if np.max(difference) <= PERIODIC_RTOL:
            return p
    return 0
