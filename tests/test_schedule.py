"""Set-point schedules (docs/schedules.md): the schedule file and its refusals, the API and the
command line, a constant schedule bit for bit, a speed step with the ideal and a PI drive."""

from __future__ import annotations

import math
import re
import tomllib
from pathlib import Path

import numpy as np
import pytest

import drillstring as ds
from cli_support import run, strict_json
from drillstring.errors import InputError
from drillstring.physics.controllers import ImpedanceDrive, PIDrive, SoftSpeed
from drillstring.physics.drive import SpeedSchedule
from drillstring.physics.formations import Formation
from drillstring.physics.hoisting import AxialSchedule
from drillstring.physics.rig import load_rig
from drillstring.physics.schedule import Schedule
from drillstring.physics.schedule_file import load_schedule, parse_schedule
from drillstring.physics.top_drive import drive_series
from drillstring.simulation.analysis import Trajectory
from drillstring.simulation.measures import Measures
from drillstring.simulation.operation import setpoint_phases

RPM = ds.RPM


def _parse(text: str) -> Schedule:
    return parse_schedule(tomllib.loads(text))


# The file -------------------------------------------------------------------------------------
def test_points_steps_and_ramps_become_the_set_point_tables() -> None:
    """Points, a step, a ramp to a value and a ramp at a rate give the tables they describe, in
    SI units from the field units (RPM, klbf, m/h)."""
    schedule = _parse(
        """
        [schedule.speed]
        points = [[0, 60], [10, 80]]
        changes = [{at = 20, to = 100}, {at = 30, to = "6 rad/s", ramp = "0.5 min"},
                   {at = 60, rate = "2 rpm/s", ramp = 5}]
        [schedule.weight_on_bit]
        start = "40 klbf"
        changes = [{at = 5, to = "200 kN", ramp = 10}]
        """
    )
    speed = schedule.speed
    assert speed is not None and schedule.axial is not None
    assert speed.times == (0.0, 10.0, 20.0, 20.0, 30.0, 60.0, 65.0)
    np.testing.assert_allclose(
        np.array(speed.speeds) / RPM,
        [60, 80, 80, 100, 100, 6.0 / RPM, 6.0 / RPM + 10.0],
        rtol=1e-12,
    )
    assert speed.speed(19.999) == pytest.approx(80 * RPM)  # the step at 20 s
    assert speed.speed(20.0) == pytest.approx(100 * RPM)
    assert schedule.axial.quantity == "weight_on_bit"
    assert schedule.axial.times == (0.0, 5.0, 15.0)
    assert schedule.axial.values == pytest.approx((40 * 4448.2216152605, 40 * 4448.2216152605, 2e5))
    block = _parse('[schedule.block_speed]\nstart = "18 m/h"').axial
    assert block is not None and block.values == pytest.approx((0.005,))


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            "[schedule.speed]\npoints = [[0, 80], [20, 90], [10, 100]]",
            r"schedule\.speed\.points\[2\] time = 10 is invalid: the times must increase",
        ),
        (
            "[schedule.speed]\nstart = 80\nchanges = [{at = 30, to = 90}, {at = 20, to = 70}]",
            r"schedule\.speed\.changes\[1\]\.at = 20 is invalid: the times must increase",
        ),
        (
            "[schedule.speed]\npoints = [[0, 80], [10, 2000]]",
            r"schedule\.speed\.points\[1\] value = 2000 is invalid: must be <= 1000",
        ),
        (
            '[schedule.weight_on_bit]\nstart = "-5 kN"',
            r"schedule\.weight_on_bit\.start = '-5 kN' is invalid: must be >= 0",
        ),
        (
            "[schedule.weight_on_bit]\nstart = 1e5\n[schedule.block_speed]\nstart = 0.001",
            r"schedule: one axial quantity only, got weight_on_bit and block_speed",
        ),
        (
            "[schedule.speed]\nstart = 80\nchanges = [{at = 10, rate = -5, ramp = 20}]",
            r"schedule\.speed\.changes\[0\]\.rate = -5 is invalid: the ramp from 80 rpm over "
            r"20 s would end at -20 rpm, a negative speed",
        ),
        (
            "[schedule.hook_load]\nstart = 1e5\nchanges = [{at = 10, to = 2e5}]",
            r"schedule\.hook_load\.changes\[0\]: a step of the hook_load is not supported",
        ),
        (
            "[schedule.speed]\nstart = 80\npoints = [[0, 80]]",
            r"schedule\.speed: give exactly one of 'start'",
        ),
        ("[schedule.speed]\nstrat = 80", r"schedule\.speed: unknown key 'strat'"),
        ("[schedule]\nrpm = 80", r"schedule: unknown key 'rpm'"),
        (
            "[schedule.speed]\nstart = '80 rpn'",
            r"schedule\.speed\.start = '80 rpn' is invalid: expected a number",
        ),
    ],
)
def test_bad_schedules_are_refused_naming_the_entry(text: str, message: str) -> None:
    with pytest.raises(InputError, match=message):
        _parse(text)


