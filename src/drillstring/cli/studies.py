"""Study commands: ``sweep``, ``design``, ``reproduce`` and ``plot``.

Points run through `drillstring.studies`; every finished point is committed to the SQLite store
beside the outputs (`drillstring.studies.store.DEFAULT_NAME`), so an interrupted command picks up
where it stopped. Default outputs: ``drillstring-output/<command>/``. Heavy modules are imported
inside the commands, after the options are parsed.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Annotated, Any

import typer

from drillstring import interrupt
from drillstring.cli import files, options
from drillstring.cli.options import EPILOG, EPILOG_NO_RUN
from drillstring.errors import InputError, require

Out = Annotated[
    str | None,
    typer.Option(
        "--out",
        metavar="FILE",
        help="NetCDF dataset to write (default: drillstring-output/"
        "<command>/<command>.nc); figures go beside it",
    ),
]


RigOption = Annotated[
    str | None,
    typer.Option(
        "--rig",
        metavar="FILE",
        help="study this rig file's (or built-in example's) multi-element string instead of "
        "the paper's lumped models (docs/rigs.md): its survey sets the inclination "
        "(--inclinations refused), its lumped reduction the parameters (--params refused); "
        "cases benchmark (AST locked) and ast; --element-length or --elements-per-section "
        "choose its discretisation",
    ),
]


def _rig(value: str | None, study_file: str | None, **given: Any) -> Any:
    """The `RigSetup` of ``--rig`` (None without it; its discretisation is the study's option,
    `_study`); `InputError` for a typed option in ``given`` (None: not typed) that the rig file
    sets itself, a discretisation option that does not fit the rig, or one without a rig (on
    the command line or in the study file)."""
    typed = {name: v for name, v in given.items() if v is not None}
    if value is None:
        if study_file is None:
            options.refuse_without_rig(typed)
        return None
    options.refuse_with_rig(typed)
    from drillstring.cli import rig
    from drillstring.simulation.rigs import RigSetup

    loaded = rig.load(value, "--rig")
    rig.discretisation(loaded, typed.get("element_length"), typed.get("elements_per_section"))
    return RigSetup(loaded)


def write_figures(dataset: Any, folder: Path, stem: str) -> list[Path]:
    """Every figure of ``dataset`` as PNG in ``folder``: ``<stem>.png`` for a dataset with one
    figure, else ``<stem>_<name>.png`` (names of `drillstring.plotting.studies.dataset_figures`).
    Each path is checked before the first figure is drawn."""
    from drillstring.plotting.responses import save
    from drillstring.plotting.studies import dataset_figures

    figures = dataset_figures(dataset)
    paths = [
        files.output_file(
            str(folder / (f"{stem}.png" if len(figures) == 1 else f"{stem}_{name}.png")),
            "figure",
            files.FIGURE_SUFFIXES,
        )
        for name, _ in figures
    ]
    for path, (_, draw) in zip(paths, figures, strict=True):
        files.write_atomic(path, partial(_save_drawn, save, draw))
    return paths


def _save_drawn(save: Any, draw: Any, path: Path) -> None:
    save(draw(), path)


def _study(
    kind: str,
    study_file: str | None,
    params: str | None,
    given: dict[str, Any],
    rig: Any = None,
) -> Any:
    """The study of ``kind`` from the study file, overridden by the command-line options
    (``rig``: the `RigSetup` of ``--rig``)."""
    from drillstring.studies import load_study_file, study_from_options
    from drillstring.studies.files import DISCRETISATION_OPTIONS

    document: dict[str, Any] = {}
    path = None
    if study_file is not None:
        path = files.toml_file(study_file, "--study")
        file_kind, document = _from_file(path, load_study_file, path)
        if file_kind != kind:
            raise InputError(
                f"--study = {study_file!r} is invalid: it has kind = "
                f"'{file_kind}': use `drillstring {file_kind}`"
            )
    file_params = document.pop("params", None)
    parameters = (
        files.parameters(params)
        if params is not None
        else files.parameters(file_params, f"params in '{path}'")
        if file_params is not None
        else None
    )
    if path is not None:  # the file alone first, so that its errors name it and the line
        _from_file(path, study_from_options, kind, dict(document), parameters)
    if any(given.get(k) is not None for k in DISCRETISATION_OPTIONS):  # the command line's
        for key in DISCRETISATION_OPTIONS:
            document.pop(key, None)
    document.update({k: v for k, v in given.items() if v is not None})
    if rig is not None:
        document.pop("rig", None)
    return study_from_options(kind, document, params=parameters, rig=rig)


def _from_file(path: Path, call: Any, *args: Any) -> Any:
    """``call(*args)`` on the content of the study file ``path``; an error names the file and,
    where the message names a key of it, its line."""
    try:
        return files.read_with("--study", path, call, *args)
    except InputError as error:
        text = str(error)
        key = re.search(r"(?:^|: )([A-Za-z_]\w*) = ", text)
        line = files.key_line(path, key[1]) if key is not None and "line " not in text else None
        if str(path) in text:  # the loader named the file
            if line is None:
                raise
            raise InputError(f"{text} (line {line})") from error
        where = f" at line {line}" if line is not None else ""
        raise InputError(f"--study = '{path}' is invalid{where}: {text}") from error


def _figure_outputs(folder: Path, stem: str) -> list[Path]:
    """The figures `write_figures` may write for a dataset ``stem`` in ``folder`` that exist
    already (``<stem>.png``, ``<stem>_*.png``): checked before a study runs, whose figures'
    names depend on its axes."""
    return sorted(
        p for p in folder.glob(f"{stem}*.png") if p.stem == stem or p.stem.startswith(f"{stem}_")
    )


def _run_study(
    study: Any,
    command: str,
    out: str | None,
    store: str | None,
    jobs: int | None,
    scheduler: str | None,
    quiet: bool,
    verbose: bool,
    plot: bool,
    overwrite: bool,
    json_output: bool,
    result: Callable[[Any], tuple[Any, dict[str, Any]]] | None = None,
) -> Any:
    """Run ``study`` with the options of ``command``, write its dataset and figures (an
    existing output is kept unless ``overwrite``: refused before any work; the store is no
    output, a rerun after an interruption reuses its points), then print the summary and
    ``result(outcome)`` (renderables and JSON fields, computed before the command is complete:
    `drillstring.interrupt.complete`) on stdout: text unless ``quiet``, or one JSON object."""
    from drillstring.cli.progress import compile_kernel, run_with_progress
    from drillstring.studies import default_store_path, run_studies, save

    options.require_points(sum(math.prod(grid.shape) for grid in study.grids))
    output = (
        files.output_file(out, "--out", files.DATASET_SUFFIXES)
        if out is not None
        else options.default_output(command, f"{command}.nc")
    )
    files.keep_existing(
        [output, *(_figure_outputs(output.parent, output.stem) if plot else [])], "--out", overwrite
    )
    store_path = (
        files.output_file(store, "--store", None)
        if store is not None
        else default_store_path(output)
    )
    address = files.scheduler_address(scheduler)
    if address is None:
        compile_kernel(quiet)
    outcome = run_with_progress(
        run_studies, quiet, verbose, studies=[study], store=store_path, jobs=jobs, scheduler=address
    )
    interrupt.check()
    dataset = outcome.datasets[0]
    written = [files.write_atomic(output, lambda path: save(dataset, path))]
    if plot:
        written += write_figures(dataset, output.parent, output.stem)
    statuses = [v for v in dataset.data_vars if str(v).startswith("status")]
    failed = int(sum((dataset[v] != "ok").sum() for v in statuses))
    points = int(sum(dataset[v].size for v in statuses))
    shown, fields = result(outcome) if result is not None else ([], {})
    summary = (
        f"{outcome.computed} points computed, {outcome.reused} reused from "
        f"{store_path}; {failed} of {points} grid points failed (stored with their status); "
        f"{outcome.wall_time:.1f} s"
    )
    if json_output:
        text: str | None = files.json_text(
            {
                "command": command,
                "status": "ok",
                "dataset": str(output),
                "figures": [str(p) for p in written[1:]],
                "store": str(store_path),
                "grid_points": points,
                "failed_points": failed,
                "computed": outcome.computed,
                "reused": outcome.reused,
                "wall_time_s": outcome.wall_time,
                **fields,
            }
        )
    elif quiet:
        text = None
    else:  # (the lines unwrapped: paths stay whole for a reader and a script)
        text = "\n".join(
            ([options.rendered(*shown)] if shown else [])
            + [summary, *(f"wrote {path}" for path in written)]
        )
    interrupt.complete()
    if text is not None:
        typer.echo(text)
    return outcome


FixedWob = Annotated[
    float | None,
    typer.Option(
        "--fixed-wob",
        help="the one W0 of the Omega0 sweep [kN] (default 184 kN, the paper's Figs. 8-10; "
        "with --rig: its top drive's)",
    ),
]
FixedRpm = Annotated[
    float | None,
    typer.Option(
        "--fixed-rpm",
        help="the one Omega0 of the W0 sweep [RPM] (default 80 RPM, the paper's Figs. 8-10; "
        "with --rig: its top drive's)",
    ),
]


def sweep(
    study_file: options.StudyFile = None,
    wob_axis: Annotated[
        str | None,
        typer.Option(
            "--wob-axis",
            help="W0 axis [kN]: START:STOP:POINTS or a comma list (default 155:225:8, the "
            "paper's Figs. 8-10)",
        ),
    ] = None,
    rpm_axis: Annotated[
        str | None,
        typer.Option(
            "--rpm-axis",
            help="Omega0 axis [RPM]: START:STOP:POINTS or a comma list (default 30:150:7, the "
            "paper's Figs. 8-10)",
        ),
    ] = None,
    fixed_wob: FixedWob = None,
    fixed_rpm: FixedRpm = None,
    inclinations: options.Inclinations = None,
    cases: Annotated[
        str | None,
        typer.Option(
            "--cases",
            help="comma list of benchmark, ast_delta0, ast_delta1 (default all); with --rig: "
            "benchmark (AST locked), ast (default both)",
        ),
    ] = None,
    max_duration: options.MaxDuration = None,
    params: options.Params = None,
    rig: RigOption = None,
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
    """Operating-condition study of Figs. 8-10: ROP and efficiency against W0 and Omega0.

    Per inclination, for the benchmark and the AST with Delta = 0 and 1: W0 along --wob-axis at
    --fixed-rpm, Omega0 along --rpm-axis at --fixed-wob. Writes the dataset (NetCDF) and its
    figures; finished points are kept in the store and reused on a rerun. With --rig FILE: the
    rig's string with its AST locked (benchmark) and free (ast), the fixed W0 and Omega0
    defaulting to its top drive."""
    rig_setup = _rig(
        rig,
        study_file,
        params=params,
        inclinations=inclinations,
        element_length=element_length,
        elements_per_section=elements_per_section,
    )
    study = _study(
        "sweep",
        study_file,
        params,
        {
            "wob_axis": wob_axis,
            "rpm_axis": rpm_axis,
            "fixed_wob": fixed_wob,
            "fixed_rpm": fixed_rpm,
            "inclinations": inclinations,
            "cases": cases,
            "max_duration": max_duration,
            "element_length": element_length,
            "elements_per_section": elements_per_section,
        },
        rig_setup,
    )
    _run_study(
        study,
        "sweep",
        out,
        store,
        jobs,
        scheduler,
        quiet,
        verbose,
        not no_plot,
        overwrite,
        json_output,
    )


def design(
    study_file: options.StudyFile = None,
    lead_angle_axis: Annotated[
        str | None,
        typer.Option(
            "--lead-angle-axis",
            help="lead-angle axis beta [deg]: START:STOP:POINTS or a comma list (default "
            "10:70:13, the paper's Figs. 12-13)",
        ),
    ] = None,
    spring_stiffness_axis: Annotated[
        str | None,
        typer.Option(
            "--spring-stiffness-axis",
            help="spring-stiffness axis K_b [kN/m]: log-spaced START:STOP:POINTS or a comma "
            "list (default 50:11133:5, the paper's Figs. 12-13)",
        ),
    ] = None,
    rpms: Annotated[
        str | None,
        typer.Option(
            "--rpms",
            help="rotary speeds Omega0 [RPM], a comma list, one panel each (default 50,120, the "
            "paper's Figs. 12-13)",
        ),
    ] = None,
    inclinations: options.Inclinations = None,
    wob: Annotated[
        float | None,
        typer.Option(
            "--wob",
            help="nominal WOB W0 [kN] (default 201 kN, the paper's Figs. 12-13 captions; its "
            "text says 171; with --rig: its top drive's)",
        ),
    ] = None,
    delta: Annotated[
        float | None,
        typer.Option(
            "--delta", help="share Delta of stabilizer friction above the AST, 0-1 (default 1)"
        ),
    ] = None,
    ast_position_axis: Annotated[
        str | None,
        typer.Option(
            "--ast-position-axis",
            help="AST-position axis [m above the bit] with --rig: START:STOP:POINTS or a comma "
            "list; a design over position x lead angle (position x spring stiffness with "
            "--spring-stiffness-axis and no --lead-angle-axis); each within the BHA, not at a "
            "stabilizer",
        ),
    ] = None,
    max_duration: options.MaxDuration = None,
    params: options.Params = None,
    rig: RigOption = None,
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
    """AST design study of Figs. 12-13: efficiency over lead angle x spring stiffness.

    One panel per rotary speed (--rpms) and inclination (--inclinations) at one W0 (--wob).
    Prints the best design per panel, its gain over the current design (45 deg, 1522.5 kN/m)
    and a robust choice across all panels; failed points are ignored and counted. With --rig
    FILE: the rig's AST in its string, W0 defaulting to its top drive; --ast-position-axis
    makes the tool's position a design variable."""
    rig_setup = _rig(
        rig,
        study_file,
        params=params,
        inclinations=inclinations,
        delta=delta,
        element_length=element_length,
        elements_per_section=elements_per_section,
    )
    study = _study(
        "design",
        study_file,
        params,
        {
            "lead_angle_axis": lead_angle_axis,
            "spring_stiffness_axis": spring_stiffness_axis,
            "rpms": rpms,
            "inclinations": inclinations,
            "wob": wob,
            "delta": delta,
            "ast_position_axis": ast_position_axis,
            "max_duration": max_duration,
            "element_length": element_length,
            "elements_per_section": elements_per_section,
        },
        rig_setup,
    )
    _run_study(
        study,
        "design",
        out,
        store,
        jobs,
        scheduler,
        quiet,
        verbose,
        not no_plot,
        overwrite,
        json_output,
        _best_designs,
    )


