"""How the AST's stroke limits, preload and restitution change the drilling of the example
``deviated_stroke`` (docs/rigs.md §9): ``python benchmarks/stroke_scan.py [ELEMENT_LENGTH_M]``.

Each variant changes one value of the example's tool (10 deg, 2 cm closed / 8 cm open stroke,
2400 kN preload, e = 0.5) and runs the rig at its operating point until settled (default
tolerance, at most 600 s simulated), at 50 m elements unless told otherwise. Prints one JSON line
per variant (status, ROP and efficiency with their 95 % intervals, bit speed range, the stop's
counters `stop_contacts` and `stop_steps`, wall time) and writes them all to
benchmarks/out/stroke_scan_<length>m.json. About 20-75 s of wall time per variant on the
project's 2-core VM."""

from __future__ import annotations

import dataclasses
import json
import math
import sys
import time
from pathlib import Path

import drillstring as ds
from drillstring.physics.conditions import RPM
from drillstring.physics.discretisation import Discretisation
from drillstring.physics.rig import load_rig
from drillstring.simulation.rigs import RigSetup

#: the tool's values changed by each variant (the example's own values elsewhere)
VARIANTS: dict[str, dict[str, float]] = {
    "the example (8 cm open, 2400 kN, e 0.5)": {},
    "open stop at 6 cm": {"stroke_open": 0.06},
    "open stop at 7 cm": {"stroke_open": 0.07},
    "open stop at 10 cm": {"stroke_open": 0.10},
    "no preload": {"preload": 0.0},
    "restitution 0": {"restitution": 0.0},
    "restitution 0.9": {"restitution": 0.9},
    "no stops": {"stroke_closed": math.inf, "stroke_open": math.inf, "preload": 0.0},
}
MAX_DURATION = 600.0


def main(argv: list[str]) -> int:
    element = float(argv[0]) if argv else 50.0
    base = load_rig("deviated_stroke")
    assert base.ast is not None
    rows = {}
    for name, change in VARIANTS.items():
        rig = dataclasses.replace(base, ast=dataclasses.replace(base.ast, **change))
        setup = RigSetup(rig, Discretisation(element_length=element))
        start = time.perf_counter()
        result = ds.solve(ds.Problem(setup, stop=ds.StoppingRule(max_duration=MAX_DURATION)))
        m, c = result.measures, result.counters
        rows[name] = {
            "status": str(result.status),
            "rop_mm_per_s": result.rop * 1e3,
            "rop_ci_mm_per_s": m.rop_ci * 1e3,
            "efficiency": result.efficiency,
            "efficiency_ci": m.efficiency_ci,
            "bit_speed_rpm": [m.bit_speed_min / RPM, m.bit_speed_max / RPM],
            "simulated_s": result.duration,
            "wall_s": time.perf_counter() - start,
            "stop_contacts": c.stop_contacts,
            "stop_steps": c.stop_steps,
            "steps": c.steps,
        }
        print(json.dumps({name: rows[name]}), flush=True)
    out = Path(__file__).resolve().parent / "out" / f"stroke_scan_{element:g}m.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