def test_a_rig_file_holds_the_same_tables(tmp_path: Path) -> None:
    """[schedule] and [[formation]] in a rig file become `Rig.schedule`; the rig's other tables
    and its hash are those of the file without them when it has none."""
    source = Path(ds.__file__).parent / "physics" / "data" / "rigs" / "vertical_3000m.toml"
    text = source.read_text()
    path = tmp_path / "rig.toml"
    path.write_text(
        text + "\n[schedule.speed]\nstart = 80\nchanges = [{at = 10, to = 100}]\n"
        '[[formation]]\nname = "shale"\n[[formation]]\nname = "stringer"\ntop = 3000.2\n'
        'epsilon = "400 MPa"\n'
    )
    rig = load_rig(path)
    assert rig.schedule is not None and rig.schedule.speed is not None
    assert rig.schedule.speed.times == (0.0, 10.0, 10.0)
    assert [f.name for f in rig.schedule.formations] == ["shale", "stringer"]
    plain = load_rig("vertical_3000m")
    assert plain.schedule is None
    from drillstring.physics.rig_data import rig_hash

    assert rig_hash(plain) != rig_hash(rig)
    (tmp_path / "bad.toml").write_text(text + "\n[schedule.speed]\nstart = 5000\n")
    with pytest.raises(InputError, match=r"schedule\.speed\.start = 5000 is invalid"):
        load_rig(tmp_path / "bad.toml")


def test_a_schedule_replaces_the_rig_file_s_own_part_by_part(tmp_path: Path) -> None:
    """A rig file's speed table and formations; a schedule with a speed table only replaces
    the speed and keeps the formations (`Schedule.over`), and the run starts at its speed."""
    source = Path(ds.__file__).parent / "physics" / "data" / "rigs" / "vertical_3000m.toml"
    rig = tmp_path / "rig.toml"
    rig.write_text(
        source.read_text() + "\n[schedule.speed]\nstart = 80\nchanges = [{at = 10, to = 100}]\n"
        '[[formation]]\nname = "shale"\n[[formation]]\nname = "stringer"\ntop = 3000.2\n'
        'epsilon = "400 MPa"\n'
    )
    own = ds.Problem(rig).resolved_schedule
    assert own is not None and own.speed is not None and own.speed.times == (0.0, 10.0, 10.0)
    path = tmp_path / "speed.toml"
    path.write_text("[schedule.speed]\nstart = 90\nchanges = [{at = 5, to = 70}]\n")
    problem = ds.Problem(rig, schedule=path)
    schedule = problem.resolved_schedule
    assert schedule is not None and schedule.speed is not None
    assert schedule.speed.times == (0.0, 5.0, 5.0)
    assert [f.name for f in schedule.formations] == ["shale", "stringer"]
    assert problem.scenario is not None and problem.scenario.Omega0 == pytest.approx(90 * RPM)
    model = problem.build_rig().model
    assert model.formations is not None and model.formations.tops[1] == 3000.2
    assert model.top_drive == schedule.speed


def test_phases_follow_the_breakpoints() -> None:
    """The set-point phases tile the run: constant, ramp and, after a step, constant again."""
    model = ds.build_model("benchmark")
    w = model.conditions.Omega0
    schedule = Schedule(speed=SpeedSchedule((0.0, 5.0, 8.0, 12.0, 12.0), (w, w, 2 * w, 2 * w, w)))
    phases = setpoint_phases(model, schedule, 20.0)
    assert [(p.t_start, p.t_end, p.kind) for p in phases] == [
        (0.0, 5.0, "constant"),
        (5.0, 8.0, "ramp"),
        (8.0, 12.0, "constant"),
        (12.0, 20.0, "constant"),
    ]
    assert phases[1].label == "speed 80 -> 160 rpm, weight on bit 192 kN"
    assert phases[3].label.startswith("speed 80 rpm")


