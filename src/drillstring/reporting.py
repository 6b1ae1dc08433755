"""Cooperative progress reports from long computations, the companion of `drillstring.interrupt`.

A long single run gives no sign of life of its own: the integrator calls `report` between its
bounded kernel pieces (with the simulated time) and the runner after each analysis of a chunk
(with the relative 95 % half-width reached so far). Nothing happens unless a caller installed a
reporter with `reporting`; the command line installs one that prints a live line
(`drillstring.cli.progress.LiveLine`). A reporter must be cheap and must not raise.

Base layer: imports nothing from drillstring.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from contextlib import contextmanager

#: a reporter: called with the simulated time [s] and the relative 95 % half-width of ROP and
#: efficiency reached so far (nan where none is known yet)
Reporter = Callable[[float, float], None]

_reporters: list[Reporter] = []


def report(t: float, interval: float = math.nan) -> None:
    """Tell the installed reporters (none: nothing happens) that the run is at simulated time
    ``t`` [s] with the relative half-width ``interval``."""
    for reporter in _reporters:
        reporter(t, interval)


@contextmanager
def reporting(reporter: Reporter) -> Iterator[None]:
    """Within the block, `report` calls ``reporter``."""
    _reporters.append(reporter)
    try:
        yield
    finally:
        _reporters.remove(reporter)
