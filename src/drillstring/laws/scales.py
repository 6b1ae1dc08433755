"""The velocity scales over which the regularised method smooths the set-valued laws."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Scales:
    """Smoothing velocities of the regularised laws: ``axial`` [m/s] (the wearflat contact),
    ``torsion`` [rad/s] (the wearflat torque), ``disc`` [m/s] (the discs)."""

    axial: float
    torsion: float
    disc: float
