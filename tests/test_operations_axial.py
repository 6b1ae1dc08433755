"""Axial operations over time (docs/theory.md §4.8): the weight on bit, hook load or block speed
as a schedule (`attach_axial`), and a run that starts with the bit above the rock and tags
bottom (`Problem(tag_height=...)`).

The checks: a constant schedule is today's run bit for bit; after a step of the weight on bit
the benchmark settles to the ROP and efficiency of a run at the new weight within that run's 95 %
interval; the bit released from rest 1 mm above the rock tags bottom, every step certified, and
drills at the scheduled weight: the axial force balance over the window W = <W_b> + D <U_b'> +
M dU_b'/T holds to round-off and ROP and efficiency agree with the steady run's interval; a rig
lowered by its block through the drill line drills at the block's speed; the discrete work
balance closes with a time-varying applied force and with the drill line; bad schedules are
refused naming the entry.
"""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest

import drillstring as ds
from drillstring.errors import InputError
from drillstring.numerics.integrator import Integrator, SolverSettings
from drillstring.numerics.nominal import initial_state, nominal_solution, rest_state
from drillstring.physics.axial import attach_axial
from drillstring.physics.controllers import PIDrive
from drillstring.physics.hoisting import AxialSchedule
from drillstring.physics.top_drive import drive_series
from drillstring.simulation.analysis import Trajectory
from drillstring.simulation.rigs import as_rig_setup
from test_simulation import energy_balance

W0 = 192e3  #: the benchmark's weight on bit [N]
RIG = "paper_equivalent"  #: the rig example of the lumped benchmark's string (3 DOF)


def _solve(model: str, duration: float, **keywords: object) -> ds.SimulationResult:
    return ds.solve(ds.Problem(model, stop=ds.StoppingRule(duration=duration), **keywords))


def _agrees(result: ds.SimulationResult, reference: ds.SimulationResult) -> None:
    """ROP and efficiency of ``result`` inside the 95 % intervals of ``reference``."""
    m, ref = result.measures, reference.measures
    assert np.isfinite(ref.rop_ci) and np.isfinite(ref.efficiency_ci)
    assert abs(m.rop - ref.rop) <= ref.rop_ci
    assert abs(m.efficiency - ref.efficiency) <= ref.efficiency_ci


def _axial_balance(result: ds.SimulationResult) -> float:
    """<W_b> + D <U_b'> + M_tot dU_b'/T [N] over the records of the averaging window, from the
    running integrals (W^c dt, the wearflat's impulse) and the bit's positions and speeds: the
    benchmark's weight on bit exactly, the scheme's momentum balance over the window (its
    damping is trapezoidal: the sum of dt u_bar is the bit's advance)."""
    trajectory, m, p = result.trajectory, result.measures, result.model.params
    span = trajectory._span(m.t_start, m.t_end)
    rows = trajectory.records[[span.start, span.stop - 1]]
    c = trajectory.channels
    T = rows[1, 0] - rows[0, 0]
    change = rows[1] - rows[0]
    bit_force = change[c.cum_W_c] - change[c.cum_lam]  # W^c and the wearflat's -lambda_ba
    advance = trajectory.bit_position[span.stop - 1] - trajectory.bit_position[span.start]
    speeds = trajectory.bit_axial_speed[[span.start, span.stop - 1]]
    return float((bit_force + p.D * advance + p.M_tot * (speeds[1] - speeds[0])) / T)


# A constant schedule ------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "model, schedule",
    [
        ("benchmark", AxialSchedule("weight_on_bit", (0.0,), (W0,))),
        ("benchmark", AxialSchedule("weight_on_bit", (0.0, 5.0), (W0, W0))),
        (RIG, "hook_load"),
    ],
)
def test_a_constant_schedule_is_todays_run_bit_for_bit(model: str, schedule: object) -> None:
    if schedule == "hook_load":  # the rig's own hook load H0 = W_s - W0, held
        schedule = AxialSchedule("hook_load", (0.0, 3.0), (as_rig_setup(RIG).W_s - W0,) * 2)
    today = _solve(model, 8.0)
    scheduled = _solve(model, 8.0, axial=schedule)
    assert scheduled.model.axial is None  # (no channel added)
    assert np.array_equal(today.trajectory.records, scheduled.trajectory.records)


