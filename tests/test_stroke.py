"""The AST's stroke limits and preload: the stop law with Newton's impact law (docs/rigs.md,
docs/theory.md §4)."""

from __future__ import annotations

import copy
import dataclasses
import math
import re
from importlib import resources

import numpy as np
import pytest

import drillstring as ds
from drillstring.errors import InputError
from drillstring.numerics import kernel
from drillstring.numerics.integrator import Integrator, SolverSettings
from drillstring.numerics.nominal import NominalSolution, initial_state, nominal_solution
from drillstring.numerics.reference import interpreted
from drillstring.physics import string_model as sm
from drillstring.physics.conditions import Scenario
from drillstring.physics.discretisation import Discretisation
from drillstring.physics.models import Model, StopLaw
from drillstring.physics.parameters import load_parameters
from drillstring.physics.rig import load_rig
from physics_support import nominal_residual

#: the stroke limits of these tests [m]: the tool's free nominal travel is about 0.38 m
CLOSED = 0.01


def _rig_model(elements: int = 2, **tool: float) -> Model:
    """The deviated example with the paper's lead angle (45 deg, whatever the example's default)
    and the AST's stroke and preload ``tool`` (coarse: fast tests), without the tubulars'
    Kelvin-Voigt damping (docs/rigs.md §2): its coarse string then stick-slips, which these tests
    run the stops through."""
    rig = load_rig("deviated_ast")
    assert rig.ast is not None
    tool = {"lead_angle": 45.0, **tool}
    rig = dataclasses.replace(rig, ast=dataclasses.replace(rig.ast, **tool), stiffness_damping=0.0)
    return sm.build(rig, Discretisation(elements_per_section=elements)).model


def _integrator(model: Model, settings: SolverSettings | None = None) -> Integrator:
    nominal = nominal_solution(model)
    return Integrator(model, nominal, *initial_state(model, nominal), settings or SolverSettings())


def _travel(model: Model, integrator: Integrator, records: np.ndarray) -> np.ndarray:
    ch = integrator.channels
    travel: np.ndarray = records[:, ch.q : ch.q + model.n_dof] @ model.W[:, -1]
    return travel


def _stop_force(model: Model, integrator: Integrator, records: np.ndarray) -> np.ndarray:
    column: np.ndarray = records[:, integrator.channels.lam + model.n_laws - 1]
    return column


# One impact --------------------------------------------------------------------------------------
def _two_bodies(restitution: float) -> tuple[Model, NominalSolution]:
    """Two free bodies q = [U_a, U_b] plus the bit angle, the stop law on x = U_a - U_b
    (closed stop at -CLOSED) and nothing else: no springs, damping or weight, and the bit off
    bottom (the delay history lies 1 m below it), so neither cutting nor wearflat acts."""
    params = load_parameters()
    conditions = Scenario()
    W = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
    model = Model(
        name="two-bodies",
        dof_names=("U_a", "U_b", "Phi_b"),
        M=np.diag([300.0, 500.0, 2.0]),
        K=np.zeros((3, 3)),
        C=np.zeros((3, 3)),
        f0=np.zeros(3),
        drive_velocity=np.zeros(3),
        axial_pattern=np.array([1.0, 1.0, 0.0]),
        W=W,
        law_names=("lambda_ba", "lambda_bt", "lambda_s"),
        disc_bounds=np.zeros(0),
        params=params,
        conditions=conditions,
        stop=StopLaw(closed=-CLOSED, open=math.inf, restitution=restitution, preload=0.0),
    )
    nominal = NominalSolution(
        V0=0.0,
        depth_of_cut=0.0,
        delay=params.blade_delay(conditions.Omega0),
        lam=np.zeros(3),
        q_offset=np.array([0.0, 1.0, 0.0]),
        velocity=np.zeros(3),
        W_c=0.0,
        T_c=0.0,
    )
    return model, nominal


