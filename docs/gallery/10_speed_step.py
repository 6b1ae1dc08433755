"""An operation: changes of the top drive's speed

A speed schedule (`drillstring.physics.drive.SpeedSchedule`, docs/theory.md §4.5) on the
benchmark model with the ideal drive: 80 RPM for 40 s, down to 60 RPM within 1 s, held for 99 s,
then down to 5 RPM. The time response shades the run's phases (`result.operation_measures`,
docs/theory.md §5.1: every other constant phase grey, ramps dotted) and marks its stalls, the
bit slower than 1 RPM for longer than 1 s, as bars along the bottom of the bit-speed panel: at 60 RPM
the bit sticks for less than half a second each cycle, at 5 RPM for more than a second."""

import dataclasses

import drillstring as ds
from drillstring.physics.drive import SpeedSchedule
from drillstring.plotting.responses import time_response

rpm = ds.RPM
speeds = (80 * rpm, 80 * rpm, 60 * rpm, 60 * rpm, 5 * rpm)
schedule = SpeedSchedule((0.0, 40.0, 41.0, 140.0, 141.0), speeds)
model = dataclasses.replace(ds.build_model("benchmark"), drive=schedule)
operation = ds.solve(ds.Problem(model, stop=ds.StoppingRule(duration=200.0)))
fig = time_response([operation])
