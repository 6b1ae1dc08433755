"""Limit-cycle detection and the performance measures of eq. (52).

Measures are averaged over whole torsional limit cycles after the transient. Cycles are marked
by the upward crossings (with hysteresis) of the detrended bit angle Phi_b - Omega0 t through its
median: this angle is the integral of the bit speed, so the fast axial ripple does not create
spurious crossings. Averages come from the kernel's running integrals, so they are exact over the
marked window whatever the record spacing.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from functools import cached_property

import numpy as np

from .models import Model
from .stepper import Channels

#: cycles per block in the settling test (the window averages two blocks)
CYCLES_PER_BLOCK = 5
#: relative change between the two blocks below which the limit cycle counts as settled
SETTLE_RTOL = 2e-3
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
    settled: bool  #: cycle-to-cycle change below SETTLE_RTOL (or steady drilling)
    change: float  #: relative change of the measures between the last two blocks [-]

    def as_dict(self) -> dict[str, float | int | bool]:
        return asdict(self)

    @classmethod
    def invalid(cls) -> "Measures":
        """Measures of a run that produced no usable window (e.g. diverged at once)."""
        nan = float("nan")
        return cls(nan, nan, nan, nan, nan, nan, nan, nan, nan, nan, 0, nan, nan, nan, False, nan)


def cycle_markers(t: np.ndarray, phi: np.ndarray, Omega0: float) -> np.ndarray:
    """Indices of torsional-cycle starts: upward crossings of Phi_b - Omega0 t through the median
    of its second half, each preceded by a dip below the median minus a hysteresis band."""
    y = phi - Omega0 * t
    tail = y[len(y) // 2:]
    if tail.size < 3:
        return np.empty(0, dtype=int)
    level = float(np.median(tail))
    band = 0.2 * float(np.max(tail) - np.min(tail))
    if band <= 0.0:
        return np.empty(0, dtype=int)
    up = np.flatnonzero((y[:-1] < level) & (y[1:] >= level)) + 1
    below = np.where(y < level - band, np.arange(y.size), -1)
    last_below = np.maximum.accumulate(below)
    markers: list[int] = []
    for index in up:
        previous = markers[-1] if markers else -1
        if last_below[index] > previous:
            markers.append(int(index))
    return np.asarray(markers, dtype=int)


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

    def window_average(self, i: int, j: int, column: int) -> float:
        """Exact time average of a running-integral column between records i and j."""
        return float((self.records[j, column] - self.records[i, column])
                     / (self.records[j, 0] - self.records[i, 0]))

    def window_measures(self, i: int, j: int, cycles: int, settled: bool,
                        change: float) -> Measures:
        c = self.channels
        p = self.model.params
        span = self.records[j, 0] - self.records[i, 0]
        rop = float((self.bit_position[j] - self.bit_position[i]) / span)
        T_c = self.window_average(i, j, c.cum_T_c)
        W_c = self.window_average(i, j, c.cum_W_c)
        T_f = -self.window_average(i, j, c.cum_lam + 1)
        W_f = -self.window_average(i, j, c.cum_lam)
        speed = self.bit_speed[i:j + 1]
        axial = self.bit_axial_speed[i:j + 1]
        return Measures(
            rop=rop, efficiency=T_c / (T_c + T_f),
            efficiency_paper=T_c / (T_c + p.wearflat_arm * W_f),
            stick_fraction=self.window_average(i, j, c.cum_stick),
            bit_speed_min=float(speed.min()), bit_speed_max=float(speed.max()),
            axial_speed_min=float(axial.min()), axial_speed_max=float(axial.max()),
            mean_wob=W_c + W_f, mean_tob=T_c + T_f, cycles=cycles,
            period=span / cycles if cycles else float("nan"),
            t_start=float(self.records[i, 0]), t_end=float(self.records[j, 0]),
            settled=settled, change=change)

    def _block_change(self, markers: np.ndarray) -> float:
        """Relative change of ROP, efficiency and bit-speed range between the last two blocks
        of CYCLES_PER_BLOCK cycles."""
        n = CYCLES_PER_BLOCK
        a, b, e = markers[-2 * n - 1], markers[-n - 1], markers[-1]
        c = self.channels
        speed = self.bit_speed

        def block(i: int, j: int) -> np.ndarray:
            rop = (self.bit_position[j] - self.bit_position[i]) / (self.t[j] - self.t[i])
            T_c = self.window_average(i, j, c.cum_T_c)
            T_f = -self.window_average(i, j, c.cum_lam + 1)
            return np.array([rop, T_c / (T_c + T_f), np.ptp(speed[i:j + 1])])

        first, second = block(a, b), block(b, e)
        return float(np.max(np.abs(second - first) / np.abs(second)))

    def steady_measures(self, fixed_duration: bool = False) -> Measures:
        """Measures over the steady window.

        Settled when the last two blocks of CYCLES_PER_BLOCK whole cycles agree within
        SETTLE_RTOL, or when the bit speed no longer varies (steady drilling). The window is the
        last two blocks; for a fixed-duration run it is every whole cycle of the second half
        of the run (at least two blocks).
        """
        omega0 = self.model.conditions.Omega0
        t = self.t
        half = int(np.searchsorted(t, 0.5 * t[-1]))
        tail_speed = self.bit_speed[half:]
        if tail_speed.size > 1 and np.ptp(tail_speed) <= STEADY_RANGE * omega0:
            return self.window_measures(half, len(t) - 1, cycles=0, settled=True, change=0.0)
        markers = cycle_markers(t, self.bit_angle, omega0)
        needed = 2 * CYCLES_PER_BLOCK + 1
        if markers.size < needed:
            i = min(half, len(t) - 2)
            return self.window_measures(i, len(t) - 1, cycles=0, settled=False,
                                        change=float("inf"))
        change = self._block_change(markers)
        settled = change <= SETTLE_RTOL
        if fixed_duration:
            in_second_half = markers[markers >= half]
            start_k = min(markers.size - needed, markers.size - in_second_half.size)
        else:
            start_k = markers.size - needed
        i, j = markers[start_k], markers[-1]
        return self.window_measures(i, j, cycles=markers.size - 1 - start_k, settled=settled,
                                    change=change)
