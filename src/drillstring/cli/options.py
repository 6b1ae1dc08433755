"""Option definitions shared by the commands: one flag name and one help text per concept.

Flags: ``--model``, ``--params``, ``--out``, ``--store``, ``--jobs``, ``--scheduler``,
``--quiet``, ``--json``, ``--overwrite``, ``--max-duration`` mean the same in every command that
has them. One scheme for quantities (`RENAMED` lists the old spellings, refused with the new
one): the singular is one value (``--wob``, ``--rpm``, ``--inclination``, ``--lead-angle``,
``--spring-stiffness``), the plural a comma list (``--inclinations``, ``--rpms``, ``--cases``,
``--figures``), ``-axis`` an axis ``START:STOP:POINTS`` or a comma list (``--wob-axis``,
``--rpm-axis``, ``--lead-angle-axis``, ``--spring-stiffness-axis``, ``--ast-position-axis``).
Field units at the command line (kN, RPM, deg, kN/m, m), stated in every help text.

Paths are taken as text and checked by `drillstring.cli.files` before any work starts (an empty
string is an error, not the current folder). Default outputs go into one folder per command
under `OUTPUT_ROOT`.

Imports only typer and the standard library, so that ``drillstring --help`` stays fast.
"""

from __future__ import annotations

from collections.abc import Mapping
from enum import StrEnum
from pathlib import Path
from typing import Annotated, Any

import typer
from typer.core import TyperCommand, TyperGroup

from drillstring import interrupt
from drillstring.errors import InputError, require


class _HelpIsTheResult:
    """A command (or group) whose help text (``--help``) is its result: the command is
    complete (`drillstring.interrupt.complete`) before the text is made and printed, so that a
    signal before it prints the interruption alone, and one after it changes nothing."""

    def get_help(self, ctx: Any) -> str:
        interrupt.complete()
        return super().get_help(ctx)  # type: ignore[misc, no-any-return]


class Command(_HelpIsTheResult, TyperCommand):
    """A command of drillstring (`_HelpIsTheResult`)."""


class Group(_HelpIsTheResult, TyperGroup):
    """A command group of drillstring (`_HelpIsTheResult`)."""


#: folder of the default outputs, one subfolder per command (listed in .gitignore)
OUTPUT_ROOT = Path("drillstring-output")

#: simulated time [s] after which an unsettled run or study point stops:
#: `drillstring.simulation.problem.MAX_DURATION` = `drillstring.studies.STUDY_MAX_DURATION` (a
#: test checks that they agree; importing them here would load numba and xarray for ``--help``)
MAX_DURATION_TEXT = "6000"

#: target element length [m] of a rig without a rig file's or an option's
#: (`drillstring.physics.rig_data.DEFAULT_ELEMENT_LENGTH`, checked by a test)
DEFAULT_ELEMENT_LENGTH_TEXT = "50"

#: most elements of a rig's string (`drillstring.physics.rig_data.MAX_ELEMENTS`, checked by a test)
MAX_ELEMENTS_TEXT = "1000"

#: most points one command runs (a study point takes seconds, a stability point milliseconds)
MAX_POINTS = 1_000_000

#: appended to the help of a command that runs simulations
EPILOG = (
    "Exit status: 0 success, 1 a run failed (its status is printed) or was interrupted by "
    "SIGINT/SIGTERM (what was kept is printed), 2 bad input (one line naming the option, the "
    "value and what is expected). --debug shows the traceback of an error."
)
#: appended to the help of a command that runs no simulation (params, rig show, plot)
EPILOG_NO_RUN = (
    "Exit status: 0 success, 1 interrupted by SIGINT/SIGTERM (what was kept is printed), 2 bad "
    "input (one line naming the option, the value and what is expected). --debug shows the "
    "traceback of an error."
)
#: appended to the help of ``stability`` (no simulation: linearisations)
EPILOG_MAP = (
    "Exit status: 0 success, 1 interrupted by SIGINT/SIGTERM (the points kept in the store are "
    "printed), 2 bad input (one line naming the option, the value and what is expected). "
    "--debug shows the traceback of an error."
)

