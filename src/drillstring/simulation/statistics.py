"""Statistics of a simulated time series (docs/theory.md §5): classification of the motion
(`super_period`), the end of the transient (`mser_truncation`), confidence intervals of time
averages that account for correlation in time (`mean_half_width`, `ratio_half_width`) and the
accuracy rule of a run (`Accuracy`; the step rule is
`drillstring.numerics.integrator.accurate_dt`).

Everything here works on plain arrays, so it is tested on synthetic signals with known answers
(tests/test_statistics.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import special

from drillstring.errors import renamed, require, require_number

#: two-sided confidence level of every interval
CONFIDENCE = 0.95
#: default bound on the relative 95 % half-width of ROP and efficiency at which a run stops
#: (`Accuracy.interval_rtol`)
INTERVAL_RTOL = 5e-3
#: batches of a window for its interval (batch means: a deterministic pattern within a few
#: cycles, such as a near super-period, averages out inside each batch)
BATCHES = 20
#: fewest effective samples (of the BATCHES batch means) for an interval, and at the time cap
#: (Student t with their number less one degrees of freedom widens a small one; a slow
#: modulation over hundreds of cycles leaves 5-8 at the soft-spring corner even after 3000 s,
#: and stopping early on so few misses slow drifts)
MIN_EFFECTIVE_SAMPLES = 10
MIN_EFFECTIVE_SAMPLES_AT_CAP = 5
#: fewest effective samples behind a reported 95 % interval [-]; below it the interval is not
#: available (NaN in `Measures`, null in JSON, "n/a" in tables), never a number. With fewer
#: samples the interval says nothing: with 2 (the periodic headline benchmark's two
#: super-periods) Student's t with 1 degree of freedom multiplies a spread of two nearly equal
#: numbers by 12.7, and the autocorrelation time of BATCHES batch means cannot be estimated
#: below about BATCHES / 4. It is the smallest sample the settling rule ever accepts
#: (MIN_EFFECTIVE_SAMPLES_AT_CAP), so every settled irregular window keeps its interval; the
#: settling decisions themselves are unchanged (they use the half-widths before this rule).
MIN_INTERVAL_SAMPLES = MIN_EFFECTIVE_SAMPLES_AT_CAP
#: longest super-period searched [cycles], repetitions required and their tolerance
MAX_SUPER_PERIOD = 8
REPEATS = 2
PERIODIC_RTOL = 2e-3


@renamed(
    {"rtol": "interval_rtol"},
    moved={"allow_coarse_step": "SolverSettings(allow_coarse_step=...) (settings=...)"},
)
@dataclass(frozen=True)
class Accuracy:
    """How accurate the averages of a run must be (the stopping rule's tolerance).

    Parameters
    ----------
    interval_rtol
        Bound on the relative 95 % half-width of ROP and efficiency below which irregular
        motion counts as settled (periodic motion: the batch means of its successive
        super-periods) [-], in [1e-6, 0.5]; formerly ``rtol`` (which still works
        with a `DeprecationWarning`). ``allow_coarse_step``, formerly here, is a field of
        `drillstring.numerics.integrator.SolverSettings` (the old keyword is an `InputError`
        naming it).
    """

    interval_rtol: float = INTERVAL_RTOL

    def __post_init__(self) -> None:
        require_number("interval_rtol", self.interval_rtol)
        require(
            math.isfinite(self.interval_rtol) and 1e-6 <= self.interval_rtol <= 0.5,
            "interval_rtol",
            self.interval_rtol,
            "",
            "the relative tolerance of the averages must lie in [1e-6, 0.5]",
        )


def super_period(values: np.ndarray) -> int:
    """Smallest p <= MAX_SUPER_PERIOD such that the per-cycle rows of the last REPEATS * p
    cycles equal those p cycles earlier within PERIODIC_RTOL (relative to their mean); 0 if
    there is none (quasi-periodic, chaotic or still transient)."""
    scale = np.abs(values.mean(axis=0))
    for p in range(1, MAX_SUPER_PERIOD + 1):
        n = REPEATS * p
        if values.shape[0] < n + p:
            break
        difference = np.abs(values[-n:] - values[-n - p : -p]) / scale
        if np.max(difference) <= PERIODIC_RTOL:
            return p
    return 0


def mser_truncation(*series: np.ndarray) -> int:
    """MSER truncation point of a batch series (White 1997): the d <= n/2 that minimises the
    squared standard error of the mean of series[d:], sum (y - mean)^2 / (n - d)^2; of several
    series of one length, the latest of theirs (each row's sums run in its own order: the very
    point of that series alone). The rule needs no periodicity: a slow drift keeps the error of
    the early part large."""
    reversed_y = np.array(series, dtype=float, ndmin=2)[:, ::-1]  # (one row per series)
    n = reversed_y.shape[1]
    k = n // 2 + 1  # (d = 0 .. k - 1)
    tail_n = np.arange(n, n - k, -1)  # n - d
    s1 = np.cumsum(reversed_y, axis=1)[:, : -k - 1 : -1]  # sum of y[d:]
    s2 = np.cumsum(reversed_y * reversed_y, axis=1)[:, : -k - 1 : -1]
    sse = np.maximum(s2 - s1**2 / tail_n, 0.0)
    return int(np.max(np.argmin(sse / tail_n.astype(float) ** 2, axis=1)))


def integrated_autocorrelation(x: np.ndarray) -> float:
    """Integrated autocorrelation time tau >= 1 [samples] of a series by Geyer's initial
    monotone sequence: Var(mean) = Var(x) tau / n."""
    x = np.asarray(x, dtype=float) - np.mean(x)
    n = x.size
    spectrum = np.fft.rfft(x, 2 * n)
    acov = np.fft.irfft(spectrum * np.conj(spectrum))[:n] / n
    if acov[0] <= 0.0:
        return 1.0
    rho = acov / acov[0]
    pairs = rho[: 2 * (n // 2)].reshape(-1, 2).sum(axis=1)
    positive = np.flatnonzero(pairs <= 0.0)
    pairs = pairs[: positive[0]] if positive.size else pairs
    pairs = np.minimum.accumulate(pairs)
    return max(1.0, -1.0 + 2.0 * float(pairs.sum()))


def t_quantile(degrees: float) -> float:
    """Two-sided CONFIDENCE quantile of Student's t with ``degrees`` of freedom (the function
    behind scipy.stats.t.ppf, without its argument handling)."""
    return float(special.stdtrit(degrees, 0.5 + 0.5 * CONFIDENCE))


@dataclass(frozen=True)
class Interval:
    """95 % half-width of a mean and the effective number of independent samples behind it."""

    half_width: float
    effective_samples: float


def mean_half_width(x: np.ndarray) -> Interval:
    """95 % half-width of the mean of a correlated stationary series: Student t with the
    effective sample size n / tau (`integrated_autocorrelation`)."""
    x = np.asarray(x, dtype=float)
    n = x.size
    if n < 3:
        return Interval(math.inf, float(n))
    ess = n / integrated_autocorrelation(x)
    quantile = t_quantile(max(ess - 1.0, 1.0))
    return Interval(float(quantile * np.std(x, ddof=1) / math.sqrt(ess)), float(ess))


def ratio_half_width(numerator: np.ndarray, denominator: np.ndarray) -> Interval:
    """95 % half-width of the ratio of sums R = sum(numerator) / sum(denominator) of batch
    series (a time average over batches of unequal length, the drilling efficiency from T^c
    and T^c + T^f), by linearisation: the mean of (numerator - R denominator) /
    mean(denominator)."""
    numerator = np.asarray(numerator, dtype=float)
    denominator = np.asarray(denominator, dtype=float)
    ratio = float(numerator.sum() / denominator.sum())
    interval = mean_half_width((numerator - ratio * denominator) / denominator.mean())
    return interval


def window_interval(numerator: np.ndarray, denominator: np.ndarray) -> Interval:
    """`ratio_half_width` of a window's batch series plus the drift the comparison of its two
    halves shows beyond their noise: the half-width grows by max(0, |R2 - R1| - h12), R1 and R2
    the ratios of the halves and h12 the 95 % half-width of their difference. A stationary
    window keeps its statistical interval; a slow drift (a slowly saturating amplitude) widens it
    by about the distance of the window's end from its mean."""
    if not np.any(np.asarray(denominator, dtype=float)):  # (no bit torque at all: off bottom)
        return Interval(math.nan, math.nan)
    whole = ratio_half_width(numerator, denominator)
    half = len(numerator) // 2
    if half < 3:
        return whole
    first = ratio_half_width(numerator[:half], denominator[:half])
    second = ratio_half_width(numerator[half:], denominator[half:])
    difference = abs(
        float(
            np.sum(numerator[half:]) / np.sum(denominator[half:])
            - np.sum(numerator[:half]) / np.sum(denominator[:half])
        )
    )
    noise = math.hypot(first.half_width, second.half_width)
    return Interval(whole.half_width + max(0.0, difference - noise), whole.effective_samples)


