"""Command-line interface: ``drillstring simulate``, ``drillstring params`` and the study commands.

Exit status: 0 success, 1 a simulation failed (status other than ``ok``), 2 bad input (one line on
stderr; ``--debug`` shows the traceback).
"""

from __future__ import annotations

import json
import math
import sys
import traceback
import warnings
from enum import Enum
from pathlib import Path
from typing import Annotated, Optional

import click
import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from drillstring.errors import InputError
from drillstring.physics.parameters import Parameters, load_parameters, parameter_table, table1
from drillstring.physics.conditions import RPM, OperatingConditions
from drillstring.paper.report import format_value
from drillstring.simulation.runner import (PAPER_HEADLINE, STATUS_HINTS, SimulationResult,
                                           simulate as run_simulation)
from drillstring.simulation.statistics import RTOL, Accuracy
from drillstring.cli.studies import Params, register as register_study_commands, run_with_progress

try:  # typer >= 0.22 ships its own copy of click
    from typer._click import exceptions as _typer_click

    CLICK_ERRORS: tuple[type[Exception], ...] = (click.ClickException,
                                                  _typer_click.ClickException)
    ABORTS: tuple[type[BaseException], ...] = (click.exceptions.Abort, typer.Abort)
except ImportError:  # pragma: no cover - older typer uses click itself
    CLICK_ERRORS = (click.ClickException,)
    ABORTS = (click.exceptions.Abort,)

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  rich_markup_mode=None,
                  help="Drill-string dynamics with an anti-stall tool (Wildemans et al. 2019).")
console = Console()
#: the paper's values are shown only next to results of the unchanged paper parameters
PAPER_PARAMETERS = load_parameters()


class ModelChoice(str, Enum):
    benchmark = "benchmark"
    ast = "ast"
    both = "both"


ParamsOption = Params  # one --params option for every command
InclinationOption = Annotated[float, typer.Option(
    help="borehole inclination Theta [deg], 0-90")]
DeltaOption = Annotated[float, typer.Option(
    help="share Delta of stabilizer friction above the AST, 0-1")]
LeadAngleOption = Annotated[Optional[float], typer.Option(
    help="AST lead angle beta [deg] (default: parameter set, 45)")]
SpringStiffnessOption = Annotated[Optional[float], typer.Option(
    help="AST spring stiffness K_b [kN/m] (default: parameter set, 1522.5)")]


def _load(params_file: Path | None) -> Parameters:
    return load_parameters(params_file)


def _is_headline(result: SimulationResult) -> bool:
    """The paper's headline case with its parameters: the only one the paper gives values for."""
    c = result.model.conditions
    return (abs(c.W0 - 192e3) < 1 and abs(c.rpm - 80) < 1e-9 and c.inclination == 0
            and result.model.params == PAPER_PARAMETERS)


def _with_interval(value: float | None, interval: float | None, spec: str) -> str:
    text = format_value(value, spec)
    if interval is None or text == "-":
        return text
    return f"{text} ± {format_value(interval, '.2g')}"


def _failure(result: SimulationResult) -> str:
    """A failed run's status in words, with what to try."""
    detail = f" at t = {result.diverged_at:.3f} s" if result.diverged_at is not None else ""
    window, run = result.window_counters, result.counters
    counts = (f"; bouncing steps {window['bouncing_steps']} in the window "
              f"({run['bouncing_steps']} in the run), backward steps "
              f"{window['backward_steps']} ({run['backward_steps']})"
              if result.status in ("bit_bouncing", "backward_rotation") else "")
    return (f"{result.model.name} run failed: status {result.status}{detail}: "
            f"{STATUS_HINTS.get(result.status, '')}{counts}")


