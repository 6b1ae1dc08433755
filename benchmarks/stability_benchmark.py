"""Wall time of a full 30 x 30 stability map (W0 160-225 kN x Omega0 30-150 RPM) per model.

Run: ``python benchmarks/stability_benchmark.py [--points 30] [--repeat 3]``. Prints the best of
``repeat`` wall times per map, the time per point, and the map's cost relative to one settled
simulation of the headline case (W0 = 192 kN, 80 RPM), which is the machine-independent figure.
Then, for the benchmark at Theta = 0, the wall time of the map through the study machinery
(`drillstring.studies.run_studies`) against a bare loop over `stability_point`, with a new and
with a full store, and on 2 local worker processes.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks.profile_kernel import _best as best_of  # noqa: E402
from drillstring import simulate  # noqa: E402
from drillstring.physics.parameters import load_parameters  # noqa: E402
from drillstring.physics.conditions import RPM  # noqa: E402
from drillstring.stability.maps import StabilityCase, stability_map, stability_point  # noqa: E402

CASES = (("benchmark", 0.0, 1.0), ("benchmark", 90.0, 1.0), ("ast", 0.0, 1.0),
         ("ast", 90.0, 0.0))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--points", type=int, default=30, help="grid points per axis")
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    params = load_parameters()
    W0 = np.linspace(160e3, 225e3, args.points)
    Omega0 = np.linspace(30, 150, args.points) * RPM
    simulate("benchmark", params=params)  # load the compiled kernel before timing
    for model, inclination, Delta in CASES:
        reference = best_of(lambda: simulate(model, params=params), args.repeat)
        case = StabilityCase(model, inclination=inclination, Delta=Delta, params=params)
        wall = best_of(lambda: stability_map(case, W0, Omega0), args.repeat)
        print(f"{model:9s} Theta = {inclination:4.0f} deg Delta = {Delta:g}: "
              f"{args.points} x {args.points} map {wall:6.2f} s "
              f"({1e3 * wall / args.points**2:5.2f} ms/point) = "
              f"{wall / reference:6.1f} x one settled headline simulation ({reference:.2f} s)")
    case = StabilityCase("benchmark", params=params)
    with tempfile.TemporaryDirectory() as folder:
        runs = {
            "bare loop over stability_point": lambda: [
                stability_point(case, float(w), float(om)) for w in W0 for om in Omega0],
            "stability_map, in this process": lambda: stability_map(case, W0, Omega0),
            "stability_map, new store": lambda: stability_map(
                case, W0, Omega0, store=Path(tempfile.mkdtemp(dir=folder)) / "s.sqlite"),
            "stability_map, every point reused": lambda: stability_map(
                case, W0, Omega0, store=Path(folder) / "full.sqlite"),
            "stability_map, jobs = 2": lambda: stability_map(case, W0, Omega0, jobs=2),
        }
        stability_map(case, W0, Omega0, store=Path(folder) / "full.sqlite")
        bare = None
        for label, run in runs.items():
            wall = wall_best_of(run, args.repeat)
            bare = wall if bare is None else bare
            print(f"benchmark Theta = 0, {label:34s}: {wall:6.2f} s wall "
                  f"({wall / bare:5.2f} x the bare loop)")


def wall_best_of(function, repeats: int) -> float:
    """Shortest of ``repeats`` wall-clock times of ``function()`` [s] (worker processes
    included, unlike processor time)."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return min(times)


if __name__ == "__main__":
    main()
