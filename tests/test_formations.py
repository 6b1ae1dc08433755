"""Formation layers (docs/theory.md §4.9, docs/schedules.md): the rock switches where the bit's
own penetration crosses an interface; each layer drills as a run in that rock alone; the layers'
input is checked."""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest

import drillstring as ds
from drillstring.errors import InputError
from drillstring.laws.cutting import RING_HEAD, RING_SIZE
from drillstring.numerics import kernel
from drillstring.numerics.integrator import Integrator, SolverSettings, default_dt
from drillstring.numerics.nominal import initial_state, nominal_solution
from drillstring.physics.formations import Formation, resolve_formations
from drillstring.physics.models import stiffest_frequency
from drillstring.physics.parameters import load_parameters
from drillstring.physics.schedule import Schedule
from drillstring.physics.schedule_file import parse_schedule
from test_schedule import settled_after

BASE = load_parameters()
#: two rocks of 1.5 and 2 times the paper's intrinsic specific energy epsilon (both cutting
#: constants), the second with a 5 % higher wearflat contact stress
SOFT = {"a_eps_zeta": 1.5 * BASE.a_eps_zeta, "eps_a2": 1.5 * BASE.eps_a2}
HARD = {"a_eps_zeta": 2.0 * BASE.a_eps_zeta, "eps_a2": 2.0 * BASE.eps_a2}
#: the speed of the runs through both rocks: periodic stick-slip in each, reached within about
#: 70 s and kept (a 600 s run gives the averages of the automatic stop within its intervals)
OMEGA0 = 100 * ds.RPM


def _two_rocks(top: float) -> Schedule:
    return Schedule(
        formations=(Formation(name="soft", **SOFT), Formation(name="hard", top=top, **HARD))
    )


@pytest.mark.slow  # (~25 s, mostly compiling; the fast tests of the feature stay)
def test_each_formation_drills_as_a_run_in_that_rock_alone() -> None:
    """Soft rock then a hard one at 100 RPM: each stretch, analysed like a run of its own (up
    to the crossing, and from it to the end), gives the ROP and efficiency of the run in that
    rock alone within its 95 % intervals."""
    dt = default_dt(
        ds.Problem("benchmark", ds.Scenario(Omega0=OMEGA0), schedule=_two_rocks(1.0)).build()
    )
    soft = ds.simulate("benchmark", Omega0=OMEGA0, params=SOFT, dt=dt)  # (the same step)
    hard = ds.simulate("benchmark", Omega0=OMEGA0, params=HARD, dt=dt)
    assert soft.ok and hard.ok and soft.measures.settled and hard.measures.settled
    assert hard.rop < 0.85 * soft.rop  # (a rock that makes a difference)
    s, h = soft.measures, hard.measures
    reach = 2.0 * s.t_end + 10.0  # the crossing's time: its window settled before it
    top = soft.rop * reach
    duration = 2.0 * (reach + h.t_end + 10.0)
    result = ds.simulate("benchmark", Omega0=OMEGA0, schedule=_two_rocks(top), duration=duration)
    assert result.ok, result.status
    assert result.dt == dt
    operation = result.operation
    assert operation is not None
    (crossing,) = operation.crossings
    assert (crossing.left, crossing.entered) == ("soft", "hard")
    assert crossing.depth >= top and 0.9 * reach < crossing.t < 1.1 * reach
    before = settled_after(result, 0.0, crossing.t)
    after = settled_after(result, crossing.t, result.duration)
    assert before.settled and after.settled and after.t_start > crossing.t + h.t_start
    for measured, alone in ((before, s), (after, h)):
        assert abs(measured.rop - alone.rop) <= alone.rop_ci
        assert abs(measured.efficiency - alone.efficiency) <= alone.efficiency_ci
    phases = operation.of_kind("formation")
    assert [(p.label, p.t_start, p.t_end) for p in phases] == [
        ("soft", 0.0, crossing.t),
        ("hard", crossing.t, result.duration),
    ]


