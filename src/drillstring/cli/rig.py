"""The ``drillstring rig`` command group: ``rig show`` and ``rig simulate`` (docs/rigs.md), and
the rig runs of ``drillstring simulate --rig`` (`simulate_rig`: a `drillstring.Problem` on the
rig solved by `drillstring.solve`). ``rig simulate FILE`` is the same command as ``simulate
--rig FILE`` (both call `drillstring.cli.simulate._simulate_rig`: the same options, defaults
and output).

A FILE is a rig TOML file or the name of a built-in example (``paper_equivalent``,
``vertical_3000m``, ``deviated_ast``, ``deviated_stroke``, ``deviated_pi``,
``deviated_off_bottom``). Heavy modules (numpy, numba, matplotlib) are imported inside the
commands, after the options are parsed, so that ``--help`` stays fast.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated, Any

import typer

from drillstring import interrupt
from drillstring.cli import files, options
from drillstring.cli.options import EPILOG, EPILOG_NO_RUN, rendered
from drillstring.errors import InputError

#: the built-in example rigs (`drillstring.physics.rig.EXAMPLES`; a test checks that they agree,
#: importing physics here would load numpy for ``--help``)
EXAMPLES = (
    "paper_equivalent",
    "vertical_3000m",
    "deviated_ast",
    "deviated_stroke",
    "deviated_pi",
    "deviated_off_bottom",
)
app = typer.Typer(
    cls=options.Group,
    no_args_is_help=True,
    add_completion=False,
    help="Real rigs: multi-element strings built from a rig file and a well survey (docs/rigs.md).",
)

RigFile = Annotated[
    str,
    typer.Argument(
        help=f"rig TOML file or built-in example name ({', '.join(EXAMPLES)})", show_default=False
    ),
]
Locked = Annotated[
    bool,
    typer.Option(
        "--locked",
        help="show the rig with its AST locked (a rigid tool: the benchmark model of the rig)",
    ),
]
Wob = Annotated[
    float | None,
    typer.Option("--wob", help="nominal weight on bit W0 [kN] (default: the rig file's top drive)"),
]
Rpm = Annotated[
    float | None,
    typer.Option(
        "--rpm", help="top-drive rotary speed Omega0 [RPM] (default: the rig file's top drive)"
    ),
]


def load(value: str, option: str) -> Any:
    """The `Rig` of a built-in example name or of a rig TOML file, checked with
    `drillstring.cli.files` (readable, UTF-8, well-formed TOML); every message names ``option``
    and the file."""
    from drillstring.physics.rig import example_name, load_rig

    if example_name(value, option) is not None:
        return load_rig(value)
    if (
        isinstance(value, str)
        and value.strip()
        and "\x00" not in value
        and not os.path.lexists(value)
    ):
        raise InputError(
            f"{option} = {value!r} is invalid: no such file and not a built-in "
            f"example ({', '.join(EXAMPLES)})"
        )
    path = files.toml_file(value, option)
    try:
        return files.read_with(option, path, load_rig, path)
    except InputError as error:
        message = " ".join(str(error).split())
        if message.startswith(f"{option} = "):
            raise
        raise InputError(f"{option} = {value!r} is invalid: {message}") from None


def discretisation(rig: Any, element_length: float | None, per_section: int | None) -> Any:
    """The `drillstring.physics.discretisation.Discretisation` of ``--element-length`` [m] or
    ``--elements-per-section`` for ``rig`` (None, None: the file's), checked before any work by
    `drillstring.physics.rig_data.check_discretisation` (messages name the options)."""
    from drillstring.physics.discretisation import Discretisation
    from drillstring.physics.rig_data import check_discretisation

    check_discretisation(
        rig, element_length, per_section, ("--element-length", "--elements-per-section")
    )
    return Discretisation(element_length, per_section)


def setup(
    rig: Any,
    element_length: float | None = None,
    per_section: int | None = None,
    tool: bool = True,
) -> Any:
    """The `drillstring.simulation.rigs.RigSetup` of ``rig``: its discretisation
    (`discretisation`; None: the file's) and the AST free (``tool``) or locked."""
    from drillstring.simulation.rigs import RigSetup

    return RigSetup(rig, discretisation(rig, element_length, per_section), tool)


def design(rig: Any, lead_angle: float | None, spring_stiffness: float | None) -> dict[str, float]:
    """The AST design of ``--lead-angle`` [deg] and ``--spring-stiffness`` [kN/m] for ``rig`` as
    `Scenario` fields in SI units (only those given; each checked as for the lumped models);
    `InputError` naming the option if the rig has no AST."""
    from drillstring.physics.conditions import SCENARIO

    given = {"lead_angle": lead_angle, "K_b": spring_stiffness}
    for name, value in given.items():
        if value is not None and rig.ast is None:
            raise InputError(
                f"{SCENARIO[name].flag} = {value!r} is invalid with rig '{rig.name}': it has no "
                'AST to change (add a [[bha]] table with type = "ast", or leave the option out)'
            )
    return {
        name: SCENARIO[name].from_field_units(value)
        for name, value in given.items()
        if value is not None
    }


def scenario(
    rig_setup: Any,
    wob: float | None,
    rpm: float | None,
    tool: dict[str, float] | None = None,
    schedule: Any = None,
) -> Any:
    """The rig's top drive (at the set-points at 0 s of ``schedule`` over the rig file's own,
    where it sets them) with ``wob`` [kN] and ``rpm`` [RPM] where given and the AST design
    ``tool`` (`design`), as a `Scenario` (validated)."""
    from dataclasses import replace

    from drillstring.physics.conditions import SCENARIO
    from drillstring.simulation.problem import resolve_schedule, starting_point

    changes = {
        name: SCENARIO[name].from_field_units(value)
        for name, value in (("W0", wob), ("Omega0", rpm))
        if value is not None
    }
    start = starting_point(rig_setup.scenario(), resolve_schedule(schedule, rig_setup))
    return replace(start, **changes, **(tool or {}))


#: rows of the table of a rig run: summary key -> (label in field units, format; None: the
#: value as text); keys of `SimulationResult.summary` with a rig
SIMULATE_ROWS: dict[str, tuple[str, str | None]] = {
    "status": ("status", None),
    "rop_m_per_h": ("ROP [m/h]", ".4g"),
    "efficiency": ("efficiency η", ".4f"),
    "stick_fraction": ("stick fraction", ".3f"),
    "bit_speed_min_rpm": ("bit speed min [RPM]", ".1f"),
    "bit_speed_max_rpm": ("bit speed max [RPM]", ".1f"),
    "bha_top_speed_min_rpm": ("BHA top speed min [RPM]", ".1f"),
    "bha_top_speed_max_rpm": ("BHA top speed max [RPM]", ".1f"),
    "stick_slip_severity": ("stick-slip severity", ".3f"),
    "surface_torque_mean_N_m": ("surface torque mean [kN m]", ".2f"),
    "surface_torque_min_N_m": ("surface torque min [kN m]", ".2f"),
    "surface_torque_max_N_m": ("surface torque max [kN m]", ".2f"),
    "top_drive_speed_min_rpm": ("top-drive speed min [RPM]", ".1f"),
    "top_drive_speed_max_rpm": ("top-drive speed max [RPM]", ".1f"),
    "peak_surface_torque_N_m": ("peak surface torque, whole run [kN m]", ".4g"),
    "peak_wob_N": ("peak WOB, whole run [kN]", ".4g"),
    "stall_count": ("stalls (docs/theory.md §5.1)", "g"),
    "stall_time_s": ("stall time [s]", ".3g"),
    "tool_stroke_rate_rms_m_per_s": ("AST stroke rate rms [mm/s]", ".4g"),
    "tool_twist_rate_rms_rad_per_s": ("AST twist rate rms [RPM]", ".4g"),
    "ast_position_m": ("AST position [m above bit]", ".5g"),
    "lead_angle_deg": ("lead angle β [deg]", ".5g"),
    "spring_stiffness_kN_per_m": ("K_b [kN/m]", ".5g"),
    "mean_wob_kN": ("mean WOB [kN]", ".5g"),
    "mean_tob_kN_m": ("mean TOB [kN m]", ".5g"),
    "motion": ("motion", None),
    "settled": ("settled", None),
    "cycles": ("cycles averaged", "g"),
    "period_s": ("period [s]", ".4g"),
    "duration_s": ("simulated time [s]", ".5g"),
    "dt_s": ("step dt [s]", ".3g"),
    "n_dof": ("degrees of freedom", "g"),
    "contact_discs": ("contact discs", "g"),
    "wall_time_s": ("wall time [s]", ".3g"),
}
#: the factor from a summary's SI value to the unit of its row (rates shown in field units)
ROW_FACTORS = {
    "tool_stroke_rate_rms_m_per_s": 1e3,
    "tool_twist_rate_rms_rad_per_s": 60.0 / (2.0 * 3.141592653589793),
    "surface_torque_mean_N_m": 1e-3,
    "surface_torque_min_N_m": 1e-3,
    "surface_torque_max_N_m": 1e-3,
    "peak_surface_torque_N_m": 1e-3,
    "peak_wob_N": 1e-3,
}
#: the top drive's rows (`drillstring.simulation.drive.DRIVE_MEASURES`), in the tables of a rig
#: run and of a lumped one (`drillstring.cli.simulate`)
DRIVE_ROWS = (
    "stick_slip_severity",
    "surface_torque_mean_N_m",
    "surface_torque_min_N_m",
    "surface_torque_max_N_m",
    "top_drive_speed_min_rpm",
    "top_drive_speed_max_rpm",
)


#: rows of the AST's design, shown for the free tool only (a locked tool has no spring or spline)
TOOL_ROWS = ("lead_angle_deg", "spring_stiffness_kN_per_m")
#: rows shown with their 95 % half-width: row -> (key of the half-width, its factor to the row's
#: unit); "± n/a" where the interval is not available (too few effective samples)
INTERVAL_ROWS = {"rop_m_per_h": ("rop_ci_m_per_s", 3600.0), "efficiency": ("efficiency_ci", 1.0)}


def _print_result(
    text: str, figure: Path | None, json_output: bool, beside: Path | None = None
) -> None:
    """Print a rig command's result, once its files are written (`drillstring.interrupt`: a
    signal after this changes nothing), and name its figure and the one ``beside`` it (not with
    ``json_output``)."""
    interrupt.complete()
    typer.echo(text)
    if figure is not None and not json_output:
        typer.echo(f"wrote {figure}" + (f" and {beside}" if beside is not None else ""))


def _model_of(variant: str) -> str:
    """The `--model` name of a rig's variant (`RigSetup.variant`): ``ast`` for the tool free,
    ``benchmark`` for the tool locked or a rig without one."""
    return "ast" if variant == "ast" else "benchmark"


def simulate_rig(
    setups: list[Any],
    *,
    wob: float | None,
    rpm: float | None,
    duration: float | None,
    dt: float | None,
    tool: dict[str, float] | None = None,
    step_rtol: float | None = None,
    max_duration: float | None = None,
    allow_coarse_step: bool = False,
    tolerance: float | None = None,
    figure: Path | None = None,
    json_output: bool = False,
    as_array: bool = True,
    drive: Any = None,
    off_bottom: bool = False,
    from_rest: bool = False,
    schedule: str | None = None,
) -> None:
    """Solve the `drillstring.Problem` of every rig setup (`drillstring.simulation.rigs.
    RigSetup`, the rig's variants) at ``wob`` [kN] and ``rpm`` [RPM] (None: its top drive) with
    the AST design ``tool`` (`design`; ignored by a locked tool), the step ``dt`` [s] or the
    default step for the accuracy target ``step_rtol`` (`SolverSettings`), and print one strict
    JSON document (`SimulationResult.summary` with the rig's extras and ``model``, benchmark
    for the AST locked, ast for it free: an array if ``as_array``, else the one object) or
    one table;
    write the time responses to ``figure`` (checked by the caller); exit 1 if a run failed;
    ``schedule``: a schedule file's path (over the rig file's own, its values at 0 s the
    defaults of ``wob`` and ``rpm``). The code path of ``drillstring rig simulate`` and
    ``drillstring simulate --rig``."""
    from drillstring.cli.progress import compile_kernel, live_line
    from drillstring.physics.schedule_file import load_schedule
    from drillstring.simulation.problem import MAX_DURATION, Problem, StoppingRule
    from drillstring.simulation.runner import solve

    settings, accuracy = options.run_settings(dt, step_rtol, allow_coarse_step, tolerance)
    longest = MAX_DURATION if max_duration is None else max_duration
    stop = StoppingRule(duration=duration, max_duration=longest, accuracy=accuracy)
    plan = load_schedule(schedule) if schedule is not None else None
    problems = [  # every input checked
        Problem(
            s,
            scenario(s, wob, rpm, tool, plan),
            stop=stop,
            drive=drive,
            off_bottom=off_bottom,
            from_rest=from_rest,
            schedule=plan,
        )
        for s in setups
    ]
    for problem in problems:
        problem.build_rig()  # every variant builds before the first one runs
    compile_kernel(quiet=json_output)
    results = []
    for problem, setup in zip(problems, setups, strict=True):
        label = f"rig {setup.rig.name} ({_model_of(setup.variant)}) run"
        with live_line(label, stop.longest, quiet=json_output):
            results.append(solve(problem, settings=settings))
        interrupt.check()
    summaries = [{**r.summary()} for r in results]
    for summary in summaries:
        summary["model"] = _model_of(summary["variant"])
    if figure is not None:  # the files first, the result printed last (drillstring.interrupt)
        from drillstring.plotting.responses import time_response

        _write_figure(figure, lambda: time_response(results))
    from drillstring.cli.phases import write_phases_figure

    measured = write_phases_figure(figure, results) if schedule is not None else None
    text = (
        files.json_text(summaries if as_array or len(summaries) > 1 else summaries[0])
        if json_output
        else _simulate_table(summaries, results)
    )
    _print_result(text, figure, json_output, measured)
    for s in summaries:
        if s["note"] is not None and not json_output:
            typer.echo(f"drillstring: rig {s['rig']} ({s['model']}): {s['note']}", err=True)
    failed = [(s, r.status.hint) for s, r in zip(summaries, results, strict=True) if not r.ok]
    for s, hint in failed:
        typer.echo(
            f"drillstring: rig {s['rig']} ({s['model']}) run failed: status "
            f"{s['status']}: {s['status_message']}" + (f"; {hint}" if hint else ""),
            err=True,
        )
    if failed:
        raise typer.Exit(1)


def _write_figure(path: Path, draw: Any) -> None:
    """Write the figure ``draw()`` to ``path`` (checked before the run) atomically."""
    from drillstring.plotting.responses import save

    files.write_atomic(path, lambda temporary: save(draw(), temporary))


def _simulate_table(summaries: list[dict[str, Any]], results: list[Any]) -> str:
    """The table of a rig run, rendered: one column per model (benchmark: the AST locked, ast:
    free), rows labelled in field units; a table of the phases of each of the ``results`` with
    more than one below it (`drillstring.cli.phases.phases_tables`)."""
    from rich import box
    from rich.markup import escape
    from rich.table import Table

    from drillstring.cli.phases import phases_tables
    from drillstring.paper.findings import format_value

    first = summaries[0]
    table = Table(
        title=escape(
            f"drillstring simulate --rig {first['rig']}: {first['n_dof']} DOF, "
            f"{first['contact_discs']} contact discs (± 95 % half-width)"
        ),
        box=box.SIMPLE_HEAD,
    )
    table.add_column("quantity")
    for summary in summaries:
        table.add_column(escape(summary["model"]), justify="right")
    for key, (label, spec) in SIMULATE_ROWS.items():
        if not any(key in s for s in summaries):
            continue
        cells = [
            None if key in TOOL_ROWS and s["variant"] != "ast" else s.get(key) for s in summaries
        ]
        factor = ROW_FACTORS.get(key, 1.0)
        texts = [
            "-"
            if v is None
            else escape(str(v))
            if spec is None or isinstance(v, bool)
            else format_value(v * factor, spec)
            for v in cells
        ]
        if key in INTERVAL_ROWS:
            ci, ci_factor = INTERVAL_ROWS[key]
            texts = [
                text if text == "-" else _plus_minus(text, s.get(ci), ci_factor)
                for text, s in zip(texts, summaries, strict=True)
            ]
        table.add_row(escape(label), *texts)
    return rendered(table, *phases_tables(results))


def _plus_minus(text: str, half_width: float | None, factor: float) -> str:
    """``text`` (a value) with its 95 % half-width ``half_width`` times ``factor``, or
    "± n/a" where it is not available (None)."""
    from drillstring.paper.findings import format_value

    shown = "n/a" if half_width is None else format_value(half_width * factor, ".2g")
    return f"{text} ± {shown}"


def show(
    file: RigFile,
    element_length: options.ElementLength = None,
    elements_per_section: options.ElementsPerSection = None,
    locked: Locked = False,
    plot: Annotated[
        str | None,
        typer.Option(
            "--plot",
            metavar="FILE",
            help="figure of the well path with the nodes and "
            "contacts, the tension and the normal-force profile "
            "to write: .png, .pdf, .svg, ...; an existing one is kept unless --overwrite",
        ),
    ] = None,
    overwrite: options.Overwrite = False,
    json_output: options.Json = False,
) -> None:
    """Weights, the lumped reduction (M_tot, I_tot, C_p, the paper's Table 1), natural
    frequencies with the top drive held and the soft-string normal force at every contact.

    All values in SI units in --json (keys end in the unit); the tables show kN and Hz."""
    rig = load(file, "FILE")
    figure = files.output_file(plot, "--plot", files.FIGURE_SUFFIXES) if plot is not None else None
    files.keep_existing([figure] if figure is not None else [], "--plot", overwrite)
    from drillstring.cli.rig_summary import describe
    from drillstring.numerics.integrator import default_dt, stability_limit

    rig_setup = setup(rig, element_length, elements_per_section, not locked)
    built = rig_setup.build(rig_setup.scenario())
    data = describe(built)
    data["default_dt_s"] = default_dt(built.model)
    data["stability_limit_s"] = stability_limit(built.model)
    if figure is not None:  # the files first, the result printed last (drillstring.interrupt)
        from drillstring.plotting.rigs import rig_profile

        _write_figure(figure, lambda: rig_profile(built))
    text = (
        files.json_text({"command": "rig show", "status": "ok", **data})
        if json_output
        else _show_tables(data)
    )
    _print_result(text, figure, json_output)


def _show_tables(data: dict[str, Any]) -> str:
    """The tables of ``rig show``, rendered."""
    import math

    from rich.markup import escape
    from rich.table import Table

    shown: list[Any] = [escape(f"rig '{data['name']}': {data['description']}")]
    table = Table(title="string and its lumped reduction")
    table.add_column("quantity")
    table.add_column("value", justify="right")
    rows = [
        ("measured depth [m]", data["measured_depth_m"]),
        ("weight in air [kN]", data["weight_in_air_N"] / 1e3),
        ("buoyed weight along the well W_s [kN]", data["buoyed_weight_N"] / 1e3),
        ("nominal weight on bit W0 [kN]", data["W0_N"] / 1e3),
        ("hook load H0 = W_s - W0 [kN]", data["hook_load_N"] / 1e3),
        ("rotary speed [RPM]", data["rpm"]),
        ("M_tot [kg]", data["M_tot_kg"]),
        ("I_tot [kg m^2]", data["I_tot_kg_m2"]),
        ("C_p [N m/rad]", data["C_p_N_m_per_rad"]),
        ("M_BHA [kg]", data["M_BHA_kg"]),
        ("W_f [kN]", data["W_f_N"] / 1e3),
        (
            "nodes / DOF / contact discs",
            "{nodes} / {n_dof} / {discs}".format(**data["discretisation"]),
        ),
        (
            "default step / stability limit [s]",
            f"{data['default_dt_s']:.3g} / {data['stability_limit_s']:.3g}",
        ),
    ]
    for label, value in rows:
        table.add_row(escape(label), value if isinstance(value, str) else f"{value:.6g}")
    shown.append(table)
    groups = Table(title="Table 1 of the paper for the equivalent lumped model")
    for column in ("symbol", "definition", "value"):
        groups.add_column(column)
    for row in data["table1"]:
        groups.add_row(escape(row["symbol"]), escape(row["definition"]), f"{row['value']:.4g}")
    shown.append(groups)
    freq = Table(title="natural frequencies, top drive held, bit off bottom")
    for column in ("mode", "axial [Hz]", "torsional [Hz]"):
        freq.add_column(escape(column), justify="right")
    f = data["natural_frequencies_rad_per_s"]
    for k in range(max(len(f["axial"]), len(f["torsional"]))):
        cells = [
            f"{v[k] / (2 * math.pi):.4g}" if k < len(v) else ""
            for v in (f["axial"], f["torsional"])
        ]
        freq.add_row(str(k + 1), *cells)
    shown.append(freq)
    contacts = Table(title="contacts (soft string at the nominal drilling state)")
    for column in ("md [m]", "F_N [kN]", "mu", "radius [mm]", "mu F_N [kN]"):
        contacts.add_column(escape(column), justify="right")
    for c in data["contacts"]:
        contacts.add_row(
            f"{c['md_m']:.1f}",
            f"{c['normal_force_N'] / 1e3:.3f}",
            f"{c['friction']:.3g}",
            f"{c['radius_m'] * 1e3:.1f}",
            f"{c['bound_N'] / 1e3:.3f}",
        )
    if not data["contacts"]:
        contacts.add_row("none", "", "", "", "")
    shown.append(contacts)
    return rendered(*shown)


def simulate(
    ctx: typer.Context,
    file: RigFile,
    model: options.RunModel = options.Model.both,
    wob: Wob = None,
    rpm: Rpm = None,
    duration: options.Duration = None,
    max_duration: options.RunMaxDuration = None,
    dt: options.Dt = None,
    step_rtol: options.StepRtol = None,
    allow_coarse_step: options.AllowCoarseStep = False,
    tolerance: options.Tolerance = None,
    lead_angle: options.LeadAngle = None,
    spring_stiffness: options.SpringStiffness = None,
    element_length: options.ElementLength = None,
    elements_per_section: options.ElementsPerSection = None,
    plot: options.ResponsePlot = None,
    overwrite: options.Overwrite = False,
    json_output: options.Json = False,
) -> None:
    """The same command as `drillstring simulate` given the rig FILE (one code path, the same
    options and output): the rig's multi-element model from the paper's initial condition, one
    column per model (benchmark: its AST locked, ast: free); ROP, efficiency, status and the
    stick-slip severity at the top of the BHA and at the bit.

    --lead-angle and --spring-stiffness change the rig's AST (not the locked one's)."""
    from drillstring.cli.simulate import _figure, _simulate_rig

    _simulate_rig(
        ctx,
        file,
        model,
        0.0 if wob is None else wob,
        0.0 if rpm is None else rpm,
        _figure(plot, overwrite),
        (element_length, elements_per_section),
        (lead_angle, spring_stiffness),
        duration=duration,
        max_duration=max_duration,
        dt=dt,
        step_rtol=step_rtol,
        allow_coarse_step=allow_coarse_step,
        tolerance=tolerance,
        json_output=json_output,
    )


def register(parent: typer.Typer) -> None:
    """Add the ``rig`` group (``rig show``, ``rig simulate``) to the ``drillstring`` app."""
    app.command(
        cls=options.Command,
        short_help="Weights, lumped reduction, Table 1, natural frequencies and contacts of a rig.",
        epilog=EPILOG_NO_RUN,
    )(show)
    app.command(
        cls=options.Command,
        short_help="The same as `drillstring simulate` of a rig FILE: its multi-element "
        "string, AST locked and free.",
        epilog=EPILOG,
    )(simulate)
    parent.add_typer(
        app,
        name="rig",
        short_help="Real rigs: show or simulate a rig file's multi-element string (docs/rigs.md).",
        epilog=EPILOG,
    )
