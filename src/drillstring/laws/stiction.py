"""Coulomb friction with distinct static and kinetic coefficients (stiction) at a disc contact: a
stabilizer of the lumped models or any contact of a rig (docs/theory.md §4.4).

The friction impulse of the contact lies in a disc |Lambda| <= b dt and opposes the sliding
velocity, as for `drillstring.laws.coulomb`, but its bound depends on the contact's state:
b = mu_s F_n while it sticks, b = mu_k F_n while it slides (mu_s >= mu_k).

Per-step rule: the bound of a step is chosen from the contact's state at the start of the step
(the outcome of the previous step's solve): static if the contact stuck in the previous step (the
solve's impulse was interior, the relative velocity zero), kinetic if it slid. Within the step
the law is then an ordinary Coulomb disc with that bound, so the step's problem has the unique
solution of the Coulomb case and the same exact block solve and certificate apply. A contact at
rest breaks away in the first step in which the load exceeds mu_s F_n, and from then on slides
with mu_k F_n; it sticks again in the first step whose solution with the kinetic bound is
interior. The rule is explicit in the state: a different choice (e.g. re-solving with the static
bound when the kinetic solve ends at rest) could give two solutions of a step, which the rule
rules out. With mu_s = mu_k the law is the Coulomb disc, bit for bit.

Columns of W: those of the disc (a pair per contact). What the rest of the code needs of it: the
bound of a step (`step_bound`, compiled, the only law-specific stage in the kernel); the sliding
force, the smoothed force and the linearisation are the Coulomb disc's with the kinetic bound
(a sliding contact feels only mu_k; `sliding_force`, `smoothed_force`, `sliding_damping`); the
smoothed stiction of the regularised method adds the excess static friction near rest
(`smoothed_force`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from drillstring.laws import coulomb
from drillstring.laws.scales import Scales
from drillstring.physics.models import LawInstance
from drillstring.physics.parameters import Parameters


@njit(cache=True, error_model="numpy", inline="always")
def step_bound(static, kinetic, stuck):
    """The disc's bound for one step [N or N s]: ``static`` if the contact stuck in the previous
    step (``stuck`` nonzero), else ``kinetic``."""
    return static if stuck != 0 else kinetic


def sliding_force(kinetic: float, gamma: np.ndarray) -> np.ndarray:
    """Force [N] while sliding at ``gamma`` [m/s]: the Coulomb disc's with the kinetic bound."""
    return coulomb.sliding_force(kinetic, gamma)


def smoothed_force(static: float, kinetic: float, gamma: np.ndarray, eps: float) -> np.ndarray:
    """The smoothed stiction force [N] of the regularised method: a Coulomb disc whose bound falls
    from ``static`` at rest to ``kinetic`` over the velocity ``eps`` [m/s],
    b(|gamma|) = kinetic + (static - kinetic) exp(-|gamma| / eps), times -gamma /
    sqrt(|gamma|^2 + eps^2). As eps -> 0 it tends to the kinetic law at every nonzero velocity
    and admits forces up to the static bound at rest."""
    speed = math.sqrt(float(gamma @ gamma))
    bound = kinetic + (static - kinetic) * math.exp(-speed / eps)
    return coulomb.smoothed_force(bound, gamma, eps)


def sliding_damping(kinetic: float, gamma: np.ndarray) -> np.ndarray:
    """The linearisation about sliding at ``gamma`` [m/s]: the Coulomb disc's with the kinetic
    bound (`drillstring.laws.coulomb.sliding_damping`)."""
    return coulomb.sliding_damping(kinetic, gamma)


# The law's uniform interface (`drillstring.laws.law_module`)


def sliding(law: LawInstance, gamma: np.ndarray, params: Parameters) -> np.ndarray:
    """Its force while sliding at ``gamma``: the kinetic one (`sliding_force`)."""
    return sliding_force(law.kinetic, gamma)


def smoothed(
    law: LawInstance, gamma: np.ndarray, params: Parameters, scales: Scales, contact: bool
) -> np.ndarray:
    """Its smoothed force over the velocity scales.disc (`smoothed_force`)."""
    return smoothed_force(law.static, law.kinetic, gamma, scales.disc)


def damping(law: LawInstance, gamma: np.ndarray, params: Parameters) -> np.ndarray:
    """Its linearisation about sliding at ``gamma`` (`sliding_damping`)."""
    return sliding_damping(law.kinetic, gamma)
