"""Motion classification, transient rule and confidence intervals (docs/theory.md §5): on
synthetic signals with known answers, and on the paper's operating points."""

from __future__ import annotations

import math

import numpy as np
import pytest

import drillstring as ds
from drillstring.simulation.statistics import (
    MIN_INTERVAL_SAMPLES,
    SEPARATION,
    Accuracy,
    batch_means_interval,
    batch_sums,
    coexisting_motions,
    ensemble_interval,
    mean_half_width,
    mser_truncation,
    ratio_half_width,
    super_period,
    window_interval,
)


def _cycles(rows: int, pattern: np.ndarray) -> np.ndarray:
    """Per-cycle rows (period, ROP, efficiency, amplitude) repeating ``pattern`` (one value per
    cycle of the super-period, scaled into each column)."""
    values = np.resize(pattern, rows)
    return np.column_stack(
        [
            2.8 + 0.1 * values,
            4e-3 * (1 + 0.05 * values),
            0.28 * (1 + 0.1 * values),
            1.0 + 0.2 * values,
        ]
    )


# Classification --------------------------------------------------------------------------------
def test_pure_periodic_signal_has_its_super_period() -> None:
    assert super_period(_cycles(40, np.array([0.0, 1.0, -0.5]))) == 3
    assert super_period(_cycles(40, np.array([0.0, 1.0, -0.5, 0.3, 0.8]))) == 5
    assert super_period(_cycles(40, np.array([0.7]))) == 1


def test_quasi_periodic_two_tone_signal_is_not_periodic() -> None:
    k = np.arange(200)
    tones = np.sin(2 * np.pi * k / 3.0) + np.sin(2 * np.pi * math.sqrt(2.0) * k / 7.0)
    assert super_period(_cycles(200, tones)) == 0


def test_two_tone_interval_covers_the_mean_and_shrinks() -> None:
    """A quasi-periodic signal: the interval of its mean covers the true mean and shrinks
    (about like 1/n or faster: the deterministic signal averages out)."""
    widths = []
    for n in (400, 1600):
        k = np.arange(n)
        x = 3.0 + np.sin(2 * np.pi * k / 3.3) + 0.5 * np.sin(2 * np.pi * math.sqrt(2.0) * k / 17)
        interval = mean_half_width(x)
        assert abs(x.mean() - 3.0) <= interval.half_width
        widths.append(interval.half_width)
    assert widths[1] < 0.5 * widths[0]


# Intervals -------------------------------------------------------------------------------------
def _ar1(rng: np.random.Generator, n: int, phi: float) -> np.ndarray:
    noise = rng.standard_normal(n)
    x = np.empty(n)
    x[0] = noise[0] / math.sqrt(1 - phi * phi)
    for i in range(1, n):
        x[i] = phi * x[i - 1] + noise[i]
    return x


def test_ar1_modulated_interval_covers_the_true_mean_95_percent() -> None:
    """An AR(1)-modulated oscillation with known mean 5: over 400 seeds the 95 % interval covers
    it in 90-99 % of the cases (without the correlation correction it would cover ~50 %)."""
    rng = np.random.default_rng(1)
    covered = batched = naive = 0
    seeds = 400
    k = np.arange(600)
    ones = np.ones(k.size)
    for _ in range(seeds):
        x = 5.0 + 0.3 * _ar1(rng, k.size, 0.85) * (1.0 + 0.5 * np.sin(2 * np.pi * k / 6.0))
        covered += abs(x.mean() - 5.0) <= mean_half_width(x).half_width
        batched += abs(x.mean() - 5.0) <= batch_means_interval(x, ones).half_width
        naive += abs(x.mean() - 5.0) <= 1.96 * x.std(ddof=1) / math.sqrt(x.size)
    assert 0.90 <= covered / seeds <= 0.99
    assert 0.90 <= batched / seeds <= 0.99
    assert naive / seeds < 0.75


def test_ratio_interval_of_unequal_batches() -> None:
    """The efficiency from batch integrals of T^c and T^f: the ratio of sums, its interval
    covering the true ratio 0.4."""
    rng = np.random.default_rng(2)
    span = rng.uniform(2.0, 4.0, 300)
    T_c = span * (4.0 + 0.2 * _ar1(rng, 300, 0.5))
    total = T_c / 0.4 + span * 0.2 * rng.standard_normal(300)
    interval = ratio_half_width(T_c, total)
    assert abs(T_c.sum() / total.sum() - 0.4) <= interval.half_width < 0.01