@pytest.mark.parametrize("restitution", [0.0, 0.5, 1.0])
def test_impact_loses_one_minus_e_squared_of_the_relative_kinetic_energy(restitution) -> None:
    model, nominal = _two_bodies(restitution)
    dt = 1e-4
    closing = -0.8  # x' = U_a' - U_b' [m/s] (the rock is 1 m below the bit)
    u0 = np.array([0.3, 1.1, 0.0])
    # the gap at the first midpoint is -dt |x'| / 4: the stop acts in the first step only
    q0 = np.array([-CLOSED + 0.25 * dt * abs(closing), 0.0, 0.0])
    integrator = Integrator(model, nominal, q0, u0, SolverSettings(dt=dt, work_integrals=True))
    integrator.advance(dt)
    gamma = model.W[:, -1] @ integrator.u
    assert gamma == pytest.approx(-restitution * closing, rel=1e-12, abs=1e-15)
    G_ss = model.W[:, -1] @ np.linalg.solve(model.M, model.W[:, -1])
    lost = model.kinetic_energy(u0) - model.kinetic_energy(integrator.u)
    relative = 0.5 * closing**2 / G_ss  # kinetic energy of the relative (impact normal) motion
    assert lost == pytest.approx((1.0 - restitution**2) * relative, rel=1e-12, abs=1e-12)
    # the law's exact discrete work is that loss; nothing else did work
    work = {
        key: integrator.state.integrals[col - integrator.channels.cum]
        for key, col in integrator.channels.cum_work.items()
    }
    assert work["laws"] == pytest.approx(-lost, rel=1e-12, abs=1e-12)
    assert all(value == 0.0 for key, value in work.items() if key != "laws")
    assert integrator.counters.uncertified_steps == 0
    # the common motion is untouched: momentum is conserved by the internal impulse
    assert model.M[0, 0] * integrator.u[0] + model.M[1, 1] * integrator.u[1] == pytest.approx(
        300.0 * 0.3 + 500.0 * 1.1, rel=1e-14
    )


# Preload -----------------------------------------------------------------------------------------
def test_preloaded_tool_stays_closed_and_its_stop_carries_the_load_difference() -> None:
    """A preload above every load across the tool keeps it on its closed stop, to round-off,
    through stick-slip; the stop force is the preload minus the load: another preload shifts it
    by the difference of the preloads."""
    free = nominal_solution(_rig_model())
    held = [_rig_model(stroke_closed=CLOSED, preload=preload) for preload in (1.5e6, 3e6)]
    K_b = 1522.5e3
    runs = []
    for model in held:
        nominal = nominal_solution(model)
        assert np.abs(nominal_residual(model, nominal)).max() <= 1e-9 * 3e6
        load = K_b * float(model.W[:, -1] @ free.q_offset)  # across the tool: K_b x, free
        assert model.stop is not None
        assert nominal.lam[-1] == pytest.approx(model.stop.preload - K_b * CLOSED - load, rel=1e-9)
        integrator = _integrator(model)
        records = integrator.advance(8.0, record_every=2)
        travel = _travel(model, integrator, records)
        assert np.abs(travel + CLOSED).max() <= 1e-14
        assert integrator.counters.uncertified_steps == 0
        runs.append((integrator, records))
    (a, first), (b, second) = runs
    assert first[-1, a.channels.cum_stick] > 0.05  # the run holds sticks [s]
    # over the first second (later, stick-slip amplifies the round-off of the two runs' different
    # stop forces into different trajectories)
    window = round(1.0 / (2 * a.dt))
    difference = _stop_force(held[1], b, second) - _stop_force(held[0], a, first)
    assert difference[:window] == pytest.approx(np.full(window, 1.5e6), rel=1e-9)


