"""The axial set-point of a drilling operation: weight on bit, hook load or block speed over time.

The driller controls one axial quantity at a time, through the drawworks:

- ``"weight_on_bit"``: W(t) [N] imposed as the force the bit feels in steady state (the lumped
  models' W0, eq. 1; a rig's buoyed weight minus the hook load, eq. 53);
- ``"hook_load"``: H(t) [N] carried at the top of a rig's string (rigs only: a lumped model has
  no string weight);
- ``"block_speed"``: the travelling block lowered at V(t) [m/s] (positive down), the top of the
  string following it through the drill line's stiffness.

An `AxialSchedule` is a piecewise-linear table of one of them against time, constant after its
last entry, in SI units. It checks its own shape here; the values' ranges that depend on the
model (a weight on bit below the string's buoyed weight, a hook load above zero) are checked when
it is attached to a model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from drillstring.errors import InputError
from drillstring.physics.drive import piecewise_quadratic

#: the axial quantities a schedule may set, with their SI unit
AXIAL_QUANTITIES: dict[str, str] = {
    "weight_on_bit": "N",
    "hook_load": "N",
    "block_speed": "m/s",
}


#: the drill line's default stiffness k_line [N/m] (docs/theory.md §4.8): n^2 E A / L_rope of a
#: 10-line block on a 1 3/8 in wire rope (metallic area 5.7e-4 m^2, rope modulus 1e11 Pa) of
#: 480 m reeved length (10 lines of a 43 m derrick plus the fast and dead lines), about
#: 1.2e7 N/m, the derrick's own compliance in series lowering it to about 1e7 N/m
K_LINE = 1.0e7


@dataclass(frozen=True)
class AxialSchedule:
    """``values`` of ``quantity`` (one of `AXIAL_QUANTITIES`, SI) at ``times`` [s], linear in
    between and constant after the last time.

    Raises `InputError`, naming the entry, for an unknown quantity, tables of different lengths
    or empty, times that do not start at 0 or do not increase strictly, or a value that is not
    finite (a weight on bit or hook load must also be non-negative), or a drill line's
    stiffness ``k_line`` [N/m] (of a block-speed schedule: the line between the block and the
    top of the string, docs/theory.md §4.8) that is not finite and > 0."""

    quantity: str
    times: tuple[float, ...]
    values: tuple[float, ...]
    k_line: float = K_LINE

    def __post_init__(self) -> None:
        if self.quantity not in AXIAL_QUANTITIES:
            raise InputError(
                f"axial schedule quantity {self.quantity!r} is invalid: choose one of "
                f"{', '.join(AXIAL_QUANTITIES)}"
            )
        object.__setattr__(self, "times", tuple(float(t) for t in self.times))
        object.__setattr__(self, "values", tuple(float(v) for v in self.values))
        if not self.times or len(self.times) != len(self.values):
            raise InputError(
                f"axial schedule of {self.quantity}: times {list(self.times)} and values "
                f"{list(self.values)} must be two lists of the same length, at least one entry"
            )
        for k, t in enumerate(self.times):
            previous = self.times[k - 1] if k else None
            if (
                not math.isfinite(t)
                or (k == 0 and t != 0.0)
                or (previous is not None and not t > previous)
            ):
                raise InputError(
                    f"axial schedule of {self.quantity}, entry {k + 1}: time {t:.6g} s is "
                    "invalid: the times must start at 0 and increase strictly"
                )
        unit = AXIAL_QUANTITIES[self.quantity]
        for k, value in enumerate(self.values):
            if not math.isfinite(value) or (self.quantity != "block_speed" and value < 0.0):
                rule = "finite" if self.quantity == "block_speed" else "finite and >= 0"
                raise InputError(
                    f"axial schedule of {self.quantity}, entry {k + 1}: value {value:.6g} {unit} "
                    f"is invalid: it must be {rule}"
                )

        if not (math.isfinite(self.k_line) and self.k_line > 0.0):
            raise InputError(
                f"axial schedule of {self.quantity}: k_line = {self.k_line!r} N/m is invalid: "
                "the drill line's stiffness must be a finite number > 0"
            )

    def value(self, t: float) -> float:
        """The set-point at time ``t`` [s] (SI)."""
        k = max(i for i, start in enumerate(self.times) if start <= t) if t >= 0.0 else 0
        if k + 1 == len(self.times):
            return self.values[k]
        x = (t - self.times[k]) / (self.times[k + 1] - self.times[k])
        return self.values[k] + x * (self.values[k + 1] - self.values[k])

    @property
    def constant(self) -> bool:
        """True when every entry has the same value (today's single operating point)."""
        return all(v == self.values[0] for v in self.values)

    @property
    def breakpoints(self) -> np.ndarray:
        """The table's times [s] as an array."""
        return np.asarray(self.times, dtype=float)


@dataclass(frozen=True, eq=False)
class AxialLoad:
    """An axial set-point attached to a model (`drillstring.physics.axial.attach_axial`): a
    force channel of the kernel, the per-DOF force ``vector`` (f_a) times the amplitude a(t),
    piecewise quadratic on the breakpoints ``times`` [s] with per segment the coefficients (a,
    a', a'') at its start (``coefficients``, the form of `drillstring.physics.drive.Drive.
    winding`), exact at every step's midpoint.

    - weight on bit / hook load: f_a the unit axial force on the top axial DOF (a rig's U_1, the
      lumped models' first DOF, where W0 acts), a(t) = W(t) - W(0) [N] (for a hook load
      H(0) - H(t)): the applied force W(t) - W(0) added to f0's weight;
    - block speed: the drill line, a spring ``k_line`` [N/m] between the travelling block and
      the top axial DOF (in the model's K), f_a = k_line e_top and a(t) = U_top(0) + z_b(t) [m],
      z_b(t) the integral of the block speed (the top's initial position U_top(0) is added by
      the stepper, `with_start`), so that the line carries f0's hook load H0 at t = 0 and H(t) =
      H0 + k_line (U_top(t) - U_top(0) - z_b(t)) after.

    ``top``: the index of that DOF in q."""

    schedule: AxialSchedule
    vector: np.ndarray
    times: np.ndarray
    coefficients: np.ndarray
    top: int = 0
    k_line: float = 0.0

    def amplitude(self, t: Any) -> Any:
        """a(t) at times ``t`` [s] (without the block's start U_top(0))."""
        return piecewise_quadratic(self.times, self.coefficients, t)[0]

    def with_start(self, q0: np.ndarray) -> np.ndarray:
        """The coefficients with the top's initial position U_top(0) [m] of ``q0`` added to the
        block's position (a drill line; unchanged for a force schedule)."""
        if self.k_line == 0.0:
            return self.coefficients
        shifted = self.coefficients.copy()
        shifted[:, 0] += float(q0[self.top])
        return shifted