# A step of the weight on bit ---------------------------------------------------------------------
def test_a_wob_step_settles_to_the_run_at_the_new_weight() -> None:
    """192 kN for 10 s, then up to 230 kN over 1 s: over the second half of a 300 s run the
    ROP and efficiency lie inside the 95 % intervals of a run at 230 kN throughout."""
    step = AxialSchedule("weight_on_bit", (0.0, 10.0, 11.0), (W0, W0, 230e3))
    stepped = _solve("benchmark", 300.0, axial=step)
    fixed = _solve("benchmark", 300.0, scenario=ds.Scenario(W0=230e3))
    before = _solve("benchmark", 300.0)
    assert stepped.status.value == "ok" and fixed.status.value == "ok"
    assert stepped.model.conditions.W0 == W0  # (the run starts at the schedule's first value)
    _agrees(stepped, fixed)
    assert abs(stepped.rop - before.rop) > 10 * before.measures.rop_ci  # the step mattered
    series = stepped.trajectory.axial["wob_set_point"]
    assert series[0] == W0 and series[-1] == 230e3


def test_a_hook_load_schedule_is_the_weight_on_bit_it_leaves() -> None:
    """On a rig H(t) = W_s - W(t): a hook-load schedule gives the run of the weight-on-bit
    schedule it leaves on the bit (to round-off: its amplitude is H(0) - H(t)), its series say
    so, and the run differs from the constant one."""
    W_s = as_rig_setup(RIG).W_s
    wob = AxialSchedule("weight_on_bit", (0.0, 2.0, 3.0), (W0, W0, 230e3))
    hook = AxialSchedule("hook_load", wob.times, tuple(W_s - w for w in wob.values))
    by_wob, by_hook, held = (_solve(RIG, 6.0, axial=a) for a in (wob, hook, None))
    assert by_hook.model.conditions.W0 == pytest.approx(W0, rel=1e-12)
    np.testing.assert_allclose(by_hook.trajectory.q, by_wob.trajectory.q, rtol=1e-9, atol=1e-12)
    series = by_hook.trajectory.axial
    np.testing.assert_allclose(series["hook_load"], W_s - series["wob_set_point"], rtol=1e-12)
    assert series["wob_set_point"][-1] == pytest.approx(230e3, rel=1e-12)
    assert np.max(np.abs(by_hook.trajectory.q - held.trajectory.q)) > 1e-6


# Tagging bottom ----------------------------------------------------------------------------------
def test_released_from_rest_the_bit_tags_bottom_and_drills_at_the_scheduled_weight() -> None:
    """The benchmark from rest 1 mm above the rock, the weight released from 0 to 192 kN over
    2 s: no weight on bit until the bit reaches the rock, every step certified, and over the
    window the axial balance of the steady state, W = <W_b> + D <U_b'> (+ M dU_b'/T), with the
    ROP and efficiency of the steady run."""
    release = AxialSchedule("weight_on_bit", (0.0, 2.0), (0.0, W0))
    tagged = _solve("benchmark", 300.0, axial=release, tag_height=1e-3, from_rest=True)
    steady = _solve("benchmark", 300.0)
    assert tagged.counters.uncertified_steps == 0 and tagged.status.value == "ok"
    trajectory = tagged.trajectory
    above = trajectory.bit_position < 1e-3  # (U_b(0) = 0: the rock's top 1 mm below)
    assert above[0] and not above[-1]
    first = int(np.argmin(above))  # the first record on the rock
    assert np.all(trajectory.wob[:first] == 0.0) and trajectory.wob[first:].max() > 0.5 * W0
    assert np.all(trajectory.depth_of_cut[1:first] < 0.0)  # (none recorded at t = 0)
    for run in (tagged, steady):  # the steady state's balance, to round-off
        assert _axial_balance(run) == pytest.approx(W0, rel=1e-9)
    _agrees(tagged, steady)


