"""What the commands show while they work: the one-time kernel compilation and the progress over
study points. Messages go to stderr so that stdout stays clean for pipes and ``--json``.

On a terminal, a spinner (compilation) and a progress bar (points); elsewhere (a log file, CI,
a notebook cell, a pipe) plain lines, at most one every `PLAIN_INTERVAL` seconds, so that a
person reading a log sees the work advance. ``quiet`` silences both.

Imports rich only when called (``--help`` stays fast).
"""

from __future__ import annotations

import hashlib
import math
import os
import struct
import sys
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager, nullcontext
from pathlib import Path
from typing import Any

from drillstring import interrupt

#: measured: the first `drillstring simulate` takes 19 s with an empty numba cache, 2.4 s with
#: it (`python benchmarks/run.py --only newcomer`, idle 2-core machine)
COMPILE_MESSAGE = "compiling the kernel once (about 20 s); later runs start at once"

#: seconds between two plain progress lines (stderr not a terminal)
PLAIN_INTERVAL = 5.0


def _duration_text(seconds: float) -> str:
    """``seconds`` as "12 s", "3.4 min" or "2.1 h"."""
    if seconds < 100:
        return f"{seconds:.0f} s"
    if seconds < 6000:
        return f"{seconds / 60:.1f} min"
    return f"{seconds / 3600:.1f} h"


