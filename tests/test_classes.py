"""Honest classes and intervals and fixed durations as complete runs: steady
motion by the relative bit-speed range, no interval from too few effective samples, a
consistent super-period, marginal stability within the growth rate's tolerance of zero."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from rich.console import Console

import drillstring as ds
from cli_support import run, strict_json
from drillstring.cli import files
from drillstring.physics.conditions import RPM
from drillstring.simulation import analysis
from drillstring.simulation.analysis import STEADY_FRACTION
from drillstring.simulation.measures import Measures, reported
from drillstring.simulation.statistics import MIN_INTERVAL_SAMPLES, available
from drillstring.stability.linearise import linearise
from drillstring.stability.maps import StabilityCase
from drillstring.stability.spectrum import MARGINAL_RTOL, rightmost_root, stability_classes

#: a strongly damped benchmark whose perturbation dies out (tests/test_stability.py)
DAMPED = {"D": 3e6, "D_Phi": 200.0}


def test_an_interval_from_too_few_effective_samples_is_not_available() -> None:
    measures = dataclasses.replace(
        Measures.invalid(), rop=1e-3, rop_ci=1e-7, efficiency=0.3, efficiency_ci=1e-4
    )
    few = reported(dataclasses.replace(measures, effective_samples=MIN_INTERVAL_SAMPLES - 0.5))
    assert math.isnan(few.rop_ci) and math.isnan(few.efficiency_ci)
    enough = reported(dataclasses.replace(measures, effective_samples=MIN_INTERVAL_SAMPLES))
    assert enough.rop_ci == 1e-7 and enough.efficiency_ci == 1e-4
    assert math.isnan(available(1.0, math.nan)) and available(1.0, math.inf) == 1.0


def test_the_periodic_headline_benchmark_has_no_interval_in_json_and_table(headline) -> None:
    """Its window holds 4 super-periods (the second half of its 100 s run), about 3.4
    effective samples: the interval is null in JSON and n/a in the table, the values are there;
    the AST's irregular window keeps its interval."""
    from drillstring.cli.simulate import _results_table

    bench = headline["benchmark"]
    assert bench.measures.cycles // bench.measures.super_period == 4
    assert bench.measures.effective_samples < MIN_INTERVAL_SAMPLES
    summary = json.loads(files.json_text(bench.summary()))
    assert summary["rop_ci_m_per_s"] is None and summary["efficiency_ci"] is None
    assert summary["rop_m_per_s"] > 0 and summary["status"] == "ok"
    ast = headline["ast"].summary()
    assert ast["effective_samples"] >= MIN_INTERVAL_SAMPLES and ast["rop_ci_m_per_s"] > 0
    console = Console(record=True, width=200)
    console.print(_results_table([bench, headline["ast"]]))
    text = console.export_text()
    lines = text.splitlines()
    at = next(k for k, line in enumerate(lines) if "ROP [m/s]" in line)
    spread = lines[at + 1]  # the half-widths: the row below the value's
    assert spread.split()[:3] == ["±", "95", "%"]
    assert " n/a " in f"{spread} " and spread.count("±") == 2  # n/a for one, a number for the other


def test_super_period_cycles_and_time_are_both_null_or_both_given(headline) -> None:
    bench, ast = headline["benchmark"].summary(), headline["ast"].summary()
    assert bench["super_period_cycles"] == 5 and bench["super_period_s"] > 0
    assert ast["motion"] == "irregular"
    assert ast["super_period_cycles"] is None and ast["super_period_s"] is None


def test_a_small_decaying_range_is_steady_by_the_relative_rule(monkeypatch) -> None:
    """The damped benchmark after 10 s: its bit speed varies by 6e-6 of its mean, above the
    absolute STEADY_RANGE; the relative rule makes it steady and settled, and without it the
    same run is a motion of one cycle."""
    result = ds.simulate("benchmark", params=DAMPED, duration=10.0)
    m = result.measures
    spread = (m.bit_speed_max - m.bit_speed_min) / result.model.conditions.Omega0
    assert analysis.STEADY_RANGE < spread < STEADY_FRACTION
    assert m.motion == "steady" and m.settled and result.status == "ok"
    assert result.note is None and m.cycles == 0
    assert 0 <= m.rop_ci < 1e-6 * m.rop  # the drift between the window's halves
    monkeypatch.setattr(analysis, "STEADY_FRACTION", 0.0)
    assert ds.simulate("benchmark", params=DAMPED, duration=10.0).measures.motion != "steady"


def test_a_growing_oscillation_is_not_steady() -> None:
    """The headline benchmark grows out of its perturbation: not steady, whatever its range."""
    m = ds.simulate("benchmark", duration=10.0).measures
    assert m.motion != "steady"


def test_a_fixed_duration_is_complete_and_the_automatic_cap_fails() -> None:
    fixed = ds.simulate("benchmark", duration=5.0)
    assert fixed.ok and not fixed.measures.settled and fixed.note is not None
    assert math.isfinite(fixed.rop)
    capped = ds.simulate("benchmark", max_duration=5.0)
    assert capped.status == ds.Status.UNSETTLED and capped.note is None
    assert "--max-duration" in capped.status.hint and "eq. (52))" in capped.status.message
    assert ds.simulate("benchmark", duration=1e-3).status == "too_short"


