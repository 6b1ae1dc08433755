"""What the commands show while they work: the one-time kernel compilation and the progress bar
over study points. Messages go to stderr so that stdout stays clean for pipes and ``--json``.

Imports rich only when called (``--help`` stays fast).
"""

from __future__ import annotations

import hashlib
import os
import sys
from contextlib import nullcontext
from pathlib import Path
from typing import Any

from drillstring import interrupt

COMPILE_MESSAGE = "compiling the kernel once, about 20 s; later runs start at once"


def stderr_console() -> Any:
    from rich.console import Console

    return Console(stderr=True)


def kernel_cached() -> bool:
    """Whether numba's on-disk cache of the kernel is current, judged cheaply without importing
    numba: an index file (``kernel.advance-*.nbi``) of the time loop in the cache folder
    (``$NUMBA_CACHE_DIR`` if set, else ``numerics/__pycache__``) that holds the source stamp
    numba compares, the SHA-256 digest of ``numerics/kernel.py`` (numba >= 0.60: the content,
    not the modification time, so that a checkout that rewrites the file unchanged keeps the
    cache). numba recompiles on a stale or missing index."""
    source = Path(__file__).resolve().parents[1] / "numerics" / "kernel.py"
    pattern = f"kernel.advance-*.py{sys.version_info.major}{sys.version_info.minor}.nbi"
    folder = os.environ.get("NUMBA_CACHE_DIR")
    indexes = (
        Path(folder).rglob(pattern) if folder else (source.parent / "__pycache__").glob(pattern)
    )
    try:
        digest = hashlib.sha256(source.read_bytes()).digest()
        return any(digest in index.read_bytes() for index in indexes)
    except OSError:
        return False


def compile_kernel(quiet: bool) -> None:
    """Compile the kernel now, with a message and a spinner, if its cache is missing or stale
    (a first run); otherwise do nothing. A very short benchmark run compiles every kernel
    function that a simulation uses; forked worker processes inherit the compiled code."""
    if kernel_cached():
        return
    console = stderr_console()
    status = console.status(COMPILE_MESSAGE) if console.is_terminal and not quiet else nullcontext()
    if not quiet and not console.is_terminal:
        console.print(COMPILE_MESSAGE)
    with status:
        from drillstring.simulation.runner import simulate

        simulate("benchmark", duration=0.01)
    interrupt.check()


def run_with_progress(run: Any, quiet: bool, verbose: bool, **kwargs: Any) -> Any:
    """Call ``run(on_point=..., on_start=..., **kwargs)`` with a progress bar over points (rate
    and ETA) on a terminal; silent with ``quiet`` or when stderr is not a terminal."""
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

    def on_start(total: int, reused: int) -> None:
        progress.update(task, total=total)
        if verbose:
            console.print(f"{total} points, {reused} already in the store")

    def on_point(point: Any, result: Any, reused: bool) -> None:
        progress.advance(task)
        elapsed = progress.tasks[0].elapsed or 0.0
        done = progress.tasks[0].completed
        progress.update(task, rate=f"{done / elapsed:.2f} pt/s" if elapsed > 0 else "")
        if verbose and not reused:
            console.print(escape(point_text(point, result)))

    with progress:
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
