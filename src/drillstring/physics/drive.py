"""The top drive: the top boundary of the string, as a component of a model.

A drive says how the top of the string turns; everything else reads it from the drive: the
speed at a time (`Drive.speed`: the nominal state and the blade delay use the speed at t = 0),
the angle the top has turned since t = 0 (`Drive.angle`: the analysis's bit angle behind the top),
and the schedule of the top's winding that the kernel evaluates at each step's midpoint
(`Drive.winding`). A model's drive pattern v_d (`drillstring.physics.models.Model`) carries the
drive's speed at t = 0, Omega0, in its angular entries, and the top's angle is v_d s(t) with
s(t) = angle(t) / Omega0 [s]; the winding force of the pipe spring is K v_d s(t) (eq. 2, where
s(t) = t for today's drive).

Drives:

- `IdealDrive`: the speed imposed exactly and constant (an infinitely stiff drive, the paper's
  boundary condition): s(t) = t.
- `SpeedSchedule`: the speed imposed exactly but following a piecewise-linear set-point table
  (times [s], speeds [rad/s]; a time given twice is a step of the speed): s(t) is then
  piecewise quadratic, exact at every step's midpoint.

A drive with its own states (a top-drive inertia and a speed controller's integrator) adds its
degrees of freedom to the model and a motor torque channel evaluated at the step's midpoint; the
kernel's forcing stage takes channels and schedules of any number without a change of its
signature (`drillstring.numerics.kernel.Forcing`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from drillstring.errors import InputError


class Drive(Protocol):
    """The top boundary of a string (module docstring)."""

    @property
    def name(self) -> str:
        """Its kind ("ideal", "schedule", ...)."""
        ...

    @property
    def max_speed(self) -> float:
        """The fastest the top turns at any time [rad/s] (the shortest time between two
        blades, which the step must resolve)."""
        ...

    def speed(self, t: float) -> float:
        """The top's speed at ``t`` [s] (rad/s)."""
        ...

    def angle(self, t: np.ndarray) -> np.ndarray:
        """The top's angle turned since t = 0 at times ``t`` [s] (rad)."""
        ...

    def winding_at(self, t: Any) -> Any:
        """s(t) = angle(t) / speed(0) [s] at times ``t`` [s]."""
        ...

    def winding_rate(self, t: np.ndarray) -> np.ndarray:
        """s'(t) = speed(t) / speed(0) [-] at times ``t`` [s]."""
        ...

    def winding(self) -> tuple[np.ndarray, np.ndarray]:
        """The schedule of s(t) = angle(t) / speed(0) [s]: breakpoints ``times`` [s]
        (ascending, times[0] = 0) and per segment the coefficients (s, s', s'') at its start
        (segments x 3), s(t) = s_k + x (s'_k + x s''_k / 2), x = t - times[k] (the first segment
        also before times[0])."""
        ...


@dataclass(frozen=True)
class IdealDrive:
    """The speed ``Omega0`` [rad/s] imposed exactly (the paper's top boundary)."""

    Omega0: float
    name: str = "ideal"

    @property
    def max_speed(self) -> float:
        return self.Omega0

    def speed(self, t: float) -> float:
        return self.Omega0

    def angle(self, t: np.ndarray) -> np.ndarray:
        angle: np.ndarray = self.Omega0 * t
        return angle

    def winding_at(self, t: Any) -> Any:
        return t

    def winding_rate(self, t: np.ndarray) -> np.ndarray:
        return np.ones_like(np.asarray(t, dtype=float))

    def winding(self) -> tuple[np.ndarray, np.ndarray]:
        return np.zeros(1), np.array([[0.0, 1.0, 0.0]])  # s(t) = t, exactly


