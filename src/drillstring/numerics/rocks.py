"""The formations of a run in the time-stepper (docs/theory.md §4.9): `Rocks`, each layer's
kernel settings and law data, and the swap where the bit crosses an interface."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from drillstring.laws.cutting import RING_HEAD
from drillstring.numerics import kernel
from drillstring.physics.models import Model


@dataclass
class Rocks:
    """The formations of a run (`drillstring.physics.formations`, docs/theory.md §4.9): each
    layer's kernel settings and law data (its bit-law constants W_f, arm, k_cut, k_torque and
    the certificate's scales), the interfaces as the bit's axial coordinate U_b [m] (depth(t) =
    bit_depth + U_b(t) - U_b(0)), the layer now and the crossings so far."""

    settings: list[Any]  #: per layer, `kernel.Settings`
    laws: list[Any]  #: per layer, `kernel.Laws`
    interfaces: np.ndarray  #: U_b at each layer's top (-inf for the first) [m]
    depth_offset: float  #: bit_depth - U_b(0) [m]
    layer: int  #: the layer that holds the bit now
    #: (t [s], bit depth [m], layer left, layer entered) of every crossing, in order
    crossings: list[tuple[float, float, int, int]] = field(default_factory=list)

    @classmethod
    def of(cls, model: Model, settings: Any, laws: Any, q0: np.ndarray) -> Rocks:
        """The rocks of ``model`` starting from the kernel's ``settings`` and ``laws`` (those of
        ``model.params``, the layer at the start) and the bit at ``q0``; one layer and no
        interface without formations."""
        formations = model.formations
        if formations is None:
            return cls([settings], [laws], np.array([-math.inf]), 0.0, 0)
        offset = formations.bit_depth - float(model.bit_axial(np.asarray(q0, dtype=float)))
        per_settings, per_laws = [], []
        for p in formations.parameters:
            per_settings.append(
                settings._replace(
                    W_f=float(p.W_f),
                    arm=float(p.wearflat_arm),
                    k_cut=float(p.k_cut),
                    k_torque=float(p.k_torque),
                )
            )
            r, inv_scale = kernel.residual_factors(
                laws.G_diag, float(p.W_f) * settings.dt, float(p.wearflat_arm), laws.kinetic
            )
            per_laws.append(laws._replace(r=r, inv_scale=inv_scale))
        start = formations.start
        per_settings[start], per_laws[start] = settings, laws  # (the very start: bit for bit)
        interfaces = np.array(formations.tops) - offset
        return cls(per_settings, per_laws, interfaces, offset, start)

    @property
    def layered(self) -> bool:
        """Whether the run crosses formations (more than one layer)."""
        return self.interfaces.size > 1

    @property
    def bounds(self) -> tuple[float, float]:
        """The U_b interval [-inf, next interface) of the layer now (the kernel stops once the
        bit reaches the next interface); (-inf, inf) for one rock or in the last layer (the
        kernel never stops: one compiled kernel with and without formations)."""
        k = self.layer
        high = self.interfaces[k + 1] if k + 1 < self.interfaces.size else math.inf
        return -math.inf, float(high)

    def follow(self, t: float, history: Any) -> tuple[Any, Any]:
        """The kernel settings and laws of the layer at the bottom of the hole at time t [s],
        the end of the kernel's last step: the deepest layer the bit has reached (its U_b, the
        newest sample of the delay ``history``, `kernel.History`: the kernel's own value),
        recording a crossing; the bit lifting back above an interface changes nothing (the
        rock below it is the new one), nor does a non-finite U_b (a diverged run)."""
        ring = history.ring
        U_b = float(history.ub[(ring[RING_HEAD] - 1) % history.ub.shape[0]])
        layer = int(np.searchsorted(self.interfaces, U_b, side="right")) - 1
        if math.isfinite(U_b) and layer > self.layer:
            self.crossings.append((t, U_b + self.depth_offset, self.layer, layer))
            self.layer = layer
        return self.settings[self.layer], self.laws[self.layer]
