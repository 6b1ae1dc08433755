"""The measures of an operation in the tables of ``drillstring simulate`` (docs/theory.md §5.1,
`drillstring.simulation.phases`): the whole run's rows beside the steady measures
(`operation_rows`) and one table of the phases of each run that has more than one
(`phases_tables`). Field units: kN, kN m, RPM, m/h."""

from __future__ import annotations

from typing import Any

from drillstring.paper.findings import format_value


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


def _interval(value: float | None, half: float | None, spec: str, scale: float = 1.0) -> str:
    """``value ± half`` (scaled), the value alone when the half-width is missing."""
    if value is None:
        return "-"
    text = format_value(value * scale, spec)
    return text if half is None else f"{text} ± {format_value(half * scale, '.2g')}"


def phases_tables(results: list[Any]) -> list[Any]:
    """A rich table of the phases of each run in ``results`` with more than one phase: times,
    settle time, ROP [m/h] and efficiency with their 95 % half-widths, stick fraction,
    stick-slip severity, peak surface torque of the phase's window and why intervals are
    missing."""
    from rich import box
    from rich.markup import escape
    from rich.table import Table

    tables = []
    for result in results:
        operation = result.operation_measures
        if len(operation.phases) < 2:
            continue
        phases = operation.as_dict()["phases"]
        rules = operation.rules
        table = Table(
            title=f"{result.model.name}: measures per phase (settled: the bit speed's envelope "
            f"within {100 * rules.settle_rtol:g} % of its band)",
            box=box.SIMPLE_HEAD,
        )
        for column in (
            "phase",
            "t [s]",
            "settle [s]",
            "ROP [m/h]",
            "η",
            "stick",
            "SSI",
            "T_s max [kN m]",
        ):
            table.add_column(escape(column), justify="left" if column == "phase" else "right")
        table.add_column("note", overflow="fold")
        for p in phases:
            table.add_row(
                escape(f"{p['label'] or p['kind']} ({p['kind']})"),
                f"{p['t_start_s']:.4g}–{p['t_end_s']:.4g}",
                format_value(p["settle_time_s"], ".3g"),
                _interval(p["rop_m_per_s"], p["rop_ci_m_per_s"], ".3g", 3600.0),
                _interval(p["efficiency"], p["efficiency_ci"], ".3f"),
                format_value(p["stick_fraction"], ".3f"),
                format_value(p["stick_slip_severity"], ".3f"),
                format_value(_scaled(p["surface_torque_max_N_m"], 1e-3), ".4g"),
                escape(p["reason"] or ""),
            )
        tables.append(table)
    return tables


def _scaled(value: float | None, factor: float) -> float | None:
    return None if value is None else value * factor
