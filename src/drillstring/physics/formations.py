"""Formation layers: the rock the bit drills, by depth (docs/theory.md §4.9).

A `Formation` is one layer of rock from the measured depth of its top [m] down to the next
layer's top (the last one without end); its rock is given in one of two vocabularies, each key
left out taking the model's own value:

- a rig's ``[bit]`` keys (the rock's share of the bit law, eqs. 6-13): the intrinsic specific
  energy ``epsilon`` [Pa], the cutting-face ratio ``zeta`` [-], the wearflat contact stress
  ``sigma`` [Pa] and the bit-rock friction ``mu`` [-]; with the rig's bit radius a, its blades
  n, wearflat length l_n and orientation xi they give the law's constants
  (`drillstring.physics.lumped.bit_law`);
- a parameter set's combinations (`drillstring.physics.parameters.Parameters`): ``a_eps_zeta``
  [N/m], ``eps_a2`` [N], ``W_f`` [N] and ``wearflat_arm`` [m], for any model (the paper's lumped
  ones have no bit geometry of their own, so only these).

`resolve_formations` turns the layers into a model's `Formations`: the interfaces, each layer's
`Parameters` and the bit's measured depth at t = 0. The bit's depth then advances by its own
penetration, depth(t) = depth(0) + U_b(t) - U_b(0); the time-stepper computes every step with the
rock at the bottom of the hole (the deepest layer the bit has reached by the step's start) and
switches at the end of the step that first reaches an interface (`drillstring.numerics.rocks`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Any

from drillstring.errors import InputError
from drillstring.physics.lumped import bit_law
from drillstring.physics.parameters import Parameters
from drillstring.physics.rig_data import Bit
from drillstring.physics.rig_values import RANGES, _name

#: a rig's [bit] keys that belong to the rock, with their range (docs/rigs.md)
ROCK_KEYS: dict[str, str] = {
    "epsilon": "stress",
    "zeta": "coefficient",
    "sigma": "stress",
    "mu": "coefficient",
}
#: a parameter set's bit-law constants, for any model (finite and > 0)
LAW_KEYS: tuple[str, ...] = ("a_eps_zeta", "eps_a2", "W_f", "wearflat_arm")


@dataclass(frozen=True)
class Formation:
    """One layer of rock (module docstring), SI units.

    Parameters
    ----------
    top
        Measured depth of its top [m]; None for the first layer only (it then reaches up past
        the bit). The layers may begin above the bit's start: it starts in the one that holds
        its depth.
    name
        A label (the phases of a run name it); "" for ``formation[k]``.
    epsilon, zeta, sigma, mu
        The rock as a rig's [bit] keys (Pa, -, Pa, -); only with a rig.
    a_eps_zeta, eps_a2, W_f, wearflat_arm
        The rock as a parameter set's constants (N/m, N, N, m).

    Raises
    ------
    InputError
        For a value out of its range (a rig file's for the [bit] keys; finite and > 0 for the
        others), or both vocabularies in one layer.
    """

    top: float | None = None
    name: str = ""
    epsilon: float | None = None
    zeta: float | None = None
    sigma: float | None = None
    mu: float | None = None
    a_eps_zeta: float | None = None
    eps_a2: float | None = None
    W_f: float | None = None
    wearflat_arm: float | None = None

    def __post_init__(self) -> None:
        where = f"formation {self.name!r}" if self.name else "formation"
        if self.name:
            _name(f"{where}.name", self.name)
        if self.top is not None and not math.isfinite(self.top):
            raise InputError(f"{where}.top = {self.top!r} m is invalid: must be a finite depth")
        for key, kind in ROCK_KEYS.items():
            value = getattr(self, key)
            if value is not None:
                RANGES[kind].check(f"{where}.{key}", float(value), "Pa" if kind == "stress" else "")
        for key in LAW_KEYS:
            value = getattr(self, key)
            if value is not None and not (math.isfinite(value) and value > 0.0):
                raise InputError(f"{where}.{key} = {value!r} is invalid: must be finite and > 0")
        if self.rock_keys() and self.law_keys():
            raise InputError(
                f"{where}: give its rock either as {', '.join(ROCK_KEYS)} (a rig's [bit] keys) or "
                f"as {', '.join(LAW_KEYS)} (a parameter set's), not both"
            )

    def rock_keys(self) -> dict[str, float]:
        """The [bit] keys it gives (SI)."""
        return {k: float(getattr(self, k)) for k in ROCK_KEYS if getattr(self, k) is not None}

    def law_keys(self) -> dict[str, float]:
        """The parameter set's constants it gives (SI)."""
        return {k: float(getattr(self, k)) for k in LAW_KEYS if getattr(self, k) is not None}