def _results_table(results: list[SimulationResult]) -> Table:
    table = Table(title="drillstring simulate: steady performance (± 95 % interval)")
    table.add_column("quantity")
    headline = [_is_headline(r) for r in results]
    for result, paper in zip(results, headline):
        table.add_column(result.model.name, justify="right")
        if paper:
            table.add_column("paper", justify="right", style="dim")
    summaries = [r.summary() for r in results]
    inputs = [("W0 [kN]", "wob_kN", ".4g"), ("Omega0 [RPM]", "rpm", ".4g"),
              ("inclination Theta [deg]", "inclination_deg", "g"), ("Delta", "delta", "g"),
              ("lead angle beta [deg]", "lead_angle_deg", "g"),
              ("K_b [kN/m]", "spring_stiffness_kN_per_m", ".5g")]
    rows: list[tuple[str, str, str | None, str | None]] = [
        ("ROP [m/s]", "rop_m_per_s", ".3e", "rop_ci_m_per_s"), ("ROP [m/h]", "rop_m_per_h", ".2f",
                                                                None),
        ("drilling efficiency η (exact T^f)", "efficiency", ".3f", "efficiency_ci"),
        ("η with T^f ≈ c W^f (paper)", "efficiency_paper", ".3f", None),
        ("stick fraction", "stick_fraction", ".3f", None),
        ("bit speed min [RPM]", "bit_speed_min_rpm", ".1f", None),
        ("bit speed max [RPM]", "bit_speed_max_rpm", ".1f", None),
        ("nominal ROP V0 [m/s]", "nominal_rop_m_per_s", ".3e", None),
        ("motion", "motion", None, None),
        ("cycles averaged", "cycles", "d", None),
        ("period kind", "period_kind", None, None),
        ("period [s]", "period_s", ".3f", None),
        ("super-period [s]", "super_period_s", ".3f", None),
        ("simulated time [s]", "duration_s", ".0f", None), ("step dt [s]", "dt_s", ".3g", None),
        ("status", "status", None, None),
    ]
    for label, key, spec in inputs:
        cells = [escape(label)]
        for result, summary, paper in zip(results, summaries, headline):
            unused = result.model.name == "benchmark" and key in (
                "delta", "lead_angle_deg", "spring_stiffness_kN_per_m")  # no AST, no Delta
            cells += ["-" if unused else format_value(summary[key], spec)] + (
                [""] if paper else [])
        table.add_row(*cells)
    for label, key, spec, interval in rows:
        cells = [escape(label)]
        for result, summary, paper in zip(results, summaries, headline):
            value = summary[key]
            cells.append(str(value) if spec is None else _with_interval(
                value, summary[interval] if interval else None, spec))
            if not paper:
                continue
            values = PAPER_HEADLINE[result.model.name]
            cells.append({"rop_m_per_s": f"{values['rop']:.3e}",
                          "rop_m_per_h": f"{values['rop'] * 3600:.2f}",
                          "efficiency": f"{values['efficiency']:.2f}",
                          "efficiency_paper": f"{values['efficiency']:.2f}"}.get(key, ""))
        table.add_row(*cells)
    return table


@app.command()
def simulate(
    model: Annotated[ModelChoice, typer.Option(help="model to simulate")] = ModelChoice.both,
    wob: Annotated[float, typer.Option(help="nominal weight on bit W0 [kN]")] = 192.0,
    rpm: Annotated[float, typer.Option(help="top-drive rotary speed Omega0 [RPM]")] = 80.0,
    inclination: InclinationOption = 0.0,
    delta: DeltaOption = 1.0,
    lead_angle: LeadAngleOption = None,
    spring_stiffness: SpringStiffnessOption = None,
    duration: Annotated[Optional[float], typer.Option(
        help="simulated time [s]; default: stop once the limit cycle has settled")] = None,
    dt: Annotated[Optional[float], typer.Option(help="time step [s]; default: automatic")] = None,
    allow_coarse_step: Annotated[bool, typer.Option(
        "--allow-coarse-step", help="run a --dt coarser than 20 steps per shortest period or "
                                    "blade delay (status coarse_step, exit 1)")] = False,
    tolerance: Annotated[float, typer.Option(
        help="relative 95 % half-width of ROP and efficiency at which the run stops")] = RTOL,
    params: ParamsOption = None,
    plot: Annotated[Optional[Path], typer.Option(
        help="write time responses (axial bit velocity, bit speed, WOB, TOB) to this PNG")] = None,
    json_output: Annotated[bool, typer.Option("--json", help="print one JSON object per model "
                                                              "instead of the table")] = False,
) -> None:
    """Simulate the benchmark and/or AST model and report ROP, drilling efficiency and status.

    Defaults are the paper's headline case: W0 = 192 kN, 80 RPM, vertical well (Theta = 0).
    """
    parameters = _load(params)
    conditions = OperatingConditions.from_field_units(wob, rpm, inclination, delta)
    names = ["benchmark", "ast"] if model == ModelChoice.both else [model.value]
    kwargs = dict(W0=conditions.W0, Omega0=conditions.Omega0, inclination=conditions.inclination,
                  Delta=conditions.Delta,
                  lead_angle=lead_angle,
                  K_b=None if spring_stiffness is None else spring_stiffness * 1e3,
                  params=parameters, duration=duration, dt=dt,
                  accuracy=Accuracy(rtol=tolerance, allow_coarse_step=allow_coarse_step))
    results = [run_simulation(name, **kwargs) for name in names]
    if json_output:
        for result in results:
            typer.echo(json.dumps(result.summary()))
    else:
        console.print(_results_table(results))
    if plot is not None:
        from drillstring.plotting.responses import save, time_response

        save(time_response(results), plot)
        if not json_output:
            console.print(f"time responses written to {plot}")
    failed = [r for r in results if not r.ok]
    if failed:
        for r in failed:
            typer.echo(f"drillstring: {_failure(r)}", err=True)
        raise typer.Exit(1)