def test_tool_below_its_load_opens_to_the_spring_equilibrium() -> None:
    """Preload F_p below the load L across the tool: open at x = (L - F_p) / K_b with no stop
    force in the nominal state, and off the stop in the run."""
    free = nominal_solution(_rig_model())
    model = _rig_model(stroke_closed=CLOSED, preload=200e3)
    nominal = nominal_solution(model)
    x_free = float(model.W[:, -1] @ free.q_offset)
    assert float(model.W[:, -1] @ nominal.q_offset) == pytest.approx(
        x_free - 200e3 / 1522.5e3, rel=1e-9
    )
    assert nominal.lam[-1] == 0.0
    integrator = _integrator(model)
    records = integrator.advance(2.0, record_every=10)
    assert _travel(model, integrator, records).min() > -CLOSED + 0.05


# Impacts in the whole model ----------------------------------------------------------------------
def _discrete_energy(model: Model, dt: float, t: float, q: np.ndarray, u: np.ndarray) -> float:
    """Energy the midpoint scheme balances exactly (docs/theory.md §4.2)."""
    return float(
        model.kinetic_energy(u)
        - 0.125 * dt**2 * u @ model.K @ u
        + model.elastic_energy(np.asarray(t), q)
    )


def test_work_energy_balance_and_certificate_with_impacts_and_stick_slip() -> None:
    """Stops on both sides (the open one below the nominal travel of 0.18 m, e = 0.5) and a
    preload: the exact discrete work of every term, the stop's impacts included, closes the
    scheme's energy balance to 1e-9 of the work put in (the tolerance of the models without
    stops), with 0 uncertified steps through stick-slip; the kernel's stop counters
    (`Integrator.counters`: contacts, steps on a stop) equal what the records show."""
    model = _rig_model(stroke_closed=CLOSED, stroke_open=0.1, preload=300e3, restitution=0.5)
    integrator = _integrator(model, SolverSettings(work_integrals=True))
    integrator.advance(2.0)
    before = _discrete_energy(model, integrator.dt, integrator.t, integrator.q, integrator.u)
    acc = integrator.state.integrals.copy()
    counters = {key: getattr(integrator.counters, key) for key in ("stop_contacts", "stop_steps")}
    before_stop = integrator.lam[-1]
    records = integrator.advance(6.0, record_every=1)
    after = _discrete_energy(model, integrator.dt, integrator.t, integrator.q, integrator.u)
    ch = integrator.channels
    work = {
        key: integrator.state.integrals[col - ch.cum] - acc[col - ch.cum]
        for key, col in ch.cum_work.items()
    }
    work_in = work["weight"] + work["drive"]
    assert work_in > 0 and work["laws"] < 0
    assert abs(after - before - sum(work.values())) <= 1e-9 * work_in
    stop = _stop_force(model, integrator, records)
    impacts = np.count_nonzero((stop[1:] != 0.0) & (stop[:-1] == 0.0))
    assert impacts >= 3  # the tool hits its open stop again and again
    # the kernel's stop counters over these steps: the records' contacts and steps on a stop
    counted = {key: getattr(integrator.counters, key) - counters[key] for key in counters}
    first = int(stop[0] != 0.0 and before_stop == 0.0)
    assert counted == {"stop_contacts": impacts + first, "stop_steps": np.count_nonzero(stop)}
    travel = _travel(model, integrator, records)
    assert travel.max() <= 0.1 + 1e-3  # Moreau's velocity-level law: a drift of O(dt)
    assert integrator.counters.uncertified_steps == 0
    assert integrator.counters.max_residual <= 1e-12
    assert records[-1, ch.cum_stick] - acc[kernel.A_STICK] > 0.1  # sticks [s]


# Reduction, the interpreted kernel, input ---------------------------------------------------------
def test_unlimited_stroke_and_zero_preload_are_the_tool_without_stops() -> None:
    plain = _rig_model()
    parsed = _rig_model(restitution=0.7)  # a restitution alone adds no stop
    assert plain.stop is None and parsed.stop is None
    assert parsed.n_laws == plain.n_laws
    a, b = _integrator(plain), _integrator(parsed)
    assert np.array_equal(a.advance(1.0), b.advance(1.0))


