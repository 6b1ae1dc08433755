"""The ``drillstring`` command's typer app, its command groups and the exit statuses (imported by
`drillstring.cli.main` once the signal handlers are installed).

Command groups, one module each: `drillstring.cli.simulate` (simulate, params),
`drillstring.cli.stability` (stability), `drillstring.cli.studies` (sweep, design, reproduce,
plot); shared options in `drillstring.cli.options`, file checks in `drillstring.cli.files`.

Exit status: 0 success, 1 a simulation failed (status other than ``ok``) or the command was
interrupted (SIGINT, SIGTERM: "interrupted" and what was kept on stderr; with ``--json`` a JSON
object with ``"status": "interrupted"``), 2 bad input (one line on stderr; with ``--json`` also
a JSON object with ``"status": "input_error"`` on stdout). ``--debug`` shows the traceback.
Signals follow the rule of `drillstring.interrupt`: a command prints its result only once its work
is done (`drillstring.interrupt.complete`); an interrupted one prints one line saying what was
kept and no result, and any error after a signal is reported as the interruption. Only typer and
the standard library are imported before a command runs, so ``--help`` is fast.
"""

from __future__ import annotations

import threading
import traceback
from typing import Annotated

import click
import typer

from drillstring import interrupt
from drillstring._version import __version__
from drillstring.cli import rig, simulate, stability, studies
from drillstring.cli.files import json_text
from drillstring.cli.main import report_interrupted
from drillstring.errors import InputError

try:  # typer >= 0.22 ships its own copy of click
    from typer._click import exceptions as _typer_click

    CLICK_ERRORS: tuple[type[click.ClickException | _typer_click.ClickException], ...] = (
        click.ClickException,
        _typer_click.ClickException,
    )
    #: a Ctrl-C before the signal handlers were installed: click's Abort or KeyboardInterrupt
    ABORTS: tuple[type[BaseException], ...] = (
        click.exceptions.Abort,
        typer.Abort,
        KeyboardInterrupt,
    )
except ImportError:  # pragma: no cover - older typer uses click itself
    CLICK_ERRORS = (click.ClickException,)
    ABORTS = (click.exceptions.Abort, KeyboardInterrupt)

# the group's --help is declared below: typer's own one is coerced through pydantic whenever a
# subcommand runs (its value is None then, not a bool), which costs ~0.1 s of every start
app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
    add_help_option=False,
    help="Drill-string dynamics with an anti-stall tool (Wildemans et al. 2019).",
)


def _version(value: bool) -> None:
    if value:
        interrupt.complete()
        typer.echo(f"drillstring {__version__}")
        raise typer.Exit()


def _help(ctx: typer.Context, value: bool) -> None:
    if value:
        interrupt.complete()
        typer.echo(ctx.get_help())
        raise typer.Exit()


@app.callback()
def _root(
    debug: Annotated[
        bool,
        typer.Option(
            "--debug", help="show the traceback of an error (also accepted after the command)"
        ),
    ] = False,
    version: Annotated[
        bool,
        typer.Option(
            "--version", callback=_version, is_eager=True, help="print the version and exit"
        ),
    ] = False,
    show_help: Annotated[
        bool,
        typer.Option("--help", callback=_help, is_eager=True, help="Show this message and exit."),
    ] = False,
) -> None:
    """Drill-string dynamics with an anti-stall tool (Wildemans et al. 2019)."""


for group in (simulate, stability, studies, rig):
    group.register(app)


def _report(status: str, message: str, as_json: bool, label: str = "error: ") -> None:
    """One line on stderr; with ``--json`` also a JSON object on stdout (the only one: a
    command prints its result only once it is complete, and then reports nothing else)."""
    typer.echo(f"drillstring: {label}{message}", err=True)
    if as_json:
        typer.echo(json_text({"status": status, "message": message}))


def _pending_interruption() -> interrupt.Interrupted | None:
    """The interruption behind an error: a signal that arrived before the command completed
    (e.g. a worker pool broken by the SIGTERM to the whole process group)."""
    signum = interrupt.requested()
    if signum is None or interrupt.completed():
        return None
    return interrupt.Interrupted(signum)


def run(args: list[str], as_json: bool, debug: bool) -> int:
    """Run the command of ``args`` (without ``--debug``) and return its exit status, with
    every error and interruption reported in one line (`drillstring.cli.main`)."""
    try:
        code = app(args=args, standalone_mode=False, prog_name="drillstring")
        interrupt.complete()  # a signal after the last check of a command that printed nothing
        return int(code or 0)
    except interrupt.Interrupted as error:
        _settle()
        report_interrupted(error, as_json)
        return error.exit_code
    except ABORTS:  # a KeyboardInterrupt: a signal before the handlers were installed
        _settle()
        report_interrupted(interrupt.Interrupted(interrupt.requested() or 2), as_json)
        return 1
    except Exception as error:  # bad input, a click usage error, out of memory or a bug
        stop = _pending_interruption()
        _settle()
        if stop is not None:  # an error after a signal: the signal's consequence
            report_interrupted(stop, as_json)
            return 1
        return _report_error(error, as_json, debug)


def _settle() -> None:
    """Take the right to report (`drillstring.interrupt.claim`); if the signal guard is already
    reporting, wait for it to end the process."""
    if not interrupt.claim():
        threading.Event().wait()


def _report_error(error: BaseException, as_json: bool, debug: bool) -> int:
    """Report an error in one line; its exit status."""
    if isinstance(error, CLICK_ERRORS) and type(error).__name__ == "NoArgsIsHelpError":
        typer.echo(error.format_message())  # bare `drillstring`: the help text
        return 0
    if debug:
        traceback.print_exc()
    if isinstance(error, InputError):
        _report("input_error", " ".join(str(error).split()), as_json)
        return 2
    if isinstance(error, CLICK_ERRORS):
        _report("input_error", " ".join(error.format_message().split()), as_json)
        return 2
    if isinstance(error, MemoryError):  # a request too large for this machine, e.g. a huge grid
        _report(
            "input_error",
            f"out of memory ({error or 'MemoryError'}): ask for fewer "
            "points or a coarser resolution",
            as_json,
        )
        return 2
    _report(  # a bug, not bad input: say so in one line
        "internal_error",
        f"{type(error).__name__}: {error} (run with --debug for the traceback)",
        as_json,
        label="internal error: ",
    )
    return 1