# The command line ---------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("content", "message"),
    [
        (
            b"[schedule.speed]\npoints = [[0, 80], [20, 90], [10, 100]]\n",
            r"schedule\.speed\.points\[2\] time = 10 is invalid",
        ),
        (b"[schedule.speed]\npoints = [[0, 80], [10, 0.5]]\n", r"points\[1\] value = 0\.5"),
        (
            b"[schedule.weight_on_bit]\nstart = 1e5\n[schedule.hook_load]\nstart = 1e5\n",
            r"one axial quantity only",
        ),
        (
            b"[schedule.speed]\nstart = 80\nchanges = [{at = 1, rate = -8, ramp = 20}]\n",
            r"a negative speed",
        ),
        (
            bytes(range(256)) * 4,
            r"schedule file '.*' is invalid: byte 0x80 at line \d+ is not UTF-8",
        ),
        (None, r"schedule file '.*' is a directory"),
    ],
)
def test_the_command_line_refuses_bad_schedule_files(capsys, tmp_path, content, message) -> None:
    """Exit 2 with one line naming the entry (with and without --rig), before any work."""
    path = tmp_path / "schedule.toml"
    if content is None:
        path.mkdir()
    else:
        path.write_bytes(content)
    for rig in ([], ["--rig", "vertical_3000m"]):
        code, out, err = run(capsys, "simulate", "--schedule", str(path), *rig, "--duration", "1")
        assert code == 2, err
        lines = err.strip().splitlines()
        assert len(lines) == 1 and re.search(message, lines[0]), err
        assert out == ""


def test_the_command_line_runs_a_schedule_and_reports_it(capsys, tmp_path) -> None:
    """--schedule sets --rpm's default from the file and --json holds the schedule and the
    phases; a --rpm that disagrees with the schedule is refused."""
    path = tmp_path / "step.toml"
    path.write_text("[schedule.speed]\nstart = 90\nchanges = [{at = 0.5, to = 100}]\n")
    code, out, err = run(
        capsys, "simulate", "--schedule", str(path), "--model", "benchmark", "--duration", "1",
        "--json",
    )  # fmt: skip
    assert code in (0, 1), err
    summary = strict_json(out)
    assert summary["rpm"] == pytest.approx(90.0)
    assert summary["schedule"]["speed"]["rpm"] == pytest.approx([90.0, 90.0, 100.0])
    kinds = [(p["t_start"], p["kind"]) for p in summary["operation"]["phases"]]
    assert kinds == [(0.0, "constant"), (0.5, "constant")]
    code, _, err = run(
        capsys, "simulate", "--schedule", str(path), "--rpm", "80", "--model", "benchmark",
        "--duration", "1",
    )  # fmt: skip
    assert code == 2 and "its speed starts at 90 rpm but Omega0 is 80 rpm" in err


# Runs ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["benchmark", "ast"])
def test_a_constant_schedule_gives_today_s_run_bit_for_bit(name: str, tmp_path: Path) -> None:
    """A schedule file with a constant speed and one formation of the model's own rock runs the
    very records of the run without a schedule."""
    path = tmp_path / "constant.toml"
    path.write_text('[schedule.speed]\nstart = 80\n[[formation]]\nname = "one rock"\n')
    plain = ds.simulate(name, duration=5.0)
    scheduled = ds.simulate(name, duration=5.0, schedule=path)
    assert scheduled.model.formations is not None
    assert np.array_equal(plain.trajectory.records, scheduled.trajectory.records)
    assert scheduled.operation is not None and scheduled.operation.crossings == ()


def settled_after(result: ds.SimulationResult, t_start: float, t_end: float) -> Measures:
    """The measures of ``result``'s records from ``t_start`` to ``t_end`` [s], analysed as a
    fixed-duration run (its own cycles and window, in the second half of [0, t_end])."""
    t = result.trajectory.t
    records = result.trajectory.records[(t >= t_start) & (t <= t_end)]
    return Trajectory(result.model, records).steady_measures()