@app.command()
def params(params: ParamsOption = None) -> None:
    """Print the parameter set and the paper's Table 1 recomputed from it."""
    parameters = _load(params)
    table = Table(title=f"parameter set '{parameters.name}' (SI units)")
    for column in ("symbol", "value", "unit", "meaning", "source"):
        table.add_column(column, overflow="fold")
    for row in parameter_table(parameters):
        table.add_row(*row.values())
    console.print(table)
    groups = Table(title="Table 1 of the paper recomputed from this set")
    for column in ("symbol", "definition", "computed", "rounded", "printed", "match"):
        groups.add_column(column)
    for row in table1(parameters):
        groups.add_row(row["symbol"], row["definition"], row["value"], row["rounded"],
                       row["printed"], "yes" if row["match"] else "NO")
    console.print(groups)
    console.print(f"alpha = r_spline tan(beta) = {parameters.alpha:.5g} m/rad; "
                  f"mu_w F_N at 90 deg = {parameters.mu_w * parameters.normal_force(90) / 1e3:.4g} kN")


@app.command()
def stability(
    model: Annotated[ModelChoice, typer.Option(help="model: benchmark or ast")]
    = ModelChoice.benchmark,
    wob: Annotated[str, typer.Option(help="W0 axis [kN]: START:STOP:POINTS or a comma list")]
    = "160:225:30",
    rpm: Annotated[str, typer.Option(help="Omega0 axis [RPM]: START:STOP:POINTS or a comma "
                                          "list")] = "30:150:30",
    inclination: InclinationOption = 0.0,
    delta: DeltaOption = 1.0,
    lead_angle: LeadAngleOption = None,
    spring_stiffness: SpringStiffnessOption = None,
    nodes: Annotated[Optional[int], typer.Option(
        help="Chebyshev collocation intervals N (default: automatic)")] = None,
    params: ParamsOption = None,
    output: Annotated[Path, typer.Option(help="NetCDF file of the map")] = Path("stability.nc"),
    plot: Annotated[Optional[Path], typer.Option(
        help="write the growth-rate map with its stability boundary to this PNG")] = None,
    overlay: Annotated[Optional[Path], typer.Option(
        help="sweep dataset (NetCDF of `drillstring sweep`) whose simulated measure is drawn "
             "on the map")] = None,
    overlay_variable: Annotated[str, typer.Option(
        help="measure of the overlay: stick_fraction or rop")] = "stick_fraction",
    store: Annotated[Optional[Path], typer.Option(
        help="SQLite results store (default: drillstring-store.sqlite beside the output)")]
    = None,
    jobs: Annotated[int, typer.Option(
        "--jobs", "-j", help="local worker processes (default 1: in this process, the points "
                             "take ~1-2 ms)")] = 1,
    scheduler: Annotated[Optional[str], typer.Option(
        help="address of a Dask distributed scheduler (e.g. tcp://host:8786) to run the "
             "points on instead")] = None,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="no progress bar or summary")]
    = False,
) -> None:
    """Linear stability of steady drilling: growth rate of the rightmost characteristic root
    over a (W0, Omega0) grid, its zero contour (stability boundary), NetCDF output.

    Finished points are kept in the store and reused on a rerun, like the study commands."""
    from drillstring.stability.linear import StabilityCase, linearise, rightmost_roots, stability_map
    from drillstring.studies.store import default_store_path
    from drillstring.studies import load, parse_axis, save

    if model == ModelChoice.both:
        raise InputError("model = 'both' is invalid for a stability map: choose benchmark or ast")
    W0 = [w * 1e3 for w in parse_axis(wob, "wob", "kN")]
    Omega0 = [r * RPM for r in parse_axis(rpm, "rpm", "RPM")]
    for w, r in ((min(W0), min(Omega0)), (max(W0), max(Omega0))):
        OperatingConditions(W0=w, Omega0=r, inclination=inclination, Delta=delta)  # validate
    case = StabilityCase(model=model.value, inclination=inclination, Delta=delta,
                         lead_angle=lead_angle,
                         K_b=None if spring_stiffness is None else spring_stiffness * 1e3,
                         params=_load(params), nodes=nodes)
    sweep = load(overlay) if overlay is not None else None
    store = store if store is not None else default_store_path(output)
    dataset = run_with_progress(stability_map, quiet, False, case=case, W0=W0, Omega0=Omega0,
                                store=store, jobs=jobs, scheduler=scheduler)
    save(dataset, output)
    growth = dataset["growth_rate"].values
    if not quiet:
        console.print(
            f"{model.value}: {growth.shape[0]} x {growth.shape[1]} stability map in "
            f"{dataset.attrs['wall_time_s']:.2f} s ({dataset.attrs['computed']} points "
            f"computed, {dataset.attrs['reused']} reused from {store}); growth rate "
            f"{growth.min():.4g} to {growth.max():.4g} 1/s; steady drilling stable "
            f"at {int((growth < 0).sum())} of {growth.size} points; written to {output}")
    if growth.size == 1 and not quiet:
        table = Table(title="rightmost characteristic roots s (Im s >= 0)")
        for column in ("Re s [1/s]", "Im s [rad/s]", "frequency [Hz]", "Newton"):
            table.add_column(column, justify="right")
        for root in rightmost_roots(linearise(case.build(W0[0], Omega0[0])), nodes):
            table.add_row(f"{root.growth_rate:.6g}", f"{root.frequency:.6g}",
                          f"{root.frequency / (2 * math.pi):.4g}",
                          "converged" if root.refined else "not converged")
        console.print(table)
    if plot is not None:
        from drillstring.plotting.responses import save as save_figure
        from drillstring.plotting.stability import growth_rate_map

        save_figure(growth_rate_map(dataset, sweep, overlay_variable), plot)
        console.print(f"map written to {plot}")