@pytest.mark.slow  # (~25 s, mostly compiling; the fast tests of the feature stay)
def test_from_rest_on_a_pi_drive_the_bit_tags_bottom_the_drive_reaches_its_set_point() -> None:
    """The benchmark at rest 1 mm above the rock on a PI drive, the weight released over 2 s:
    the drive spins up and holds its set-point (its lag behind the set-point's angle bounded:
    the mean speed over the run's second half within 1 % through the stick-slip),
    the bit drills, every step is certified, and the discrete work balance closes to 1e-9 of the
    work put in over the start-up, the tagging and the drilling (docs/theory.md §4.2)."""
    release = AxialSchedule("weight_on_bit", (0.0, 2.0), (0.0, W0))
    drive = PIDrive(J_td=500.0, k_p=2000.0, k_i=1e4)
    problem = ds.Problem(
        "benchmark",
        axial=release,
        tag_height=1e-3,
        from_rest=True,
        drive=drive,
        stop=ds.StoppingRule(duration=60.0),
    )
    result = ds.solve(problem)
    assert result.counters.uncertified_steps == 0 and result.rop > 0.0
    tr = result.trajectory
    speed = drive_series(result.model, tr.t, tr.q, tr.u)["top_drive_speed"]
    assert speed[0] == 0.0
    Omega0 = result.model.conditions.Omega0
    window = tr.t >= 30.0  # the run's second half
    lag = Omega0 * tr.t[window] - tr.q[window, -1]  # behind the set-point's angle [rad]
    T = tr.t[window][-1] - tr.t[window][0]
    mean_speed = Omega0 - (lag[-1] - lag[0]) / T
    # the integral action holds the lag within the stick-slip's swing (k_i^-1 of the torque's):
    # the mean speed is the set-point's to within that swing over T
    assert abs(mean_speed - Omega0) <= (lag.max() - lag.min()) / T < 0.01 * Omega0
    model = problem.build()
    integrator = Integrator(
        model, nominal_solution(model), *rest_state(model), SolverSettings(work_integrals=True)
    )
    imbalance, work = energy_balance(integrator, 20.0)
    work_in = work["weight"] + work["drive"]
    assert work_in > 0.0 and work["cutting"] < 0.0
    assert abs(imbalance) <= 1e-9 * work_in


@pytest.mark.parametrize("c_line", [0.0, 5e4])
def test_a_rig_lowered_by_its_block_tags_bottom_and_drills_at_the_block_speed(
    c_line: float,
) -> None:
    """The rig hanging from its drill line (with and without the line's dashpot) turning off
    bottom 5 mm above the rock, the block lowered at the rig's steady ROP: the weight on bit
    builds up until the bit drills at the block's speed (the line's stretch stays bounded), the
    hook load falls by that weight."""
    V = _solve(RIG, 1.0).nominal.V0  # (its steady ROP at its W0)
    lower = AxialSchedule("block_speed", (0.0, 1.0), (0.0, V), c_line=c_line)
    result = _solve(RIG, 200.0, axial=lower, tag_height=5e-3)
    assert result.counters.uncertified_steps == 0
    assert result.rop == pytest.approx(V, rel=0.02)
    series = result.trajectory.axial
    W_s = result.model.buoyed_weight
    assert series["hook_load"][0] == pytest.approx(W_s, rel=1e-12)
    window = result.trajectory.t >= result.measures.t_start
    assert np.mean(series["hook_load"][window]) == pytest.approx(
        W_s - result.measures.mean_wob, rel=0.02
    )


# Work and energy -------------------------------------------------------------------------------
@pytest.mark.parametrize("model", ["benchmark", RIG])
def test_discrete_work_balance_closes_with_a_time_varying_axial_force(model: str) -> None:
    """The kernel's work of the applied channel a(t_M) f_a . u_bar dt is the scheme's: the work
    balance of docs/theory.md §4.2 closes to 1e-9 of the work put in through a ramp of the weight
    on bit (the benchmark) and through a drill line, spring and dashpot, lowered at a varying
    speed (the rig)."""
    if model == "benchmark":
        schedule = AxialSchedule("weight_on_bit", (0.0, 3.0, 6.0), (W0, 120e3, 230e3))
        built = ds.Problem(model, axial=schedule).build()
    else:
        schedule = AxialSchedule("block_speed", (0.0, 3.0, 6.0), (0.0, 4e-3, 1e-3), c_line=5e4)
        built = ds.Problem(model, axial=schedule).build_rig().model
    nominal = nominal_solution(built)
    integrator = Integrator(
        built, nominal, *initial_state(built, nominal), SolverSettings(work_integrals=True)
    )
    imbalance, work = energy_balance(integrator, 8.0)
    work_in = abs(work["weight"]) + work["drive"]
    assert work_in > 0 and abs(imbalance) <= 1e-9 * work_in