def _best_designs(outcome: Any) -> tuple[list[Any], dict[str, Any]]:
    """The best design per panel and the robust design of a design study: renderables and the
    fields of ``--json`` (field units: deg, kN/m, RPM, m, m/h)."""
    from rich.table import Table

    from drillstring.physics.conditions import RPM
    from drillstring.studies import best_designs, robust_design

    ds = outcome.datasets[0]
    with_position = "current_ast_position" in ds.attrs
    table = Table(
        title="best design per panel (failed points ignored)"
        + (f", rig {ds.attrs['rig']}" if "rig" in ds.attrs else "")
    )
    for column in (
        "Ω0 [RPM]",
        "Θ [deg]",
        *(["best AST position [m]"] if with_position else []),
        "best β [deg]",
        "best K_b [kN/m]",
        "best η",
        "η current",
        "gain [%]",
        "ignored",
    ):
        table.add_column(column, justify="right")
    best = best_designs(ds)
    for d in best:
        position = "-" if d.ast_position is None else f"{d.ast_position:g}"
        table.add_row(
            f"{d.Omega0 / RPM:g}",
            f"{d.inclination:g}",
            *([position] if with_position else []),
            "-" if d.lead_angle is None else f"{d.lead_angle:g}",
            "-" if d.K_b is None else f"{d.K_b / 1e3:.4g}",
            f"{d.efficiency:.4f}",
            f"{d.current_efficiency:.4f}",
            f"{100 * d.gain:+.2f}",
            str(d.ignored),
        )
    robust = robust_design(ds)
    if robust.lead_angle is None or robust.K_b is None:
        line = f"robust design: none is ok in every panel ({robust.ignored} designs ignored)"
    else:
        where = (
            f"AST at {robust.ast_position:g} m above the bit, "
            if robust.ast_position is not None
            else ""
        )
        line = (
            f"robust design: {where}β = {robust.lead_angle:g}°, K_b = "
            f"{robust.K_b / 1e3:.4g} kN/m keeps ≥ {100 * robust.worst_relative:.2f}"
            f" % of every panel's best efficiency ({robust.ignored} designs failing "
            f"in some panel ignored)"
        )
    fields = {
        "best_designs": [
            {
                "rpm": d.Omega0 / RPM,
                "inclination_deg": d.inclination,
                "ast_position_m": d.ast_position,
                "lead_angle_deg": d.lead_angle,
                "spring_stiffness_kN_per_m": None if d.K_b is None else d.K_b / 1e3,
                "efficiency": d.efficiency,
                "efficiency_ci": d.efficiency_ci,
                "rop_m_per_h": d.rop * 3600.0,
                "current_efficiency": d.current_efficiency,
                "gain": d.gain,
                "ignored": d.ignored,
            }
            for d in best
        ],
        "robust_design": {
            "ast_position_m": robust.ast_position,
            "lead_angle_deg": robust.lead_angle,
            "spring_stiffness_kN_per_m": None if robust.K_b is None else robust.K_b / 1e3,
            "worst_relative_efficiency": robust.worst_relative,
            "ignored": robust.ignored,
        },
    }
    return [table, line], fields