def test_a_speed_step_settles_to_the_fixed_speed_run_at_the_new_speed() -> None:
    """Ideal drive, a step from 80 to 110 RPM at 30 s: analysed from the step on like a run of
    its own, ROP and efficiency agree with the fixed run at 110 RPM within its 95 % intervals
    (periodic stick-slip there, reached within about 100 s and kept)."""
    fixed = ds.simulate("benchmark", Omega0=110 * RPM)
    assert fixed.ok and fixed.measures.settled
    m = fixed.measures
    assert math.isfinite(m.rop_ci) and math.isfinite(m.efficiency_ci)
    step_at = 30.0
    w = 80 * RPM
    schedule = Schedule(speed=SpeedSchedule((0.0, step_at, step_at), (w, w, 110 * RPM)))
    duration = 2.0 * (step_at + m.t_end)  # (its window: the second half, past the settling)
    stepped = ds.simulate("benchmark", schedule=schedule, duration=duration)
    assert stepped.ok and stepped.model.conditions.Omega0 == w and stepped.dt == fixed.dt
    after = settled_after(stepped, step_at, stepped.duration)
    assert after.settled and after.t_start > step_at + m.t_start
    assert abs(after.rop - m.rop) <= m.rop_ci
    assert abs(after.efficiency - m.efficiency) <= m.efficiency_ci
    assert abs(after.rop - ds.simulate("benchmark").rop) > 10 * m.rop_ci  # (the step matters)


@pytest.mark.parametrize(
    "drive",
    [
        PIDrive(J_td=500.0, k_p=2000.0, k_i=1e4),
        SoftSpeed(J_td=500.0, zeta=2000.0),
        ImpedanceDrive(zeta=2000.0),
    ],
    ids=["pi", "soft_speed", "impedance"],
)
def test_a_controlled_drive_follows_a_speed_step(drive: object) -> None:
    """Each controlled drive on the benchmark: the top drive turns at 80 RPM on average before
    a step of its set-point to 100 RPM and at 100 RPM after it (the controller's integral
    action holds the mean speed at the set-point)."""
    w = 80 * RPM
    schedule = Schedule(speed=SpeedSchedule((0.0, 30.0, 30.0), (w, w, 100 * RPM)))
    result = ds.simulate("benchmark", drive=drive, schedule=schedule, duration=150.0)  # type: ignore[arg-type]
    assert result.ok, result.status
    trajectory = result.trajectory
    series = drive_series(result.model, trajectory.t, trajectory.q, trajectory.u)
    speed = series["top_drive_speed"]
    t = trajectory.t
    for start, end, target in ((10.0, 30.0, 80.0), (90.0, 150.0, 100.0)):
        inside = (t >= start) & (t <= end)
        mean = np.trapezoid(speed[inside], t[inside]) / (t[inside][-1] - t[inside][0])
        assert mean / RPM == pytest.approx(target, rel=5e-3)


def test_schedule_api_input_is_checked() -> None:
    with pytest.raises(InputError, match="schedule = 5 is invalid"):
        ds.Problem("benchmark", schedule=5)  # type: ignore[arg-type]
    with pytest.raises(InputError, match="schedule speed = 3 is invalid"):
        Schedule(speed=3)  # type: ignore[arg-type]
    with pytest.raises(InputError, match="built Model"):
        ds.Problem(ds.build_model("benchmark"), schedule=Schedule(formations=(Formation(),)))
    with pytest.raises(InputError, match="schedule file not found"):
        load_schedule("no_such_schedule.toml")
    schedule = Schedule(speed=SpeedSchedule((0.0,), (100 * RPM,)))
    assert ds.Problem("benchmark", schedule=schedule).build().conditions.Omega0 == 100 * RPM
    with pytest.raises(InputError, match="its speed starts at 100 rpm but Omega0 is 80 rpm"):
        ds.Problem("benchmark", ds.Scenario(Omega0=80 * RPM), schedule=schedule)