@pytest.mark.parametrize(
    "command",
    [
        ("rig", "simulate", "deviated_ast", "--duration", "10"),
        ("simulate", "--rig", "deviated_ast", "--duration", "10"),
    ],
)
def test_the_readme_rig_commands_exit_0_with_their_measures(capsys, command) -> None:
    """README: ``rig simulate deviated_ast --duration 40`` and ``simulate --rig deviated_ast
    --duration 40``, shortened to 10 s (the README allows it): exit 0 with ROP and efficiency
    and their intervals; the locked tool turns steadily (79.998-80.002 RPM) and is steady."""
    code, out, err = run(capsys, *command, "--json")
    assert code == 0, err
    document = strict_json(out)  # one document: an array for both models, else an object
    summaries = document if isinstance(document, list) else [document]
    for summary in summaries:
        assert summary["status"] == "ok" and summary["rop_m_per_s"] > 0
        assert 0 < summary["efficiency"] < 1
    locked = [s for s in summaries if s["variant"] == "locked"]
    assert len(locked) == 1  # `rig simulate` is `simulate --rig`: both models
    for summary in locked:
        assert summary["motion"] == "steady" and summary["settled"] is True
        assert summary["rop_ci_m_per_s"] is not None and summary["cycles"] == 0
    code, out, err = run(capsys, *command)
    assert code == 0 and "ROP [m/h]" in out and "±" in out and "run failed" not in err


def test_growth_rates_within_the_tolerance_of_zero_are_marginal() -> None:
    classes = stability_classes(
        [-1.4e-4, 6.5, -0.025, math.nan, 1e-3, 1e-3], [2.22, 35.0, 47.0, 1.0, 2.26, 2.26]
    )
    assert classes.tolist() == ["marginal", "unstable", "stable", "", "unstable", "unstable"]
    # a root Newton did not refine has the collocation's wider tolerance
    assert stability_classes(1e-3, 2.26, refined=0.0) == "marginal"
    assert MARGINAL_RTOL * 2.22 > 1.4e-4


def test_the_benchmark_at_150_rpm_and_160_kn_is_marginal(capsys, tmp_path) -> None:
    """The rightmost root there is -1.4e-4 + 2.22i 1/s: marginal, in the root and the summary."""
    root = rightmost_root(linearise(StabilityCase("benchmark").build(160e3, 150 * RPM)))
    assert -2e-4 < root.growth_rate < 0 and root.stability == "marginal"
    code, out, err = run(
        capsys,
        "stability",
        "--wob-axis",
        "160",
        "--rpm-axis",
        "150",
        "--out",
        str(tmp_path / "s.nc"),
    )
    assert code == 0, err
    summary = " ".join(out.split())
    assert "stable at 0, marginal at 1" in summary and "unstable at 0 of 1 points" in summary
    assert "marginal" in summary.split("class")[-1]  # the root table's class column


def test_a_stability_map_figure_hatches_marginal_points(tmp_path) -> None:
    import xarray as xr

    from drillstring.plotting.stability import growth_rate_map

    growth = np.array([[-1.0, -1e-5], [1e-5, 2.0]])
    dataset = xr.Dataset(
        {
            "growth_rate": (("W0", "Omega0"), growth),
            "frequency": (("W0", "Omega0"), np.full((2, 2), 2.0)),
            "refined": (("W0", "Omega0"), np.ones((2, 2))),
        },
        coords={"W0": [160e3, 170e3], "Omega0": [10.0, 12.0]},
        attrs={"model": "benchmark", "inclination_deg": 0.0},
    )
    figure = growth_rate_map(dataset)
    hatches = [list(getattr(c, "hatches", [])) for c in figure.axes[0].collections]
    assert ["...."] in hatches  # the marginal cells (|Re s| = 1e-5 <= 1e-4 |s|)
    growth[:] = [[-1.0, -0.5], [0.5, 2.0]]  # none marginal: no hatching
    hatches = [
        list(getattr(c, "hatches", [])) for c in growth_rate_map(dataset).axes[0].collections
    ]
    assert ["...."] not in hatches


def test_a_stability_map_figure_labels_its_boundary_and_marginal_class() -> None:
    """The boundary of the unstable class is drawn as a contour and named in the figure's
    legend, beside the marginal class with its tolerance; a map with no unstable point has no
    boundary (and says so on the panel)."""
    import xarray as xr

    from drillstring.plotting.stability import MARGINAL_TEXT, growth_rate_map

    growth = np.array([[-1.0, -1e-5, 0.5], [-1.0, 1e-5, 2.0], [-1.0, -0.5, 1.0]])
    dataset = xr.Dataset(
        {
            "growth_rate": (("W0", "Omega0"), growth),
            "frequency": (("W0", "Omega0"), np.full((3, 3), 2.0)),
            "refined": (("W0", "Omega0"), np.ones((3, 3))),
        },
        coords={"W0": [160e3, 170e3, 180e3], "Omega0": [10.0, 12.0, 14.0]},
        attrs={"model": "benchmark", "inclination_deg": 0.0},
    )
    figure = growth_rate_map(dataset)
    labels = [t.get_text() for t in figure.legends[0].get_texts()]
    assert labels == [f"marginal: {MARGINAL_TEXT}", "stability boundary (Re s = 0)"]
    lines = [c for c in figure.axes[0].collections if getattr(c, "filled", True) is False]
    assert len(lines) == 1 and lines[0].get_paths()[0].vertices.shape[0] >= 2  # the boundary
    growth[:] = -1.0  # stable everywhere: no boundary
    figure = growth_rate_map(dataset)
    assert not figure.legends
    assert any("no stability boundary" in t.get_text() for t in figure.axes[0].texts)
