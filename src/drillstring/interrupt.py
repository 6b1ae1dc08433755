"""Cooperative interruption by SIGINT and SIGTERM.

A long computation (the compiled kernel, a study) must stop promptly on Ctrl-C or a termination
signal without leaving anything half-done: `handle_signals` replaces the handlers with ones that
only set a flag, and long loops call `check` between bounded pieces of work (the integrator runs
the kernel in chunks of bounded length for that reason). `check` raises `Interrupted`, which
carries the signal number (its message names the signal) and what a study kept; the command line
exits with status 1 (`Interrupted.exit_code`: a run that did not complete; every command ends
with 0, 1 or 2). Without `handle_signals` active, `check` only reacts to a flag set by
`request`.

Base layer: imports nothing from drillstring.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType

_requested: list[int] = []  # signal numbers received while handling is active


class Interrupted(Exception):
    """A computation stopped by a signal; ``signum`` is the signal (SIGINT or SIGTERM).

    A study that stops sets ``kept`` (points safely in its store) and ``store`` (the store's
    path, None without a store), so that the command line can say how to continue."""

    def __init__(
        self, signum: int = signal.SIGINT, kept: int | None = None, store: str | None = None
    ) -> None:
        self.signum = signum
        self.kept = kept
        self.store = store
        super().__init__(f"interrupted by {signal.Signals(signum).name}")

    @property
    def exit_code(self) -> int:
        """The command line's exit status: 1, a run that did not complete (the message names
        the signal's effect and what was kept; statuses are 0, 1 or 2 only)."""
        return 1


def request(signum: int = signal.SIGINT) -> None:
    """Ask the running computation to stop at its next `check`."""
    _requested.append(signum)


def clear() -> None:
    """Forget a pending interruption request."""
    _requested.clear()


def requested() -> int | None:
    """The first signal received since the last `clear`, or None."""
    return _requested[0] if _requested else None


def check() -> None:
    """Raise `Interrupted` if a stop was requested."""
    if _requested:
        raise Interrupted(_requested[0])


def _handler(signum: int, frame: FrameType | None) -> None:
    request(signum)


@contextmanager
def handle_signals() -> Iterator[None]:
    """Within the block, SIGINT and SIGTERM set the flag instead of raising at an arbitrary
    point (in the main thread only; elsewhere the block changes nothing). The flag is cleared on
    entry and on exit: a request belongs to the block it arrived in (which acted on it), and a
    library call after it, e.g. in the same notebook, must not find it pending."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    clear()
    previous = {s: signal.signal(s, _handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        clear()
