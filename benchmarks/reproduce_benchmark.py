"""Wall time of ``drillstring reproduce --figures all`` at the default resolution, from an empty
store (every point computed), on all cores.

Run: ``python benchmarks/reproduce_benchmark.py [--figures all] [--jobs N] [--out DIR]``
(``--out``: keep the reproduction in a new folder; default: a temporary one). Prints the wall
time, the points computed, and the cost relative to one settled simulation of the headline AST
case (the machine-independent figure). The requirement is at most 10 minutes on 2 cores.
"""

from __future__ import annotations

import argparse
import json
import sqlite3
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from drillstring import simulate
from drillstring.studies import default_jobs


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--figures", default="all")
    parser.add_argument("--jobs", type=int, default=default_jobs())
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()
    start = time.perf_counter()
    simulate("ast")
    headline = time.perf_counter() - start
    with tempfile.TemporaryDirectory() as folder:
        out = args.out if args.out is not None else Path(folder) / "reproduction"
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "drillstring.cli.main", "reproduce", "--figures",
                        args.figures, "--out", str(out), "--jobs", str(args.jobs), "--quiet"],
                       check=True)
        wall = time.perf_counter() - start
        with sqlite3.connect(out / "drillstring-store.sqlite") as db:
            points, point_wall = db.execute(
                "SELECT COUNT(*), SUM(wall_time) FROM points").fetchone()
    print(json.dumps({"figures": args.figures, "jobs": args.jobs, "wall_s": round(wall, 1),
                      "points": points, "point_wall_s_sum": round(point_wall or 0.0, 1),
                      "headline_ast_simulation_s": round(headline, 3),
                      "cost_in_headline_simulations": round(wall / headline)}))


if __name__ == "__main__":
    main()