def batch_sums(x: np.ndarray, batches: int = BATCHES) -> np.ndarray:
    """Sums of ``x`` over ``batches`` consecutive batches of (nearly) equal count (all of ``x``
    when it is shorter)."""
    x = np.asarray(x, dtype=float)
    if x.size <= batches:
        return x
    # the batches of np.array_split: the first size % batches one longer; each row of a
    # reshaped block is summed as its slice would be (pairwise), so the sums are x[a:b].sum()
    size, longer = divmod(x.size, batches)
    head = longer * (size + 1)
    return np.concatenate(
        (
            x[:head].reshape(longer, size + 1).sum(axis=1),
            x[head:].reshape(batches - longer, size).sum(axis=1),
        )
    )


def batch_means_interval(
    numerator: np.ndarray, denominator: np.ndarray, batches: int = BATCHES
) -> Interval:
    """`window_interval` of the ratio sum(numerator) / sum(denominator) from ``batches`` batch
    sums of the series (batch means with an effective-size correction for any correlation left
    between the batches)."""
    return window_interval(batch_sums(numerator, batches), batch_sums(denominator, batches))


def available(half_width: float, effective_samples: float) -> float:
    """``half_width`` when at least MIN_INTERVAL_SAMPLES effective samples stand behind it (an
    infinite count: a steady motion), else NaN (the interval is not available)."""
    if not effective_samples >= MIN_INTERVAL_SAMPLES:  # NaN counts as too few
        return math.nan
    return half_width