#: the old spellings of renamed options, per command (the command's path after
#: ``drillstring``): old flag -> what to type now. An old spelling is refused with this text
#: (`drillstring.cli.commands`), never accepted with another meaning.
_WOB_AXIS = "the W0 axis is --wob-axis (START:STOP:POINTS or a comma list [kN])"
_RPM_AXIS = "the Omega0 axis is --rpm-axis (START:STOP:POINTS or a comma list [RPM])"
RENAMED: dict[str, dict[str, str]] = {
    "sweep": {
        "--wob": _WOB_AXIS + "; the one W0 of the Omega0 sweep is --fixed-wob",
        "--rpm": _RPM_AXIS + "; the one Omega0 of the W0 sweep is --fixed-rpm",
        "--inclination": "the inclinations are --inclinations (a comma list [deg])",
    },
    "stability": {"--wob": _WOB_AXIS, "--rpm": _RPM_AXIS},
    "design": {
        "--lead-angle": "the lead-angle axis is --lead-angle-axis (START:STOP:POINTS or a comma "
        "list [deg])",
        "--spring-stiffness": "the spring-stiffness axis is --spring-stiffness-axis "
        "(START:STOP:POINTS, log-spaced, or a comma list [kN/m])",
        "--ast-position": "the AST-position axis is --ast-position-axis (START:STOP:POINTS or a "
        "comma list [m above the bit])",
        "--rpm": "the rotary speeds are --rpms (a comma list [RPM])",
        "--inclination": "the inclinations are --inclinations (a comma list [deg])",
    },
    "reproduce": {"--figure": "the figures are --figures (a comma list or all)"},
    "simulate": {
        "--inclinations": "one inclination is --inclination [deg]; several: drillstring sweep "
        "--inclinations",
        "--wob-axis": "one W0 is --wob [kN]; an axis: drillstring sweep or drillstring stability",
        "--rpm-axis": "one Omega0 is --rpm [RPM]; an axis: drillstring sweep or drillstring "
        "stability",
    },
    "rig simulate": {
        "--locked": "rig simulate runs what simulate --rig runs: --model benchmark for the AST "
        "locked, ast for it free, both (default)"
    },
}


def require_points(count: int) -> None:
    """Refuse a grid of more than `MAX_POINTS` points before it is enumerated."""
    require(
        count <= MAX_POINTS,
        "grid",
        f"{count} points",
        "",
        f"at most {MAX_POINTS} points per command: use coarser axes",
    )


#: options that a rig file sets itself (`refuse_with_rig`): name -> why
NOT_WITH_RIG = {
    "inclination": "the rig's well survey sets the inclination along the whole well",
    "inclinations": "the rig's well survey sets the inclination along the whole well",
    "delta": "the rig's contacts along the well replace the paper's split Delta of the "
    "stabilizer friction",
    "params": "the rig file sets the string, the bit and the tool (its lumped reduction is its "
    "parameter set)",
}
#: options for a rig only (`refuse_without_rig`): its discretisation
RIG_ONLY = ("element_length", "elements_per_section")


def given(ctx: typer.Context, name: str) -> bool:
    """Whether the option ``name`` was typed (not left at its default)."""
    source = ctx.get_parameter_source(name)
    return source is not None and source.name != "DEFAULT"


def typed(ctx: typer.Context) -> dict[str, object]:
    """The options of the command that were typed (not left at their default): name -> value."""
    return {name: value for name, value in ctx.params.items() if given(ctx, name)}


def flag(name: str) -> str:
    """The command-line flag of the parameter ``name``."""
    return "--" + name.replace("_", "-")


def refuse_with_rig(given: Mapping[str, object]) -> None:
    """`InputError` for an option among the typed ones, ``given`` (name -> value), that a rig
    file sets itself (`NOT_WITH_RIG`): the flag, the value and why, before any work."""
    for name, why in NOT_WITH_RIG.items():
        if name in given:
            raise InputError(
                f"{flag(name)} = {given[name]!r} is invalid with --rig: {why}; edit the rig "
                "file or leave --rig out"
            )


def refuse_without_rig(given: Mapping[str, object]) -> None:
    """`InputError` for a rig-only option (`RIG_ONLY`) among the typed ones, ``given``, without
    ``--rig``."""
    for name in RIG_ONLY:
        if name in given:
            raise InputError(
                f"{flag(name)} = {given[name]!r} is invalid without --rig: the paper's lumped "
                "models have no elements (give a rig file with --rig)"
            )


