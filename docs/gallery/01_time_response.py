"""Time responses of simulations

`drillstring.plotting.responses.time_response`: axial bit velocity, bit speed, weight and torque
on bit against time for any number of results, the averaging window of whole limit cycles shaded
(the paper's Figs. 7 and 11 style). Here the last 20 s of both models at the headline case."""

import drillstring as ds
from drillstring.plotting.responses import time_response

results = [ds.simulate("benchmark"), ds.simulate("ast")]  # W0 = 192 kN, 80 RPM, vertical well
fig = time_response(results, last=20.0)