#: replicas whose ROP and efficiency differ by more than this many combined 95 % half-widths
#: (sqrt(h_a^2 + h_b^2)) belong to different motions (`coexisting_motions`)
SEPARATION = 3.0
#: level of the one-sided F tests of `ensemble_interval` (replicas that spread more, or less,
#: than their own noise says)
SPREAD_TEST = 0.05


@dataclass(frozen=True)
class EnsembleInterval:
    """The mean of an ensemble of replicas (docs/theory.md §5, "Ensembles of replicas") with
    its 95 % half-width, the effective samples behind it and the estimated correlation of the
    replicas' means."""

    mean: float
    half_width: float
    effective_samples: float
    correlation: float


def ensemble_interval(
    means: np.ndarray,
    half_widths: np.ndarray,
    effective_samples: np.ndarray,
    weights: np.ndarray,
) -> EnsembleInterval:
    """Combined estimate of R replicas' time averages ``means`` (each over a window of weight
    ``weights``, its length [s]) with the 95 % half-widths ``half_widths`` of their time
    statistics on ``effective_samples`` (nan: not available); docs/theory.md §5.

    x = sum w_r x_r / sum w_r. Within: s_w^2 = sum w_r^2 se_r^2 / (sum w_r)^2 with se_r = h_r /
    t(n_r - 1), the variance of x if the replicas were independent, on nu_w = sum (n_r - 1)
    degrees of freedom. Between: s_b^2 = R / (R - 1) sum w_r^2 (x_r - x)^2 / (sum w_r)^2, the
    same variance from the replicas' spread, on R - 1. Their ratio F = s_b^2 / s_w^2 decides
    (F test, one-sided at `SPREAD_TEST`): above its upper quantile the replicas spread more than
    their own noise says (a modulation slower than a replica) and s_b^2 governs on R - 1 degrees
    of freedom; below its lower quantile they stay in phase (correlated), and s_w^2 is inflated
    by the design effect 1 + (R - 1) rho, rho = 1 - F; in between both estimate one variance
    and are pooled on nu_w + R - 1 degrees of freedom. Without every replica's interval the
    spread alone counts (R - 1)."""
    x = np.asarray(means, dtype=float)
    h = np.asarray(half_widths, dtype=float)
    n = np.asarray(effective_samples, dtype=float)
    w = np.asarray(weights, dtype=float) / np.sum(weights)
    size = x.size
    mean = float(np.sum(w * x))
    if size < 2:
        return EnsembleInterval(mean, math.nan, math.nan, math.nan)
    between = size / (size - 1) * float(np.sum(w**2 * (x - mean) ** 2))
    nu_b = size - 1.0
    rho = 0.0
    if not bool(np.all(np.isfinite(h) & (n > 1.0))):
        variance, degrees = between, nu_b
    else:
        se = h / np.array([t_quantile(k - 1.0) for k in n])
        within = float(np.sum(w**2 * se**2))
        nu_w = float(np.sum(n - 1.0))
        ratio = between / within if within > 0.0 else math.inf
        if ratio > special.fdtri(nu_b, nu_w, 1.0 - SPREAD_TEST):
            variance, degrees = between, nu_b
        elif ratio < special.fdtri(nu_b, nu_w, SPREAD_TEST):
            rho = 1.0 - ratio
            effect = 1.0 + nu_b * rho
            variance, degrees = within * effect, float(np.sum(n)) / effect - 1.0
        else:
            degrees = nu_w + nu_b
            variance = (nu_w * within + nu_b * between) / degrees
    half_width = t_quantile(max(degrees, 1.0)) * math.sqrt(variance)
    return EnsembleInterval(mean, half_width, degrees + 1.0, rho)