def test_drift_between_halves_widens_the_interval() -> None:
    rng = np.random.default_rng(3)
    ones = np.ones(400)
    flat = 1.0 + 0.01 * rng.standard_normal(400)
    drifting = flat + np.linspace(0.0, 0.02, 400)
    assert window_interval(flat, ones).half_width == pytest.approx(
        ratio_half_width(flat, ones).half_width
    )
    widened = window_interval(drifting, ones).half_width
    assert widened >= 0.005  # the halves differ by 0.01 against noise of about 0.001


def test_identical_super_periods_have_a_zero_interval() -> None:
    """The blocks of an exactly periodic window (equal super-periods, equal spans) have a zero
    half-width; a drift over them is added to it."""
    spans = np.full(12, 2.5)
    exact = batch_means_interval(0.277 * spans, spans)
    assert exact.half_width == pytest.approx(0.0, abs=1e-15)
    drifting = batch_means_interval((0.277 + 1e-3 * np.arange(12)) * spans, spans)
    assert drifting.half_width >= 0.5 * 6e-3  # the halves' means lie 6e-3 apart


RPM = math.pi / 30


@pytest.mark.parametrize(
    "model, point",
    [
        ("benchmark", {"Omega0": 120 * RPM}),
        ("ast", {"W0": 201e3, "Omega0": 50 * RPM, "lead_angle": 60.0, "K_b": 11133e3}),
    ],
)
def test_a_periodic_points_interval_covers_a_run_four_times_as_long(model, point) -> None:
    """Two points that the former periodic rule (the last 10 cycles, their super-periods taken as
    independent blocks) stopped early with intervals 6 and 100 half-widths too narrow: the
    benchmark at 120 RPM (a slow approach, then a slow sawtooth of the cycle) and the AST at
    50 RPM, lead 60 deg (rare odd cycles). Their automatic stop's intervals cover the value of a
    fixed run four times as long (its window: every super-period of its second half)."""
    short = ds.simulate(model, **point)
    assert short.status == "ok" and short.measures.motion == "periodic"
    long = ds.simulate(model, duration=4.0 * short.duration, **point).measures
    m = short.measures
    assert abs(m.rop - long.rop) <= m.rop_ci
    assert abs(m.efficiency - long.efficiency) <= m.efficiency_ci


# Transient -------------------------------------------------------------------------------------
def test_mser_cuts_a_slow_drift_not_a_stationary_series() -> None:
    rng = np.random.default_rng(4)
    stationary = rng.standard_normal(200)
    assert mser_truncation(stationary) < 20
    drift = np.concatenate([np.linspace(5.0, 0.0, 60), np.zeros(140)]) + 0.1 * rng.standard_normal(
        200
    )
    assert 50 <= mser_truncation(drift) <= 75


def test_accuracy_options_are_validated() -> None:
    with pytest.raises(ds.InputError, match=r"interval_rtol = 0.0 is invalid: .* \[1e-6, 0.5\]"):
        Accuracy(interval_rtol=0.0)


# The paper's operating points ------------------------------------------------------------------
@pytest.mark.parametrize("inclination, Delta", [(0.0, 1.0), (90.0, 1.0), (90.0, 0.0)])
def test_fig11_ast_point_is_ok_within_tolerance(inclination: float, Delta: float) -> None:
    """Fig. 11 (AST, 171 kN, 80 RPM): ok with both half-widths below the default tolerance,
    within the default time cap (at Theta = 0 the torsional amplitude grows for about 2000 s
    and the point settles at 4645 s)."""
    result = ds.simulate("ast", W0=171e3, inclination=inclination, Delta=Delta)
    m = result.measures
    assert result.status == "ok", (result.status, m)
    assert m.motion in ("periodic", "irregular")
    assert 0 <= m.rop_ci <= 5e-3 * m.rop and 0 <= m.efficiency_ci <= 5e-3 * m.efficiency


def test_headline_intervals(headline) -> None:
    bench, ast = headline["benchmark"].measures, headline["ast"].measures
    assert bench.motion == "periodic" and bench.super_period == 5
    assert bench.period_kind == "torsional stick-slip"
    # periodic: 4 super-periods in the window, too few effective samples for an interval
    assert bench.cycles == 20 and bench.effective_samples < MIN_INTERVAL_SAMPLES
    assert math.isnan(bench.rop_ci)
    assert ast.rop_ci <= 5e-3 * ast.rop
    summary = headline["ast"].summary()
    assert summary["motion"] == ast.motion and summary["rop_ci_m_per_s"] == ast.rop_ci


