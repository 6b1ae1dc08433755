"""What is to be solved, apart from how: a `Problem` (model, scenario, parameters, initial
state, `StoppingRule`), solved by `drillstring.simulation.runner.solve` with a method of
`drillstring.simulation.methods.METHODS`."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np

from drillstring.errors import InputError, as_float, require
from drillstring.numerics.nominal import (
    INITIAL_PERTURBATION,
    NominalSolution,
    initial_state,
    rest_state,
)
from drillstring.physics.axial import attach_axial, require_within_weight
from drillstring.physics.conditions import RPM, Scenario
from drillstring.physics.controllers import CONTROLLED, IDEAL, TopDrive
from drillstring.physics.formations import resolve_formations
from drillstring.physics.hoisting import AxialSchedule
from drillstring.physics.models import MODELS, Model, lifted, require_tag_height, tagging
from drillstring.physics.parameters import Parameters, resolve_parameters, with_design
from drillstring.physics.rig import Rig
from drillstring.physics.schedule import Schedule
from drillstring.physics.schedule_file import load_schedule
from drillstring.physics.string_model import RigModel
from drillstring.physics.top_drive import attach, lumped_context, resolve, rig_context
from drillstring.simulation.rigs import RigSetup, as_rig_setup
from drillstring.simulation.statistics import Accuracy

#: automatic stop: check after CHUNK seconds and then every max(CHUNK, CHUNK_GROWTH t), give up
#: after MAX_DURATION [s] (the Fig. 11 AST point at Theta = 0 settles at 4645 s: its torsional
#: amplitude grows out of the perturbation for about 2000 s; the chaotic stick-slip of soft,
#: low-lead designs at 50 RPM has ~35 s cycles and needs ~60 of them for a 0.5 % interval)
CHUNK = 20.0
CHUNK_GROWTH = 0.1
MAX_DURATION = 6000.0


@dataclass(frozen=True)
class StoppingRule:
    """When a run ends: after exactly ``duration`` [s] when given; otherwise as soon as the
    torsional limit cycle has settled (checked after `CHUNK` s and then at geometrically growing
    intervals), after at most ``max_duration`` [s].

    Parameters
    ----------
    duration
        Fixed simulated time [s], > 0: the run lasts exactly this long and is complete (its
        intervals are reported where they exist). None (default): stop once the averages of
        ROP and efficiency have settled to the tolerance of ``accuracy``.
    max_duration
        Longest simulated time of an automatic stop [s], > 0 (default `MAX_DURATION`, 6000 s);
        a run that has not settled by then has the status ``unsettled``.
    accuracy
        Tolerance of the averages (relative 95 % half-width of ROP and efficiency) and the rule
        for a user-given step (`drillstring.simulation.statistics.Accuracy`).

    Raises
    ------
    InputError
        If ``duration`` or ``max_duration`` is not a finite number > 0, or ``accuracy`` is not
        an `Accuracy`.
    """

    duration: float | None = None
    max_duration: float = MAX_DURATION
    #: tolerance of the averages, rule for a user-given dt
    accuracy: Accuracy = field(default_factory=Accuracy)

    def __post_init__(self) -> None:
        if not isinstance(self.accuracy, Accuracy):
            raise InputError(
                f"accuracy = {self.accuracy!r} is invalid: give a "
                "drillstring.simulation.statistics.Accuracy"
            )
        for name in ("duration", "max_duration"):
            value = getattr(self, name)
            if value is None and name == "duration":
                continue
            number = as_float(name, value, "s")
            require(
                math.isfinite(number) and number > 0,
                name,
                value,
                "s",
                "must be a finite number > 0",
            )
            object.__setattr__(self, name, number)

    @property
    def fixed(self) -> bool:
        """True when the run lasts exactly ``duration`` [s] instead of stopping once the
        averages have settled."""
        return self.duration is not None

    @property
    def longest(self) -> float:
        """The longest simulated time the rule allows [s]."""
        return self.duration if self.duration is not None else self.max_duration

    def next_chunk(self, t: float) -> float:
        """Simulated time to advance from ``t`` before the next check [s]: geometric chunks
        keep the repeated analysis linear in the simulated time."""
        if self.duration is not None:
            return self.duration - t
        return min(max(CHUNK, CHUNK_GROWTH * t), self.max_duration - t)


@dataclass(frozen=True)
class Problem:
    """One simulation problem (SI units), solved by `drillstring.solve`.

    Every input is checked when the problem is created; a problem compares and hashes by value.

    Parameters
    ----------
    model
        "benchmark" or "ast" (`drillstring.physics.models.MODELS`), a built `Model` (then
        ``scenario`` and ``params`` must be left out: the model holds them), or a rig
        (docs/rigs.md): a `Rig`, a `RigSetup` (discretisation, tool free or locked) or a rig
        file's path (a `Path`, a str ending in .toml or naming a file, or a built-in example);
        a rig is kept as a `RigSetup`, and ``params`` must be left out (the rig sets them).
    scenario
        The operating conditions and AST design (`Scenario`; None: the defaults, 192 kN and 80
        RPM). For a rig, None means its file's top drive; W0 [N] and Omega0 [rad/s] are the
        top drive's, lead_angle [deg] and K_b [N/m] change its AST, and inclination and Delta
        must keep their defaults (the survey and the contacts set them).
    params
        The parameter set: a `Parameters`, the path of a TOML file or a mapping of overrides
        (symbol -> SI value); None: the built-in set. Resolved to a `Parameters` on creation.
        The AST design inputs lead_angle and K_b are set in one place: the scenario's (when not
        None) replace the parameter set's; a parameter set that changes one from its built-in
        base together with a scenario giving a different value is an `InputError` naming both.
    perturbation
        Initial axial offset of the bit in units of the characteristic length L* [-] (section
        2.4), any finite number (default: the paper's).
    initial_state
        (q0, u0), the positions [m, rad] and velocities [m/s, rad/s] of the model's degrees of
        freedom, instead of the perturbed nominal state; None: the nominal state (kept as
        tuples of floats, so that problems compare and hash by value).
    stop
        When the run ends (`StoppingRule`: a fixed duration or when the averages have settled).
    ast_position
        A rig's AST position [m above the bit], inside the rig's BHA (None: as in the rig file;
        only for a rig).
    drive
        The top drive (`drillstring.physics.controllers`: `PIDrive`, `SoftSpeed`,
        `ImpedanceDrive`; docs/theory.md §4.6), or "ideal" (the speed imposed exactly, the
        paper's, also for a rig whose file has a control); None: a rig file's ``[top_drive]``
        control, else the ideal drive.
    off_bottom
        True: the bit lifted off bottom (no bit-rock interaction, the hook carries the whole
        string; docs/theory.md §4.6).
    from_rest
        True: start from rest (`drillstring.numerics.nominal.rest_state`: the string hanging in
        static equilibrium, no twist, nothing turning) instead of the perturbed steady state;
        only with the bit off bottom and without ``initial_state``.
    axial
        The axial set-point over time (`drillstring.physics.hoisting.AxialSchedule`: a weight
        on bit, a rig's hook load or its block speed; docs/theory.md §4.8), attached to the model
        by `drillstring.physics.axial.attach_axial`; None: the scenario's constant W0. On bottom
        a weight-on-bit schedule's first value is the run's W0 and a hook-load schedule's first
        value H(0) sets it to W_s - H(0) (they replace the scenario's: the run starts from the
        steady state there); off bottom, or before tagging bottom, they must start at no weight
        on bit (the hook carries the string), and a run that tags bottom drills at the
        schedule's last weight on bit (W_s - H for a hook load): its W0.
    tag_height
        The bit starts this far above the rock [m] (>= 0) and drills once it reaches it
        (docs/theory.md §4.8: `drillstring.physics.models.tagging`): the hook carries the string
        at t = 0 (the lifted model's steady state, or with ``from_rest`` its state at rest), and
        an ``axial`` schedule (a weight on bit released from 0, or a rig's block lowered) takes
        the bit down. None: the bit on the rock (or lifted, ``off_bottom``). Needs a fixed
        duration.
    schedule
        The operation (docs/schedules.md): a `drillstring.physics.schedule.Schedule` (the top
        drive's speed set-point, an axial set-point, formation layers) or a schedule file's path;
        for a rig it replaces the rig file's own [schedule] and [[formation]] part by part
        (`Schedule.over`). None: a rig file's, else none (one operating point, one rock). Its
        speed at t = 0 is the scenario's Omega0 (and a weight on bit at t = 0 its W0) where the
        scenario is left out; a scenario given must start there. Its axial set-point is the
        problem's ``axial`` (give it in one place).

    Raises
    ------
    InputError
        If an input is invalid (the message names it, its value and the valid range).
    """

    model: str | Model | Rig | RigSetup | Path = "benchmark"
    scenario: Scenario | None = None
    params: Parameters | str | Path | Mapping[str, Any] | None = None
    perturbation: float = INITIAL_PERTURBATION
    initial_state: tuple[Any, Any] | None = None
    stop: StoppingRule = field(default_factory=StoppingRule)
    ast_position: float | None = None
    drive: TopDrive | Literal["ideal"] | None = None
    off_bottom: bool = False
    from_rest: bool = False
    axial: AxialSchedule | None = None
    tag_height: float | None = None
    schedule: Schedule | str | Path | None = None

    def __post_init__(self) -> None:
        named = isinstance(self.model, str) and self.model in MODELS
        rig = None if named or isinstance(self.model, Model) else as_rig_setup(self.model)
        if isinstance(self.model, Model) and self.schedule is not None:
            raise InputError(
                "schedule: a built Model carries its drive and its rock; give schedule only with "
                "a model name or a rig"
            )
        schedule = resolve_schedule(self.schedule, rig)
        object.__setattr__(self, "schedule", schedule)
        if schedule is not None and schedule.axial is not None:
            if self.axial is not None and self.axial != schedule.axial:
                raise InputError(
                    "axial is given twice: as axial and in the schedule; give the axial "
                    "set-point in one place"
                )
            object.__setattr__(self, "axial", schedule.axial)
        if rig is not None:
            if self.params is not None:
                raise InputError(
                    "params is invalid with a rig: the rig file sets the string, the bit and "
                    "the tool (its lumped reduction is equivalent_parameters(rig))"
                )
            object.__setattr__(self, "model", rig)
            if self.scenario is None:
                object.__setattr__(self, "scenario", starting_point(rig.scenario(), schedule))
        elif self.ast_position is not None:
            raise InputError(
                f"ast_position = {self.ast_position!r} is invalid: only a rig's AST has a "
                "position (give a rig as the model)"
            )
        if isinstance(self.model, Model):
            if self.scenario is not None or self.params is not None:
                raise InputError(
                    "model: a built Model carries its scenario and parameters; "
                    "give scenario and params only with a model name"
                )
        elif rig is None and (not isinstance(self.model, str) or self.model not in MODELS):
            raise InputError(
                f"model = {self.model!r} is invalid: choose one of "
                f"{', '.join(MODELS)}, give a built Model, or a rig (a Rig, a RigSetup or "
                "a rig file's path)"
            )
        scenario = (
            self.scenario if self.scenario is not None else starting_point(Scenario(), schedule)
        )
        if not isinstance(scenario, Scenario):
            raise InputError(f"scenario = {scenario!r} is invalid: give a Scenario")
        check_start(scenario, schedule)
        scenario = self._axial_start(scenario, rig)
        object.__setattr__(self, "scenario", scenario)
        if rig is not None:
            rig.check(scenario, self.ast_position)  # every input checked now
        elif not isinstance(self.model, Model):
            params = resolve_parameters(self.params)
            with_design(params, scenario)  # the design inputs given once (InputError)
            object.__setattr__(self, "params", params)
        number = as_float("perturbation", self.perturbation)
        require(math.isfinite(number), "perturbation", self.perturbation, "", "must be finite")
        object.__setattr__(self, "perturbation", number)
        if self.initial_state is not None:
            try:
                q0, u0 = (tuple(np.asarray(x, dtype=float).tolist()) for x in self.initial_state)
            except (TypeError, ValueError):
                raise InputError(
                    f"initial_state = {self.initial_state!r} is invalid: give "
                    "(q0, u0), two sequences of numbers"
                ) from None
            object.__setattr__(self, "initial_state", (q0, u0))
        if not isinstance(self.stop, StoppingRule):
            raise InputError(f"stop = {self.stop!r} is invalid: give a StoppingRule")
        if self.drive not in (None, IDEAL) and not isinstance(self.drive, CONTROLLED):
            raise InputError(
                f"drive = {self.drive!r} is invalid: give a PIDrive, SoftSpeed or ImpedanceDrive "
                "(drillstring.physics.controllers), 'ideal', or None (a rig file's control, else "
                "the ideal drive)"
            )
        for name in ("off_bottom", "from_rest"):
            if not isinstance(getattr(self, name), bool):
                raise InputError(f"{name} = {getattr(self, name)!r} is invalid: give True or False")
        if self.off_bottom and not self.stop.fixed:
            raise InputError(
                "off_bottom: a run with the bit off bottom needs a fixed duration (duration, "
                "--duration): the automatic stop settles the averages of ROP and efficiency, "
                "which the bit does not have off bottom"
            )
        above = self.off_bottom or self.tag_height is not None  # (the bit off the rock)
        if self.from_rest and (not above or self.initial_state is not None):
            raise InputError(
                "from_rest: a start from rest needs the bit off bottom (off_bottom, --off-bottom, "
                "or tag_height) and no initial_state of its own"
            )
        if self.tag_height is not None:
            self._check_tagging()
        if isinstance(self.model, Model) and (self.drive is not None or self.off_bottom):
            raise InputError(
                "model: a built Model carries its drive and whether the bit is on bottom; give "
                "drive and off_bottom only with a model name or a rig"
            )

    @property
    def resolved_schedule(self) -> Schedule | None:
        """The schedule as run (``schedule`` resolved on creation: a file read, a rig file's
        own parts under it); None: one operating point in one rock."""
        assert not isinstance(self.schedule, (str, Path)), "resolved on creation"
        return self.schedule

    def _check_tagging(self) -> None:
        """`InputError` for a run that tags bottom with the bit lifted for good, an automatic
        stop, a built model or a height that is not finite and >= 0."""
        require_tag_height(self.tag_height)
        if self.off_bottom:
            raise InputError(
                "tag_height: a run that tags bottom has a rock below the bit; off_bottom lifts "
                "the bit with no rock at all: give one of them"
            )
        if not self.stop.fixed:
            raise InputError(
                "tag_height: a run that tags bottom needs a fixed duration (duration, "
                "--duration): the automatic stop settles from the steady state on bottom"
            )
        if isinstance(self.model, Model):
            raise InputError(
                "tag_height: a built Model carries whether the bit is on bottom; give a model "
                "name or a rig (or build it with drillstring.physics.models.tagging)"
            )
        if self.axial is not None and self.axial.quantity == "block_speed":
            negative = [k for k, v in enumerate(self.axial.values) if v < 0.0]
            if negative:
                k = negative[0]
                raise InputError(
                    f"axial schedule of block_speed, entry {k + 1}: value "
                    f"{self.axial.values[k]:.6g} m/s is invalid for a run that tags bottom: the "
                    "block must be lowered (a speed >= 0) to take the bit to the rock"
                )

    def _axial_start(self, scenario: Scenario, rig: RigSetup | None) -> Scenario:
        """The scenario at the axial schedule's start (on bottom: its W0 from the schedule's
        first weight on bit or hook load, module docstring); `InputError` for a schedule that is
        not an `AxialSchedule` or a built `Model` given with one."""
        axial = self.axial
        if axial is None:
            return scenario
        if not isinstance(axial, AxialSchedule):
            raise InputError(
                f"axial = {axial!r} is invalid: give a drillstring.physics.hoisting.AxialSchedule "
                "or None"
            )
        if isinstance(self.model, Model):
            raise InputError(
                "axial: a built Model carries its own forces; attach the schedule with "
                "drillstring.physics.axial.attach_axial, or give a model name or a rig"
            )
        if rig is not None:  # (entry by entry, before W0 is set from one)
            require_within_weight(axial, rig.W_s, f"rig:{rig.rig.name}")
        if self.off_bottom or axial.quantity == "block_speed":
            return scenario
        first = axial.values[-1 if self.tag_height is not None else 0]
        if axial.quantity == "hook_load":
            if rig is None:
                return scenario  # (refused by attach_axial, naming the lumped model)
            first = rig.W_s - first
        if self.tag_height is not None:  # it drills at the schedule's last weight on bit
            return scenario if first <= 0.0 else replace(scenario, W0=first)
        if first <= 0.0:
            raise InputError(
                f"axial schedule of {axial.quantity}, entry 1: value {axial.values[0]:.6g} N is "
                f"invalid on bottom: the weight on bit it gives, {first:.6g} N, must be > 0 "
                "(start off bottom, off_bottom, for a run that tags bottom)"
            )
        return replace(scenario, W0=first)

    def build(self) -> Model:
        """The model of this problem."""
        if isinstance(self.model, RigSetup):
            return self.build_rig().model
        if isinstance(self.model, Model):
            return self.model
        scenario = self.scenario
        assert isinstance(scenario, Scenario) and isinstance(self.params, Parameters)
        assert isinstance(self.model, str), "a name of MODELS: checked on creation"
        model = MODELS[self.model](with_design(self.params, scenario), scenario.conditions)
        if self.off_bottom or self.tag_height is not None:
            model = lifted(model)
        if self.tag_height is not None:
            model = tagging(model, self.tag_height)
        if isinstance(self.drive, CONTROLLED):
            model = attach(model, resolve(self.drive, lumped_context(model)))
        model = operated(model, self.resolved_schedule)
        return model if self.axial is None else attach_axial(model, self.axial)

    def build_rig(self) -> RigModel:
        """The rig's built multi-element model (structure, assembly, contacts and `Model`),
        off bottom and on its drive where asked; `InputError` unless the model is a rig."""
        if not isinstance(self.model, RigSetup):
            raise InputError(f"model = {self.model!r} is invalid here: give a rig")
        assert isinstance(self.scenario, Scenario), "normalised on creation"
        setup = self.model
        above = self.off_bottom or self.tag_height is not None
        built = setup.build(self.scenario, self.ast_position, on_bottom=not above)
        if self.tag_height is not None:
            built = replace(built, model=tagging(built.model, self.tag_height))
        drive = self.drive if self.drive is not None else setup.rig.drive
        model = built.model
        if isinstance(drive, CONTROLLED):  # (not None or IDEAL)
            context = rig_context(built.structure.rig, built.discretisation, setup.tool)
            model = attach(model, resolve(drive, context))
        model = operated(model, self.resolved_schedule, built.structure.rig)
        if self.axial is not None:
            model = attach_axial(model, self.axial)
        return built if model is built.model else replace(built, model=model)

    def start(self, model: Model, nominal: NominalSolution) -> tuple[np.ndarray, np.ndarray]:
        """The initial state (q0, u0) of ``model``."""
        if self.from_rest:
            return rest_state(model)
        if self.initial_state is None:
            return initial_state(model, nominal, self.perturbation)
        q0, u0 = (np.array(x, dtype=float) for x in self.initial_state)
        for name, x in (("q0", q0), ("u0", u0)):
            require(
                x.shape == (model.n_dof,) and bool(np.all(np.isfinite(x))),
                name,
                x.tolist(),
                "",
                f"must be {model.n_dof} finite numbers ({', '.join(model.dof_names)})",
            )
        return q0, u0


def resolve_schedule(value: object, rig: RigSetup | None = None) -> Schedule | None:
    """The `Schedule` meant by ``value`` (a `Schedule`, a schedule file's path or None) over
    the rig file's own (`Schedule.over`); None where neither sets anything."""
    if isinstance(value, (str, Path)):
        value = load_schedule(value)
    elif value is not None and not isinstance(value, Schedule):
        raise InputError(
            f"schedule = {value!r} is invalid: give a drillstring.physics.schedule.Schedule or "
            "a schedule file's path"
        )
    base = rig.rig.schedule if rig is not None else None
    schedule = value.over(base) if value is not None else base
    return None if schedule is None or schedule.empty else schedule


def schedule_start(schedule: Schedule | None) -> dict[str, float]:
    """The scenario fields that the schedule sets at t = 0: its speed's Omega0 [rad/s] (an
    axial set-point sets W0 through the problem's ``axial``, `Problem`)."""
    if schedule is None or schedule.speed is None:
        return {}
    return {"Omega0": schedule.speed.speeds[0]}


def starting_point(scenario: Scenario, schedule: Schedule | None) -> Scenario:
    """``scenario`` at the schedule's set-points at t = 0 (`schedule_start`)."""
    start = schedule_start(schedule)
    return replace(scenario, **start) if start else scenario


def check_start(scenario: Scenario, schedule: Schedule | None) -> None:
    """`InputError` unless the schedule's speed starts at the scenario's Omega0 (the nominal
    state and the drive pattern are built at it)."""
    speed = None if schedule is None else schedule.speed
    if speed is not None and not math.isclose(speed.speeds[0], scenario.Omega0, rel_tol=1e-12):
        raise InputError(
            f"schedule: its speed starts at {speed.speeds[0] / RPM:.6g} rpm but Omega0 is "
            f"{scenario.Omega0 / RPM:.6g} rpm; leave Omega0 (--rpm) out or start the schedule "
            "there"
        )


def operated(model: Model, schedule: Schedule | None, rig: Rig | None = None) -> Model:
    """``model`` under ``schedule``: the speed set-point as its drive, the formations (the bit
    law's constants of the layer at the bit's start, `drillstring.physics.formations`; a rig's
    bit at its string's length unless the schedule says where)."""
    if schedule is None:
        return model
    if schedule.speed is not None:
        model = replace(model, drive=schedule.speed)
    if schedule.formations:
        depth = schedule.bit_depth
        if depth is None:
            depth = rig.length if rig is not None else 0.0
        layers = resolve_formations(
            schedule.formations, model.params, depth, rig.bit if rig is not None else None
        )
        model = replace(model, params=layers.parameters[layers.start], formations=layers)
    return model
