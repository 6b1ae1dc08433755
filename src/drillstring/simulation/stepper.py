"""The interface every solution method's stepper implements (`Stepper`), which
`drillstring.simulation.runner.solve` drives to the same `SimulationResult` whatever the
method: the compiled Moreau `drillstring.numerics.integrator.Integrator` (and its uncompiled
debugging backend) and the `drillstring.numerics.regularised.RegularisedIntegrator`.
tests/test_stepper_protocol.py checks every method of `METHODS` against it."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from drillstring.numerics.counters import Counters


@runtime_checkable
class Stepper(Protocol):
    """A running solution from t = 0, advanced in chunks; it keeps all its state between
    `advance` calls, so that a trajectory does not depend on how a run is cut into chunks.

    A stepper may take further keyword-only arguments with defaults (the Moreau integrator's
    ``record_every``); `solve` uses only these.
    """

    @property
    def t(self) -> float:
        """Simulated time reached [s]."""
        ...

    @property
    def dt(self) -> float:
        """Step size [s] (the mean accepted step of an adaptive method)."""
        ...

    @property
    def diverged_at(self) -> float | None:
        """Simulated time at which the run diverged [s], or None."""
        ...

    @property
    def counters(self) -> Counters:
        """Event counters and solver statistics so far."""
        ...

    @property
    def history_capacity(self) -> int:
        """Delay-history samples held [-]."""
        ...

    def initial_record(self) -> np.ndarray:
        """The record of the initial state: one row of the kernel's record layout
        (`drillstring.numerics.integrator.Channels`)."""
        ...

    def records_needed(self, duration: float) -> int:
        """Rows that `advance` may write for ``duration`` [s]."""
        ...

    def advance(self, duration: float, out: np.ndarray | None = None) -> np.ndarray:
        """Advance by ``duration`` [s] and return the new records (written into ``out``, of
        at least `records_needed` rows, when given)."""
        ...