def test_stuck_bit_is_stalled() -> None:
    with pytest.warns(UserWarning, match="lead_angle"):
        result = ds.simulate("ast", lead_angle=0.1)
    assert result.status == "stalled"
    assert result.measures.rotation < 2 * math.pi / result.model.params.n


def test_coarse_step_is_refused_or_not_ok() -> None:
    with pytest.raises(
        ds.InputError,
        match=r"dt = 0.059 s is invalid: is too coarse .* largest "
        r"accurate step is 0.00625 s",
    ):
        ds.simulate("benchmark", dt=0.059)
    result = ds.simulate("benchmark", dt=0.059, duration=30.0, settings={"allow_coarse_step": True})
    assert result.status == "coarse_step"


def test_measures_do_not_depend_on_record_interval_or_chunks() -> None:
    """Periodic motion (benchmark headline): the same averages to interpolation accuracy with
    another record interval and when the run is advanced in other chunks."""
    from drillstring.numerics.integrator import Integrator, SolverSettings
    from drillstring.numerics.nominal import initial_state, nominal_solution
    from drillstring.simulation.analysis import Trajectory

    base = ds.simulate("benchmark", duration=150.0)
    other = ds.simulate("benchmark", duration=150.0, settings=SolverSettings(record_interval=2e-3))
    assert base.measures.motion == other.measures.motion == "periodic"
    assert other.measures.rop == pytest.approx(base.measures.rop, rel=1e-5)
    assert other.measures.efficiency == pytest.approx(base.measures.efficiency, rel=1e-5)
    model = base.model
    nominal = nominal_solution(model)
    integrator = Integrator(model, nominal, *initial_state(model, nominal))
    rows = [integrator.initial_record()]
    for chunk in (7.3, 50.0, 92.7):
        rows.append(integrator.advance(chunk))
    chunked = Trajectory(model, np.concatenate(rows)).steady_measures()
    assert chunked.rop == base.measures.rop and chunked.efficiency == base.measures.efficiency


def test_incremental_analysis_equals_analysis_from_scratch() -> None:
    """The channels `RunRecords` keeps chunk by chunk (the stopping analysis between chunks)
    equal those derived from the whole record array whatever the chunks, and the measures of
    an automatic-stop run of irregular motion (AST headline) are exactly those of its finished
    record array analysed from scratch."""
    from drillstring.simulation.analysis import Trajectory
    from drillstring.simulation.records import RunRecords

    result = ds.simulate("ast")
    records = np.array(result.trajectory.records)  # a plain row-major copy
    plain = Trajectory(result.model, records)
    assert result.measures.motion == "irregular" and result.measures.settled
    assert plain.steady_measures(interval_rtol=result.accuracy.interval_rtol) == result.measures
    grown = RunRecords(result.model, records[:1], 100)  # too small: it must grow
    for piece in np.array_split(records[1:], [7, 500, 4321, 4322]):
        grown.room(len(piece))[: len(piece)] = piece
        grown.commit(len(piece))
    np.testing.assert_array_equal(grown.records, records)
    incremental = Trajectory.of_run(grown).analysed()
    for key, values in plain.analysed().items():
        np.testing.assert_array_equal(incremental[key], values, err_msg=str(key))
    for key in Trajectory.EXTREMES:  # the block extremes kept as the blocks filled
        kept, made = Trajectory.of_run(grown).extremes(key), plain.extremes(key)
        np.testing.assert_array_equal(kept.low, made.low, err_msg=key)
        np.testing.assert_array_equal(kept.high, made.high, err_msg=key)


def test_irregular_measures_agree_within_the_interval_across_record_intervals() -> None:
    from drillstring.numerics.integrator import SolverSettings

    base = ds.simulate("ast", duration=200.0)
    other = ds.simulate("ast", duration=200.0, settings=SolverSettings(record_interval=2e-3))
    assert base.measures.motion == other.measures.motion == "irregular"
    for name in ("rop", "efficiency"):
        a, b = getattr(base.measures, name), getattr(other.measures, name)
        assert abs(a - b) <= getattr(base.measures, name + "_ci"), name


