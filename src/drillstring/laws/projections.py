"""Projections onto the admissible sets of the set-valued laws (the interval of the wearflat
laws, eqs. 16-17; the disc of a Coulomb contact, eq. 26), compiled; used by the laws' exact
solves and certificate residuals."""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True, error_model="numpy")
def prox_interval(x, lower, upper):
    """Proximal point (projection) onto the interval [lower, upper]."""
    if x < lower:
        return lower
    if x > upper:
        return upper
    return x


@njit(cache=True, error_model="numpy")
def vector_norm(x, y):
    """|(x, y)|: sqrt(x^2 + y^2) where the squares neither overflow nor underflow, else
    math.hypot (which is safe everywhere but about twice as slow)."""
    norm2 = x * x + y * y
    if 1e-290 < norm2 < 1e290:
        return math.sqrt(norm2)
    return math.hypot(x, y)


@njit(cache=True, error_model="numpy")
def prox_disc(x, y, bound):
    """Proximal point (projection) of (x, y) onto the disc of radius ``bound``."""
    norm = vector_norm(x, y)
    if norm <= bound:
        return x, y
    scale = bound / norm
    return x * scale, y * scale