def reproduce(
    figures: Annotated[
        str,
        typer.Option(
            "--figures",
            help="figures of the paper: a comma list of 7, 8, 9, 10, 11, 12, 13, or all",
        ),
    ] = "all",
    out: Annotated[
        str | None,
        typer.Option(
            "--out",
            metavar="FOLDER",
            help="output folder (default: drillstring-output/reproduce); files already in it "
            "are kept unless --overwrite",
        ),
    ] = None,
    overwrite: options.Overwrite = False,
    max_duration: options.MaxDuration = None,
    params: options.Params = None,
    store: options.Store = None,
    jobs: options.Jobs = None,
    scheduler: options.Scheduler = None,
    quiet: options.Quiet = False,
    verbose: options.Verbose = False,
    json_output: options.Json = False,
) -> None:
    """Reproduce the paper's Figs. 7-13 with data and a report (report.md, report.html).

    Each figure is set beside the paper's statements, the trends measured here and the
    headline table (simulated vs paper), at the paper's own conditions of each figure. An
    output folder that already holds files (other than the store) is refused without
    --overwrite; the points of an interrupted run are in the store and reused."""
    from rich.console import Console

    from drillstring.cli.progress import compile_kernel, run_with_progress
    from drillstring.errors import require
    from drillstring.paper.report import parse_figures
    from drillstring.paper.report import reproduce as run_reproduce
    from drillstring.studies import STUDY_MAX_DURATION, default_store_path

    numbers = parse_figures(figures)
    parameters = files.parameters(params)
    if max_duration is not None:
        require(
            max_duration > 0 and max_duration < float("inf"),
            "--max-duration",
            max_duration,
            "s",
            "must be a finite number > 0",
        )
    folder = (
        files.output_folder(out, "--out")
        if out is not None
        else options.default_output("reproduce")
    )
    store_path = (
        files.output_file(store, "--store", None)
        if store is not None
        else default_store_path(folder)
    )
    companions = tuple(Path(str(store_path) + s) for s in ("", "-journal", "-wal", "-shm"))
    files.keep_existing(files.existing_files(folder, companions)[:1], "--out", overwrite)
    address = files.scheduler_address(scheduler)
    if address is None:
        compile_kernel(quiet)
    console = Console(stderr=True)
    interrupt.note_written_later(partial(_changed_files, folder, _files_in(folder), store_path))
    outcome = run_with_progress(
        run_reproduce,
        quiet,
        verbose,
        figures=numbers,
        out=folder,
        params=parameters,
        max_duration=max_duration if max_duration is not None else STUDY_MAX_DURATION,
        store=store_path,
        jobs=jobs,
        scheduler=address,
        on_stage=None if quiet else (lambda text: console.print(text)),
    )
    if json_output:
        text: str | None = files.json_text(
            {
                "command": "reproduce",
                "status": "ok",
                "figures": list(numbers),
                "out": str(folder),
                "report_md": str(outcome.report_md),
                "report_html": str(outcome.report_html),
                "files": [str(p) for p in outcome.files],
                "store": str(store_path),
                "computed": outcome.computed,
                "reused": outcome.reused,
                "wall_time_s": outcome.wall_time,
            }
        )
    elif quiet:
        text = None
    else:
        text = (
            f"{outcome.computed} points computed, {outcome.reused} reused from {store_path}; "
            f"{outcome.wall_time:.1f} s; {len(outcome.files)} files in {folder}; report: "
            f"{outcome.report_md}, {outcome.report_html}"
        )
    interrupt.complete()
    if text is not None:
        typer.echo(text)


