"""Commands of single runs: ``drillstring simulate`` and ``drillstring params``.

Heavy modules (numba, numpy, matplotlib) are imported inside the commands, after the options
are parsed, so that ``--help`` stays fast.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Annotated, Any

import typer

from drillstring import interrupt
from drillstring.cli import drive_options, files, options
from drillstring.cli.options import EPILOG, EPILOG_NO_RUN, rendered
from drillstring.errors import InputError

if TYPE_CHECKING:
    from drillstring.simulation.runner import SimulationResult


def _is_headline(result: Any, paper_parameters: Any) -> bool:
    """The paper's headline case with its parameters: the only one the paper gives values for."""
    from drillstring.paper.statements import HEADLINE_OMEGA0, HEADLINE_W0
    from drillstring.physics.conditions import RPM

    c = result.model.conditions
    return bool(
        abs(c.W0 - HEADLINE_W0) < 1
        and abs(c.rpm - HEADLINE_OMEGA0 / RPM) < 1e-9
        and c.inclination == 0
        and result.model.params == paper_parameters
        and result.model.top_drive.name == "ideal"  # (not a schedule of the speed)
    )


def _failure(result: SimulationResult) -> str:
    """A failed run's status in words, with what to try."""
    from drillstring.simulation.status import Status

    status = result.status
    detail = f" at t = {result.diverged_at:.3f} s" if result.diverged_at is not None else ""
    window, run = result.window_counters, result.counters
    counts = (
        f"; bouncing steps {window['bouncing_steps']} in the window "
        f"({run.bouncing_steps} in the run), backward steps "
        f"{window['backward_steps']} ({run.backward_steps})"
        if status in (Status.BIT_BOUNCING, Status.BACKWARD_ROTATION)
        else ""
    )
    return (
        f"{result.model.name} run failed: status {status}{detail}: {status.message}; "
        f"{status.hint}{counts}"
    )


#: rows of the table of `drillstring simulate`: (label, summary key, format, key of its 95 %
#: half-width shown on the next row, or None); format None: the value as text
RESULT_ROWS: tuple[tuple[str, str, str | None, str | None], ...] = (
    ("ROP [m/s]", "rop_m_per_s", ".3e", "rop_ci_m_per_s"),
    ("ROP [m/h]", "rop_m_per_h", ".2f", None),
    ("efficiency η (exact T^f)", "efficiency", ".3f", "efficiency_ci"),
    ("η with T^f ≈ c W^f (paper)", "efficiency_paper", ".3f", None),
    ("stick fraction", "stick_fraction", ".3f", None),
    ("bit speed min [RPM]", "bit_speed_min_rpm", ".1f", None),
    ("bit speed max [RPM]", "bit_speed_max_rpm", ".1f", None),
    ("nominal ROP V0 [m/s]", "nominal_rop_m_per_s", ".3e", None),
    ("motion", "motion", None, None),
    ("cycles averaged", "cycles", "d", None),
    ("period kind", "period_kind", None, None),
    ("settled", "settled", None, None),
    ("period [s]", "period_s", ".3f", None),
    ("super-period [s]", "super_period_s", ".3f", None),
    ("simulated time [s]", "duration_s", ".0f", None),
    ("step dt [s]", "dt_s", ".3g", None),
    ("status", "status", None, None),
)
#: the inputs shown first: (label, summary key, format)
INPUT_ROWS = (
    ("W0 [kN]", "wob_kN", ".4g"),
    ("Omega0 [RPM]", "rpm", ".4g"),
    ("inclination Θ [deg]", "inclination_deg", "g"),
    ("Delta", "delta", "g"),
    ("lead angle β [deg]", "lead_angle_deg", "g"),
    ("K_b [kN/m]", "spring_stiffness_kN_per_m", ".5g"),
)