def test_the_bit_crosses_at_its_own_penetration_and_the_rock_switches_there() -> None:
    """Recording every step: the depth at the crossing is the start depth plus the integral of
    the bit's axial speed (the trapezoidal rule of the midpoint scheme, exact to round-off), it
    lies past the interface while the step before did not, and the cutting force per depth of
    cut is the soft rock's n a eps zeta up to the crossing and the hard one's after it."""
    top = 0.02
    schedule = Schedule(formations=_two_rocks(100.0 + top).formations, bit_depth=100.0)
    dt = default_dt(ds.Problem("benchmark", schedule=schedule).build())
    result = ds.simulate(
        "benchmark", schedule=schedule, duration=15.0, settings=SolverSettings(record_interval=dt)
    )
    assert result.ok, result.status
    trajectory = result.trajectory
    t = trajectory.t
    assert np.allclose(np.diff(t), result.dt, rtol=1e-6)  # one record per step
    assert result.operation is not None
    (crossing,) = result.operation.crossings
    k = int(np.flatnonzero(t == crossing.t)[0])
    speed = trajectory.bit_axial_speed
    integral = float(np.sum(0.5 * (speed[1 : k + 1] + speed[:k]) * np.diff(t[: k + 1])))
    assert crossing.depth == pytest.approx(100.0 + integral, rel=0.0, abs=1e-12 * 100.0)
    depth = result.bit_depth
    assert depth[k] == crossing.depth and depth[k] >= 100.0 + top > depth[k - 1]
    assert 0.0 <= depth[0] - 100.0 < 1e-15
    cut = trajectory.records[:, trajectory.channels.W_c]
    d_n = trajectory.depth_of_cut
    cutting = d_n > 1e-7
    ratio = cut[cutting] / d_n[cutting]
    rows = np.flatnonzero(cutting)
    soft_k, hard_k = BASE.n * SOFT["a_eps_zeta"], BASE.n * HARD["a_eps_zeta"]
    np.testing.assert_allclose(ratio[rows <= k], soft_k, rtol=1e-12)  # the steps up to it
    np.testing.assert_allclose(ratio[rows > k], hard_k, rtol=1e-12)  # the steps after it


def test_formations_use_the_kernel_compiled_for_one_rock() -> None:
    """A run through two rocks adds no compiled specialisation of the kernel to that of the
    same model in one rock (the layer's bounds are always a pair of floats): a fresh machine
    compiles the kernel once for both."""
    ds.simulate("benchmark", duration=0.5)
    compiled = len(kernel.advance.signatures)
    result = ds.simulate("benchmark", schedule=_two_rocks(1e-4), duration=0.5)
    assert result.operation is not None and len(result.operation.crossings) == 1
    assert len(kernel.advance.signatures) == compiled


def test_formations_are_resolved_and_checked() -> None:
    """A lumped model takes the parameter set's constants; a rig its [bit] keys with the bit's
    geometry (`bit_law`); bad layers are refused naming them."""
    layers = resolve_formations(
        (Formation(name="a", top=-5.0), Formation(name="b", top=1.0, W_f=2e5)), BASE, 0.0
    )
    assert layers.tops == (-math.inf, 1.0) and layers.start == 0
    assert layers.parameters[1].W_f == 2e5 and layers.parameters[1].a_eps_zeta == BASE.a_eps_zeta
    assert layers.parameters[0] == BASE
    rig = ds.Problem(
        "vertical_3000m",
        schedule=Schedule(
            formations=(Formation(name="shale"), Formation(name="sand", top=3000.1, epsilon=4e8))
        ),
    ).build_rig()
    formations = rig.model.formations
    bit = rig.structure.rig.bit
    assert formations is not None and formations.bit_depth == rig.structure.rig.length
    assert formations.parameters[1].a_eps_zeta == pytest.approx(bit.radius * 4e8 * bit.zeta)
    assert formations.parameters[1].eps_a2 == pytest.approx(4e8 * bit.radius**2)
    assert formations.parameters[1].W_f == formations.parameters[0].W_f
    for layers, message in [
        ((Formation(), Formation(top=2.0), Formation(top=1.0)), r"formation\[2\]\.top = 1 m"),
        ((Formation(), Formation()), r"formation\[1\]: missing its top"),
        ((Formation(top=3.0),), r"formation\[0\]\.top = 3 m is invalid: the bit starts at 0 m"),
        ((Formation(), Formation(top=1.0, epsilon=3e8)), r"formation\[1\]\.epsilon is invalid"),
    ]:
        with pytest.raises(InputError, match=message):
            resolve_formations(layers, BASE, 0.0)
    with pytest.raises(InputError, match="not both"):
        Formation(epsilon=3e8, W_f=1e5)
    with pytest.raises(InputError, match=r"formation 'x'\.sigma = 1\.0 Pa is invalid"):
        Formation(name="x", sigma=1.0)
    with pytest.raises(InputError, match=r"formation\.W_f = -1"):
        Formation(W_f=-1.0)