@dataclass(frozen=True)
class Formations:
    """The layers of a model (`resolve_formations`): their ``names``, the measured depths of
    their tops ``tops`` [m] (ascending; tops[0] = -inf: the first layer reaches up past the
    bit), each layer's ``parameters`` (the model's with the layer's bit-law constants) and the
    bit's measured depth at t = 0 ``bit_depth`` [m]."""

    names: tuple[str, ...]
    tops: tuple[float, ...]
    parameters: tuple[Parameters, ...]
    bit_depth: float

    def layer_at(self, depth: float) -> int:
        """The layer that holds measured depth ``depth`` [m]: the last whose top is at or above
        it."""
        return max(k for k, top in enumerate(self.tops) if top <= depth)

    @property
    def start(self) -> int:
        """The layer that holds the bit at t = 0."""
        return self.layer_at(self.bit_depth)


def resolve_formations(
    layers: tuple[Formation, ...],
    params: Parameters,
    bit_depth: float,
    bit: Bit | None = None,
) -> Formations:
    """The `Formations` of ``layers`` for a model of parameter set ``params`` whose bit (a rig's
    `Bit`; None for the lumped models) starts at measured depth ``bit_depth`` [m].

    Raises `InputError` naming the layer for tops that do not increase strictly, a first layer
    whose top lies below the bit's start, a later one without a top, or a rig's [bit] key on a
    model without a bit."""
    if not layers:
        raise InputError("formation: give at least one layer")
    names = tuple(layer.name or f"formation[{k}]" for k, layer in enumerate(layers))
    tops: list[float] = []
    for k, layer in enumerate(layers):
        if layer.top is None:
            if k > 0:
                raise InputError(f"{names[k]}: missing its top (or the layer above's thickness)")
            tops.append(-math.inf)
            continue
        if k == 0 and layer.top > bit_depth:
            raise InputError(
                f"{names[0]}.top = {layer.top:g} m is invalid: the bit starts at {bit_depth:g} m "
                "measured depth, above every layer; give the first layer's top at or above the "
                "bit, or leave it out"
            )
        if tops and not layer.top > tops[-1]:
            raise InputError(
                f"{names[k]}.top = {layer.top:g} m is invalid: the tops must increase strictly "
                f"(the layer above starts at {tops[-1]:g} m)"
            )
        tops.append(layer.top)
    parameters = tuple(
        _layer_parameters(layer, name, params, bit)
        for layer, name in zip(layers, names, strict=True)
    )
    return Formations(
        names=names, tops=(-math.inf, *tops[1:]), parameters=parameters, bit_depth=bit_depth
    )


def _layer_parameters(
    layer: Formation, name: str, params: Parameters, bit: Bit | None
) -> Parameters:
    """``params`` with the bit-law constants of ``layer`` (module docstring)."""
    rock: dict[str, Any] = layer.rock_keys()
    if rock and bit is None:
        raise InputError(
            f"{name}.{next(iter(rock))} is invalid here: the model has no bit geometry (a lumped "
            f"model); give the layer's rock as {', '.join(LAW_KEYS)}, or use a rig"
        )
    values = bit_law(replace(bit, **rock)) if rock and bit is not None else layer.law_keys()
    return params.with_values(**values)


#: the keys of a `Formation`
FORMATION_KEYS: tuple[str, ...] = tuple(f.name for f in fields(Formation))