@pytest.mark.parametrize(
    "lead_angles",
    [
        (20.0, 30.0),
        pytest.param((10.0, 30.0), marks=pytest.mark.slow),  # 10 deg, 50 kN/m: ~2200 s simulated
    ],
)
def test_soft_spring_corner_design_study_has_no_unsettled_point(tmp_path, lead_angles) -> None:
    """The corner the design question is about (lead 10-30 deg, K_b 50-200 kN/m, 50 RPM, with
    the slowest chaotic stick-slip of the default study): every point ok, with its interval."""
    import drillstring.studies as studies

    dataset = studies.design(
        lead_angle=lead_angles,
        K_b=(50e3, 200e3),
        Omega0s=(50 * ds.RPM,),
        inclinations=(0.0,),
        jobs=1,
        store=tmp_path / "store.sqlite",
    )
    assert set(dataset["status"].values.ravel()) == {"ok"}
    ok = dataset["efficiency_ci"].values <= 5e-3 * dataset["efficiency"].values
    assert ok.all()
    (best,) = studies.best_designs(dataset)
    assert best.plateau and (best.lead_angle, best.K_b) in best.plateau


def test_sensitivity_blade_count_keeps_table_1() -> None:
    """Varying the unprinted blade count n keeps the cutting stiffness, torque coefficient and
    wearflat force of Table 1; only the time between two blades changes."""
    from drillstring.paper.sensitivity import varied

    params = ds.load_parameters()
    four = varied(params, "n", 4)
    assert four.n == 4 and four.k_cut == pytest.approx(params.k_cut)
    assert four.k_torque == pytest.approx(params.k_torque) and four.W_f == params.W_f
    assert four.blade_delay(8.0) == pytest.approx(1.5 * params.blade_delay(8.0))


def test_a_slowly_growing_oscillation_is_not_taken_for_steady_motion() -> None:
    """AST, lead 30 deg, K_b 50 kN/m, Theta 45 deg, 120 RPM: the torsional amplitude grows out of
    an unstable state for about 1000 s while ROP falls by 3 %. A rule on ROP and efficiency alone
    stopped at 60 s on the early value with an interval of 0.5 %; the amplitude's transient rule
    must carry the run into the final motion, whose ROP a long fixed run gives independently."""
    scenario = ds.Scenario(
        W0=201e3, Omega0=120 * ds.RPM, inclination=45.0, lead_angle=30.0, K_b=50e3
    )
    settled = ds.solve(ds.Problem("ast", scenario))
    assert settled.status == "ok"
    trajectory = ds.solve(ds.Problem("ast", scenario, stop=ds.StoppingRule(duration=3000.0)))
    t, x = trajectory.trajectory.t, trajectory.trajectory.bit_position
    late = (np.interp(t[-1], t, x) - np.interp(2000.0, t, x)) / (t[-1] - 2000.0)
    m = settled.measures
    assert m.t_start > 500.0
    # a missing interval (a periodic window of too few super-periods) counts as zero width
    assert abs(m.rop - late) <= np.nan_to_num(m.rop_ci) + 2e-3 * late, (m.rop, late)


def test_batch_sums_are_the_sums_of_the_array_split_batches():
    """`batch_sums` gives exactly (bitwise) the sums of np.array_split's batches, whatever the
    length (the stored intervals of a study depend on it), and short series unchanged."""
    rng = np.random.default_rng(7)
    for n in (*range(21, 400), 4321, 54321):
        x = 1e3 + rng.standard_normal(n) * 10.0 ** rng.integers(-3, 6)
        expected = np.array([batch.sum() for batch in np.array_split(x, 20)])
        np.testing.assert_array_equal(batch_sums(x), expected, err_msg=str(n))
    short = rng.standard_normal(20)
    np.testing.assert_array_equal(batch_sums(short), short)


