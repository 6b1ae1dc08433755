"""The ``drillstring mitigate`` command: the mitigation study "AST or soft-speed?" of a rig
(`drillstring.studies.mitigation`, docs/studies.md), stored, resumed and plotted like the other
studies (`drillstring.cli.study_runs`). Heavy modules are imported inside the command."""

from __future__ import annotations

import math
from typing import Annotated, Any

import typer

from drillstring.cli import files, options
from drillstring.cli.options import EPILOG
from drillstring.cli.study_runs import Out, run_study


def mitigate(
    rig: Annotated[
        str,
        typer.Option(
            "--rig",
            metavar="FILE",
            help="the rig file (or built-in example, e.g. deviated_ast) whose multi-element "
            "string is studied (docs/rigs.md); its [top_drive] control is replaced by each "
            "strategy's drive",
        ),
    ],
    wob_axis: Annotated[
        str | None,
        typer.Option(
            "--wob-axis", help="W0 axis [kN]: START:STOP:POINTS or a comma list (default 170:250:5)"
        ),
    ] = None,
    rpm_axis: Annotated[
        str | None,
        typer.Option(
            "--rpm-axis",
            help="Omega0 axis [RPM]: START:STOP:POINTS or a comma list (default 40:120:5)",
        ),
    ] = None,
    strategies: Annotated[
        str | None,
        typer.Option(
            "--strategies",
            help="comma list of ideal, stiff_pi, soft_speed, impedance (the AST locked), ast, "
            "ast_soft_speed (the AST free); default all (a rig without an AST: the first four)",
        ),
    ] = None,
    duration: Annotated[
        float | None,
        typer.Option("--duration", help="simulated time of every point [s], > 0 (default 40 s)"),
    ] = None,
    drive_inertia: Annotated[
        float | None,
        typer.Option(
            "--drive-inertia",
            help="top-drive inertia J_td of the controlled drives [kg m^2] (default 2000)",
        ),
    ] = None,
    schedule: Annotated[
        str | None,
        typer.Option(
            "--schedule",
            metavar="FILE",
            help="the operation every strategy goes through (a schedule file, docs/schedules.md): "
            "its speed set-point scaled to start at each point's Omega0, and its formations; an "
            "axial set-point is refused (W0 is the study's axis)",
        ),
    ] = None,
    element_length: options.ElementLength = None,
    elements_per_section: options.ElementsPerSection = None,
    out: Out = None,
    overwrite: options.Overwrite = False,
    store: options.Store = None,
    jobs: options.Jobs = None,
    scheduler: options.Scheduler = None,
    quiet: options.Quiet = False,
    verbose: options.Verbose = False,
    no_plot: options.NoPlot = False,
    json_output: options.Json = False,
) -> None:
    """Mitigation study "AST or soft-speed?": strategies side by side on a rig over W0 x Omega0.

    Six strategies (--strategies): the ideal drive, a stiff PI drive, a soft-speed drive and an
    impedance (torque-feedback) drive with the AST locked, and the AST free on the ideal and on
    the soft-speed drive; every point a run of --duration seconds. Prints per strategy the mean
    ROP, efficiency, stick-slip severity and surface-torque range over its ok points; writes
    the dataset (NetCDF) and the maps of the stick-slip severity; finished points are kept in
    the store and reused on a rerun."""
    from drillstring.cli import rig as rigs
    from drillstring.physics.conditions import RPM
    from drillstring.studies import MITIGATION_DEFAULTS, mitigation_study, parse_axis

    setup = rigs.setup(rigs.load(rig, "--rig"), element_length, elements_per_section)
    given: dict[str, Any] = {}
    if wob_axis is not None:
        given["W0"] = tuple(v * 1e3 for v in parse_axis(wob_axis, "--wob-axis", "kN"))
    if rpm_axis is not None:
        given["Omega0"] = tuple(v * RPM for v in parse_axis(rpm_axis, "--rpm-axis", "RPM"))
    if strategies is not None:
        given["strategies"] = tuple(s.strip() for s in strategies.split(","))
    if schedule is not None:
        given["schedule"] = files.toml_file(schedule, "--schedule")
    study = mitigation_study(
        setup,
        duration=MITIGATION_DEFAULTS["duration"] if duration is None else duration,
        drive_inertia=(
            MITIGATION_DEFAULTS["drive_inertia"] if drive_inertia is None else drive_inertia
        ),
        **given,
    )
    run_study(
        study,
        "mitigate",
        out,
        store,
        jobs,
        scheduler,
        quiet,
        verbose,
        not no_plot,
        overwrite,
        json_output,
        _strategy_table,
    )