def _results_table(results: list[Any]) -> Any:
    """The table of the runs: one column per model (and the paper's values beside the headline
    case), the 95 % half-widths on their own rows, so that two models with the paper's columns
    fit in `drillstring.cli.options.TABLE_WIDTH` columns; the top drive's rows
    (`drillstring.cli.rig.DRIVE_ROWS`) follow the bit's speeds."""
    from rich import box
    from rich.markup import escape
    from rich.table import Table

    from drillstring.cli.phases import operation_rows
    from drillstring.cli.rig import DRIVE_ROWS, ROW_FACTORS, SIMULATE_ROWS
    from drillstring.paper.findings import PAPER_ROWS, format_value
    from drillstring.paper.statements import PAPER_HEADLINE
    from drillstring.physics.parameters import load_parameters

    paper_parameters = load_parameters()  # the paper's values are shown only next to these
    table = Table(
        title="drillstring simulate: steady performance (± 95 % half-width)", box=box.SIMPLE_HEAD
    )
    table.add_column("quantity")
    headline = [_is_headline(r, paper_parameters) for r in results]
    for result, paper in zip(results, headline, strict=True):
        table.add_column(result.model.name, justify="right")
        if paper:
            table.add_column("paper", justify="right", style="dim")
    summaries = [r.summary() for r in results]
    for label, key, spec in INPUT_ROWS:
        cells = [escape(label)]
        for result, summary, paper in zip(results, summaries, headline, strict=True):
            unused = result.model.name == "benchmark" and key in (
                "delta",
                "lead_angle_deg",
                "spring_stiffness_kN_per_m",
            )  # no AST, no Delta
            cells += ["-" if unused else format_value(summary[key], spec)] + ([""] if paper else [])
        table.add_row(*cells)
    for label, key, value_spec, interval in RESULT_ROWS:
        cells = [escape(label)]
        spread = ["  ± 95 %"]
        for result, summary, paper in zip(results, summaries, headline, strict=True):
            value = summary[key]
            cells.append(str(value) if value_spec is None else format_value(value, value_spec))
            if interval is not None:
                half = summary[interval]
                shown = format_value(half, ".2g")
                spread.append("n/a" if half is None or shown == "-" else f"± {shown}")
            if paper:
                text = PAPER_ROWS.get(key)
                cells.append(text(PAPER_HEADLINE[result.model.name]) if text else "")
                spread.append("")
        table.add_row(*cells)
        if interval is not None:
            table.add_row(*spread)
        if key == "super_period_s":  # the whole run's (docs/theory.md §5.1)
            for row_label, values in operation_rows(summaries):
                cells = [escape(row_label)]
                for value, paper in zip(values, headline, strict=True):
                    cells += [value] + ([""] if paper else [])
                table.add_row(*cells)
        if key == "bit_speed_max_rpm":
            for drive_key in DRIVE_ROWS:
                drive_label, drive_spec = SIMULATE_ROWS[drive_key]
                assert drive_spec is not None, "the drive's rows are numbers"
                factor = ROW_FACTORS.get(drive_key, 1.0)
                cells = [escape(drive_label)]
                for summary, paper in zip(summaries, headline, strict=True):
                    measure = summary[drive_key]
                    scaled = None if measure is None else float(measure) * factor
                    cells += [format_value(scaled, drive_spec)] + ([""] if paper else [])
                table.add_row(*cells)
    return table


def _simulate_rig(
    ctx: typer.Context,
    value: str,
    model: options.Model,
    wob: float,
    rpm: float,
    figure: Any,
    discretisation: tuple[float | None, int | None],
    design: tuple[float | None, float | None],
    **run: Any,
) -> None:
    """``simulate --rig``: the rig's variants run by `drillstring.cli.rig.simulate_rig`."""
    from drillstring.cli import rig

    options.refuse_with_rig(options.typed(ctx))
    option = "FILE" if "file" in ctx.params else "--rig"  # (`rig simulate FILE`)
    loaded = rig.load(value, option)
    tool = rig.design(loaded, *design)
    tools = {
        options.Model.benchmark: [False],
        options.Model.ast: [True],
        options.Model.both: [False, True],
    }[model]
    if loaded.ast is None:
        if model == options.Model.ast:
            raise InputError(
                f"--model = 'ast' is invalid with {option} = {value!r}: the rig has "
                "no AST (expected benchmark or both)"
            )
        tools = [False]  # without an AST both variants are the same string
    rig.simulate_rig(
        [rig.setup(loaded, *discretisation, tool=free) for free in tools],
        wob=wob if options.given(ctx, "wob") else None,
        rpm=rpm if options.given(ctx, "rpm") else None,
        figure=figure,
        tool=tool,
        as_array=model == options.Model.both,
        **run,
    )


