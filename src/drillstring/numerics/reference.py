"""The ``moreau-python`` method, a debugging backend of ``moreau`` (not an independent reference):
the compiled kernel's own source, run by the Python interpreter.

`interpreted` executes a fresh copy of `drillstring.numerics.kernel` from its source with numba's
``njit`` replaced by the identity, and a fresh copy of `drillstring.numerics.integrator` whose
``kernel`` is that copy. The scheme, its laws, solver, counters and record layout are therefore
the kernel's, line for line, whatever the kernel becomes: the plain-Python transliteration that
the compiled kernel's speed is measured against (benchmarks/run.py); it agrees with the kernel to
round-off (tests/test_problem.py), which catches miscompilation only, not an error of the scheme
(the independent check of the scheme is the method ``regularised``). Nothing of it is
compiled: a step takes about 50-300 us instead of 50-250 ns.
"""

from __future__ import annotations

import functools
import importlib.util
import sys
import types
from typing import Any

from drillstring.numerics import integrator, kernel  # the compiled ones are imported first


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


@functools.cache
def interpreted() -> types.ModuleType:
    """The integrator module driving the uncompiled kernel (built once per process); its
    `Integrator` has the interface and state layout of the compiled one."""
    python_kernel = _copy(kernel, "drillstring.numerics._kernel_interpreted")
    return _copy(integrator, "drillstring.numerics._integrator_interpreted", kernel=python_kernel)
