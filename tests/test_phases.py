"""Measures of an operation over time (docs/theory.md §5.1, `drillstring.simulation.phases`):
stalls and settle times on synthetic signals with known answers, the measures of the phases of
a speed step against fixed-speed runs, and the strict JSON of the command line."""

from __future__ import annotations

import dataclasses
import io
import math
import re

import numpy as np
import pytest

import drillstring as ds
from cli_support import run, strict_json
from drillstring.errors import InputError
from drillstring.physics.conditions import RPM, Scenario
from drillstring.physics.drive import SpeedSchedule
from drillstring.physics.hoisting import AxialSchedule
from drillstring.physics.schedule import Schedule
from drillstring.simulation.operation import Phase, setpoint_phases
from drillstring.simulation.phases import (
    RAMP,
    TOO_SHORT,
    OperationRules,
    operation_measures,
    settle_time,
    stalls,
)

DT = 1e-3  #: record spacing of the synthetic signals [s]


def test_stalls_of_a_piecewise_linear_speed_have_their_exact_count_and_lengths() -> None:
    """A speed of 8 rad/s with dips to rest (knots at whole half-seconds): each stretch below
    0.5 rad/s runs from the downward crossing of its linear flank to the upward one (the
    threshold is 1/16 of the way down the flanks of 0.5 s); the one at the start and the one
    at the end run from and to the record's ends."""
    t = np.arange(0.0, 20.0 + 0.5 * DT, DT)
    knots = [
        (0.0, 0.0), (1.2, 0.0), (1.7, 8.0),  # stuck at the start: 0 to 1.23125 s
        (2.0, 8.0), (2.5, 0.0), (3.0, 0.0), (3.5, 8.0),  # 0.5625 s below: no stall
        (6.0, 8.0), (6.5, 0.0), (8.0, 0.0), (8.5, 8.0),  # 1.5625 s
        (11.0, 8.0), (11.5, 0.0), (14.5, 0.0), (15.0, 8.0),  # 3.5625 s
        (18.0, 8.0), (18.5, 0.0), (20.0, 0.0),  # stuck at the end: from 18.46875 s
    ]  # fmt: skip
    speed = np.interp(t, *zip(*knots, strict=True))
    found = stalls(t, speed, 0.5, 1.0)
    expected = [(0.0, 1.23125), (6.46875, 8.03125), (11.46875, 14.53125), (18.46875, 20.0)]
    assert len(found) == 4
    np.testing.assert_allclose(found, expected, rtol=0, atol=1e-9)
    # a shorter minimum takes the short dip too; a threshold at rest finds none
    assert len(stalls(t, speed, 0.5, 0.5)) == 5
    assert stalls(t, speed, 0.0, 0.0) == []


@pytest.mark.parametrize("start", [20.0, 5.0])
def test_settle_time_of_a_first_order_response_is_the_analytic_one(start: float) -> None:
    """y = 10 + (y0 - 10) exp(-t/tau) (a step down from 20 and up from 5): the envelope stays
    within 5 % of the settled speed 10 once |y - 10| <= 0.5, at tau ln(|y0 - 10| / 0.5), to
    within one record."""
    tau = 2.0
    t = np.arange(0.0, 30 * tau, DT)
    y = 10.0 + (start - 10.0) * np.exp(-t / tau)
    found = settle_time(t, y, window=0.5 * tau, settle_rtol=0.05)
    assert found is not None
    assert abs(found - tau * math.log(abs(start - 10.0) / 0.5)) <= DT
    # a tighter tolerance takes longer, by tau ln 5 for a fifth of it
    tighter = settle_time(t, y, window=0.5 * tau, settle_rtol=0.01)
    assert tighter is not None and abs(tighter - found - tau * math.log(5.0)) <= 2 * DT


def test_a_drifting_speed_does_not_settle_and_a_short_record_is_too_short() -> None:
    t = np.arange(0.0, 40.0, DT)
    assert settle_time(t, 10.0 + 0.5 * t, window=1.0) is None  # it never stops changing
    steady = np.full(t.size, 10.0)
    assert settle_time(t, steady, window=1.0) == 0.0  # steady from the start
    assert settle_time(t, steady, window=10.5) is None  # shorter than 4 windows