def simulate(
    ctx: typer.Context,
    model: options.RunModel = options.Model.both,
    wob: options.RunWob = 192.0,
    rpm: options.RunRpm = 80.0,
    inclination: options.Inclination = 0.0,
    delta: options.Delta = 1.0,
    lead_angle: options.LeadAngle = None,
    spring_stiffness: options.SpringStiffness = None,
    duration: options.Duration = None,
    max_duration: options.RunMaxDuration = None,
    dt: options.Dt = None,
    step_rtol: options.StepRtol = None,
    allow_coarse_step: options.AllowCoarseStep = False,
    tolerance: options.Tolerance = None,
    params: options.Params = None,
    element_length: options.ElementLength = None,
    elements_per_section: options.ElementsPerSection = None,
    plot: options.ResponsePlot = None,
    overwrite: options.Overwrite = False,
    rig: Annotated[
        str | None,
        typer.Option(
            "--rig",
            metavar="FILE",
            help="simulate this rig file's (or built-in example's) multi-element string instead "
            "of the paper's lumped models (`drillstring rig simulate FILE` is the same command); "
            "--model benchmark locks its AST, ast frees it; --wob and --rpm default to its top "
            "drive, --lead-angle and --spring-stiffness change its AST, --element-length or "
            "--elements-per-section its discretisation; --inclination, --delta and --params are "
            "refused (the file sets them)",
        ),
    ] = None,
    json_output: options.Json = False,
    drive: drive_options.DriveOption = None,
    drive_inertia: drive_options.DriveInertia = None,
    kp: drive_options.Kp = None,
    ki: drive_options.Ki = None,
    soft_speed_a: drive_options.SoftSpeedA = None,
    tuning_frequency: drive_options.TuningFrequency = None,
    impedance: drive_options.Impedance = None,
    bandwidth: drive_options.Bandwidth = None,
    integral_corner: drive_options.IntegralCorner = None,
    torque_limit: drive_options.TorqueLimit = None,
    off_bottom: drive_options.OffBottom = False,
    from_rest: drive_options.FromRest = False,
    schedule: options.ScheduleFile = None,
) -> None:
    """Simulate the benchmark and/or AST model and report ROP, drilling efficiency and status.

    Defaults are the paper's headline case (section 3.3): W0 = 192 kN, 80 RPM, vertical well
    (Theta = 0). With --rig FILE: a rig's multi-element string (docs/rigs.md), one column per
    model (benchmark: its AST locked, ast: free). --json prints one JSON object for one model,
    an array of one object per model for --model both."""
    figure = _figure(plot, overwrite, schedule)
    top_drive = drive_options.from_params(ctx.params)
    if rig is not None:
        _simulate_rig(
            ctx,
            rig,
            model,
            wob,
            rpm,
            figure,
            (element_length, elements_per_section),
            (lead_angle, spring_stiffness),
            duration=duration,
            max_duration=max_duration,
            dt=dt,
            step_rtol=step_rtol,
            allow_coarse_step=allow_coarse_step,
            tolerance=tolerance,
            json_output=json_output,
            drive=top_drive,
            off_bottom=off_bottom,
            from_rest=from_rest,
            schedule=schedule,
        )
        return
    options.refuse_without_rig(options.typed(ctx))
    from drillstring.simulation.problem import MAX_DURATION, Problem, StoppingRule
    from drillstring.simulation.runner import build_model
    from drillstring.simulation.runner import simulate as run_simulation

    parameters = files.parameters(params)
    conditions, plan = _lumped_start(ctx, (wob, rpm, inclination, delta), schedule)
    names = ["benchmark", "ast"] if model == options.Model.both else [model.value]
    K_b = None if spring_stiffness is None else spring_stiffness * 1e3
    settings, accuracy = options.run_settings(dt, step_rtol, allow_coarse_step, tolerance)
    longest = MAX_DURATION if max_duration is None else max_duration
    stop = StoppingRule(duration=duration, max_duration=longest)  # checked before any work
    operation = {"drive": top_drive, "off_bottom": off_bottom, "from_rest": from_rest}
    operation["schedule"] = plan
    for name in names:  # every model is valid before the first one runs (with its drive)
        build_model(name, conditions, parameters, lead_angle, K_b)
        Problem(name, conditions, parameters, stop=stop, **operation).build()
    from drillstring.cli.progress import compile_kernel, live_line

    compile_kernel(quiet=json_output)
    results = []
    for name in names:
        with live_line(f"{name} run", duration or longest, quiet=json_output):
            result = run_simulation(
                name,
                W0=conditions.W0,
                Omega0=conditions.Omega0,
                inclination=conditions.inclination,
                Delta=conditions.Delta,
                lead_angle=lead_angle,
                K_b=K_b,
                params=parameters,
                duration=duration,
                max_duration=longest,
                settings=settings,
                accuracy=accuracy,
                **operation,
            )
        results.append(result)
        interrupt.check()
    if figure is not None:  # the files first, the result printed last (drillstring.interrupt)
        from drillstring.plotting.responses import save, time_response

        files.write_atomic(figure, lambda path: save(time_response(results), path))
    from drillstring.cli.phases import phases_tables, write_phases_figure

    measured = write_phases_figure(figure, results) if schedule is not None else None

    summaries = [result.summary() for result in results]
    text = (
        files.json_text(summaries if model == options.Model.both else summaries[0])
        if json_output
        else rendered(_results_table(results), *phases_tables(results))
    )
    interrupt.complete()
    typer.echo(text)
    if figure is not None and not json_output:
        typer.echo(f"wrote {figure}" + (f" and {measured}" if measured is not None else ""))
    for r in results:
        if r.note is not None and not json_output:
            typer.echo(f"drillstring: {r.model.name}: {r.note}", err=True)
    failed = [r for r in results if not r.ok]
    for r in failed:
        typer.echo(f"drillstring: {_failure(r)}", err=True)
    if failed:
        raise typer.Exit(1)


