"""The ensemble estimator of irregular motion (docs/theory.md §5, "Ensembles of replicas") on
synthetic replicas with known answers: its interval covers the true mean, it does not shrink
when the replicas stay in phase, and replicas on two coexisting attractors are two motions."""

from __future__ import annotations

import math

import numpy as np

from drillstring.simulation.statistics import (
    SEPARATION,
    batch_means_interval,
    coexisting_motions,
    ensemble_interval,
)


def _ar1(rng: np.random.Generator, n: int, phi: float) -> np.ndarray:
    noise = rng.standard_normal(n)
    x = np.empty(n)
    x[0] = noise[0] / math.sqrt(1 - phi * phi)
    for i in range(1, n):
        x[i] = phi * x[i - 1] + noise[i]
    return x


def _replica(series: np.ndarray) -> tuple[float, float, float]:
    """(mean, 95 % half-width, effective samples) of one replica's time statistics."""
    interval = batch_means_interval(series, np.ones(series.size))
    return float(series.mean()), interval.half_width, interval.effective_samples


def _estimate(replicas: list[np.ndarray]) -> tuple[float, float, float]:
    stats = np.array([_replica(x) for x in replicas])
    e = ensemble_interval(stats[:, 0], stats[:, 1], stats[:, 2], np.ones(len(replicas)))
    return e.mean, e.half_width, e.correlation


def test_independent_replicas_cover_the_true_mean_and_agree_with_one_long_run() -> None:
    """Eight independent AR(1) replicas of 300 samples against one run of 2400: over 300 seeds
    the ensemble's interval covers the true mean 2 in 90-99 % of the cases, is about as wide as
    the long run's (the same samples in all), and the two estimates agree within their
    intervals combined in nearly every case."""
    rng = np.random.default_rng(11)
    seeds, covered, agree, ratios = 300, 0, 0, []
    for _ in range(seeds):
        replicas = [2.0 + 0.2 * _ar1(rng, 300, 0.8) for _ in range(8)]
        mean, half, _ = _estimate(replicas)
        long = 2.0 + 0.2 * _ar1(rng, 2400, 0.8)
        long_mean, long_half, _ = _replica(long)
        covered += abs(mean - 2.0) <= half
        agree += abs(mean - long_mean) <= math.hypot(half, long_half)
        ratios.append(half / long_half)
    assert 0.90 <= covered / seeds <= 0.99
    assert agree / seeds >= 0.95
    assert 0.7 <= float(np.median(ratios)) <= 1.5


def test_replicas_in_phase_give_no_more_than_one_replica() -> None:
    """Replicas that are one trajectory with small noise of their own (in phase, a
    quasi-periodic motion whose perturbed copies never separate): their spread is far below
    their own noise, the correlation is near 1, and the interval stays that of one replica
    instead of shrinking by the root of their number."""
    rng = np.random.default_rng(12)
    shared = 1.0 + 0.1 * _ar1(rng, 400, 0.9)
    replicas = [shared + 0.001 * rng.standard_normal(400) for _ in range(8)]
    mean, half, rho = _estimate(replicas)
    one = _replica(replicas[0])
    assert rho > 0.9
    assert half >= 0.9 * one[1]
    assert abs(mean - 1.0) <= half


def test_spread_beyond_the_replicas_own_noise_widens_the_interval() -> None:
    """Replicas whose means spread more than their time statistics say (a slow modulation each
    replica is too short to see): the between-replica spread governs, with R - 1 degrees of
    freedom, and covers the true mean in most seeds."""
    rng = np.random.default_rng(13)
    seeds, covered = 200, 0
    for _ in range(seeds):
        offsets = 0.05 * rng.standard_normal(8)  # the slow part: one value per replica
        replicas = [3.0 + o + 0.01 * rng.standard_normal(200) for o in offsets]
        mean, half, _ = _estimate(replicas)
        within = math.sqrt(sum(_replica(x)[1] ** 2 for x in replicas)) / 8
        assert half > 2.0 * within
        covered += abs(mean - 3.0) <= half
    assert 0.90 <= covered / seeds <= 0.99


def test_two_coexisting_attractors_are_two_motions_with_their_shares() -> None:
    """Five replicas settle on one motion (ROP 4.0e-3, efficiency 0.30), three on another (ROP
    5.2e-3, efficiency 0.41), each with its own noise: two motions, shares 5/8 and 3/8, the
    first replica's labelled 0; the estimate of each from its members alone is its own."""
    rng = np.random.default_rng(14)
    centres = [(4.0e-3, 0.30)] * 5 + [(5.2e-3, 0.41)] * 3
    order = rng.permutation(8)
    values = np.array([centres[i] for i in order]) * (1 + 0.002 * rng.standard_normal((8, 2)))
    widths = np.abs(values) * 0.004
    labels = coexisting_motions(values, widths)
    assert labels[0] == 0 and set(labels) == {0, 1}
    shares = {label: float(np.mean(labels == label)) for label in (0, 1)}
    first = 5 / 8 if order[0] < 5 else 3 / 8
    assert shares[0] == first and shares[1] == 1 - first
    for label in (0, 1):
        members = labels == label
        e = ensemble_interval(
            values[members, 0],
            widths[members, 0],
            np.full(8, 20.0)[members],
            np.ones(int(members.sum())),
        )
        truth = 4.0e-3 if (order[members] < 5).all() else 5.2e-3
        assert abs(e.mean - truth) <= e.half_width


def test_one_attractor_is_one_motion() -> None:
    """Replicas within SEPARATION combined half-widths of each other are one motion (single
    linkage: a chain of close replicas too, though its ends lie further apart); one beyond
    that from all of them is a motion of its own."""
    widths = np.full((4, 2), 0.01 / math.sqrt(2))  # combined: 0.01
    step = 0.9 * SEPARATION * 0.01
    values = np.array([[1.0, 0.3], [1.0 + step, 0.3], [1.0 + 2 * step, 0.3], [1.2, 0.3]])
    assert coexisting_motions(values, widths).tolist() == [0, 0, 0, 1]
    values[3] = [1.0 + 2 * step, 0.3 + 1.1 * SEPARATION * 0.01]
    assert coexisting_motions(values, widths).tolist() == [0, 0, 0, 1]