def test_rules_refuse_bad_values_naming_them() -> None:
    with pytest.raises(InputError, match=re.escape("stall_speed = -1.0 rad/s")):
        OperationRules(stall_speed=-1.0)
    with pytest.raises(InputError, match=re.escape("stall_time = -2.0 s")):
        OperationRules(stall_time=-2.0)
    with pytest.raises(InputError, match=re.escape("settle_rtol = 1.5")):
        OperationRules(settle_rtol=1.5)


def test_a_speed_schedule_given_to_a_built_model_cuts_its_phases() -> None:
    """The set-point phases follow the model's drive, also a `SpeedSchedule` given to a built
    model (docs/theory.md §4.5) without a `Schedule`."""
    w = 80 * RPM
    schedule = SpeedSchedule((0.0, 10.0, 12.0), (w, w, 1.5 * w))
    model = dataclasses.replace(ds.build_model("benchmark"), drive=schedule)
    phases = setpoint_phases(model, None, 25.0)
    assert [(p.t_start, p.t_end, p.kind) for p in phases] == [
        (0.0, 10.0, "constant"),
        (10.0, 12.0, "ramp"),
        (12.0, 25.0, "constant"),
    ]


# ------------------------------------------------------------------------------------------
# A speed step on the benchmark model with the ideal drive

W80, W70, W60 = 80 * RPM, 70 * RPM, 60 * RPM
STEP_AT = 40.0  #: the first ramp [s] (0.5 s long, to 70 RPM for 2 s, then to 60 RPM)
#: long enough that the error of the phase's own averages is small beside the interval of the
#: fixed-speed run (which stops once settled, after 290 s)
DURATION = 600.0


@pytest.fixture(scope="module")
def speed_step() -> ds.SimulationResult:
    """80 RPM, then 0.5 s ramps to 70 RPM (held 2 s) and 60 RPM (held to the end)."""
    schedule = SpeedSchedule(
        (0.0, STEP_AT, STEP_AT + 0.5, STEP_AT + 2.5, STEP_AT + 3.0), (W80, W80, W70, W70, W60)
    )
    model = dataclasses.replace(ds.build_model("benchmark"), drive=schedule)
    return ds.solve(ds.Problem(model, stop=ds.StoppingRule(duration=DURATION)))


def test_a_step_to_120_rpm_agrees_with_a_constant_run() -> None:
    """At 120 RPM the benchmark's cycle approaches its motion slowly and then modulates it in a
    slow sawtooth (docs/theory.md §5): the phase after a step from 80 RPM, averaged over its
    second half, lies within the interval of a constant run stopped once settled (which the
    former periodic window of the last 10 cycles placed 6 of its half-widths too high)."""
    schedule = SpeedSchedule((0.0, STEP_AT, STEP_AT + 0.5), (W80, W80, 120 * RPM))
    model = dataclasses.replace(ds.build_model("benchmark"), drive=schedule)
    step = ds.solve(ds.Problem(model, stop=ds.StoppingRule(duration=1000.0)))
    after = step.operation_measures.phases[-1]
    fixed = ds.simulate("benchmark", Omega0=120 * RPM)
    m, f = after.measures, fixed.measures
    assert fixed.ok and after.settle_time is not None and m.motion == f.motion == "periodic"
    assert abs(m.rop - f.rop) <= f.rop_ci
    assert abs(m.efficiency - f.efficiency) <= f.efficiency_ci


@pytest.fixture(scope="module")
def slowed() -> ds.SimulationResult:
    """60 RPM for 30 s, then down to 4 RPM within 1 s: the bit sticks for longer than a second
    each cycle (its sticks at 60 RPM last less than 0.5 s)."""
    schedule = SpeedSchedule((0.0, 30.0, 31.0), (W60, W60, 4 * RPM))
    model = dataclasses.replace(ds.build_model("benchmark", Scenario(Omega0=W60)), drive=schedule)
    return ds.solve(ds.Problem(model, stop=ds.StoppingRule(duration=90.0)))