def _lumped_start(
    ctx: typer.Context, point: tuple[float, float, float, float], schedule: str | None
) -> tuple[Any, Any]:
    """The scenario of a lumped run from ``point`` (--wob [kN], --rpm, --inclination [deg],
    --delta) and the schedule file's `Schedule` (None without one): Omega0 at the schedule's
    speed at 0 s where it has one and --rpm was not typed (typed, it must agree with it:
    `drillstring.Problem` checks; an axial set-point sets W0 there)."""
    from dataclasses import replace

    from drillstring.physics.conditions import Scenario
    from drillstring.simulation.problem import resolve_schedule, schedule_start

    wob, rpm, inclination, delta = point
    plan = resolve_schedule(schedule)
    start = schedule_start(plan) if not options.given(ctx, "rpm") else {}
    scenario = Scenario.from_field_units(W0=wob, Omega0=rpm, inclination=inclination, Delta=delta)
    return replace(scenario, **start), plan


def _figure(plot: str | None, overwrite: bool, schedule: str | None = None) -> Any:
    """The checked path of ``--plot`` (None without it); an existing one is kept unless
    ``overwrite``. With a ``schedule`` the measures per phase go beside it
    (`drillstring.cli.phases.phases_figure`), checked alike."""
    if plot is None:
        return None
    from drillstring.cli.phases import phases_figure

    figure = files.output_file(plot, "--plot", files.FIGURE_SUFFIXES)
    beside = [phases_figure(figure)] if schedule is not None else []
    files.keep_existing([figure, *beside], "--plot", overwrite)
    return figure


def params(params: options.Params = None, json_output: options.Json = False) -> None:
    """Print the parameter set (SI units) and the paper's Table 1 recomputed from it."""
    from rich.table import Table

    from drillstring.physics.parameters import parameter_table, table1

    parameters = files.parameters(params)
    wall_force = parameters.mu_w * parameters.normal_force(90)  # mu_w F_N [N] at 90 deg
    if json_output:
        text = files.json_text(
            {
                "command": "params",
                "status": "ok",
                "name": parameters.name,
                "parameters": list(parameter_table(parameters)),
                "table1": list(table1(parameters)),
                "alpha_m_per_rad": parameters.alpha,
                "wall_friction_force_90deg_N": wall_force,
            }
        )
        interrupt.complete()
        typer.echo(text)
        return
    table = Table(title=f"parameter set '{parameters.name}' (SI units)")
    for column in ("symbol", "value", "unit", "meaning", "source"):
        table.add_column(column, overflow="fold")
    for row in parameter_table(parameters):
        table.add_row(*row.values())
    groups = Table(title="Table 1 of the paper recomputed from this set")
    for column in ("symbol", "definition", "computed", "rounded", "printed", "match"):
        groups.add_column(column)
    for group in table1(parameters):  # text cells, and the match flag
        cells = [str(group[key]) for key in ("symbol", "definition", "value", "rounded", "printed")]
        groups.add_row(*cells, "yes" if group["match"] else "NO")
    text = rendered(
        table,
        groups,
        f"alpha = r_spline tan(beta) = {parameters.alpha:.5g} m/rad; "
        f"mu_w F_N at 90 deg = {wall_force / 1e3:.4g} kN",
    )
    interrupt.complete()
    typer.echo(text)


def register(app: typer.Typer) -> None:
    """Add ``simulate`` and ``params`` to ``app``."""
    app.command(
        cls=options.Command,
        short_help="Simulate the benchmark and/or AST model: ROP, efficiency, status.",
        epilog=EPILOG,
    )(simulate)
    app.command(
        cls=options.Command,
        short_help="Print the parameter set and the paper's Table 1 recomputed from it.",
        epilog=EPILOG_NO_RUN,
    )(params)
