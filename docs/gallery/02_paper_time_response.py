"""A time-response dataset (the paper's Fig. 7)

`drillstring.plotting.studies.time_response_figure` draws a time-response dataset, one panel per
case: here Fig. 7, the benchmark model at 171 kN and 80 RPM without and with spatial friction,
from the paper's initial condition until the limit cycle has settled."""

from drillstring.paper.figures import time_responses
from drillstring.plotting.studies import time_response_figure

fig07 = time_responses(7)
fig = time_response_figure(fig07)