def test_the_step_is_cut_into_its_phases(speed_step: ds.SimulationResult) -> None:
    """The schedule's segments, the last one cut at the last record (within one record
    interval of the end of the run)."""
    phases = [p.phase for p in speed_step.operation_measures.phases]
    assert [(p.t_start, p.t_end, p.kind) for p in phases[:-1]] == [
        (0.0, STEP_AT, "constant"),
        (STEP_AT, STEP_AT + 0.5, "ramp"),
        (STEP_AT + 0.5, STEP_AT + 2.5, "constant"),
        (STEP_AT + 2.5, STEP_AT + 3.0, "ramp"),
    ]
    last = phases[-1]
    assert (last.t_start, last.kind) == (STEP_AT + 3.0, "constant")
    assert last.label == "speed 60 rpm, weight on bit 192 kN"
    assert last.t_end == speed_step.trajectory.t[-1]
    assert abs(last.t_end - DURATION) <= speed_step.settings.record_interval


def test_after_a_speed_step_rop_and_efficiency_agree_with_a_fixed_speed_run(
    speed_step: ds.SimulationResult,
) -> None:
    """The phase at 60 RPM settles after the step and its averages lie within the 95 %
    interval of a run at a constant 60 RPM (stopped once settled); the phase before the step
    (40 s at 80 RPM, its oscillation still growing out of the initial perturbation) has not
    settled."""
    fixed = ds.simulate("benchmark", Omega0=W60)
    after = speed_step.operation_measures.phases[-1]
    assert fixed.ok and after.settle_time is not None and after.reason is None
    m, f = after.measures, fixed.measures
    assert math.isfinite(f.rop_ci) and math.isfinite(f.efficiency_ci)
    assert abs(m.rop - f.rop) <= f.rop_ci
    assert abs(m.efficiency - f.efficiency) <= f.efficiency_ci
    assert m.t_start >= after.phase.t_start + after.settle_time  # averaged once settled
    assert m.motion == f.motion == "irregular"
    first = speed_step.operation_measures.phases[0]
    assert first.settle_time is None and first.reason == TOO_SHORT


def test_a_phase_too_short_to_settle_and_a_ramp_say_so(speed_step: ds.SimulationResult) -> None:
    ramp, short = speed_step.operation_measures.phases[1:3]
    for phase, reason in ((ramp, RAMP), (short, TOO_SHORT)):
        entry = phase.as_dict()
        assert entry["reason"] == reason and entry["settled"] is False
        assert entry["settle_time_s"] is None and entry["rop_ci_m_per_s"] is None
        assert entry["window_s"] == pytest.approx(
            [phase.phase.t_start, phase.phase.t_end], abs=5e-3
        )
        assert entry["rop_m_per_s"] > 0  # the averages over the whole phase


def test_the_operation_is_in_strict_json_and_in_the_tables(
    speed_step: ds.SimulationResult, capsys: pytest.CaptureFixture[str]
) -> None:
    from rich.console import Console

    from drillstring.cli import files
    from drillstring.cli.phases import phases_tables
    from drillstring.cli.simulate import _results_table

    summary = strict_json(files.json_text(speed_step.summary()))
    assert len(summary["phases"]) == 5 and summary["phases"][2]["rop_ci_m_per_s"] is None
    peak = max(p["surface_torque_max_N_m"] for p in summary["phases"])
    assert summary["peak_surface_torque_N_m"] >= peak > 0
    assert summary["stall_count"] == len(summary["stalls_s"])
    assert summary["stall_time_s"] == pytest.approx(sum(b - a for a, b in summary["stalls_s"]))
    console = Console(record=True, width=200, file=io.StringIO())
    console.print(_results_table([speed_step]), *phases_tables([speed_step]))
    text = console.export_text()
    assert "peak surface torque [kN m]" in text and "stalls (bit < 1 RPM for > 1 s)" in text
    assert (
        "too short to settle" in text and "speed 80 -> 70 rpm, weight on bit 192 kN (ramp)" in text
    )
    rows = [line.split() for line in text.splitlines()]
    notes = [row[-1] for row in rows if row and row[0] in {"1", "2", "3", "4", "5"}]
    assert notes[:4] == ["short", "ramp", "short", "ramp"]  # (the fifth settled: no note)
    # the command line's --json, strictly parsed
    code, out, _ = run(capsys, "simulate", "--model", "benchmark", "--duration", "20", "--json")
    plain = strict_json(out)
    assert code == 0 and len(plain["phases"]) == 1 and plain["phases"][0]["kind"] == "constant"
    assert isinstance(plain["stall_count"], int) and plain["peak_wob_N"] > 0


