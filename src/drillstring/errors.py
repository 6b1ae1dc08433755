"""Exceptions shared by every layer of drillstring.

`InputError` is raised for bad user input *before* any work starts; its message names the
parameter, the value given and the valid range, so that the CLI can print it as one line.
"""

from __future__ import annotations

import numbers


class InputError(ValueError):
    """A parameter, scenario value or file given by the user is invalid."""


def closest_key_hint(key: str, valid: list[str] | tuple[str, ...]) -> str:
    """Return ``" (did you mean 'x'?)"`` for the closest valid key, or ``""`` if none is close."""
    import difflib  # (on use: the console entry point imports this module before its handlers)

    match = difflib.get_close_matches(key, list(valid), n=1, cutoff=0.5)
    return f" (did you mean '{match[0]}'?)" if match else ""


def require(condition: bool, name: str, value: object, unit: str, rule: str) -> None:
    """Raise `InputError` naming ``name``, ``value``, ``unit`` and ``rule`` unless ``condition``."""
    if not condition:
        unit_text = f" {unit}" if unit and unit != "1" else ""
        raise InputError(f"{name} = {value!r}{unit_text} is invalid: {rule}")


def is_number(value: object) -> bool:
    """True for a real number: Python int and float and the NumPy integer and floating scalars
    (`numbers.Real`); bool (also NumPy's) and strings are not numbers here."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def require_number(name: str, value: object, unit: str = "") -> None:
    """Raise `InputError` unless ``value`` is a real number (see `is_number`)."""
    require(is_number(value), name, value, unit, "must be a number")


def as_float(name: str, value: object, unit: str = "") -> float:
    """``value`` as a Python float after `require_number` (NumPy scalars become floats, so that
    they hash, print and serialise like the numbers they stand for)."""
    require_number(name, value, unit)
    return float(value)  # type: ignore[arg-type]  # a real number: require_number checked it
