"""The console entry point of ``drillstring``: signal handling first, then the command.

`main` installs the signal handling of `drillstring.interrupt` (`drillstring.interrupt.install`)
before anything else is imported: this module loads only the standard library and
`drillstring.interrupt`, typer and the commands (`drillstring.cli.commands`) come after. Exit
status: 0 success, 1 a simulation failed or the command was interrupted (SIGINT, SIGTERM: one
line saying what was kept, no result), 2 bad input; see `drillstring.cli.commands`.
"""

from __future__ import annotations

import sys

from drillstring import interrupt

TYPE_CHECKING = False  # not typing's, which takes tens of milliseconds to import
if TYPE_CHECKING:
    from typing import Any


def _one_line_warning(
    message: Any, category: Any, filename: Any, lineno: Any, file: Any = None, line: Any = None
) -> None:
    sys.stderr.write(f"drillstring: warning: {message}\n")


def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script (``argv`` None: ``sys.argv``; the process is the
    command, signals are handled from the first line and the process ends here with
    `drillstring.interrupt.exit_process`), or a call with ``argv`` from Python, which returns
    the exit status and restores the signal handlers (`drillstring.interrupt.handle_signals`)."""
    console = argv is None
    args = list(sys.argv[1:] if argv is None else argv)
    as_json = "--json" in args
    if console:
        interrupt.install(lambda error: report_interrupted(error, as_json))
    import warnings

    warnings.showwarning = _one_line_warning
    debug = "--debug" in args
    args = [a for a in args if a != "--debug"]
    if console:
        interrupt.exit_process(_run(args, as_json, debug))
    interrupt.reset()
    with interrupt.handle_signals():
        return _run(args, as_json, debug)


def _run(args: list[str], as_json: bool, debug: bool) -> int:
    from drillstring.cli import commands

    return commands.run(args, as_json, debug)


def report_interrupted(error: interrupt.Interrupted, as_json: bool) -> None:
    """The one line on stderr of an interrupted command (`drillstring.interrupt.message`) and,
    with ``--json``, the one JSON document on stdout; standard library only (the signal guard
    calls it while the main thread may be importing anything)."""
    import json

    text = interrupt.message(error)
    sys.stderr.write(f"drillstring: {text}\n")
    sys.stderr.flush()
    if as_json:
        sys.stdout.write(json.dumps({"status": "interrupted", "message": text}) + "\n")
        sys.stdout.flush()


def __getattr__(name: str) -> Any:
    """``app`` (the typer app) of `drillstring.cli.commands`, imported on first use."""
    if name == "app":
        from drillstring.cli.commands import app

        return app
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


if __name__ == "__main__":
    sys.exit(main())