def test_a_slow_phase_stalls_and_custom_rules_change_the_stalls(
    slowed: ds.SimulationResult,
) -> None:
    """Every stall of the slowed run starts after its 60 RPM phase (in the ramp down or at
    4 RPM) and lasts longer than a second; a longer minimum time finds fewer of the same
    records' stalls, a lower threshold shorter ones, a shorter minimum more of them."""
    operation = slowed.operation_measures
    fast = operation.phases[0].phase
    assert len(operation.stalls) >= 10
    assert all(fast.t_end <= a and b - a > 1.0 for a, b in operation.stalls)
    tr, dt = slowed.trajectory, slowed.dt
    assert operation_measures(tr, dt).stalls == operation.stalls  # the default rules
    longer = operation_measures(tr, dt, rules=OperationRules(stall_time=1.5)).stalls
    assert 0 < len(longer) < len(operation.stalls) and all(b - a > 1.5 for a, b in longer)
    lower = operation_measures(tr, dt, rules=OperationRules(stall_speed=0.1 * RPM))
    assert lower.stall_time < operation.stall_time
    with pytest.raises(InputError, match="a phase must end after its start"):
        operation_measures(tr, dt, phases=[Phase(5.0, 5.0, "constant", "")])
    short = operation_measures(tr, dt, rules=OperationRules(stall_time=0.5)).stalls
    assert len(short) > len(operation.stalls)  # (the sticks of 0.5-1 s at 4 RPM too)


def test_the_figures_draw_the_phases_stalls_and_measures(
    speed_step: ds.SimulationResult, slowed: ds.SimulationResult
) -> None:
    """The time response: one bar per stall on the bit-speed panel and the ramps
    hatched on every whole-run panel; the measures figure: one point per phase on each panel,
    with a vertical interval bar where the phase has one."""
    from matplotlib.patches import Polygon, Rectangle

    from drillstring.plotting.phases import PANELS, phase_measures
    from drillstring.plotting.responses import STALL_BAR, plt, time_response

    operation = slowed.operation_measures
    fig = time_response([slowed])
    speed_panel = fig.axes[2]  # (rows of two panels: the bit speed is the second row)
    assert "bit speed" in speed_panel.get_ylabel()
    bars = [line for line in speed_panel.lines if line.get_linewidth() == STALL_BAR["lw"]]
    assert len(bars) == len(operation.stalls) > 0
    for line, (start, end) in zip(bars, operation.stalls, strict=True):
        assert list(line.get_xdata()) == [start, end]
    plt.close(fig)
    fig = time_response([speed_step])
    for ax in fig.axes[::2]:
        hatched = [p for p in ax.patches if isinstance(p, Polygon | Rectangle) and p.get_hatch()]
        assert len(hatched) == 3  # the two ramps and the averaging window
    plt.close(fig)
    operation = speed_step.operation_measures
    fig = phase_measures([speed_step])
    assert len(fig.axes) == len(PANELS)
    rop = fig.axes[0]
    assert len(rop.containers) == len(operation.phases)
    with_interval = [c for c in rop.containers if c.has_yerr]
    assert len(with_interval) == sum(p.reason is None for p in operation.phases)
    plt.close(fig)
    with pytest.raises(InputError, match="axis = 'width'"):
        phase_measures([speed_step], axis="width")


# ------------------------------------------------------------------------------------------
# The mitigation study over an operation (docs/studies.md)


