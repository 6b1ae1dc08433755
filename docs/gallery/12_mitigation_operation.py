"""Strategies drilling into a hard stringer

`drillstring.plotting.mitigation.strategy_bars` of a mitigation study over an operation
(`mitigation(..., schedule=...)`, docs/studies.md): on the paper's equivalent rig every
strategy starts at 80 RPM in the rig's own rock and drills into a stringer of twice its
intrinsic specific energy 5 cm below the bit (a formation layer, docs/schedules.md; at these
weights the bit crosses after 4-10 s of the 40 s). Beside the means over the grid, the largest
surface torque over the whole runs and the stalls (the bit slower than 1 RPM for longer than
1 s, docs/theory.md §5.1) per point."""

from drillstring import RPM
from drillstring.physics.formations import Formation
from drillstring.physics.rig import load_rig
from drillstring.physics.schedule import Schedule
from drillstring.plotting.mitigation import strategy_bars
from drillstring.studies import mitigation

rig = load_rig("paper_equivalent")
epsilon = rig.bit.epsilon  # the rig's rock [Pa]
into_stringer = Schedule(
    formations=(
        Formation(name="the rig's rock"),
        Formation(name="hard stringer", top=rig.length + 0.05, epsilon=2.0 * epsilon),
    )
)
through = mitigation(
    "paper_equivalent",
    W0=[200e3, 240e3],
    Omega0=[80 * RPM],
    strategies=("ideal", "soft_speed", "impedance", "ast"),
    duration=40.0,
    schedule=into_stringer,
    jobs=1,
)
fig = strategy_bars(through)