def test_a_few_slow_cycles_are_not_taken_for_a_settled_window() -> None:
    """AST, lead 45 deg, K_b 50 kN/m, Theta 90 deg, 120 RPM: a slow torsional oscillation (period
    about 7 s) grows while the bit chatters. Cut into equal batches, a window of 3 such cycles
    passed the interval test at 20 s with ROP 5.3 % above the final motion's; an irregular window
    with cycles must hold MIN_IRREGULAR_CYCLES of them, and the settled ROP then agrees with the
    late average of a long fixed run."""
    from drillstring.simulation.analysis import MIN_IRREGULAR_CYCLES

    scenario = ds.Scenario(W0=201e3, Omega0=120 * ds.RPM, inclination=90.0, K_b=50e3)
    settled = ds.solve(ds.Problem("ast", scenario))
    m = settled.measures
    assert settled.status == "ok"
    assert m.cycles == 0 or m.cycles >= MIN_IRREGULAR_CYCLES
    trajectory = ds.solve(ds.Problem("ast", scenario, stop=ds.StoppingRule(duration=2000.0)))
    t, x = trajectory.trajectory.t, trajectory.trajectory.bit_position
    late = (np.interp(t[-1], t, x) - np.interp(1000.0, t, x)) / (t[-1] - 1000.0)
    # a missing interval (a periodic window of too few super-periods) counts as zero width
    assert abs(m.rop - late) <= np.nan_to_num(m.rop_ci) + 2e-3 * late, (m.rop, late)


def test_extremes_of_ranges_are_those_of_the_slices() -> None:
    """`Extremes` (block extremes kept once, records only at the ends of a range) gives exactly
    the min and max of any slice, and `Extremes.ranges` exactly the reduceat ranges between
    edges (with its rule for a pair of equal edges), by blocks or in one pass."""
    from drillstring.simulation.records import EXTREMES_BLOCK, FEW_RANGES, Extremes

    rng = np.random.default_rng(3)
    y = np.cumsum(rng.standard_normal(20 * EXTREMES_BLOCK + 37))
    extremes = Extremes(y)
    bounds = [(0, y.size), (0, 1), (EXTREMES_BLOCK, 2 * EXTREMES_BLOCK), (y.size - 1, y.size)]
    bounds += [tuple(sorted(rng.integers(0, y.size + 1, 2))) for _ in range(2000)]
    for lo, hi in bounds:
        if hi > lo:
            assert extremes.range(lo, hi) == (y[lo:hi].min(), y[lo:hi].max()), (lo, hi)
    for count in (2, FEW_RANGES + 1, FEW_RANGES + 2, 200):
        edges = np.sort(rng.integers(0, y.size, count))
        edges[count // 2] = edges[count // 2 - 1]  # a pair of equal edges
        expected = np.maximum.reduceat(y, edges)[:-1] - np.minimum.reduceat(y, edges)[:-1]
        np.testing.assert_array_equal(extremes.ranges(edges), expected, err_msg=str(count))


def test_cycle_starts_follow_the_hysteresis_rule() -> None:
    """`cycle_starts` on a stick-slip-like sawtooth with a fast ripple: exactly the upward
    crossings of the median of the second half that follow a dip below the median minus 20 % of
    the range since the previous crossing (the rule written as a plain loop), with and without
    the block extremes."""
    from drillstring.simulation.cycles import cycle_starts
    from drillstring.simulation.records import Extremes

    t = np.linspace(0.0, 400.0, 80001)
    y = -np.mod(t, 7.3) + 0.05 * np.sin(2.0 * np.pi * 9.0 * t) - 1e-3 * t
    tail = y[y.size // 2 :]
    level, band = np.median(tail), 0.2 * (tail.max() - tail.min())
    expected, dipped = [], False
    for i in range(1, y.size):
        dipped = dipped or y[i - 1] < level - band
        if y[i - 1] < level <= y[i]:
            if dipped:
                expected.append(
                    t[i - 1] + (level - y[i - 1]) / (y[i] - y[i - 1]) * (t[i] - t[i - 1])
                )
            dipped = False
    plain = cycle_starts(t, y)
    assert plain.size == len(expected) > 50
    np.testing.assert_array_equal(plain, expected)
    np.testing.assert_array_equal(cycle_starts(t, y, Extremes(y)), plain)


def test_median_is_numpys() -> None:
    """`cycles.median` (one selection) is bitwise np.median for odd and even sizes, with
    ties and with the middle pair equal."""
    from drillstring.simulation.cycles import median

    rng = np.random.default_rng(5)
    for size in (*range(1, 60), 1000, 1001, 54321):
        for decimals in (0, 1, 12):
            x = np.round(rng.standard_normal(size) * 3.0, decimals)
            assert median(x) == np.median(x), (size, decimals)


# Ensembles of replicas (docs/theory.md §5) -----------------------------------------------------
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
