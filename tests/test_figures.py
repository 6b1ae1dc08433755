"""Figures inspected as objects (axes, labels, units, lines, markings), and the optimum search
with error bars that the design figure draws."""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr
from matplotlib.lines import Line2D

import drillstring.studies as studies
from drillstring import RPM
from drillstring.studies import PointResult


def _design(ci: float) -> xr.Dataset:
    """Design dataset over lead angle 20/30/40 deg x K_b 100/500 kN/m at 50 RPM, Theta 0 and 90:
    efficiency peaks at 30 deg, 40 deg is 0.002 lower, 20 deg 0.02 lower; every point carries the
    interval ``ci``; 20 deg at 500 kN/m is stalled at Theta = 90 (the study adds the current
    design, 45 deg and 1522.5 kN/m, to the grid)."""
    study = studies.design_study(
        lead_angle=(20.0, 30.0, 40.0),
        K_b=(100e3, 500e3),
        Omega0s=(50 * RPM,),
        inclinations=(0.0, 90.0),
    )
    results = {}
    for point in study.grids[0].points():
        eff = {20.0: 0.40, 30.0: 0.42, 40.0: 0.418, 45.0: 0.41}[point.lead_angle]
        eff -= 0.0 if point.K_b == 100e3 else 0.0005
        status = "ok"
        if point.lead_angle == 20.0 and point.K_b == 500e3 and point.inclination == 90.0:
            eff, status = math.nan, "stalled"
        results[study.key(point)] = PointResult(
            status, studies.points._nan_measures(efficiency=eff, efficiency_ci=ci, rop=1e-3)
        )
    return studies.assemble(study, results)


def test_plateau_holds_designs_equal_within_the_intervals():
    narrow = {d.inclination: d for d in studies.best_designs(_design(1e-4))}
    wide = {d.inclination: d for d in studies.best_designs(_design(2e-3))}
    assert (narrow[0.0].lead_angle, narrow[0.0].K_b) == (30.0, 100e3)
    assert set(narrow[0.0].plateau) == {(30.0, 100e3)}  # 30 deg, 500 kN/m is 0.0005 lower
    assert set(wide[0.0].plateau) == {
        (lead, K_b) for lead in (30.0, 40.0) for K_b in (100e3, 500e3, 1522.5e3)
    }
    assert wide[0.0].plateau_lead_angles == (30.0, 40.0)
    assert wide[90.0].failures == (("stalled", 1),)
    robust = studies.robust_design(_design(2e-3))
    assert (robust.lead_angle, robust.K_b) == (30.0, 100e3)
    assert (40.0, 100e3) in robust.plateau and all(lead != 20.0 for lead, _ in robust.plateau)


def test_design_figure_hatches_failures_by_reason_and_marks_the_plateau():
    from drillstring.plotting.studies import (
        FAILED_LABEL,
        PLATEAU_LABEL,
        STATUS_HATCHES,
        design_figure,
    )

    fig = design_figure(_design(2e-3), 50 * RPM)
    panel_0, panel_90 = fig.axes[:2]
    labels = [t.get_text() for t in panel_90.get_legend().get_texts()]
    assert f"{FAILED_LABEL}: stalled" in labels and PLATEAU_LABEL in labels
    assert [p.get_hatch() for p in panel_90.patches] == [STATUS_HATCHES["stalled"]]
    assert not panel_0.patches
    plateau = [line for line in panel_0.lines if line.get_marker() == "s"]
    assert len(plateau) == 6
    assert panel_0.get_xlabel() == "lead angle β [deg]"
    assert panel_0.get_ylabel() == "spring stiffness $K_b$ [kN/m]"


def _responses() -> xr.Dataset:
    """A time-response dataset of two cases ending at 150 s and 200 s, period 2.5 s."""
    t = np.arange(0.0, 200.0, 0.01)
    speed = np.stack(
        [
            np.where(t <= 150.0, 3e-3 + 2e-3 * np.sin(2 * np.pi * t / 2.5), np.nan),
            4e-3 + 3e-3 * np.sin(2 * np.pi * t / 2.5),
        ]
    )
    case = ("a", "b")
    per_case = {
        "model": ["benchmark", "benchmark"],
        "status": ["ok", "unsettled"],
        "motion": ["periodic", "irregular"],
        "label": ["case a", "case b"],
        "period": [2.5, 2.5],
        "window_start": [100.0, 120.0],
        "window_end": [150.0, 200.0],
        "arrival": [80.0, 101.0],
    }
    variables = {"bit_axial_speed": (("case", "t"), speed)}
    variables.update({name: (("case",), values) for name, values in per_case.items()})
    return xr.Dataset(
        variables,
        coords={"case": list(case), "t": t},
        attrs={"study": "time_response", "title": "test"},
    )