# Bad schedules ---------------------------------------------------------------------------------
def test_bad_axial_schedules_are_refused_naming_the_entry() -> None:
    W_s = as_rig_setup(RIG).W_s
    cases = [
        (
            dict(model="benchmark", axial=AxialSchedule("hook_load", (0.0, 1.0), (1e5, 2e5))),
            "hook_load is invalid for the lumped 'benchmark' model",
        ),
        (
            dict(model="benchmark", axial=AxialSchedule("block_speed", (0.0,), (1e-3,))),
            "block_speed is invalid for the lumped 'benchmark' model",
        ),
        (
            dict(model=RIG, axial=AxialSchedule("weight_on_bit", (0.0, 1.0), (W0, 2 * W_s))),
            "axial schedule of weight_on_bit, entry 2: value",
        ),
        (
            dict(model=RIG, axial=AxialSchedule("weight_on_bit", (0.0,), (2 * W_s,))),
            "axial schedule of weight_on_bit, entry 1: value",
        ),
        (
            dict(model=RIG, axial=AxialSchedule("hook_load", (0.0, 1.0), (W_s - W0, 2 * W_s))),
            "axial schedule of hook_load, entry 2: value",
        ),
        (
            dict(
                model="benchmark",
                tag_height=1e-3,
                axial=AxialSchedule("weight_on_bit", (0.0, 1.0), (1e5, W0)),
            ),
            "axial schedule of weight_on_bit, entry 1: value 100000 N is invalid",
        ),
        (
            dict(
                model=RIG,
                tag_height=1e-3,
                axial=AxialSchedule("block_speed", (0.0, 1.0, 2.0), (0.0, 1e-3, -1e-3)),
            ),
            "axial schedule of block_speed, entry 3: value -0.001 m/s is invalid",
        ),
    ]
    for keywords, message in cases:
        with pytest.raises(InputError, match=re.escape(message)):
            problem = ds.Problem(stop=ds.StoppingRule(duration=1.0), **keywords)  # type: ignore[arg-type]
            problem.build_rig() if keywords["model"] == RIG else problem.build()
    with pytest.raises(InputError, match=re.escape("c_line = -1.0 N s/m is invalid")):
        AxialSchedule("block_speed", (0.0,), (0.0,), c_line=-1.0)
    with pytest.raises(InputError, match=re.escape("entry 2: value -1 N is invalid")):
        AxialSchedule("weight_on_bit", (0.0, 1.0), (W0, -1.0))
    with pytest.raises(InputError, match=re.escape("tag_height = -0.001 m is invalid")):
        ds.Problem("benchmark", tag_height=-1e-3, stop=ds.StoppingRule(duration=1.0))
    with pytest.raises(InputError, match=r"tag_height: .* off_bottom"):
        ds.Problem("benchmark", tag_height=0.0, off_bottom=True, stop=ds.StoppingRule(duration=1))
    model = ds.build_model("benchmark")
    step = AxialSchedule("weight_on_bit", (0.0, 1.0), (W0, 150e3))
    with pytest.raises(InputError, match="already has an axial set-point"):
        attach_axial(attach_axial(model, step), step)


def test_rest_state_of_a_run_that_tags_bottom_hangs_above_the_rock() -> None:
    """From rest the bit of a model that tags bottom hangs in the lifted model's equilibrium
    (nothing moves) and its history lies above the rock: no cut, no bounce, no miss counted."""
    problem = ds.Problem("benchmark", tag_height=2e-3, from_rest=True, stop=ds.StoppingRule(1.0))
    model = problem.build()
    assert model.on_bottom and model.tag_height == 2e-3 and model.held_wob == 0.0
    q0, u0 = rest_state(model)
    assert np.all(u0 == 0.0) and q0[0] == 0.0
    result = ds.solve(problem)
    assert result.counters.bouncing_steps == 0 and result.counters.history_misses == 0
    assert np.all(result.trajectory.wob == 0.0)
    assert np.all(result.trajectory.bit_position == 0.0)  # (no weight released: it hangs)
    assert dataclasses.replace(model, tag_height=None).held_wob == W0
    assert isinstance(result.trajectory, Trajectory)
