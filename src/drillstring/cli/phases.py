"""The measures of an operation in the tables of ``drillstring simulate`` (docs/theory.md §5.1,
`drillstring.simulation.phases`): the whole run's rows beside the steady measures
(`operation_rows`) and one table of the phases of each run that has more than one
(`phases_tables`). Field units: kN, kN m, RPM, m/h."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from drillstring.paper.findings import format_value
from drillstring.simulation.phases import FEW_SAMPLES, RAMP, TOO_SHORT


def operation_rows(summaries: list[dict[str, Any]]) -> list[tuple[str, list[str]]]:
    """(label, one cell per run) of the whole run's measures: peak surface torque and weight on
    bit, the stalls (their rule in the label), their total length and the time the first phase
    took to settle after the start (the others': `phases_tables`)."""
    rules = summaries[0]["operation_rules"]
    stall = f"stalls (bit < {rules['stall_speed_rpm']:g} RPM for > {rules['stall_time_s']:g} s)"
    rows = (
        ("peak surface torque [kN m]", "peak_surface_torque_N_m", ".4g", 1e-3),
        ("peak weight on bit [kN]", "peak_wob_N", ".4g", 1e-3),
        (stall, "stall_count", "d", 1),
        ("stall time [s]", "stall_time_s", ".3g", 1.0),
    )
    settle = [s["phases"][0]["settle_time_s"] if s["phases"] else None for s in summaries]
    return [
        (label, [format_value(_scaled(s[key], factor), spec) for s in summaries])
        for label, key, spec, factor in rows
    ] + [("settle time after the start [s]", [format_value(v, ".3g") for v in settle])]


#: the short notes of the phases table: reason (`drillstring.simulation.phases`) -> (note, its
#: meaning in the legend)
NOTES = {
    TOO_SHORT: ("short", "too short to settle (averaged over the whole phase)"),
    RAMP: ("ramp", "the set-point changes throughout (averaged over the whole phase)"),
    FEW_SAMPLES: ("n/a", "no interval (fewer than 5 effective samples)"),
}


def _half(half: float | None, scale: float) -> str:
    """``± half`` (scaled) for the row below a value; "" without one."""
    return "" if half is None else f"± {format_value(half * scale, '.2g')}"


def phases_tables(results: list[Any]) -> list[Any]:
    """For each run in ``results`` with more than one phase, a rich table of its phases (one
    numbered row each, their 95 % half-widths on the row below: times, settle time, ROP [m/h],
    efficiency, stick fraction, stick-slip severity, the peak surface torque of the phase's
    window [kN m], a short note why intervals are missing) and its legend (each phase's label
    and kind, the notes), narrow enough for an 80-column terminal."""
    from rich import box
    from rich.markup import escape
    from rich.table import Table

    shown: list[Any] = []
    for result in results:
        operation = result.operation_measures
        if len(operation.phases) < 2:
            continue
        phases = operation.as_dict()["phases"]
        rules = operation.rules
        table = Table(
            title=f"{result.model.name}: measures per phase (± 95 % half-width)",
            box=box.SIMPLE_HEAD,
        )
        columns = ("#", "t [s]", "settle [s]", "ROP [m/h]", "η", "stick", "SSI", "T_s max", "note")
        for column in columns:
            table.add_column(escape(column), justify="left" if column == "note" else "right")
        for k, p in enumerate(phases, 1):
            table.add_row(
                str(k),
                f"{p['t_start_s']:.3g}–{p['t_end_s']:.3g}",
                format_value(p["settle_time_s"], ".3g"),
                format_value(_scaled(p["rop_m_per_s"], 3600.0), ".3g"),
                format_value(p["efficiency"], ".3f"),
                format_value(p["stick_fraction"], ".3f"),
                format_value(p["stick_slip_severity"], ".3f"),
                format_value(_scaled(p["surface_torque_max_N_m"], 1e-3), ".4g"),
                NOTES[p["reason"]][0] if p["reason"] in NOTES else (p["reason"] or ""),
            )
            if p["rop_ci_m_per_s"] is not None or p["efficiency_ci"] is not None:
                spread = (_half(p["rop_ci_m_per_s"], 3600.0), _half(p["efficiency_ci"], 1.0))
                table.add_row("", "", "", *spread, "", "", "", "")
        legend = "; ".join(
            f"{k}: {p['label'] or '-'} ({p['kind']})" for k, p in enumerate(phases, 1)
        )
        notes = "; ".join(f"{note}: {meaning}" for note, meaning in NOTES.values())
        shown += [
            table,
            escape(
                f"{legend}. settle: the time after its start until the bit speed's envelope stays "
                f"within {100 * rules.settle_rtol:g} % of its band; T_s max: the surface torque's "
                f"peak over the phase's window [kN m]; {notes}"
            ),
        ]
    return shown


def _scaled(value: float | None, factor: float) -> float | None:
    return None if value is None else value * factor


def phases_figure(figure: Path) -> Path:
    """The file of the measures per phase beside the time responses ``figure`` (``--plot``):
    ``<stem>_phases<suffix>``."""
    return figure.with_name(f"{figure.stem}_phases{figure.suffix}")


def write_phases_figure(figure: Path | None, results: list[Any]) -> Path | None:
    """Write the measures per phase of ``results`` (`drillstring.plotting.phases.
    phase_measures`) beside ``figure`` (`phases_figure`) when a run has more than one phase;
    the path written, else None."""
    if figure is None or all(len(r.operation_measures.phases) < 2 for r in results):
        return None
    from drillstring.cli import files
    from drillstring.plotting.phases import phase_measures
    from drillstring.plotting.responses import save

    path = phases_figure(figure)
    files.write_atomic(path, lambda part: save(phase_measures(results), part))
    return path