class PlainProgress:
    """Plain progress lines for a reader of a log: ``LABEL: DONE/TOTAL points (F failed),
    RATE points/s, about T left``, at most one every ``interval`` seconds (and the last one
    always), written by ``write``."""

    def __init__(
        self,
        write: Callable[[str], None],
        label: str = "points",
        interval: float = PLAIN_INTERVAL,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.write, self.label, self.interval, self.clock = write, label, interval, clock
        self.start = clock()
        self.last = self.start
        self.total: int | None = None
        self.done = 0
        self.failed = 0

    def line(self) -> str:
        """The current progress as one line."""
        elapsed = self.clock() - self.start
        total = "?" if self.total is None else str(self.total)
        text = f"{self.label}: {self.done}/{total} points ({self.failed} failed)"
        if self.done > 0 and elapsed > 0:
            rate = self.done / elapsed
            text += f", {rate:.3g} points/s"
            if self.total is not None and self.total >= self.done:
                text += f", about {_duration_text((self.total - self.done) / rate)} left"
        return text + f", {_duration_text(elapsed)} elapsed"

    def advance(self, failed: bool = False) -> None:
        """One more point done (``failed``: with a status other than ok); a line if the last
        one is ``interval`` seconds old or this was the last point."""
        self.done += 1
        self.failed += failed
        now = self.clock()
        if now - self.last >= self.interval or self.done == self.total:
            self.last = now
            self.write(self.line())


@contextmanager
def ticking(
    write: Callable[[str], None], message: str, interval: float = PLAIN_INTERVAL
) -> Iterator[None]:
    """Within the block, ``message`` at once and then "... still working (T)" every
    ``interval`` seconds from a daemon thread (a blocking call such as numba's compilation
    gives no progress of its own)."""
    write(message)
    stop = threading.Event()
    start = time.monotonic()

    def tick() -> None:
        while not stop.wait(interval):
            write(f"... still working ({_duration_text(time.monotonic() - start)})")

    thread = threading.Thread(target=tick, daemon=True)
    thread.start()
    try:
        yield
    finally:
        stop.set()
        thread.join()


def stderr_console() -> Any:
    from rich.console import Console

    return Console(stderr=True)


def kernel_cached() -> bool:
    """Whether numba's on-disk cache of the kernel is current, judged cheaply without importing
    numba: an index file (``kernel.advance-*.nbi``) of the time loop in the cache folder
    (``$NUMBA_CACHE_DIR`` if set, else ``numerics/__pycache__``) that holds the source stamp
    numba compares: from numba 0.68 the SHA-256 digest of ``numerics/kernel.py`` (the content,
    so that a checkout that rewrites the file unchanged keeps the cache), before it the file's
    modification time (a pickled float, searched as its 8 bytes). numba recompiles on a stale
    or missing index."""
    source = Path(__file__).resolve().parents[1] / "numerics" / "kernel.py"
    pattern = f"kernel.advance-*.py{sys.version_info.major}{sys.version_info.minor}.nbi"
    folder = os.environ.get("NUMBA_CACHE_DIR")
    indexes = (
        Path(folder).rglob(pattern) if folder else (source.parent / "__pycache__").glob(pattern)
    )
    try:
        stamps = (
            hashlib.sha256(source.read_bytes()).digest(),
            struct.pack(">d", source.stat().st_mtime),
        )
        return any(
            any(stamp in content for stamp in stamps)
            for content in (index.read_bytes() for index in indexes)
        )
    except OSError:
        return False


def compile_kernel(quiet: bool) -> None:
    """Compile the kernel now, with a message and a spinner, if its cache is missing or stale
    (a first run); otherwise do nothing. A very short benchmark run compiles every kernel
    function that a simulation uses; forked worker processes inherit the compiled code."""
    if kernel_cached():
        return
    console = stderr_console()
    if quiet:
        status: Any = nullcontext()
    elif console.is_terminal:
        status = console.status(COMPILE_MESSAGE)
    else:
        status = ticking(_plain_writer(console), COMPILE_MESSAGE)
    with status:
        from drillstring.simulation.runner import simulate

        simulate("benchmark", duration=0.01)
    interrupt.check()


def is_progress_line(line: str) -> bool:
    """Whether ``line`` of stderr is one of the progress lines of this module (`PlainProgress`,
    `LiveLine`, the compilation's message and ticks), which a reader of a log or a test tells
    apart from the one-line messages of a command's outcome."""
    return (
        line.startswith(("points: ", "... still working (", COMPILE_MESSAGE))
        or " s simulated (of at most " in line
    )


#: a single run shows its live line once it has lasted this long [s]
LIVE_AFTER = 3.0


class LiveLine:
    """The live line of a single run (`drillstring.reporting` reporter): "LABEL: t = T s
    simulated (of at most M s), ROP and η known to X %, E s elapsed", once the run has lasted
    `LIVE_AFTER` seconds and then at most every ``interval`` seconds."""

    def __init__(
        self,
        write: Callable[[str], None],
        label: str,
        longest: float,
        interval: float = PLAIN_INTERVAL,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.write, self.label, self.longest = write, label, longest
        self.interval, self.clock = interval, clock
        self.start = clock()
        self.last = self.start + LIVE_AFTER - interval  # the first line at LIVE_AFTER
        self.interval_reached = math.nan

    def __call__(self, t: float, interval: float) -> None:
        if math.isfinite(interval):
            self.interval_reached = interval
        now = self.clock()
        if now - self.last < self.interval:
            return
        self.last = now
        text = f"{self.label}: t = {t:.1f} s simulated (of at most {self.longest:g} s)"
        if math.isfinite(self.interval_reached):
            text += f", ROP and η known to ±{100 * self.interval_reached:.2g} %"
        self.write(text + f", {_duration_text(now - self.start)} elapsed")


@contextmanager
def live_line(label: str, longest: float, quiet: bool) -> Iterator[None]:
    """Within the block, a `LiveLine` on stderr for the single run ``label`` of at most
    ``longest`` simulated seconds (nothing with ``quiet``)."""
    if quiet:
        yield
        return
    from drillstring import reporting

    with reporting.reporting(LiveLine(_plain_writer(stderr_console()), label, longest)):
        yield


def _plain_writer(console: Any) -> Callable[[str], None]:
    """Write a plain line to ``console`` (no markup, no wrapping, no highlighting)."""

    def write(text: str) -> None:
        console.print(text, markup=False, highlight=False, soft_wrap=True)

    return write


def _failed(result: Any) -> bool:
    """Whether a point's result has a status other than ok (results without a status, e.g. a
    stability point's, never fail)."""
    status = getattr(result, "status", "ok")
    return str(getattr(status, "value", status)) != "ok"


def run_with_progress(run: Any, quiet: bool, verbose: bool, **kwargs: Any) -> Any:
    """Call ``run(on_point=..., on_start=..., **kwargs)`` with the progress over points: a
    progress bar (rate and ETA) on a terminal, `PlainProgress` lines elsewhere; silent with
    ``quiet``."""
    from rich.markup import escape
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    console = stderr_console()
    progress = Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[rate]}"),
        TimeElapsedColumn(),
        TextColumn("ETA"),
        TimeRemainingColumn(),
        console=console,
        disable=quiet or not console.is_terminal,
        transient=False,
    )
    task = progress.add_task("points", total=None, rate="")
    plain = None if quiet or console.is_terminal else PlainProgress(_plain_writer(console))

    def on_start(total: int, reused: int) -> None:
        progress.update(task, total=total)
        if plain is not None:
            plain.total = total
        if verbose:
            console.print(f"{total} points, {reused} already in the store")

    def on_point(point: Any, result: Any, reused: bool) -> None:
        progress.advance(task)
        if plain is not None:
            plain.advance(_failed(result))
        elapsed = progress.tasks[0].elapsed or 0.0
        done = progress.tasks[0].completed
        progress.update(task, rate=f"{done / elapsed:.2f} pt/s" if elapsed > 0 else "")
        if verbose and not reused:
            console.print(escape(point_text(point, result)))

    # a disabled bar is not entered: rich before 14 ends even a disabled live display with a
    # newline on stderr, which would stand before a command's one-line message
    with progress if not progress.disable else nullcontext():
        return run(on_point=on_point, on_start=on_start, **kwargs)


def point_text(point: Any, result: Any) -> str:
    """One line describing a finished study point."""
    from drillstring.physics.conditions import RPM

    design = ""
    if point.model == "ast":
        design = f", Δ = {point.Delta:g}"
        if point.lead_angle is not None:
            design += f", β = {point.lead_angle:g}°"
        if point.K_b is not None:
            design += f", K_b = {point.K_b / 1e3:.4g} kN/m"
    if getattr(point, "ast_position", None) is not None:  # a rig's (docs/rigs.md)
        design += f", AST at {point.ast_position:g} m"
    eff = result.measures.get("efficiency", float("nan"))
    wall = result.measures.get("wall_time", float("nan"))
    return (
        f"{point.model}, W0 = {point.W0 / 1e3:g} kN, {point.Omega0 / RPM:.4g} RPM, "
        f"Θ = {point.inclination:g}°{design}: {result.status}, η = {eff:.4f} "
        f"({wall:.1f} s)" + (f" - {result.message}" if result.message else "")
    )