def test_time_response_figure_shares_the_axis_and_marks_window_and_arrival():
    from drillstring.plotting.responses import ZOOM_CYCLES
    from drillstring.plotting.studies import ARRIVAL_LABEL, time_response_figure

    fig = time_response_figure(_responses())
    full = fig.axes[0::2]
    zoom = fig.axes[1::2]
    assert len(full) == len(zoom) == 2
    assert {ax.get_xlim() for ax in full} == {(0.0, float(_responses()["t"][-1]))}
    for ax, status, motion, arrival, window in zip(
        full,
        ("ok", "unsettled"),
        ("periodic", "irregular"),
        (80, 101),
        ((100, 150), (120, 200)),
        strict=True,
    ):
        assert f"status {status}" in ax.get_title(loc="left") and motion in ax.get_title(loc="left")
        assert ax.get_ylabel() == "$\\dot U_b$ [mm/s]"
        dashed = [line for line in ax.lines if line.get_linestyle() == "--"]
        assert len(dashed) == 1 and dashed[0].get_xdata()[0] == arrival
        assert any(
            text.get_text().startswith(ARRIVAL_LABEL) for text in ax.get_legend().get_texts()
        )
        (span,) = ax.patches
        assert (span.get_x(), span.get_x() + span.get_width()) == window
    for ax, end in zip(zoom, (150.0, 199.99), strict=True):
        (line,) = ax.lines
        x = line.get_xdata()
        assert x.max() == pytest.approx(end, abs=0.01)
        assert x.max() - x.min() == pytest.approx(ZOOM_CYCLES * 2.5, abs=0.02)
    assert fig.axes[-2].get_xlabel().startswith("time t [s]")


def test_simulate_plot_names_the_design_and_zooms_on_the_last_cycles(headline):
    from drillstring.plotting.responses import CHANNELS, WINDOW_LABEL, ZOOM_CYCLES, time_response

    results = [headline["benchmark"], headline["ast"]]
    fig = time_response(results)
    assert len(fig.axes) == 2 * len(CHANNELS)
    full, zoom = fig.axes[0], fig.axes[1]
    legend = [t.get_text() for t in full.get_legend().get_texts()]
    assert any("β = 45°, K_b = 1522 kN/m" in text and "[ok, irregular]" in text for text in legend)
    assert legend.count(WINDOW_LABEL) == 2
    assert len(full.patches) == 2  # one averaging window per run
    assert len([line for line in zoom.lines if isinstance(line, Line2D)]) == 2
    longest = max(r.measures.period for r in results)
    for line in zoom.lines:
        x = line.get_xdata()
        assert x.max() == pytest.approx(0.0, abs=1e-9)
        assert -x.min() == pytest.approx(ZOOM_CYCLES * longest, abs=0.01)
    units = [ax.get_ylabel() for ax in fig.axes[0::2]]
    assert [
        "[mm/s]" in units[0],
        "[RPM]" in units[1],
        "[kN]" in units[2],
        "[kN m]" in units[3],
    ] == [True] * 4


def test_envelope_keeps_each_runs_extremes_in_time_order() -> None:
    """The min-max decimation of the whole-run panels: each run's minimum and maximum, in time
    order, the leftover samples as they are; a short series unchanged."""
    from drillstring.plotting.responses import envelope

    rng = np.random.default_rng(1)
    t = np.arange(100_003) * 1e-3
    y = rng.standard_normal(t.size).cumsum()
    t_kept, y_kept = envelope(t, y, bins=100)
    assert t_kept.size == 2 * 100 + 3 and np.all(np.diff(t_kept) > 0)
    runs = y[:100_000].reshape(100, 1000)
    pairs = np.sort(y_kept[:200].reshape(100, 2), axis=1)
    assert np.array_equal(pairs, np.column_stack((runs.min(axis=1), runs.max(axis=1))))
    assert np.array_equal(y_kept[200:], y[100_000:])
    assert np.array_equal(np.interp(t_kept, t, y), y_kept)  # samples of the series itself
    short_t, short_y = envelope(t[:400], y[:400], bins=100)
    assert np.array_equal(short_t, t[:400]) and np.array_equal(short_y, y[:400])
