"""The ``drillstring rig`` command group: ``rig show`` and ``rig simulate`` (docs/rigs.md).

A FILE is a rig TOML file or the name of a built-in example (``paper_equivalent``,
``vertical_3000m``, ``deviated_ast``).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Annotated, Any, Optional

import numpy as np
import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from drillstring.errors import InputError
from drillstring.numerics.integrator import SolverSettings, default_dt, stability_limit
from drillstring.physics import string_model as sm
from drillstring.physics.conditions import RPM
from drillstring.physics.rig import load_rig
from drillstring.simulation.runner import SimulationResult, run

app = typer.Typer(no_args_is_help=True, help="Real rigs: multi-element strings built from a rig "
                                              "file and a well survey (docs/rigs.md).")
console = Console()

RigFile = Annotated[str, typer.Argument(help="rig TOML file or built-in example name")]
ElementLength = Annotated[Optional[float], typer.Option(
    help=f"target element length [m] (default: the rig file's, else "
         f"{sm.DEFAULT_ELEMENT_LENGTH:g})")]
PerSection = Annotated[Optional[int], typer.Option(
    help="elements per section instead of a target length")]
Locked = Annotated[bool, typer.Option(
    "--locked", help="lock the AST (rigid tool: the benchmark variant of the rig)")]
JsonOut = Annotated[bool, typer.Option("--json", help="print strict JSON instead of tables")]


def register(parent: typer.Typer) -> None:
    """Add the ``rig`` group to the ``drillstring`` app."""
    parent.add_typer(app, name="rig", short_help="Real rigs: show or simulate a rig file's "
                                                  "multi-element string.")


def _build(file: str, element_length: float | None, per_section: int | None, locked: bool,
           wob: float | None = None, rpm: float | None = None) -> sm.RigModel:
    rig = load_rig(file)
    if wob is not None and not (math.isfinite(wob) and wob > 0):
        raise InputError(f"wob = {wob!r} kN is invalid: must be a finite number > 0")
    if rpm is not None and not (math.isfinite(rpm) and rpm > 0):
        raise InputError(f"rpm = {rpm!r} RPM is invalid: must be a finite number > 0")
    return sm.build(rig, sm.Discretisation(element_length, per_section), tool=not locked,
                    W0=None if wob is None else wob * 1e3,
                    Omega0=None if rpm is None else rpm * RPM)


def _strict(value: Any) -> Any:
    """Non-finite floats to None, recursively (strict JSON)."""
    if isinstance(value, dict):
        return {k: _strict(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_strict(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _echo_json(data: dict) -> None:
    typer.echo(json.dumps(_strict(data), allow_nan=False))


@app.command()
def show(file: RigFile, element_length: ElementLength = None, elements_per_section: PerSection
         = None, locked: Locked = False,
         plot: Annotated[Optional[Path], typer.Option(
             help="write the well path, the string, the tension and normal-force profiles to "
                  "this PNG")] = None,
         json_output: JsonOut = False) -> None:
    """Weights, the lumped reduction (M_tot, I_tot, C_p, Table 1), natural frequencies with the
    top drive held, and the soft-string normal force at every contact."""
    built = _build(file, element_length, elements_per_section, locked)
    data = sm.describe(built)
    data["default_dt_s"] = default_dt(built.model)
    data["stability_limit_s"] = stability_limit(built.model)
    if json_output:
        _echo_json(data)
    else:
        _print_show(data)
    if plot is not None:
        _save_figure(built, plot)
        if not json_output:
            console.print(f"figure written to {plot}")


def _print_show(data: dict) -> None:
    console.print(f"rig '{data['name']}': {data['description']}")
    table = Table(title="string and its lumped reduction (SI units)")
    table.add_column("quantity")
    table.add_column("value", justify="right")
    rows = [("measured depth [m]", data["measured_depth_m"]),
            ("weight in air [kN]", data["weight_in_air_N"] / 1e3),
            ("buoyed weight along the well W_s [kN]", data["buoyed_weight_N"] / 1e3),
            ("nominal weight on bit W0 [kN]", data["W0_N"] / 1e3),
            ("hook load H0 = W_s - W0 [kN]", data["hook_load_N"] / 1e3),
            ("rotary speed [RPM]", data["rpm"]), ("M_tot [kg]", data["M_tot_kg"]),
            ("I_tot [kg m^2]", data["I_tot_kg_m2"]), ("C_p [N m/rad]", data["C_p_N_m_per_rad"]),
            ("M_BHA [kg]", data["M_BHA_kg"]), ("W_f [kN]", data["W_f_N"] / 1e3),
            ("nodes / DOF / contact discs", "{nodes} / {n_dof} / {discs}".format(
                **data["discretisation"])),
            ("default step / stability limit [s]",
             f"{data['default_dt_s']:.3g} / {data['stability_limit_s']:.3g}")]
    for label, value in rows:
        table.add_row(escape(label), value if isinstance(value, str) else f"{value:.6g}")
    console.print(table)
    groups = Table(title="Table 1 of the paper for the equivalent lumped model")
    for column in ("symbol", "definition", "value"):
        groups.add_column(column)
    for row in data["table1"]:
        groups.add_row(row["symbol"], row["definition"], f"{row['value']:.4g}")
    console.print(groups)
    freq = Table(title="natural frequencies, top drive held, bit off bottom")
    for column in ("mode", "axial [Hz]", "torsional [Hz]"):
        freq.add_column(escape(column), justify="right")
    f = data["natural_frequencies_rad_per_s"]
    for k in range(max(len(f["axial"]), len(f["torsional"]))):
        cells = [f"{v[k] / (2 * math.pi):.4g}" if k < len(v) else ""
                 for v in (f["axial"], f["torsional"])]
        freq.add_row(str(k + 1), *cells)
    console.print(freq)
    contacts = Table(title="contacts (soft string at the nominal drilling state)")
    for column in ("md [m]", "F_N [kN]", "mu", "radius [mm]", "mu F_N [kN]"):
        contacts.add_column(escape(column), justify="right")
    for c in data["contacts"]:
        contacts.add_row(f"{c['md_m']:.1f}", f"{c['normal_force_N'] / 1e3:.3f}",
                         f"{c['friction']:.3g}", f"{c['radius_m'] * 1e3:.1f}",
                         f"{c['bound_N'] / 1e3:.3f}")
    if not data["contacts"]:
        contacts.add_row("none", "", "", "", "")
    console.print(contacts)


def _save_figure(built: sm.RigModel, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from drillstring.physics.well import WellPath

    rig = built.structure.rig
    s = np.linspace(0.0, rig.length, 400)
    xyz = WellPath(rig.survey).position_at(s)
    horizontal = np.hypot(xyz[:, 0], xyz[:, 1])
    c = built.contacts
    pieces = built.structure.pieces
    mid = np.array([0.5 * (p.md_top + p.md_bottom) for p in pieces])
    fig, axes = plt.subplots(1, 3, figsize=(13, 6), constrained_layout=True)
    axes[0].plot(horizontal, xyz[:, 2], color="0.6", lw=4, label="well")
    node_md = np.array(built.structure.md)
    nodes = WellPath(rig.survey).position_at(node_md)
    axes[0].plot(np.hypot(nodes[:, 0], nodes[:, 1]), nodes[:, 2], "k.", ms=3, label="nodes")
    if c.md.size:
        points = WellPath(rig.survey).position_at(c.md)
        axes[0].plot(np.hypot(points[:, 0], points[:, 1]), points[:, 2], "rv", ms=5,
                     label="contacts")
    axes[0].invert_yaxis()
    axes[0].set(xlabel="horizontal displacement [m]", ylabel="TVD [m]", title=rig.name)
    axes[0].set_aspect("equal", adjustable="datalim")
    axes[0].legend(fontsize=8)
    axes[1].plot(c.soft.tension_top / 1e3, [p.md_top for p in pieces], label="tension")
    axes[1].axvline(0.0, color="0.7", lw=0.8)
    axes[1].invert_yaxis()
    axes[1].set(xlabel="axial tension [kN]", ylabel="MD [m]",
                title="tension at the nominal state")
    lengths = np.array([p.md_bottom - p.md_top for p in pieces])
    axes[2].plot(c.soft.normal_force / lengths, mid, label="soft string, per length")
    axes[2].invert_yaxis()
    axes[2].set(xlabel="normal force [N/m]", ylabel="MD [m]", title="normal force")
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _speed_ranges(built: sm.RigModel, result: SimulationResult) -> dict[str, float]:
    """Stick-slip severity along the string and the tool's vibration over the steady window."""
    tr = result.trajectory
    m = result.measures
    window = ((tr.t >= m.t_start) & (tr.t <= m.t_end)) if math.isfinite(m.t_start) else \
        np.ones(tr.t.size, bool)
    axial, angular = sm.node_velocities(built, tr.u[window])
    top = sm.bha_top_node(built) - 1
    values = {"bha_top_speed_min_rpm": float(angular[:, top].min()) / RPM,
              "bha_top_speed_max_rpm": float(angular[:, top].max()) / RPM,
              "bit_speed_min_rpm": float(angular[:, -1].min()) / RPM,
              "bit_speed_max_rpm": float(angular[:, -1].max()) / RPM}
    if built.structure.ast is not None:
        u, l = built.structure.ast
        stroke_rate = axial[:, u - 1] - axial[:, l - 1]
        twist_rate = angular[:, u - 1] - angular[:, l - 1]
        values.update(tool_stroke_rate_rms_m_per_s=float(np.sqrt(np.mean(stroke_rate ** 2))),
                      tool_twist_rate_rms_rad_per_s=float(np.sqrt(np.mean(twist_rate ** 2))))
    return values


