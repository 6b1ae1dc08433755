"""The ``drillstring`` command: the typer app, its command groups and the exit statuses.

Command groups, one module each: `drillstring.cli.simulate` (simulate, params),
`drillstring.cli.stability` (stability), `drillstring.cli.studies` (sweep, design, reproduce,
plot); shared options in `drillstring.cli.options`, file checks in `drillstring.cli.files`.

Exit status: 0 success, 1 a simulation failed (status other than ``ok``) or the command was
interrupted (SIGINT, SIGTERM: "interrupted" and what was kept on stderr; with ``--json`` a JSON
object with ``"status": "interrupted"``), 2 bad input (one line on stderr; with ``--json`` also
a JSON object with ``"status": "input_error"`` on stdout). ``--debug`` shows the traceback.
Every command runs inside `drillstring.interrupt.handle_signals`, so Ctrl-C stops it at the next
check and a study keeps its finished points. Only typer and the standard library are imported
before a command runs, so ``--help`` is fast.
"""

from __future__ import annotations

import sys
import traceback
import warnings
from typing import Annotated, Any

import click
import typer

from drillstring import interrupt
from drillstring._version import __version__
from drillstring.cli import rig, simulate, stability, studies
from drillstring.cli.files import json_text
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
        typer.echo(f"drillstring {__version__}")
        raise typer.Exit()


def _help(ctx: typer.Context, value: bool) -> None:
    if value:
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


def _one_line_warning(
    message: Any, category: Any, filename: Any, lineno: Any, file: Any = None, line: Any = None
) -> None:
    typer.echo(f"drillstring: warning: {message}", err=True)


def _report(status: str, message: str, as_json: bool, label: str = "error: ") -> None:
    """One line on stderr; with ``--json`` also a JSON object on stdout."""
    typer.echo(f"drillstring: {label}{message}", err=True)
    if as_json:
        typer.echo(json_text({"status": status, "message": message}))


def _interrupted_message(error: interrupt.Interrupted) -> str:
    if error.kept is not None and error.store is not None:
        return f"interrupted: {error.kept} points kept in {error.store}, rerun to continue"
    return "interrupted"


def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script; returns the exit status."""
    warnings.showwarning = _one_line_warning
    args = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in args
    as_json = "--json" in args
    args = [a for a in args if a != "--debug"]
    try:
        with interrupt.handle_signals():
            code = app(args=args, standalone_mode=False, prog_name="drillstring")
            interrupt.check()  # a signal after the last check of the command
        return int(code or 0)
    except InputError as error:
        if debug:
            traceback.print_exc()
        _report("input_error", " ".join(str(error).split()), as_json)
        return 2
    except CLICK_ERRORS as error:
        if type(error).__name__ == "NoArgsIsHelpError":  # bare `drillstring`: the help text
            typer.echo(error.format_message())
            return 0
        if debug:
            traceback.print_exc()
        _report("input_error", " ".join(error.format_message().split()), as_json)
        return 2
    except MemoryError as error:  # a request too large for this machine, e.g. a huge grid
        if debug:
            traceback.print_exc()
        _report(
            "input_error",
            f"out of memory ({error or 'MemoryError'}): ask for fewer "
            "points or a coarser resolution",
            as_json,
        )
        return 2
    except interrupt.Interrupted as error:
        _report("interrupted", _interrupted_message(error), as_json, label="")
        return error.exit_code
    except ABORTS:  # a signal before the handlers were installed
        _report("interrupted", "interrupted", as_json, label="")
        return 1
    except Exception as error:  # a bug, not bad input: say so in one line
        if debug:
            traceback.print_exc()
        _report(
            "internal_error",
            f"{type(error).__name__}: {error} (run with --debug for the traceback)",
            as_json,
            label="internal error: ",
        )
        return 1


if __name__ == "__main__":
    sys.exit(main())
