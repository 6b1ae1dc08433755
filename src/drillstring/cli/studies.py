"""Study commands of the command line: ``sweep``, ``design``, ``reproduce`` and ``plot``.

`register` adds them to the ``drillstring`` typer app (see `drillstring.cli.main`). Points run through
`drillstring.studies`; every finished point is committed to the SQLite store beside the outputs
(`drillstring.studies.store.DEFAULT_NAME`), so an interrupted command picks up where it stopped.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Optional

import typer
from rich.console import Console
from rich.markup import escape
from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn,
                           TimeElapsedColumn, TimeRemainingColumn)
from rich.table import Table

from drillstring.errors import InputError
from drillstring.physics.parameters import load_parameters
from drillstring.physics.conditions import RPM
from drillstring.studies.store import default_store_path
from drillstring.studies import (STUDY_MAX_DURATION, Point, PointResult, Study, StudyOutcome, best_designs,
                      load, load_study_file, robust_design, run_studies, save,
                      study_from_options)

#: messages go to stderr so that stdout stays clean for pipes
console = Console(stderr=True)

StudyFile = Annotated[Optional[Path], typer.Option(
    "--study", help="TOML study file (kind = \"sweep\" | \"design\" and the options below in "
                    "field units); command-line options override it.")]
Out = Annotated[Optional[Path], typer.Option(
    "--out", help="NetCDF dataset to write (default: ./<command>.nc); figures go beside it")]
StoreOpt = Annotated[Optional[Path], typer.Option(
    "--store", help="SQLite results store (default: drillstring-store.sqlite beside the "
                    "outputs)")]
Jobs = Annotated[Optional[int], typer.Option(
    "--jobs", "-j", help="local worker processes (default: all cores)")]
Scheduler = Annotated[Optional[str], typer.Option(
    "--scheduler", help="address of a Dask distributed scheduler (e.g. tcp://host:8786) to run "
                        "the points on instead of local processes")]
MaxDuration = Annotated[Optional[float], typer.Option(
    "--max-duration", help=f"simulated time after which an unsettled point stops [s] "
                           f"(default {STUDY_MAX_DURATION:g})")]
Params = Annotated[Optional[Path], typer.Option(
    "--params", help="TOML file overriding any subset of the built-in 'wildemans2019' set "
                     "(SI units, see `drillstring params`).")]
Inclinations = Annotated[Optional[str], typer.Option(
    "--inclinations", help="well inclinations Theta [deg], comma list (default 0,45,90)")]
Quiet = Annotated[bool, typer.Option("--quiet", "-q", help="print nothing but errors")]
Verbose = Annotated[bool, typer.Option("--verbose", "-v", help="print every finished point")]
NoPlot = Annotated[bool, typer.Option("--no-plot", help="write the dataset only")]


def _point_text(point: Point, result: PointResult) -> str:
    design = ""
    if point.model == "ast":
        design = f", Δ = {point.Delta:g}"
        if point.lead_angle is not None:
            design += f", β = {point.lead_angle:g}°"
        if point.K_b is not None:
            design += f", K_b = {point.K_b / 1e3:.4g} kN/m"
    eff = result.measures.get("efficiency", float("nan"))
    wall = result.measures.get("wall_time", float("nan"))
    return (f"{point.model}, W0 = {point.W0 / 1e3:g} kN, {point.Omega0 / RPM:.4g} RPM, "
            f"Θ = {point.inclination:g}°{design}: {result.status}, η = {eff:.4f} "
            f"({wall:.1f} s)" + (f" - {result.message}" if result.message else ""))


def run_with_progress(run: Any, quiet: bool, verbose: bool, **kwargs: Any) -> Any:
    """Call ``run(on_point=..., on_start=..., **kwargs)`` with a progress bar over points (rate
    and ETA) on a terminal; silent with ``quiet`` or when stderr is not a terminal."""
    progress = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                        TextColumn("{task.fields[rate]}"), TimeElapsedColumn(),
                        TextColumn("ETA"), TimeRemainingColumn(), console=console,
                        disable=quiet or not console.is_terminal, transient=False)
    task = progress.add_task("points", total=None, rate="")

    def on_start(total: int, reused: int) -> None:
        progress.update(task, total=total)
        if verbose:
            console.print(f"{total} points, {reused} already in the store")

    def on_point(point: Point, result: PointResult, reused: bool) -> None:
        progress.advance(task)
        elapsed = progress.tasks[0].elapsed or 0.0
        done = progress.tasks[0].completed
        progress.update(task, rate=f"{done / elapsed:.2f} pt/s" if elapsed > 0 else "")
        if verbose and not reused:
            console.print(escape(_point_text(point, result)))

    with progress:
        return run(on_point=on_point, on_start=on_start, **kwargs)


def _run_study(study: Study, out: Path, store: Path | None, jobs: int | None,
               scheduler: str | None, quiet: bool, verbose: bool, plot: bool) -> StudyOutcome:
    store = store if store is not None else default_store_path(out)
    outcome = run_with_progress(run_studies, quiet, verbose, studies=[study], store=store,
                                jobs=jobs, scheduler=scheduler)
    save(outcome.datasets[0], out)
    written = [out]
    if plot:
        from drillstring.plotting.studies import plot_dataset

        written += plot_dataset(outcome.datasets[0], out.parent, stem=f"{out.stem}_")
    if not quiet:
        failed = int(sum((outcome.datasets[0][v] != "ok").sum()
                         for v in outcome.datasets[0].data_vars if v.startswith("status")))
        console.print(f"{outcome.computed} points computed, {outcome.reused} reused from "
                      f"{store}; {failed} grid points failed (stored with their status); "
                      f"{outcome.wall_time:.1f} s")
        for path in written:
            console.print(f"wrote {path}")
    return outcome


def _options(kind: str, study_file: Path | None, given: dict[str, Any]) -> dict[str, Any]:
    options: dict[str, Any] = {}
    if study_file is not None:
        file_kind, options = load_study_file(study_file)
        if file_kind != kind:
            raise InputError(f"study file '{study_file}' has kind = '{file_kind}': use "
                             f"`drillstring {file_kind}`")
    options.update({k: v for k, v in given.items() if v is not None})
    return options


def sweep(
    study_file: StudyFile = None,
    wob: Annotated[Optional[str], typer.Option(
        help="W0 axis [kN]: START:STOP:POINTS or comma list (default 155:225:8)")] = None,
    rpm: Annotated[Optional[str], typer.Option(
        help="Omega0 axis [RPM]: START:STOP:POINTS or comma list (default 30:150:7)")] = None,
    fixed_wob: Annotated[Optional[float], typer.Option(
        help="W0 of the Omega0 sweep [kN] (default 184)")] = None,
    fixed_rpm: Annotated[Optional[float], typer.Option(
        help="Omega0 of the W0 sweep [RPM] (default 80)")] = None,
    inclinations: Inclinations = None,
    cases: Annotated[Optional[str], typer.Option(
        help="comma list of benchmark, ast_delta0, ast_delta1 (default all)")] = None,
    max_duration: MaxDuration = None, params: Params = None, out: Out = None,
    store: StoreOpt = None, jobs: Jobs = None, scheduler: Scheduler = None, quiet: Quiet = False,
    verbose: Verbose = False, no_plot: NoPlot = False,
) -> None:
    """Operating-condition study (Figs. 8-10): ROP and efficiency against W0 and Omega0.

    Per inclination, for the benchmark and the AST with Delta = 0 and 1. Writes the dataset
    (NetCDF) and its figures; finished points are kept in the store and reused on a rerun."""
    options = _options("sweep", study_file, dict(
        wob=wob, rpm=rpm, fixed_wob=fixed_wob, fixed_rpm=fixed_rpm, inclinations=inclinations,
        cases=cases, max_duration=max_duration, params=params))
    study = study_from_options("sweep", options)
    _run_study(study, out or Path("sweep.nc"), store, jobs, scheduler, quiet, verbose,
               not no_plot)


def design(
    study_file: StudyFile = None,
    lead_angle: Annotated[Optional[str], typer.Option(
        help="lead-angle axis beta [deg]: START:STOP:POINTS or comma list (default 10:70:13)")]
    = None,
    spring_stiffness: Annotated[Optional[str], typer.Option(
        help="spring-stiffness axis K_b [kN/m], log-spaced START:STOP:POINTS or comma list "
             "(default 50:11133:5)")] = None,
    rpms: Annotated[Optional[str], typer.Option(
        help="rotary speeds Omega0 [RPM], comma list (default 50,120)")] = None,
    inclinations: Inclinations = None,
    wob: Annotated[Optional[float], typer.Option(
        help="nominal WOB W0 [kN] (default 201, the figure captions; the paper's text says "
             "171)")] = None,
    delta: Annotated[Optional[float], typer.Option(
        help="share Delta of stabilizer friction above the AST (default 1)")] = None,
    max_duration: MaxDuration = None, params: Params = None, out: Out = None,
    store: StoreOpt = None, jobs: Jobs = None, scheduler: Scheduler = None, quiet: Quiet = False,
    verbose: Verbose = False, no_plot: NoPlot = False,
) -> None:
    """AST design study (Figs. 12-13): efficiency over lead angle x spring stiffness.

    Prints the best design per panel, its gain over the current design (45 deg, 1522.5 kN/m)
    and a robust choice across all panels; failed points are ignored and counted."""
    options = _options("design", study_file, dict(
        lead_angle=lead_angle, spring_stiffness=spring_stiffness, rpms=rpms,
        inclinations=inclinations, wob=wob, delta=delta, max_duration=max_duration,
        params=params))
    study = study_from_options("design", options)
    outcome = _run_study(study, out or Path("design.nc"), store, jobs, scheduler, quiet, verbose,
                         not no_plot)
    if quiet:
        return
    ds = outcome.datasets[0]
    table = Table(title="best design per panel (failed points ignored)")
    for column in ("Ω0 [RPM]", "Θ [deg]", "best β [deg]", "best K_b [kN/m]", "best η",
                   "η current", "gain [%]", "ignored"):
        table.add_column(column, justify="right")
    for d in best_designs(ds):
        table.add_row(f"{d.Omega0 / RPM:g}", f"{d.inclination:g}",
                      "-" if d.lead_angle is None else f"{d.lead_angle:g}",
                      "-" if d.K_b is None else f"{d.K_b / 1e3:.4g}", f"{d.efficiency:.4f}",
                      f"{d.current_efficiency:.4f}", f"{100 * d.gain:+.2f}", str(d.ignored))
    robust = robust_design(ds)
    out_console = Console()
    out_console.print(table)
    if robust.lead_angle is None:
        out_console.print(f"robust design: none is ok in every panel ({robust.ignored} designs "
                          "ignored)")
    else:
        out_console.print(f"robust design: β = {robust.lead_angle:g}°, K_b = "
                          f"{robust.K_b / 1e3:.4g} kN/m keeps ≥ {100 * robust.worst_relative:.2f}"
                          f" % of every panel's best efficiency ({robust.ignored} designs failing "
                          f"in some panel ignored)")


def reproduce(
    figure: Annotated[str, typer.Option(
        help="figure of the paper: 7, 8, 9, 10, 11, 12, 13, a comma list, or all")] = "all",
    out: Annotated[Path, typer.Option(help="output folder")] = Path("reproduction"),
    max_duration: MaxDuration = None, params: Params = None, store: StoreOpt = None,
    jobs: Jobs = None, scheduler: Scheduler = None, quiet: Quiet = False,
    verbose: Verbose = False,
) -> None:
    """Reproduce the paper's Figs. 7-13 with data and a report (report.md, report.html).

    Each figure is set beside the paper's statements, the trends measured here and the
    headline table (simulated vs paper)."""
    from drillstring.paper.report import parse_figures, reproduce as run_reproduce

    figures = parse_figures(figure)
    parameters = load_parameters(params)
    outcome = run_with_progress(
        run_reproduce, quiet, verbose, figures=figures, out=out, params=parameters,
        max_duration=max_duration if max_duration is not None else STUDY_MAX_DURATION,
        store=store if store is not None else default_store_path(out), jobs=jobs,
        scheduler=scheduler, on_stage=None if quiet else (lambda text: console.print(text)))
    if not quiet:
        console.print(f"{outcome.computed} points computed, {outcome.reused} reused; "
                      f"{outcome.wall_time:.1f} s; report: {outcome.report_md}, "
                      f"{outcome.report_html}")


def plot(
    dataset: Annotated[Path, typer.Argument(help="NetCDF dataset written by drillstring")],
    out: Annotated[Optional[Path], typer.Option(
        help="folder of the PNG files (default: beside the dataset)")] = None,
) -> None:
    """Draw every figure of a saved study dataset (sweep, design or time response)."""
    from drillstring.plotting.studies import plot_dataset

    for path in plot_dataset(load(dataset), out if out is not None else dataset.parent,
                             stem=f"{dataset.stem}_"):
        typer.echo(f"wrote {path}")


def register(app: typer.Typer) -> None:
    """Add the study commands to ``app``."""
    for command in (sweep, design, reproduce, plot):
        app.command()(command)
