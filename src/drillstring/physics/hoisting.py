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

from drillstring.errors import InputError

#: the axial quantities a schedule may set, with their SI unit
AXIAL_QUANTITIES: dict[str, str] = {
    "weight_on_bit": "N",
    "hook_load": "N",
    "block_speed": "m/s",
}


@dataclass(frozen=True)
class AxialSchedule:
    """``values`` of ``quantity`` (one of `AXIAL_QUANTITIES`, SI) at ``times`` [s], linear in
    between and constant after the last time.

    Raises `InputError`, naming the entry, for an unknown quantity, tables of different lengths
    or empty, times that do not start at 0 or do not increase strictly, or a value that is not
    finite (a weight on bit or hook load must also be non-negative)."""

    quantity: str
    times: tuple[float, ...]
    values: tuple[float, ...]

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
