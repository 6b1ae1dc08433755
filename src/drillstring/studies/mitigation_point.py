"""The point function of the mitigation study "AST or soft-speed?" (`drillstring.studies.
mitigation`, docs/studies.md): a rig's point on one of the strategies' top drives, for a fixed
simulated time. The study's definition, run and summary live in `drillstring.studies.mitigation`,
so that a change there never invalidates the stored points."""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, replace
from typing import Any, ClassVar

from drillstring.errors import InputError, as_float, require
from drillstring.physics.controllers import ImpedanceDrive, PIDrive, SoftSpeed, TopDrive
from drillstring.physics.top_drive import rig_context
from drillstring.simulation.rigs import RigSetup
from drillstring.studies.ensemble import Ensemble
from drillstring.studies.points import Point, PointResult, RigSimulation, run_point

#: top-drive inertia J_td of the controlled strategies [kg m^2]: a mid-size top drive's rotor
#: and gearbox referred to the string
DRIVE_INERTIA = 2000.0
#: the stiff PI drive's proportional gain k_p as a multiple of the top pipe's characteristic
#: impedance zeta: it reflects torsional waves almost as the ideal drive does (|r| ~ 0.98)
STIFF_FACTOR = 100.0
#: simulated time of a mitigation point [s]: about six cycles of the first torsional mode of the
#: 3000 m examples (period ~6.2 s); the measures are those of the run's averaging window
MITIGATION_DURATION = 40.0
#: the top drives of the strategies (`drillstring.studies.points.STRATEGIES`)
DRIVES = ("ideal", "stiff_pi", "soft_speed", "impedance")


def strategy_drives(rig: RigSetup, J_td: float = DRIVE_INERTIA) -> tuple[tuple[str, Any], ...]:
    """The drives of `DRIVES` on ``rig`` as (name, drive) pairs (docs/theory.md §4.6): ideal
    (None), ``stiff_pi`` (a `PIDrive` of inertia ``J_td`` [kg m^2] with k_p = `STIFF_FACTOR`
    zeta and soft-speed's integral gain k_i = J_td omega_1^2), ``soft_speed`` (`SoftSpeed`, a = 1,
    tuned to the first torsional mode) and ``impedance`` (`ImpedanceDrive` with its defaults);
    zeta is the top pipe's impedance and omega_1 the string's first torsional frequency with the
    top held and the tool locked (`drillstring.physics.top_drive.rig_context`)."""
    soft = SoftSpeed(J_td=J_td)  # J_td checked here
    context = rig_context(rig.rig, rig.discretisation.resolved(rig.rig), tool=False)
    assert context.zeta is not None, "a rig has a pipe"
    stiff = PIDrive(J_td=J_td, k_p=STIFF_FACTOR * context.zeta, k_i=J_td * context.omega_1**2)
    impedance = ImpedanceDrive()
    return (("ideal", None), ("stiff_pi", stiff), ("soft_speed", soft), ("impedance", impedance))


def describe(drive: TopDrive | None) -> dict[str, Any] | None:
    """A drive as JSON-ready data: its control's name and constants (SI); None: the ideal."""
    return None if drive is None else {"control": drive.name, **asdict(drive)}


@dataclass(frozen=True)
class MitigationSimulation(RigSimulation):
    """`RigSimulation` of a point on the top drive that the point names (``point.drive``, a
    name of ``drives``), for exactly ``duration`` [s] of simulated time. The rig's own
    ``[top_drive]`` control is dropped: each strategy's drive replaces it (the ideal one too)."""

    duration: float = MITIGATION_DURATION
    drives: tuple[tuple[str, Any], ...] = ()  #: (name, drive or None for the ideal one)

    name: ClassVar[str] = "mitigation"

    def __post_init__(self) -> None:
        super().__post_init__()
        assert self.rig is not None, "checked by RigSimulation"
        object.__setattr__(self, "rig", replace(self.rig, rig=replace(self.rig.rig, drive=None)))
        number = as_float("duration", self.duration, "s")
        require(
            math.isfinite(number) and number > 0,
            "duration",
            self.duration,
            "s",
            "must be a finite number > 0",
        )
        object.__setattr__(self, "duration", number)

    def drive_of(self, point: Point) -> TopDrive | None:
        """The top drive that ``point`` names (None: the ideal one); `InputError` for a name
        that is not one of ``drives``."""
        drives = dict(self.drives)
        if point.drive not in drives:
            raise InputError(
                f"drive = {point.drive!r} is invalid for this mitigation study: choose from "
                f"{', '.join(drives)}"
            )
        drive: TopDrive | None = drives[point.drive]
        return drive

    def __call__(self, point: Point, params: Any) -> PointResult | Ensemble:
        return run_point(
            point,
            params,
            self.settings,
            self.max_duration,
            self.perturbation,
            self.rig,
            drive=self.drive_of(point),
            duration=self.duration,
        )

    def provenance(self) -> dict[str, Any]:
        return {
            **super().provenance(),
            "duration_s": self.duration,
            "drives": json.dumps({k: describe(v) for k, v in self.drives}, sort_keys=True),
        }
