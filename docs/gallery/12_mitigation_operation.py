"""Strategies through the same operation

`drillstring.plotting.mitigation.strategy_bars` of a mitigation study over an operation
(`mitigation(..., schedule=...)`, docs/studies.md): on the paper's equivalent rig every
strategy drills 15 s at its point's speed, then the driller cuts the speed to 3/8 of it within
1 s (80 to 30 RPM). Beside the means over the grid, the largest surface torque over the whole
runs and the stalls (the bit slower than 1 RPM for longer than 1 s, docs/theory.md §5.1) per
point."""

from drillstring import RPM
from drillstring.physics.drive import SpeedSchedule
from drillstring.plotting.mitigation import strategy_bars
from drillstring.studies import mitigation

slowdown = SpeedSchedule((0.0, 15.0, 16.0), (80 * RPM, 80 * RPM, 30 * RPM))
through = mitigation(
    "paper_equivalent",
    W0=[192e3, 230e3],
    Omega0=[80 * RPM],
    strategies=("ideal", "soft_speed", "impedance", "ast"),
    duration=40.0,
    schedule=slowdown,
    jobs=1,
)
fig = strategy_bars(through)