def coexisting_motions(values: np.ndarray, half_widths: np.ndarray) -> np.ndarray:
    """Labels 0, 1, ... of the motions the replicas settled on (single linkage): replicas a and
    b share a motion when every column of ``values`` (R x k: ROP, efficiency) differs by at
    most SEPARATION combined half-widths sqrt(h_a^2 + h_b^2) (``half_widths``, R x k; a
    half-width not available counts as 0, so that only the other replica's noise separates
    them). The kind of motion of a replica's window does not enter: a finite window of one
    attractor may be called periodic in one replica and irregular in the next. Label 0 is the
    first replica's, the others in the order of their first replica."""
    x = np.atleast_2d(np.asarray(values, dtype=float))
    h = np.nan_to_num(np.atleast_2d(np.asarray(half_widths, dtype=float)), nan=0.0)
    size = x.shape[0]
    close = np.all(
        np.abs(x[:, None, :] - x[None, :, :])
        <= SEPARATION * np.sqrt(h[:, None, :] ** 2 + h[None, :, :] ** 2),
        axis=2,
    )
    labels = np.full(size, -1)
    label = 0
    for seed in range(size):
        if labels[seed] >= 0:
            continue
        front = [seed]
        labels[seed] = label
        while front:
            linked = np.flatnonzero(close[front].any(axis=0) & (labels < 0))
            labels[linked] = label
            front = linked.tolist()
        label += 1
    return labels
