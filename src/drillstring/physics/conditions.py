"""Operating conditions of a simulation: weight on bit, rotary speed, inclination, friction split.

SI units inside (N, rad/s, degrees for the inclination); `OperatingConditions.from_field_units`
takes kN and RPM as typed at a rig.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from drillstring.errors import require, require_number

RPM = 2.0 * math.pi / 60.0  #: rad/s per revolution per minute


@dataclass(frozen=True)
class OperatingConditions:
    """Scenario inputs of both models.

    W0: nominal weight on bit W0 = W_s (+ W_bs) - H0 [N] (eq. 53).
    Omega0: rotary speed imposed by the top drive [rad/s].
    inclination: borehole inclination Theta [deg], 0 = vertical.
    Delta: share of the stabilizer normal force acting above the AST, eqs. (22)-(23) [-].
    """

    W0: float = 192e3
    Omega0: float = 80 * RPM
    inclination: float = 0.0
    Delta: float = 1.0

    def __post_init__(self) -> None:
        for name, unit in (("W0", "N"), ("Omega0", "rad/s"), ("inclination", "deg"),
                           ("Delta", "")):
            require_number(name, getattr(self, name), unit)
        require(math.isfinite(self.W0) and self.W0 > 0, "W0", self.W0, "N",
                "the weight on bit must be a finite number > 0")
        require(math.isfinite(self.Omega0) and self.Omega0 > 0, "Omega0", self.Omega0, "rad/s",
                "the rotary speed must be a finite number > 0")
        require(math.isfinite(self.inclination) and 0.0 <= self.inclination <= 90.0,
                "inclination", self.inclination, "deg", "must lie in [0, 90] deg")
        require(math.isfinite(self.Delta) and 0.0 <= self.Delta <= 1.0, "Delta", self.Delta, "",
                "the friction distribution must lie in [0, 1]")

    @classmethod
    def from_field_units(cls, wob_kN: float = 192.0, rpm: float = 80.0,
                         inclination_deg: float = 0.0, Delta: float = 1.0) -> "OperatingConditions":
        require_number("wob", wob_kN, "kN")
        require_number("rpm", rpm, "RPM")
        require(math.isfinite(wob_kN) and wob_kN > 0, "wob", wob_kN, "kN",
                "the weight on bit must be a finite number > 0")
        require(math.isfinite(rpm) and rpm > 0, "rpm", rpm, "RPM",
                "the rotary speed must be a finite number > 0")
        return cls(W0=wob_kN * 1e3, Omega0=rpm * RPM, inclination=inclination_deg, Delta=Delta)

    @property
    def rpm(self) -> float:
        """Rotary speed Omega0 in RPM."""
        return self.Omega0 / RPM