def test_python_method_follows_the_kernel_with_stops_active() -> None:
    """Impacts on the open stop and the tool resting on its closed one: the interpreted kernel
    gives the compiled kernel's records to round-off (the test pattern of the other laws)."""
    for tool in (
        dict(stroke_closed=CLOSED, stroke_open=0.1, preload=300e3, restitution=0.5),
        dict(stroke_closed=CLOSED, preload=1.5e6),
    ):
        model = _rig_model(elements=1, **tool)
        compiled = _integrator(model, SolverSettings(work_integrals=True))
        compiled.advance(1.0)
        python = object.__new__(interpreted().Integrator)  # the same state, copied
        python.__dict__.update(copy.deepcopy(vars(compiled)))
        steps = 600
        rows = python.advance(steps * python.dt, record_every=1)
        reference = compiled.advance(steps * compiled.dt, record_every=1)
        assert np.count_nonzero(_stop_force(model, compiled, reference)) > 0
        scale = np.maximum(np.abs(reference), 1e-300)
        assert np.max(np.abs(rows - reference) / scale) <= 1e-12
        assert python.counters == compiled.counters


@pytest.mark.parametrize(
    "values, message",
    [
        ({"stroke_closed": 0.0}, r"bha\[\d\]\.stroke_closed = 0\.0 is invalid: must be > 0"),
        ({"stroke_open": "-2 in"}, r"bha\[\d\]\.stroke_open = '-2 in' is invalid: must be > 0"),
        (
            {"stroke_closed": 0.01, "preload": -5.0},
            r"bha\[\d\]\.preload = -5\.0 is invalid: must be >= 0",
        ),
        ({"restitution": 1.5}, r"bha\[\d\]\.restitution = 1\.5 is invalid: must be <= 1"),
        ({"preload": "20 kN"}, r"a preload needs the closed stop"),
    ],
)
def test_bad_stroke_preload_restitution_give_input_error_and_exit_2(
    values, message, tmp_path, capsys
) -> None:
    from drillstring.cli.main import main

    text = resources.files("drillstring.physics").joinpath("data/rigs/deviated_ast.toml")
    document = text.read_text()
    lines = "".join(f"{key} = {value!r}\n".replace("'", '"') for key, value in values.items())
    document = document.replace("lower_inertia = 1.0\n", "lower_inertia = 1.0\n" + lines, 1)
    path = tmp_path / "bad.toml"
    path.write_text(document)
    with pytest.raises(InputError, match=message):
        load_rig(path)
    assert main(["rig", "show", str(path)]) == 2
    assert re.search(message, capsys.readouterr().err)


def test_regularised_method_refuses_stroke_limits() -> None:
    model = _rig_model(elements=1, stroke_closed=CLOSED)
    problem = ds.Problem(model, stop=ds.StoppingRule(duration=0.01))
    with pytest.raises(InputError, match="the regularised method has no impact law"):
        ds.solve(problem, "regularised", settings=SolverSettings())


def test_linear_stability_refuses_a_tool_resting_on_its_stop_and_takes_an_open_one() -> None:
    """On its stop at the nominal state the AST is a unilateral constraint the linearisation does
    not cover (refused, naming the stop force); open at the nominal state, away from its stops,
    it linearises like the tool without stops."""
    from drillstring.stability.linearise import linearise

    with pytest.raises(InputError, match=r"rests on a stop at the nominal state"):
        linearise(_rig_model(stroke_closed=CLOSED, preload=1.5e6))
    free = linearise(_rig_model())
    wide = linearise(_rig_model(stroke_closed=10.0, stroke_open=10.0))
    assert np.array_equal(wide.K, free.K) and np.array_equal(wide.C, free.C)