def default_output(command: str, name: str = "") -> Path:
    """The default output of ``command``: ``drillstring-output/<command>/<name>``."""
    folder = OUTPUT_ROOT / command
    return folder / name if name else folder


class Model(StrEnum):
    """The models of `drillstring simulate`."""

    benchmark = "benchmark"
    ast = "ast"
    both = "both"


class MapModel(StrEnum):
    """The models of a stability map (one model per map)."""

    benchmark = "benchmark"
    ast = "ast"


RunModel = Annotated[
    Model,
    typer.Option(
        "--model",
        help="model to simulate: benchmark, ast or both; with a rig: ast = its AST free, "
        "benchmark = the same rig with the AST locked (rigid)",
    ),
]
RunWob = Annotated[
    float,
    typer.Option(
        "--wob",
        help="nominal weight on bit W0 [kN] (default 192 kN, the paper's headline case; with a "
        "rig: its top drive's)",
    ),
]
RunRpm = Annotated[
    float,
    typer.Option(
        "--rpm",
        help="top-drive rotary speed Omega0 [RPM] (default 80 RPM, the paper's headline case; "
        "with a rig: its top drive's)",
    ),
]
ResponsePlot = Annotated[
    str | None,
    typer.Option(
        "--plot",
        metavar="FILE",
        help="figure of the time responses (axial bit velocity, bit speed, WOB, TOB) to "
        "write: .png, .pdf, .svg, ...; an existing one is kept unless --overwrite",
    ),
]
Params = Annotated[
    str | None,
    typer.Option(
        "--params",
        metavar="FILE",
        help="TOML file overriding any subset of the built-in "
        "'wildemans2019' set (SI units, see `drillstring params`)",
    ),
]
Store = Annotated[
    str | None,
    typer.Option(
        "--store",
        metavar="FILE",
        help="SQLite results store (default: drillstring-store.sqlite beside the outputs)",
    ),
]
Jobs = Annotated[
    int | None,
    typer.Option(
        "--jobs",
        "-j",
        min=1,
        help="local worker processes, >= 1 (default: all cores)",
    ),
]
MapJobs = Annotated[
    int | None,
    typer.Option(
        "--jobs",
        "-j",
        min=1,
        help="local worker processes, >= 1 (default 1: a map point takes ~1-2 ms, less than "
        "starting a worker)",
    ),
]
Scheduler = Annotated[
    str | None,
    typer.Option(
        "--scheduler",
        metavar="ADDRESS",
        help="address of a running Dask distributed scheduler "
        "(tcp://HOST:PORT) to run the points on instead of "
        "local processes",
    ),
]
Quiet = Annotated[bool, typer.Option("--quiet", "-q", help="print nothing but errors")]
Verbose = Annotated[bool, typer.Option("--verbose", "-v", help="print every finished point")]
NoPlot = Annotated[bool, typer.Option("--no-plot", help="write the dataset only")]
ScheduleFile = Annotated[
    str | None,
    typer.Option(
        "--schedule",
        metavar="FILE",
        help="run the operation of this schedule file (docs/schedules.md): the top drive's speed "
        "set-point, one axial set-point and formation layers over time, in field units; it "
        "replaces a rig file's own [schedule] and [[formation]] part by part; --rpm defaults "
        "to its speed at 0 s, and an axial table's first value sets W0",
    ),
]
Json = Annotated[
    bool,
    typer.Option(
        "--json",
        help="print the result as one strict JSON document on stdout instead of text (also "
        'for bad input: {"status": "input_error", ...}); progress stays on stderr',
    ),
]
Overwrite = Annotated[
    bool,
    typer.Option(
        "--overwrite",
        help="replace existing outputs; without it an existing output is kept and the command "
        "refuses before any work (exit 2)",
    ),
]
StudyFile = Annotated[
    str | None,
    typer.Option(
        "--study",
        metavar="FILE",
        help='TOML study file (kind = "sweep" | "design" and the '
        "options below in field units); command-line options "
        "override it",
    ),
]
MaxDuration = Annotated[
    float | None,
    typer.Option(
        "--max-duration",
        help="simulated time after which an unsettled point stops [s] (default "
        f"{MAX_DURATION_TEXT})",
    ),
]
RunMaxDuration = Annotated[
    float | None,
    typer.Option(
        "--max-duration",
        help="longest simulated time of the automatic stop, without --duration [s] (default "
        f"{MAX_DURATION_TEXT}); a run that has not settled by then fails with status unsettled",
    ),
]
Inclination = Annotated[
    float, typer.Option("--inclination", help="borehole inclination Theta [deg], 0-90")
]
Inclinations = Annotated[
    str | None,
    typer.Option(
        "--inclinations", help="well inclinations Theta [deg], comma list (default 0,45,90)"
    ),
]
Delta = Annotated[
    float, typer.Option("--delta", help="share Delta of stabilizer friction above the AST, 0-1")
]
LeadAngle = Annotated[
    float | None,
    typer.Option(
        "--lead-angle",
        help="AST lead angle beta [deg], 0.1-89.999 (default: parameter set, 45; with a rig: "
        "its AST's)",
    ),
]
SpringStiffness = Annotated[
    float | None,
    typer.Option(
        "--spring-stiffness",
        help="AST spring stiffness K_b [kN/m], in (0, 1e9] (default: parameter set, 1522.5; with "
        "a rig: its AST's)",
    ),
]
ElementLength = Annotated[
    float | None,
    typer.Option(
        "--element-length",
        help="target element length of a rig's string [m], > 0, at most "
        f"{MAX_ELEMENTS_TEXT} elements in all (default: the rig file's, else "
        f"{DEFAULT_ELEMENT_LENGTH_TEXT}; rigs only)",
    ),
]
ElementsPerSection = Annotated[
    int | None,
    typer.Option(
        "--elements-per-section",
        help="elements per tubular section of a rig's string instead of a target length, "
        ">= 1 (default: the rig file's; rigs only)",
    ),
]
Duration = Annotated[
    float | None,
    typer.Option(
        "--duration", help="simulated time [s]; default: stop once the limit cycle has settled"
    ),
]
Dt = Annotated[float | None, typer.Option("--dt", help="time step [s]; default: automatic")]
StepRtol = Annotated[
    float | None,
    typer.Option(
        "--step-rtol",
        help="accuracy target of the automatic step: ROP and efficiency within this relative "
        "error of the converged values, 1e-6 to 0.1 [default: 0.001]",
    ),
]
AllowCoarseStep = Annotated[
    bool,
    typer.Option(
        "--allow-coarse-step",
        help="run a --dt coarser than 20 steps per shortest period or blade "
        "delay (status coarse_step, exit 1)",
    ),
]
Tolerance = Annotated[
    float | None,
    typer.Option(
        "--tolerance",
        help="relative 95 % half-width of ROP and efficiency at which the run stops "
        "[default: 0.005]",
    ),
]