def _strategy_table(outcome: Any) -> tuple[list[Any], dict[str, Any]]:
    """The strategies of a mitigation study side by side: renderables and the fields of
    ``--json`` (field units: m/h, kN m)."""
    from rich import box
    from rich.markup import escape
    from rich.table import Table

    from drillstring.studies import STRATEGY_LABELS, strategy_summaries

    dataset = outcome.datasets[0]
    table = Table(
        title=f"rig {dataset.attrs['rig']}: means over each strategy's ok points "
        f"({dataset.attrs['duration_s']:g} s each)",
        box=box.SIMPLE_HEAD,
    )
    summaries = strategy_summaries(dataset)
    operation = any(math.isfinite(s.stalls) for s in summaries)  # (stored by newer studies)
    columns = ("strategy", "ok", "ROP", "η", "SSI", "max", "ΔT", "T max", "best")
    for column in columns + (("T run", "stalls", "stalled") if operation else ()):
        first = column == "strategy"
        table.add_column(column, justify="left" if first else "right", no_wrap=first)
    for s in summaries:
        table.add_row(
            s.strategy,
            f"{s.ok}/{s.points}",
            f"{3600 * s.rop:.2f}",
            f"{s.efficiency:.3f}",
            f"{s.severity:.3f}",
            f"{s.severity_max:.3f}",
            f"{s.torque_range / 1e3:.2f}",
            f"{s.torque_peak / 1e3:.1f}",
            f"{s.best}",
            *(
                (f"{s.run_torque_peak / 1e3:.1f}", f"{s.stalls:.2f}", f"{s.stall_time:.3g}")
                if operation
                else ()
            ),
        )
    legend = (
        "ROP [m/h]; SSI: stick-slip severity (ω_max − ω_min) / (2 ω_mean) of the bit speed, "
        "its mean and max; ΔT: the surface torque's range (max − min) [kN m], T max its peak "
        "[kN m] (over the averaging window); best: points where the strategy's SSI is the lowest; "
        + (
            "T run: the surface torque's peak over the whole run [kN m], stalls: the mean number "
            "of stalls per point (docs/theory.md §5.1), stalled: their mean total length [s]; "
            if operation
            else ""
        )
        + "; ".join(f"{s.strategy}: {STRATEGY_LABELS[s.strategy]}" for s in summaries)
    )
    fields = {
        "strategies": [
            {
                "strategy": s.strategy,
                "ok_points": s.ok,
                "points": s.points,
                "rop_m_per_h": 3600 * s.rop,
                "efficiency": s.efficiency,
                "stick_slip_severity_mean": s.severity,
                "stick_slip_severity_max": s.severity_max,
                "surface_torque_range_kN_m": s.torque_range / 1e3,
                "surface_torque_peak_kN_m": s.torque_peak / 1e3,
                "lowest_severity_points": s.best,
                "surface_torque_run_peak_kN_m": s.run_torque_peak / 1e3,
                "stall_count_mean": s.stalls,
                "stall_time_mean_s": s.stall_time,
            }
            for s in summaries
        ]
    }
    return [table, escape(legend)], fields


def register(app: typer.Typer) -> None:
    """Add ``mitigate`` to ``app``."""
    app.command(
        cls=options.Command,
        short_help='Mitigation study "AST or soft-speed?": strategies side by side on a rig.',
        epilog=EPILOG,
    )(mitigate)