def test_a_schedule_s_axial_table_is_the_problem_s_axial_set_point(tmp_path: Path) -> None:
    """A weight-on-bit table in a schedule file reaches `attach_axial` (the run starts at its
    first value, its ramp is a phase) and the axial set-point is given in one place only."""
    path = tmp_path / "wob.toml"
    path.write_text(
        '[schedule.weight_on_bit]\nstart = "200 kN"\n'
        'changes = [{at = 1, to = "230 kN", ramp = 2}]\n'
    )
    result = ds.simulate("benchmark", schedule=path, duration=4.0)
    assert result.ok, result.status
    assert result.model.conditions.W0 == 200e3
    assert result.model.axial is not None and result.model.axial.schedule.values == (
        200e3,
        200e3,
        230e3,
    )
    assert result.operation is not None
    assert [(p.t_start, p.kind) for p in result.operation.phases] == [
        (0.0, "constant"),
        (1.0, "ramp"),
        (3.0, "constant"),
    ]
    assert result.operation.phases[1].label == "speed 80 rpm, weight on bit 200 -> 230 kN"
    with pytest.raises(InputError, match="axial is given twice"):
        ds.Problem(
            "benchmark",
            schedule=path,
            axial=AxialSchedule("weight_on_bit", (0.0,), (200e3,)),
        )


# Tagging bottom and the drill line from the file ----------------------------------------------
def test_the_file_s_tag_height_and_drill_line_reach_the_problem() -> None:
    """``[schedule] tag_height`` becomes the problem's tag height (a different one given beside
    it is refused); a block-speed table's ``line_stiffness`` / ``line_damping`` become the
    drill line's k_line, c_line in SI."""
    schedule = _parse(
        """
        [schedule]
        tag_height = "2 mm"
        [schedule.weight_on_bit]
        points = [[0, 0], [2, "192 kN"]]
        """
    )
    assert schedule.tag_height == pytest.approx(2e-3, rel=1e-12)
    stop = ds.StoppingRule(duration=1.0)
    assert ds.Problem("benchmark", schedule=schedule, stop=stop).tag_height == schedule.tag_height
    with pytest.raises(InputError, match=r"tag_height is given twice: 0\.001 m and 0\.002 m"):
        ds.Problem("benchmark", schedule=schedule, tag_height=1e-3, stop=stop)
    lowered = _parse(
        """
        [schedule.block_speed]
        start = "10 m/h"
        line_stiffness = "20 MN/m"
        line_damping = "5 kN s/m"
        """
    )
    assert lowered.axial is not None
    assert (lowered.axial.k_line, lowered.axial.c_line) == pytest.approx((2e7, 5e3), rel=1e-12)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[schedule]\ntag_height = -1", r"schedule\.tag_height = -1 is invalid"),
        ("[schedule]\ntag_height = '500 m'", r"schedule\.tag_height = '500 m' is invalid"),
        ("[schedule]\ntag_height = 'abc'", r"schedule\.tag_height = 'abc' is invalid"),
        (
            "[schedule.weight_on_bit]\nstart = 1e5\nline_stiffness = 1e7",
            r"schedule\.weight_on_bit\.line_stiffness is invalid: the drill line is a part of a "
            r"block_speed schedule only",
        ),
        (
            "[schedule.block_speed]\nstart = 0.001\nline_stiffness = 0",
            r"schedule\.block_speed\.line_stiffness = 0 is invalid",
        ),
    ],
)
def test_bad_tag_heights_and_drill_lines_are_refused(text: str, message: str) -> None:
    with pytest.raises(InputError, match=message):
        _parse(text)


def test_the_command_line_tags_bottom_from_a_schedule_file(capsys, tmp_path) -> None:
    """A schedule file that starts the benchmark 1 mm above the rock from rest and releases the
    weight: the run tags bottom and drills (over its 60 s, the settled ROP of the steady run within
    2 %), and --json (strict) names the tag height."""
    path = tmp_path / "tag.toml"
    path.write_text(
        '[schedule]\ntag_height = "1 mm"\n[schedule.weight_on_bit]\n'
        'points = [[0, 0], [2, "192 kN"]]\n'
    )
    code, out, err = run(
        capsys, "simulate", "--schedule", str(path), "--model", "benchmark", "--from-rest",
        "--duration", "60", "--json",
    )  # fmt: skip
    assert code == 0, err
    summary = strict_json(out)
    assert summary["schedule"]["tag_height_m"] == pytest.approx(1e-3, rel=1e-12)
    steady = ds.simulate("benchmark", W0=192e3)  # (stop when settled)
    assert steady.status.value == "ok"
    assert summary["rop_m_per_s"] == pytest.approx(steady.measures.rop, rel=0.02)