def test_the_step_resolves_the_stiffest_rock_and_the_regularised_method_refuses() -> None:
    """The default step of a run through a soft and a hard rock is the hard rock's; the
    stepper holds each layer's constants and switches once the bit reaches the interface, and
    not back when it lifts above it (the rock at the hole's bottom)."""
    model = ds.Problem("benchmark", schedule=_two_rocks(0.1)).build()
    hard = ds.build_model("benchmark", params=BASE.with_values(**HARD))
    assert stiffest_frequency(model) == stiffest_frequency(hard)
    soft = ds.build_model("benchmark", params=BASE.with_values(**SOFT))
    assert stiffest_frequency(model) > stiffest_frequency(soft)
    assert model.params == soft.params  # (the layer at the start)
    dt = 1e-3
    integrator = Integrator(
        model,
        nominal_solution(model),
        *initial_state(model, nominal_solution(model)),
        SolverSettings(dt=dt),
    )
    rocks = integrator.rocks
    for layer, p in enumerate((soft.params, hard.params)):
        assert rocks.settings[layer].k_cut == p.k_cut and rocks.settings[layer].W_f == p.W_f
        assert rocks.settings[layer].k_torque == p.k_torque
        assert rocks.laws[layer].inv_scale[0] == 1.0 / (p.W_f * dt)
    assert rocks.bounds == (-math.inf, rocks.interfaces[1])
    for U_b, layer in ((rocks.interfaces[1] - 1e-9, 0), (rocks.interfaces[1], 1), (0.0, 1)):
        ring = np.zeros(RING_SIZE, dtype=np.int64)
        ring[RING_HEAD] = 1  # (the newest sample: U_b)
        history = kernel.History(np.zeros(4), np.array([U_b, 0.0, 0.0, 0.0]), ring)
        assert rocks.follow(1.0, history)[0] is rocks.settings[layer]  # (lifted back: kept)
    assert len(rocks.crossings) == 1 and rocks.bounds == (-math.inf, math.inf)
    with pytest.raises(InputError, match="regularised method does not switch the rock"):
        ds.simulate("benchmark", schedule=_two_rocks(0.1), duration=1.0, method="regularised")


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[[formation]]\nW_f = -1", r"formation\[0\]\.W_f = -1 is invalid: must be > 0 N"),
        ('[[formation]]\nepsilon = "1 kPa"', r"formation\[0\]\.epsilon = '1 kPa' is invalid"),
        ("[[formation]]\nepsilon = 3e8\nW_f = 1e5", r"formation\[0\]: give its rock either"),
        ("[[formation]]\nthickness = 1", r"formation\[0\]\.thickness needs the layer's top"),
        (
            "[[formation]]\ntop = 0\nthickness = 1\n[[formation]]\ntop = 3",
            r"formation\[1\]: its top is given twice",
        ),
        ("[[formation]]\ntopp = 1", r"formation\[0\]: unknown key 'topp' \(did you mean 'top'"),
    ],
)
def test_bad_formation_tables_are_refused_naming_the_layer(text: str, message: str) -> None:
    with pytest.raises(InputError, match=message):
        parse_schedule(tomllib.loads(text))


def test_a_thickness_sets_the_next_top() -> None:
    schedule = parse_schedule(
        tomllib.loads('[[formation]]\ntop = "10 ft"\nthickness = "0.5 m"\n[[formation]]\nW_f = 1e5')
    )
    assert [layer.top for layer in schedule.formations] == pytest.approx([3.048, 3.548])
