"""An operation: a step of the top drive's speed

A speed schedule (`drillstring.physics.drive.SpeedSchedule`, docs/theory.md §4.5) on the
benchmark model with the ideal drive: 80 RPM for 40 s, then up to 100 RPM within 0.5 s, held for
2 s, and up to 120 RPM. The time response shades the run's phases (`result.operation`,
docs/theory.md §5.1; every other constant phase grey, ramps dotted) and marks its stalls (the bit
slower than 1 RPM for longer than 1 s) as bars at zero on the bit-speed panel."""

import dataclasses

import drillstring as ds
from drillstring.physics.drive import SpeedSchedule
from drillstring.plotting.responses import time_response

rpm = ds.RPM
step = SpeedSchedule(
    (0.0, 40.0, 40.5, 42.5, 43.0), (80 * rpm, 80 * rpm, 100 * rpm, 100 * rpm, 120 * rpm)
)
model = dataclasses.replace(ds.build_model("benchmark"), drive=step)
operation = ds.solve(ds.Problem(model, stop=ds.StoppingRule(duration=200.0)))
fig = time_response([operation])