#: the width that the result tables fit in without wrapping (a terminal's default; rich's
#: width where stdout is not a terminal)
TABLE_WIDTH = 80


def rendered(*renderables: Any) -> str:
    """``renderables`` as rich prints them on stdout (its width and colours), as one text to
    print after `drillstring.interrupt.complete` (without its final newline)."""
    from rich.console import Console

    console = Console()
    with console.capture() as captured:
        for renderable in renderables:
            console.print(renderable)
    return captured.get().removesuffix("\n")


def run_settings(
    dt: float | None, step_rtol: float | None, allow_coarse_step: bool, tolerance: float | None
) -> tuple[Any, Any]:
    """The `SolverSettings` and `Accuracy` of ``--dt``, ``--step-rtol``,
    ``--allow-coarse-step`` and ``--tolerance`` (the option's defaults where None); a bad value
    is an `InputError` naming the option as typed (``step_rtol``, ``tolerance``)."""
    from drillstring.numerics.integrator import STEP_ERROR_RTOL, SolverSettings
    from drillstring.simulation.statistics import INTERVAL_RTOL, Accuracy

    try:
        accuracy = Accuracy(interval_rtol=INTERVAL_RTOL if tolerance is None else tolerance)
        settings = SolverSettings(
            dt=dt,
            step_error_rtol=STEP_ERROR_RTOL if step_rtol is None else step_rtol,
            allow_coarse_step=allow_coarse_step,
        )
    except InputError as error:  # the Python names of the two tolerances -> the options'
        text = str(error)
        for name, option in (("step_error_rtol", "step_rtol"), ("interval_rtol", "rtol")):
            text = text.replace(f"{name} = ", f"{option} = ", 1)
        raise InputError(text) from None
    return settings, accuracy
