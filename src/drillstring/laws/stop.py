"""The AST's stop law: the tool's travel x = w_s^T q between its closed and open stops, with
Newton's impact law (Moreau's sweeping process; Moreau 1988, Glocker 2001, Acary & Brogliato 2008;
docs/theory.md §4, docs/rigs.md).

Columns of W: one, the travel direction w_s (the last column of a model that has a stop). A stop
is active in a step when its gap at the midpoint is <= 0; then gamma_{k+1} + e gamma_k >= 0 ⊥
Lambda >= 0 on the closed side (the mirror image on the open side) is imposed on the end-of-step
travel velocity, one exact 1-D block (`solve_stop`) with its certificate (`stop_residual`).

What the rest of the code needs of it: the steady state puts a tool whose free travel lies beyond
a stop on that stop (`drillstring.numerics.nominal`); the regularised method has no impact law
and refuses models with stops; the linearisation covers a stop only while it is inactive."""

from __future__ import annotations

import numpy as np
from numba import njit

from drillstring.errors import InputError
from drillstring.laws.scales import Scales
from drillstring.physics.models import LawInstance
from drillstring.physics.parameters import Parameters


@njit(cache=True, error_model="numpy")
def solve_stop(g, G_ss, side, target):
    """Exact solution of an active stop (Newton's impact law, docs/theory.md §4) for the end-of-step
    travel velocity gamma = g + G_ss Lambda: on the closed side (``side`` = +1, gap x - x_closed
    <= 0 at the midpoint) gamma + e gamma_k >= 0 ⊥ Lambda >= 0, on the open side (``side`` = -1)
    the mirror image gamma + e gamma_k <= 0 ⊥ Lambda <= 0; ``target`` = e gamma_k. Returns
    Lambda = side max(0, -side (g + e gamma_k) / G_ss)."""
    return side * max(0.0, -side * (g + target) / G_ss)


@njit(cache=True, error_model="numpy")
def stop_residual(lam, gamma, r, inv, side, target):
    """Natural-map residual of an active stop in its own units (``inv`` = 1 / its impulse scale):
    |Lambda - side max(0, side (Lambda - r (gamma + e gamma_k)))| inv with r = 1 / G_ss, zero
    exactly when the impact law of `solve_stop` holds (an inactive stop carries Lambda = 0 and
    is not evaluated)."""
    return abs(lam - side * max(0.0, side * (lam - r * (gamma + target)))) * inv


# The law's uniform interface (`drillstring.laws.law_module`)


def sliding(law: LawInstance, gamma: np.ndarray, params: Parameters) -> np.ndarray:
    """No force while the tool is off its stops; the steady state puts a tool whose free travel
    lies beyond a stop on it and sets its force there (`drillstring.numerics.nominal`)."""
    return np.zeros(1)


def smoothed(
    law: LawInstance, gamma: np.ndarray, params: Parameters, scales: Scales, contact: bool
) -> np.ndarray:
    """The regularised method has no impact law: it refuses models with stops."""
    raise InputError(
        "a model with the AST's stroke limits has no regularised form (no impact law); use the "
        "method 'moreau'"
    )


def damping(law: LawInstance, gamma: np.ndarray, params: Parameters) -> None:
    """An inactive stop has no linear term (a tool resting on a stop is refused by the
    linearisation)."""
    return None