def test_mitigation_strategies_go_through_the_same_speed_schedule(tmp_path) -> None:
    """Every strategy follows the schedule scaled to its point's Omega0: a point is the run of
    its `strategy_problem` (peak torque and stalls to the last digit), its set-point is the
    schedule's, and the summaries carry the operation's measures."""
    from drillstring import studies
    from drillstring.simulation.rigs import as_rig_setup

    rig = as_rig_setup("paper_equivalent")
    shape = SpeedSchedule((0.0, 10.0, 11.0), (W80, W80, 1.5 * W80))
    options = dict(duration=25.0, schedule=shape)
    dataset = studies.mitigation(
        rig,
        W0=(192e3,),
        Omega0=(W80, W60),
        strategies=("ideal", "soft_speed"),
        store=tmp_path / "s.sqlite",
        jobs=1,
        **options,
    )
    for strategy in ("ideal", "soft_speed"):
        problem = studies.strategy_problem(rig, strategy, 192e3, W60, **options)
        drive = problem.build().top_drive
        assert drive.speeds == pytest.approx((W60, W60, 1.5 * W60), rel=1e-15)  # scaled
        run = ds.solve(problem).operation_measures
        point = dataset.sel(strategy=strategy, W0=192e3, Omega0=W60)
        assert float(point["peak_surface_torque_N_m"]) == run.peak_surface_torque, strategy
        assert float(point["stall_count"]) == len(run.stalls), strategy
        assert float(point["stall_time_s"]) == run.stall_time, strategy
    summaries = studies.strategy_summaries(dataset)
    assert all(math.isfinite(s.stalls) and s.run_torque_peak >= s.torque_peak for s in summaries)
    assert "speed_schedule" in dataset.attrs
    from drillstring.plotting.mitigation import strategy_bars
    from drillstring.plotting.responses import plt

    bars = strategy_bars(dataset)  # over an operation: its two panels beside the four
    assert len(bars.axes) == 6
    assert [p.get_width() for p in bars.axes[-1].patches] == [s.stalls for s in summaries]
    plt.close(bars)
    with pytest.raises(InputError, match="schedule = 42 is invalid"):
        studies.mitigation_study(rig, schedule=42)
    axial = Schedule(axial=AxialSchedule("weight_on_bit", (0.0, 5.0), (192e3, 200e3)))
    with pytest.raises(InputError, match=re.escape("axial set-point (weight_on_bit) is invalid")):
        studies.mitigation_study(rig, schedule=axial)


def test_mitigate_command_takes_a_schedule_file(tmp_path, capsys) -> None:
    """``drillstring mitigate --schedule FILE``: the strategies over the file's speed schedule,
    their stalls and peak torque in --json; a missing file exits 2 naming the option."""
    plan = tmp_path / "step.toml"
    plan.write_text("[schedule.speed]\nstart = 80\nchanges = [{ at = 8, to = 40, ramp = 1 }]\n")
    out = tmp_path / "m.nc"
    code, text, err = run(
        capsys,
        *("mitigate", "--rig", "paper_equivalent", "--wob-axis", "192", "--rpm-axis", "80"),
        *("--strategies", "ideal,soft_speed", "--duration", "20", "--schedule", str(plan)),
        *("--out", str(out), "--no-plot", "--json"),
    )
    assert code == 0, err
    reply = strict_json(text)
    ideal = reply["strategies"][0]
    assert ideal["strategy"] == "ideal" and isinstance(ideal["stall_count_mean"], float)
    assert ideal["surface_torque_run_peak_kN_m"] >= ideal["surface_torque_peak_kN_m"]
    from drillstring import studies

    dataset = studies.load(out)
    assert dataset.attrs["speed_schedule"] == "[[0.0, 1.0], [8.0, 1.0], [9.0, 0.5]]"
    code, _, err = run(capsys, "mitigate", "--rig", "paper_equivalent", "--schedule", "none.toml")
    assert code == 2 and "--schedule = 'none.toml' is invalid" in err


def test_simulate_with_a_schedule_writes_the_measures_per_phase_beside_the_plot(
    tmp_path, capsys
) -> None:
    """``simulate --schedule FILE --plot X.png`` writes the time responses and, beside them,
    X_phases.png; the table has the phases, and an existing X_phases.png is kept without
    --overwrite (exit 2 before any work)."""
    plan = tmp_path / "step.toml"
    plan.write_text("[schedule.speed]\nstart = 80\nchanges = [{ at = 10, to = 60, ramp = 1 }]\n")
    figure = tmp_path / "run.png"
    args = ("simulate", "--model", "benchmark", "--schedule", str(plan), "--duration", "30")
    code, out, err = run(capsys, *args, "--plot", str(figure))
    assert code == 0, err
    beside = tmp_path / "run_phases.png"
    assert figure.exists() and beside.exists() and f"wrote {figure} and {beside}" in out
    assert "measures per phase" in out and "speed 80 -> 60 rpm" in out
    figure.unlink()
    code, _, err = run(capsys, *args, "--plot", str(figure))
    assert code == 2 and "run_phases.png" in err and not figure.exists()