@app.command()
def simulate(file: RigFile,
             wob: Annotated[Optional[float], typer.Option(
                 help="nominal weight on bit W0 [kN] (default: the rig file's top drive)")]
             = None,
             rpm: Annotated[Optional[float], typer.Option(
                 help="rotary speed [RPM] (default: the rig file's)")] = None,
             duration: Annotated[Optional[float], typer.Option(
                 help="simulated time [s]; default: stop once the limit cycle has settled")]
             = None,
             max_duration: Annotated[float, typer.Option(
                 help="longest simulated time without --duration [s]")] = 600.0,
             dt: Annotated[Optional[float], typer.Option(
                 help="time step [s]; default: automatic")] = None,
             element_length: ElementLength = None, elements_per_section: PerSection = None,
             locked: Locked = False, json_output: JsonOut = False) -> None:
    """Simulate the rig's multi-element model from the paper's initial condition; report ROP,
    efficiency, status and the stick-slip severity at the top of the BHA and at the bit."""
    built = _build(file, element_length, elements_per_section, locked, wob, rpm)
    result = run(built.model, SolverSettings(dt=dt), duration=duration, max_duration=max_duration)
    summary = result.summary()
    summary.update(_speed_ranges(built, result))
    summary["rig"] = built.structure.rig.name
    summary["n_dof"] = built.model.n_dof
    summary["contact_discs"] = int(built.model.disc_bounds.size)
    if json_output:
        _echo_json(summary)
    else:
        table = Table(title=escape(f"drillstring rig simulate: {summary['rig']} "
                                   f"({summary['n_dof']} DOF, {summary['contact_discs']} "
                                   "contact discs)"))
        table.add_column("quantity")
        table.add_column("value", justify="right")
        for key in ("status", "rop_m_per_h", "efficiency", "stick_fraction", "bit_speed_min_rpm",
                    "bit_speed_max_rpm", "bha_top_speed_min_rpm", "bha_top_speed_max_rpm",
                    "tool_stroke_rate_rms_m_per_s", "tool_twist_rate_rms_rad_per_s",
                    "mean_wob_kN", "mean_tob_kN_m", "cycles", "period_s", "duration_s", "dt_s",
                    "wall_time_s"):
            if key in summary:
                value = summary[key]
                table.add_row(key, f"{value:.5g}" if isinstance(value, float) else str(value))
        console.print(table)
    if not result.ok:
        typer.echo(f"drillstring: rig run failed: status {result.status} ({result.counters})",
                   err=True)
        raise typer.Exit(1)

