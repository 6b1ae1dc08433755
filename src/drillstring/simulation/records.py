"""The records of a run and exact averages over them (eq. (52), docs/theory.md §5).

`RecordViews` names the channels of a record array of a model; its averages come from the
kernel's running integrals (interpolated at the window ends), so they are exact over the window up
to that interpolation, whatever the record spacing. A run is analysed after each of its chunks
(`runner.solve`); `RunRecords` keeps the channels the analysis passes over as contiguous arrays
extended by each chunk, with the extremes of their whole blocks of records (`Extremes`: the ranges
the analysis takes read a few blocks and records), and the running integrals are read at the
records around the times they are interpolated at only. So an analysis costs a few vectorised
passes over the detrended angle (its median, crossings, per-cycle ranges) and no copies or Python
loops over the records, and gives exactly the measures of the finished records analysed anew.
The classification of the motion is `drillstring.simulation.analysis`.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from functools import cached_property
from typing import Any, Self

import numpy as np

from drillstring.numerics.integrator import Channels
from drillstring.physics.axial import axial_series
from drillstring.physics.models import Model
from drillstring.simulation.measures import Measures, period_kind

#: the averages of `RecordViews._averages`: ROP, cutting and frictional torque, frictional and
#: cutting weight, stick share, efficiency
AVERAGES = ("rop", "T_c", "T_f", "W_f", "W_c", "stick", "efficiency")
#: records per block of `Extremes`, the most whole blocks of a range it reads record by record
#: and the most ranges it takes from its blocks in one call
EXTREMES_BLOCK = 256
FEW_BLOCKS = 8
FEW_RANGES = 16
#: rows of the record array that `RunRecords.commit` derives the analysed channels of at once
COMMIT_ROWS = 4096


class Extremes:
    """Exact minimum and maximum of a channel ``values`` over any range of its records: the
    extremes ``low``, ``high`` of the whole blocks of EXTREMES_BLOCK records inside the range
    (made once per block: by `RunRecords` as the run grows, else here from ``values``) and those
    of the few records at its ends. Minimum and maximum are exact, so the results equal
    values[lo:hi].min() and .max(), at a cost of about 2 EXTREMES_BLOCK + (hi - lo) /
    EXTREMES_BLOCK instead of hi - lo: the analysis after each chunk reads the extremes of the
    whole run (the bit-speed range of its second half, the range of the detrended angle, the
    speed ranges of the window) without passing over the records again."""

    def __init__(
        self,
        values: np.ndarray,
        low: np.ndarray | None = None,
        high: np.ndarray | None = None,
    ) -> None:
        if low is None or high is None:
            whole = values.size // EXTREMES_BLOCK
            blocks = values[: whole * EXTREMES_BLOCK].reshape(whole, EXTREMES_BLOCK)
            low, high = blocks.min(axis=1), blocks.max(axis=1)
        self.values = values
        self.low = low  #: minimum of each whole block (at least values.size // EXTREMES_BLOCK)
        self.high = high  #: maximum of each whole block

    def range(self, lo: int, hi: int) -> tuple[float, float]:
        """(min, max) of values[lo:hi] (ValueError for an empty range, as NumPy's)."""
        first, last = -(-lo // EXTREMES_BLOCK), hi // EXTREMES_BLOCK
        if last - first <= FEW_BLOCKS:  # a short range: the records themselves
            piece = self.values[lo:hi]
            return float(piece.min()), float(piece.max())
        ends = (
            self.values[lo : first * EXTREMES_BLOCK],
            self.values[last * EXTREMES_BLOCK : hi],
        )
        lows = [float(self.low[first:last].min())] + [float(p.min()) for p in ends if p.size]
        highs = [float(self.high[first:last].max())] + [float(p.max()) for p in ends if p.size]
        return min(lows), max(highs)

    def ranges(self, edges: np.ndarray) -> np.ndarray:
        """max - min of the values between each pair of consecutive record indices ``edges``
        (increasing; as np.maximum.reduceat: a pair with no record between them gives the
        record at the first, range 0). One reduceat pass over the records from edges[0] when
        there are many pairs, else the block extremes."""
        if edges.size > FEW_RANGES + 1:
            y = self.values
            # reduceat's last segment runs to the end of the array: drop it (after the last edge)
            amplitude: np.ndarray = (
                np.maximum.reduceat(y, edges)[:-1] - np.minimum.reduceat(y, edges)[:-1]
            )
            return amplitude
        pairs = [self.range(int(a), max(int(b), int(a) + 1)) for a, b in itertools.pairwise(edges)]
        return np.array([high - low for low, high in pairs])


class RunRecords:
    """Records of one run as it grows chunk by chunk: one row-major array with room for the
    longest run (rows not yet written cost no memory) that the kernel writes into in place,
    the channels the analysis passes over (`RecordViews.ANALYSED`) as contiguous arrays extended
    by each chunk's rows only, and the block extremes of those it takes ranges of
    (`RecordViews.EXTREMES`) extended by each new whole block; so an analysis between chunks
    copies and derives nothing of the earlier chunks. The running integrals are read from the
    record array at the few records the analysis interpolates between (`RecordViews._at`)."""

    def __init__(self, model: Model, first: np.ndarray, capacity: int) -> None:
        self.model = model
        self.data = np.empty((max(capacity, 1), first.shape[1]))
        self.size = 0
        self.analysed: dict[str, np.ndarray] = {}
        self.extremes: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self.blocks = 0  #: whole blocks of EXTREMES_BLOCK records in `extremes`
        self.room(1)[:1] = first
        self.commit(1)

    def room(self, rows: int) -> np.ndarray:
        """A view of at least ``rows`` free rows at the end (grows by half when needed)."""
        if self.size + rows > self.data.shape[0]:
            capacity = int(1.5 * (self.size + rows))
            grown = np.empty((capacity, self.data.shape[1]))
            grown[: self.size] = self.data[: self.size]
            self.data = grown
            for key, values in self.analysed.items():
                self.analysed[key] = np.empty(capacity)
                self.analysed[key][: self.size] = values[: self.size]
            blocks = capacity // EXTREMES_BLOCK
            for key, (low, high) in self.extremes.items():
                self.extremes[key] = (
                    np.concatenate((low[: self.blocks], np.empty(blocks))),
                    np.concatenate((high[: self.blocks], np.empty(blocks))),
                )
        return self.data[self.size :]

    def commit(self, rows: int) -> None:
        """Take the next ``rows`` rows of `room` as written. The channels are derived in pieces
        of COMMIT_ROWS rows (about 1 MB): each piece's rows are read from memory once for all
        channels, not once per channel (a chunk's rows are far larger than the caches)."""
        capacity = self.data.shape[0]
        if not self.analysed:
            self.analysed = {key: np.empty(capacity) for key in RecordViews.ANALYSED}
            self.extremes = {
                key: (np.empty(capacity // EXTREMES_BLOCK), np.empty(capacity // EXTREMES_BLOCK))
                for key in RecordViews.EXTREMES
            }
        for start in range(self.size, self.size + rows, COMMIT_ROWS):
            piece = slice(start, min(start + COMMIT_ROWS, self.size + rows))
            new = RecordViews(self.model, self.data[piece])
            for key, values in self.analysed.items():
                values[piece] = getattr(new, key)  # each value depends on its own record only
        self.size += rows
        whole = self.size // EXTREMES_BLOCK
        done = slice(self.blocks * EXTREMES_BLOCK, whole * EXTREMES_BLOCK)
        for key, (low, high) in self.extremes.items():
            blocks = self.analysed[key][done].reshape(-1, EXTREMES_BLOCK)
            low[self.blocks : whole] = blocks.min(axis=1)
            high[self.blocks : whole] = blocks.max(axis=1)
        self.blocks = whole

    @property
    def records(self) -> np.ndarray:
        return self.data[: self.size]

    def kept(self) -> tuple[dict[str, np.ndarray], dict[str, Extremes]]:
        """The analysed channels of the records so far and their block extremes (for
        `RecordViews.of_run`)."""
        analysed = {key: values[: self.size] for key, values in self.analysed.items()}
        return analysed, {
            key: Extremes(analysed[key], low[: self.blocks], high[: self.blocks])
            for key, (low, high) in self.extremes.items()
        }


class RecordViews:
    """Named views on a record array of ``model`` (time series of one run) and exact averages
    over it; `drillstring.simulation.analysis.Trajectory` adds the analysis.

    The channels the analysis passes over (`ANALYSED`) are contiguous arrays, made once per
    trajectory or handed in as ``analysed`` by `RunRecords`, which keeps them for a run as it
    grows (equal to those made from ``records``: each value depends on its own record only),
    and so are the block extremes (`Extremes`) of those it takes ranges of (`EXTREMES`,
    ``extremes``). The running integrals (eq. (52)), the bit position and the bit angle are
    only interpolated at a few times: `_at` reads them at the records around those times."""

    #: derived channels the analysis passes over, and those of them it takes ranges of
    ANALYSED = ("t", "bit_speed", "bit_axial_speed", "detrended_angle")
    EXTREMES = ("bit_speed", "bit_axial_speed", "detrended_angle")

    def __init__(
        self,
        model: Model,
        records: np.ndarray,
        analysed: dict[str, np.ndarray] | None = None,
        extremes: dict[str, Extremes] | None = None,
    ) -> None:
        self.model = model
        self.records = records
        self.channels = Channels(model.n_dof, model.n_laws)
        for key, values in (analysed or {}).items():
            self.__dict__[key] = values  # the cached_property's value
        self._extremes = dict(extremes or {})

    @classmethod
    def of_run(cls, run: RunRecords) -> Self:
        """The records of ``run`` so far, with the analysed channels and block extremes it
        kept."""
        return cls(run.model, run.records, *run.kept())

    def analysed(self) -> dict[str, np.ndarray]:
        """The channels the analysis passes over (`ANALYSED`), as contiguous arrays."""
        return {key: getattr(self, key) for key in self.ANALYSED}

    def extremes(self, key: str) -> Extremes:
        """`Extremes` of channel ``key`` (one of `EXTREMES`), made once per trajectory unless
        `RunRecords` handed them in."""
        if key not in self._extremes:
            self._extremes[key] = Extremes(getattr(self, key))
        return self._extremes[key]

    def _column(self, index: int) -> np.ndarray:
        return self.records[:, index]

    @cached_property
    def t(self) -> np.ndarray:
        return np.ascontiguousarray(self._column(0))

    @property
    def q(self) -> np.ndarray:
        c = self.channels
        return self.records[:, c.q : c.q + self.model.n_dof]

    @property
    def u(self) -> np.ndarray:
        c = self.channels
        return self.records[:, c.u : c.u + self.model.n_dof]

    @property
    def lam(self) -> np.ndarray:
        c = self.channels
        return self.records[:, c.lam : c.lam + self.model.n_laws]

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

    @cached_property
    def detrended_angle(self) -> np.ndarray:
        """Phi_b - angle of the top [rad] (`drillstring.physics.drive`; Omega0 t for the ideal
        drive): the bit angle behind the top's rotation."""
        y: np.ndarray = self.bit_angle - self.model.top_drive.angle(self.t)
        return y

    def _span(self, t_start: float, t_end: float) -> slice:
        """The records with t_start <= t <= t_end (times increase)."""
        t = self.t
        return slice(
            int(np.searchsorted(t, t_start, "left")), int(np.searchsorted(t, t_end, "right"))
        )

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
        W: np.ndarray = self.W_c - self.lam[:, 0]
        return W

    @cached_property
    def axial(self) -> dict[str, np.ndarray]:
        """The axial set-point's series (`drillstring.physics.axial.axial_series`):
        ``wob_set_point`` [N], ``hook_load`` [N] (rigs), ``block_position`` [m] (a drill
        line)."""
        return axial_series(self.model, self.t, self.q)

    @property
    def tob(self) -> np.ndarray:
        """Torque on bit T = T^c + T^f [N m]."""
        T: np.ndarray = self.T_c - self.lam[:, 1]
        return T

    def _at(
        self, times: np.ndarray, *channels: Callable[[np.ndarray], np.ndarray]
    ) -> list[np.ndarray]:
        """np.interp(times, t, values) of each channel, given as ``channel(rows)``: its values
        at the record indices ``rows``, read at the records on either side of each time only.
        np.interp finds the same pair of records among them and interpolates the same two
        values, so the result is that of the whole channel without making it."""
        t = self.t
        after = np.searchsorted(t, times, "right")
        rows = np.concatenate((after - 1, after))
        rows = np.sort(rows[(rows >= 0) & (rows < t.size)])
        rows = rows[np.concatenate(([True], rows[1:] != rows[:-1]))]  # each record once
        return [np.interp(times, t[rows], channel(rows)) for channel in channels]

    def _record_column(self, index: int) -> Callable[[np.ndarray], np.ndarray]:
        """Record column ``index`` at given record indices (for `_at`)."""
        return lambda rows: self.records[rows, index]

    def _averages(
        self, times: np.ndarray, names: tuple[str, ...] = AVERAGES
    ) -> dict[str, np.ndarray]:
        """Exact averages of ``names`` (of `AVERAGES`) over each interval between consecutive
        ``times``, and the intervals' lengths "span"."""
        c = self.channels
        span = np.diff(times)

        column = self._record_column
        # each average is the mean slope of a running integral (signed: W^f = -lambda_ba,
        # T^f = -lambda_bt)
        integrals = {
            "rop": (1.0, lambda rows: self.model.bit_axial(self.q[rows])),
            "T_c": (1.0, column(c.cum_T_c)),
            "T_f": (-1.0, column(c.cum_lam + 1)),
            "W_f": (-1.0, column(c.cum_lam)),
            "W_c": (1.0, column(c.cum_W_c)),
            "stick": (1.0, column(c.cum_stick)),
        }
        wanted = set(names) | ({"T_c", "T_f"} if "efficiency" in names else set())
        chosen = [k for k in integrals if k in wanted]
        values = self._at(times, *(integrals[k][1] for k in chosen))
        averages = {"span": span} | {
            k: mean if integrals[k][0] > 0 else -mean
            for k, mean in zip(chosen, (np.diff(v) / span for v in values), strict=True)
        }
        if "efficiency" in names:
            # an interval with no torque on the bit at all (off bottom throughout) has none
            with np.errstate(invalid="ignore", divide="ignore"):
                averages["efficiency"] = averages["T_c"] / (averages["T_c"] + averages["T_f"])
        return averages

    def _window_changes(self, t_start: float, t_end: float) -> tuple[int, int, float]:
        """Steps with the bit off bottom and with backward rotation inside [t_start, t_end]
        (from the kernel's cumulative counters) and the net bit rotation over it [rad]."""
        c = self.channels
        bouncing, backward, angle = self._at(
            np.array([t_start, t_end]),
            self._record_column(c.cum_bounce),
            self._record_column(c.cum_backward),
            lambda rows: self.model.bit_angle(self.q[rows]),
        )
        return (
            round(float(bouncing[1] - bouncing[0])),
            round(float(backward[1] - backward[0])),
            float(angle[1] - angle[0]),
        )

    def window_measures(
        self,
        t_start: float,
        t_end: float,
        cycles: int,
        settled: bool,
        change: float,
        **statistics: Any,
    ) -> Measures:
        """Measures averaged over [t_start, t_end]; ``statistics``: the remaining fields of
        `Measures` (motion, intervals, super-period)."""
        a = {k: float(v[0]) for k, v in self._averages(np.array([t_start, t_end])).items()}
        inside = self._span(t_start, t_end)
        speed = self.extremes("bit_speed").range(inside.start, inside.stop)
        axial = self.extremes("bit_axial_speed").range(inside.start, inside.stop)
        p = self.model.params
        period = float(statistics.pop("period", (t_end - t_start) / cycles if cycles else math.nan))
        bouncing, backward, rotation = self._window_changes(t_start, t_end)
        return Measures(
            rop=a["rop"],
            efficiency=a["efficiency"],
            efficiency_paper=_ratio(a["T_c"], a["T_c"] + p.wearflat_arm * a["W_f"]),
            stick_fraction=a["stick"],
            bit_speed_min=speed[0],
            bit_speed_max=speed[1],
            axial_speed_min=axial[0],
            axial_speed_max=axial[1],
            mean_wob=a["W_c"] + a["W_f"],
            mean_tob=a["T_c"] + a["T_f"],
            cycles=cycles,
            period=period,
            t_start=t_start,
            t_end=t_end,
            settled=bool(settled),
            change=float(change),
            period_kind=period_kind(period, a["stick"], 2.0 * math.pi * math.sqrt(p.I_tot / p.C_p)),
            rotation=rotation,
            window_bouncing_steps=bouncing,
            window_backward_steps=backward,
            **statistics,
        )

    def per_cycle(self, starts: np.ndarray) -> np.ndarray:
        """Per-cycle (period, ROP, efficiency, torsional amplitude), one row per interval between
        ``starts``; the amplitude is the range of Phi_b - Omega0 t over the cycle (smooth, so the
        record spacing hardly affects it, unlike the range of the bit speed)."""
        return self._per_cycle_rows(self._cycles(starts))

    def _cycles(self, starts: np.ndarray) -> dict[str, np.ndarray]:
        """`_averages` of ROP and efficiency (with T_c and T_f) over each interval between
        ``starts`` and its torsional amplitude ("amplitude"): the rows of `per_cycle`, and the
        batches of an irregular window cut into cycles."""
        return self._averages(starts, ("rop", "efficiency")) | {
            "amplitude": self._amplitude(starts)
        }

    @staticmethod
    def _per_cycle_rows(cycles: dict[str, np.ndarray]) -> np.ndarray:
        return np.column_stack([cycles[k] for k in ("span", "rop", "efficiency", "amplitude")])

    def _amplitude(self, starts: np.ndarray) -> np.ndarray:
        """Range of Phi_b - Omega0 t over each interval between ``starts`` [rad] (from the
        first record at or after each start to the last before the next)."""
        return self.extremes("detrended_angle").ranges(np.searchsorted(self.t, starts))


def _ratio(numerator: float, denominator: float) -> float:
    """numerator / denominator, NaN for a zero denominator (no bit-rock force at all: the bit
    off bottom)."""
    return numerator / denominator if denominator != 0.0 else math.nan
