"""Time responses of simulations

`drillstring.plotting.responses.time_response`: axial bit velocity, bit speed, weight and torque
on bit against time for any number of results: the whole run with the averaging window shaded
and, beside it, the last few cycles (the paper's Figs. 7 and 11 style). Here both models at the
headline case."""

import drillstring as ds
from drillstring.plotting.responses import time_response

results = [ds.simulate("benchmark"), ds.simulate("ast")]  # W0 = 192 kN, 80 RPM, vertical well
fig = time_response(results)
