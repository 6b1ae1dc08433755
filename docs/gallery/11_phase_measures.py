"""Measures per phase of an operation

`drillstring.plotting.phases.phase_measures`: the measures of each phase of the operation above
(docs/theory.md §5.1) against time: ROP and efficiency with their 95 % intervals, stick fraction,
stick-slip severity and the time the bit speed took to settle after the phase's start; a filled
point for a phase that settled (averaged from its settle time, the horizontal bar its window),
an open one for a ramp or a phase too short to settle (averaged over the whole phase)."""

from drillstring.plotting.phases import phase_measures

fig = phase_measures([operation])  # the result of the previous example
