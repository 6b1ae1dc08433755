"""Irregular points averaged by an ensemble of replicas (docs/theory.md §5, "Ensembles of
replicas"; `drillstring.studies.ensemble`): the ensemble's estimate of an irregular design
point agrees with a long single trajectory within their intervals combined, a study runs its
replicas on its workers and stores the point once, an interruption while replicas run keeps
every finished point and no part of the ensemble, and a point that is not handed over is the
single run's to the bit."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import drillstring as ds
from drillstring import RPM, studies
from drillstring.interrupt import Interrupted
from drillstring.physics.parameters import load_parameters
from drillstring.studies import ensemble
from drillstring.studies.points import Point, Simulation, point_problem

#: an irregular design point (the built-in lead angle of 45 deg, K_b 50 kN/m, 50 RPM,
#: vertical): at 220 s its window passes every test but the interval's
IRREGULAR = Point(model="ast", W0=201e3, Omega0=50 * RPM, inclination=0.0, K_b=50e3)


def _study() -> studies.Study:
    """The point and the benchmark model's beside it (periodic: a single run) as a sweep of
    two cases at one operating point, every eligible point handed over (gain 0: the ensemble
    whatever it costs)."""
    study = studies.sweep_study(
        W0=(201e3,),
        Omega0=(50 * RPM,),
        W0_fixed=201e3,
        Omega0_fixed=50 * RPM,
        inclinations=(0.0,),
        cases=("ast_delta1", "benchmark"),
        params=load_parameters(K_b=50e3),
    )
    return replace(study, function=Simulation(ensemble=0.0))


def _ensemble(problem: ds.Problem) -> ensemble.Combined:
    """The point's ensemble run in this process, round by round."""
    spread = ensemble.solve_or_spread(problem, ds.SolverSettings(), gain=0.0)
    assert isinstance(spread, ensemble.Ensemble)
    while isinstance(spread, ensemble.Ensemble):
        segments = [replica(IRREGULAR, load_parameters()) for replica in spread.next_round]
        spread = ensemble.advance(spread, segments)
    return spread


def test_ensemble_agrees_with_a_long_single_trajectory() -> None:
    """The point's ensemble (its first run handed over at its first eligible check, then
    replicas, perturbed copies of the run) against one trajectory of 3000 s: ROP and efficiency
    agree within three of their 95 % half-widths combined (the studies' acceptance rule),
    the ensemble settles to the tolerance with one motion, and its simulated time stays within
    the point's budget."""
    problem = point_problem(IRREGULAR, load_parameters())
    combined = _ensemble(problem)
    long = ds.solve(replace(problem, stop=ds.StoppingRule(duration=3000.0))).measures
    m = combined.measures
    assert combined.status == "ok"
    assert m["replicas"] == ensemble.REPLICAS and m["motions"] == 1 and m["motion_share"] == 1
    assert m["duration"] <= problem.stop.max_duration
    for name in ("rop", "efficiency"):
        assert m[f"{name}_ci"] <= 5e-3 * abs(m[name])
        combined_width = math.hypot(m[f"{name}_ci"], getattr(long, f"{name}_ci"))
        assert abs(m[name] - getattr(long, name)) <= 3.0 * combined_width, name


def test_a_point_not_handed_over_is_the_single_run() -> None:
    """The headline AST point (periodic, settled at 160 s) and a point cut by a short cap give
    the very measures of `solve` through `solve_or_spread`."""
    for problem in (
        ds.Problem("ast"),
        replace(
            point_problem(IRREGULAR, load_parameters()), stop=ds.StoppingRule(max_duration=150.0)
        ),
    ):
        spread = ensemble.solve_or_spread(problem, ds.SolverSettings(), gain=0.0)
        assert isinstance(spread, ds.SimulationResult)
        assert spread.measures == ds.solve(problem).measures


def test_a_study_runs_the_replicas_on_its_workers_and_stores_the_point_once(
    tmp_path: Path,
) -> None:
    """The study on two workers: the irregular point is averaged by the ensemble (its replicas
    and motions in the dataset), the benchmark's by a single run; the store holds both points
    once, and a rerun takes both from it."""
    store = tmp_path / "store.sqlite"
    study = _study()
    outcome = studies.run_studies([study], store=store, jobs=2)
    data = outcome.datasets[0]
    replicas = data["replicas_vs_W0"].values.ravel()
    assert sorted(replicas.tolist()) == [0.0, float(ensemble.REPLICAS)]
    assert np.all(data["motions_vs_W0"].values == 1.0)
    assert outcome.computed == 2
    again = studies.run_studies([study], store=store, jobs=2)
    assert again.computed == 0 and again.reused == 2
    for name in ("rop_vs_W0", "efficiency_vs_W0", "replicas_vs_W0"):
        np.testing.assert_array_equal(again.datasets[0][name].values, data[name].values)


def test_an_interruption_while_replicas_run_keeps_only_finished_points(tmp_path: Path) -> None:
    """Interrupted (a KeyboardInterrupt from the progress callback) when the single-run point
    has been stored while the irregular point's replicas still run: the study raises
    `Interrupted` with one point kept, the store holds that point alone, and a rerun computes
    the ensemble and gives the dataset of an uninterrupted run."""
    store = tmp_path / "store.sqlite"
    study = _study()

    def stop(point: Point, result: studies.PointResult, reused: bool) -> None:
        if result.measures.get("replicas") == 0.0:
            raise KeyboardInterrupt

    with pytest.raises(Interrupted) as stopped:
        studies.run_studies([study], store=store, jobs=2, on_point=stop)
    assert stopped.value.kept == 1
    rerun = studies.run_studies([study], store=store, jobs=2)
    assert rerun.computed == 1 and rerun.reused == 1
    clean = studies.run_studies([study], jobs=2).datasets[0]
    for name in ("rop_vs_W0", "efficiency_vs_W0", "replicas_vs_W0", "rop_ci_vs_W0"):
        np.testing.assert_array_equal(rerun.datasets[0][name].values, clean[name].values)


def test_the_default_gain_hands_over_only_where_the_ensemble_is_less_work() -> None:
    """With the default gain the point stays a single run (its remaining time, predicted at
    each check, stays below the replicas', whose every one repeats the transient); the gain is
    a setting of the point function, in its key and provenance."""
    problem = point_problem(IRREGULAR, load_parameters())
    single = ensemble.solve_or_spread(problem, ds.SolverSettings())
    assert isinstance(single, ds.SimulationResult)
    assert single.measures == ds.solve(problem).measures
    assert Simulation().provenance()["ensemble_gain"] == str(ensemble.ENSEMBLE_GAIN)