@dataclass(frozen=True)
class SpeedSchedule:
    """The speed imposed exactly along a piecewise-linear set-point: ``speeds`` [rad/s] at
    ``times`` [s] (ascending, from 0), linear in between and constant after the last time; a
    time after 0 given twice is a step from the first speed to the second (the speed is
    right-continuous: the second holds from that time on).

    Raises `InputError` for times that do not start at 0 or do not increase (a time repeated
    more than once, or at 0), for a speed that is not positive and finite, or for tables of
    different lengths."""

    times: tuple[float, ...]
    speeds: tuple[float, ...]
    name: str = "schedule"
    _winding: tuple[np.ndarray, np.ndarray] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        times = np.asarray(self.times, dtype=float)
        speeds = np.asarray(self.speeds, dtype=float)
        if times.ndim != 1 or times.size < 1 or times.shape != speeds.shape:
            raise InputError(
                f"speed schedule times {list(self.times)} and speeds {list(self.speeds)} must be "
                "two lists of the same length, at least one entry"
            )
        gaps = np.diff(times)
        steps = gaps == 0.0  # (a step: its time twice, once at most and not at 0)
        if (
            times[0] != 0.0
            or not np.all(gaps >= 0.0)
            or not np.all(np.isfinite(times))
            or bool(steps[:1].any())
            or bool(np.any(steps[1:] & steps[:-1]))
        ):
            raise InputError(
                f"speed schedule times {times.tolist()} s are invalid: they must start at 0 and "
                "increase strictly, a time after 0 given twice at most (a step of the speed)"
            )
        bad = ~(np.isfinite(speeds) & (speeds > 0.0))
        if np.any(bad):
            raise InputError(
                f"speed schedule speed {speeds[bad][0]:.6g} rad/s is invalid: every speed must "
                "be positive and finite"
            )
        object.__setattr__(
            self, "_winding", (times, integral_coefficients(times, speeds, speeds[0]))
        )

    @property
    def max_speed(self) -> float:
        return float(max(self.speeds))

    def speed(self, t: float) -> float:
        return float(self.speeds[0] * self.winding_rate(np.asarray(t, dtype=float)))

    def angle(self, t: np.ndarray) -> np.ndarray:
        angle: np.ndarray = self.speeds[0] * self.winding_at(t)
        return angle

    def winding_at(self, t: Any) -> Any:
        return piecewise_quadratic(*self._winding, t)[0]

    def winding_rate(self, t: np.ndarray) -> np.ndarray:
        rate: np.ndarray = piecewise_quadratic(*self._winding, t)[1]
        return rate

    def winding(self) -> tuple[np.ndarray, np.ndarray]:
        return self._winding


def integral_coefficients(times: np.ndarray, values: np.ndarray, scale: float) -> np.ndarray:
    """The schedule (`Drive.winding`'s form: per segment (a, a', a'') at its start) of the
    integral from 0 of the piecewise-linear table ``values`` at ``times`` (ascending, from 0;
    constant after the last), divided by ``scale``: a(t) = int_0^t v dt / scale."""
    gaps = np.diff(times)
    steps = gaps == 0.0  # (a step: a segment of no length, its rate unused)
    rates = np.append(np.where(steps, 0.0, np.diff(values) / np.where(steps, 1.0, gaps)), 0.0)
    coefficients = np.zeros((times.size, 3))
    for k in range(times.size):
        if k > 0:
            x = times[k] - times[k - 1]
            a0, a1, a2 = coefficients[k - 1]
            coefficients[k, 0] = a0 + x * (a1 + 0.5 * a2 * x)
        coefficients[k, 1] = values[k] / scale
        coefficients[k, 2] = rates[k] / scale
    return coefficients


def linear_coefficients(times: np.ndarray, values: np.ndarray) -> np.ndarray:
    """The schedule (per segment (a, a', a'') at its start) of the piecewise-linear table
    ``values`` at ``times`` itself (ascending, from 0; constant after the last)."""
    coefficients = np.zeros((times.size, 3))
    coefficients[:, 0] = values
    coefficients[:-1, 1] = np.diff(values) / np.diff(times)
    return coefficients


def piecewise_quadratic(times: np.ndarray, coefficients: np.ndarray, t: Any) -> tuple[Any, Any]:
    """(a(t), a'(t)) of a schedule (``times``, per segment (a, a', a'') at its start: a(t) =
    a_k + x (a'_k + x a''_k / 2), x = t - times[k], the first segment also before times[0])
    at times ``t`` [s]."""
    t = np.asarray(t, dtype=float)
    k = np.clip(np.searchsorted(times, t, side="right") - 1, 0, None)
    x, c = t - times[k], coefficients[k]
    value = c[..., 0] + x * (c[..., 1] + 0.5 * c[..., 2] * x)
    rate = c[..., 1] + c[..., 2] * x
    return value, rate


def check_drive(drive: Drive, Omega0: float) -> None:
    """Raise `InputError` unless the drive starts at the model's speed ``Omega0`` [rad/s]
    (the drive pattern v_d and the nominal state are built at it)."""
    start = drive.speed(0.0)
    if not math.isclose(start, Omega0, rel_tol=1e-12, abs_tol=0.0):
        raise InputError(
            f"drive {drive.name!r} starts at {start:.6g} rad/s but the model's Omega0 is "
            f"{Omega0:.6g} rad/s; they must be equal (the nominal state is the drive's at t = 0)"
        )
