"""A drilling operation: the set-points over time and the rock by depth (docs/schedules.md).

A `Schedule` holds up to three parts, each optional:

- ``speed``: the top drive's speed set-point (`drillstring.physics.drive.SpeedSchedule`, rad/s),
  imposed exactly by the ideal drive and followed by a controlled one (its integral and
  proportional actions act towards the set-point's angle and speed, docs/theory.md §4.6);
- ``axial``: one axial set-point, the weight on bit, the hook load or the block speed
  (`drillstring.physics.hoisting.AxialSchedule`, SI);
- ``formations``: the layers of rock by measured depth (`drillstring.physics.formations.
  Formation`), with ``bit_depth`` the bit's measured depth at t = 0 [m] (None: a rig's string
  length, 0 for the paper's lumped models).

`load_schedule` reads a schedule file (`drillstring.physics.schedule_file`); a rig file may hold
the same tables, and a schedule given to a run replaces the rig file's part by part
(`Schedule.over`).
"""

from __future__ import annotations

from dataclasses import dataclass

from drillstring.errors import InputError
from drillstring.physics.drive import SpeedSchedule
from drillstring.physics.formations import Formation
from drillstring.physics.hoisting import AxialSchedule
from drillstring.physics.rig_values import _name


@dataclass(frozen=True)
class Schedule:
    """An operation (module docstring), SI units.

    Parameters
    ----------
    speed
        The top drive's speed set-point (`SpeedSchedule`, rad/s); None: constant at the
        scenario's Omega0.
    axial
        The axial set-point (`AxialSchedule`: weight on bit, hook load or block speed); None:
        constant at the scenario's W0.
    formations
        The layers of rock from the top (`Formation`); empty: one rock, the model's.
    bit_depth
        The bit's measured depth at t = 0 [m], >= 0; None: a rig's string length, else 0.
    name
        A label (the file's ``[schedule] name``); "" for none.

    Raises
    ------
    InputError
        If a part has the wrong type or ``bit_depth`` is not a finite depth >= 0.
    """

    speed: SpeedSchedule | None = None
    axial: AxialSchedule | None = None
    formations: tuple[Formation, ...] = ()
    bit_depth: float | None = None
    name: str = ""

    def __post_init__(self) -> None:
        for key, kind in (("speed", SpeedSchedule), ("axial", AxialSchedule)):
            value = getattr(self, key)
            if value is not None and not isinstance(value, kind):
                raise InputError(f"schedule {key} = {value!r} is invalid: give a {kind.__name__}")
        layers = tuple(self.formations)
        if not all(isinstance(layer, Formation) for layer in layers):
            raise InputError(
                f"schedule formations = {self.formations!r} is invalid: give a sequence of "
                "drillstring.physics.formations.Formation"
            )
        object.__setattr__(self, "formations", layers)
        if self.bit_depth is not None and not (0.0 <= float(self.bit_depth) < float("inf")):
            raise InputError(
                f"schedule bit_depth = {self.bit_depth!r} m is invalid: must be a finite depth >= 0"
            )
        if self.name:
            _name("schedule.name", self.name)

    def over(self, base: Schedule | None) -> Schedule:
        """This schedule with the parts it leaves out taken from ``base`` (a rig file's): the
        speed, the axial set-point, the formations and the bit's depth each replace the base's
        where given."""
        if base is None:
            return self
        return Schedule(
            speed=self.speed if self.speed is not None else base.speed,
            axial=self.axial if self.axial is not None else base.axial,
            formations=self.formations or base.formations,
            bit_depth=self.bit_depth if self.bit_depth is not None else base.bit_depth,
            name=self.name or base.name,
        )

    @property
    def empty(self) -> bool:
        """True when it sets nothing (today's single operating point in one rock)."""
        return self.speed is None and self.axial is None and not self.formations