def _files_in(folder: Path) -> dict[str, tuple[int, int, int]]:
    """(modification time, size, inode) of every file in ``folder`` and below but hidden ones."""
    found = {}
    if folder.is_dir():
        for path in sorted(folder.rglob("*")):
            if path.is_file() and not any(
                p.startswith(".") for p in path.relative_to(folder).parts
            ):
                stat = path.stat()
                found[str(path)] = (stat.st_mtime_ns, stat.st_size, stat.st_ino)
    return found


def _changed_files(folder: Path, before: dict[str, tuple[int, int, int]], store: Path) -> list[str]:
    """The files of ``folder`` new or changed since ``before`` (`_files_in`), the store and
    its SQLite companions left out: what an interrupted ``reproduce`` wrote."""
    skipped = {str(store) + suffix for suffix in ("", "-journal", "-wal", "-shm")}
    return [
        path
        for path, stamp in _files_in(folder).items()
        if path not in skipped and before.get(path) != stamp
    ]


def plot(
    dataset: Annotated[
        str,
        typer.Argument(
            metavar="DATASET",
            help="NetCDF dataset written by drillstring (sweep, design, time "
            "response of reproduce, stability)",
        ),
    ],
    out: Annotated[
        str | None,
        typer.Option(
            "--out",
            metavar="FOLDER",
            help="folder of the figures (default: drillstring-output/plot); a figure already "
            "there is kept unless --overwrite",
        ),
    ] = None,
    overwrite: options.Overwrite = False,
    json_output: options.Json = False,
) -> None:
    """Redraw every figure of a saved dataset: NAME.png for one figure, NAME_fig08.png ... for
    several (a sweep over inclinations, a design study over speeds)."""
    from drillstring.plotting.studies import dataset_figures

    folder = (
        files.output_folder(out, "--out") if out is not None else options.default_output("plot")
    )
    data = files.dataset(dataset, "DATASET")
    empty = [str(name) for name, size in data.sizes.items() if size == 0]
    require(
        not empty,
        "DATASET",
        dataset,
        "",
        f"its axis '{empty[0] if empty else ''}' has no points: nothing to draw",
    )
    stem = Path(dataset).stem
    names = [name for name, _ in files.read_with("DATASET", Path(dataset), dataset_figures, data)]
    files.keep_existing(
        [folder / (f"{stem}.png" if len(names) == 1 else f"{stem}_{name}.png") for name in names],
        "--out",
        overwrite,
    )
    # a file that lacks what its kind holds is bad input, as is one that is no dataset at all
    written = files.read_with("DATASET", Path(dataset), write_figures, data, folder, stem)
    text = (
        files.json_text(
            {
                "command": "plot",
                "status": "ok",
                "dataset": dataset,
                "figures": [str(p) for p in written],
            }
        )
        if json_output
        else "\n".join(f"wrote {path}" for path in written)
    )
    interrupt.complete()
    if text:
        typer.echo(text)


def register(app: typer.Typer) -> None:
    """Add the study commands to ``app``."""
    short: dict[Callable[..., None], str] = {
        sweep: "Operating-condition study (Figs. 8-10): ROP and efficiency vs W0 and Omega0.",
        design: "AST design study (Figs. 12-13): efficiency over lead angle x spring stiffness.",
        reproduce: "Reproduce the paper's Figs. 7-13 with data and a report.",
        plot: "Redraw every figure of a saved dataset (sweep, design, time response, stability).",
    }
    for command, text in short.items():
        app.command(short_help=text, epilog=EPILOG_NO_RUN if command is plot else EPILOG)(command)