register_study_commands(app)  # sweep, design, reproduce, plot

def _one_line_warning(message, category, filename, lineno, file=None, line=None) -> None:
    typer.echo(f"drillstring: warning: {message}", err=True)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script; returns the exit status."""
    warnings.showwarning = _one_line_warning
    args = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in args
    args = [a for a in args if a != "--debug"]
    try:
        code = app(args=args, standalone_mode=False, prog_name="drillstring")
        return int(code or 0)
    except InputError as error:
        if debug:
            traceback.print_exc()
        typer.echo(f"drillstring: error: {error}", err=True)
        return 2
    except CLICK_ERRORS as error:
        if type(error).__name__ == "NoArgsIsHelpError":  # bare `drillstring`: the help text
            typer.echo(error.format_message())
            return 0
        if debug:
            traceback.print_exc()
        message = " ".join(error.format_message().split())
        typer.echo(f"drillstring: error: {message}", err=True)
        return 2
    except ABORTS + (KeyboardInterrupt,):
        typer.echo("drillstring: interrupted", err=True)
        return 130
    except Exception as error:  # a bug, not bad input: say so in one line
        if debug:
            traceback.print_exc()
        typer.echo(f"drillstring: internal error: {type(error).__name__}: {error} "
                   "(run with --debug for the traceback)", err=True)
        return 1


if __name__ == "__main__":
    sys.exit(main())
