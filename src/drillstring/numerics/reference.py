"""The ``moreau-python`` method, a debugging backend of ``moreau`` (not an independent reference):
the compiled kernel's own source, run by the Python interpreter.

`interpreted` executes fresh copies of the compiled law modules (`drillstring.laws`) and of
`drillstring.numerics.kernel` from their source with numba's ``njit`` replaced by the identity,
each copy's compiled functions rebound to the other copies', and a fresh copy of
`drillstring.numerics.integrator` whose ``kernel`` is that copy. The scheme, its laws, solver,
counters and record layout are therefore the kernel's, line for line, whatever the kernel
becomes: a debugging backend (a breakpoint or a print inside the step loop works), and the
plain-Python reference of the benchmark's speed ratios (benchmarks/run.py); it agrees with the
kernel to round-off (tests/test_problem.py). It is not an independent check of the method: that
is the regularised method as its smoothing goes to zero (tests/test_regularised_convergence.py).
Nothing of it is compiled: a step takes about 50-300 us instead of 50-250 ns.
"""

from __future__ import annotations

import functools
import importlib.util
import sys
import types
from typing import Any

from drillstring.laws import bit, coulomb, cutting, projections, stiction, stop, wearflat
from drillstring.numerics import integrator, kernel  # the compiled ones are imported first

#: the compiled modules, in the order of their imports (each copy's compiled globals are rebound
#: to the copies made before it)
COMPILED = (projections, wearflat, coulomb, bit, stop, cutting, stiction, kernel)


def _identity(*args: Any, **kwargs: Any) -> Any:
    """Stand-in for numba.njit, bare (``@njit``) or with options (``@njit(cache=True)``)."""
    if len(args) == 1 and callable(args[0]) and not kwargs:
        return args[0]
    return lambda function: function


def _copy(module: types.ModuleType, name: str, **bindings: Any) -> types.ModuleType:
    """A fresh module ``name`` executed from the source of ``module`` with numba's njit replaced
    by `_identity` while it runs; ``bindings`` then replace some of its globals."""
    spec = importlib.util.spec_from_file_location(name, module.__file__)
    assert spec is not None and spec.loader is not None
    copy = importlib.util.module_from_spec(spec)
    numba = sys.modules.get("numba")
    stub = types.ModuleType("numba")
    stub.njit = _identity  # type: ignore[attr-defined]  # a bare module standing in for numba
    sys.modules["numba"], sys.modules[name] = stub, copy
    try:
        spec.loader.exec_module(copy)
    finally:
        if numba is not None:
            sys.modules["numba"] = numba
        else:
            del sys.modules["numba"]
    copy.__dict__.update(bindings)
    return copy


def _rebound(copy: types.ModuleType, copies: dict[str, types.ModuleType]) -> None:
    """Replace each compiled function (a numba dispatcher, ``py_func``) that ``copy`` imported
    by the function of the same name in the interpreted copy of its module."""
    for name, value in list(vars(copy).items()):
        function = getattr(value, "py_func", None)
        if function is not None and function.__module__ in copies:
            setattr(copy, name, getattr(copies[function.__module__], function.__name__))


@functools.cache
def interpreted() -> types.ModuleType:
    """The integrator module driving the uncompiled kernel (built once per process); its
    `Integrator` has the interface and state layout of the compiled one."""
    copies: dict[str, types.ModuleType] = {}
    for module in COMPILED:
        copy = _copy(module, f"{module.__name__}_interpreted")
        _rebound(copy, copies)
        copies[module.__name__] = copy
    python_kernel = copies[kernel.__name__]
    return _copy(integrator, "drillstring.numerics._integrator_interpreted", kernel=python_kernel)
