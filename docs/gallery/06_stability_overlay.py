"""A stability map with simulated results on top

`growth_rate_map` with a sweep dataset: the simulated stick fraction (or ROP) of the sweep above
(`sweep`, made by the sweep script of this gallery) drawn as coloured markers on the growth-rate
map of the same model and inclination (the parameter set of the paper: unstable everywhere)."""

from drillstring import RPM
from drillstring.plotting.stability import growth_rate_map
from drillstring.stability.maps import StabilityCase, stability_map

case = StabilityCase(model="benchmark", inclination=0.0)
grid_W0 = [165e3 + 5e3 * i for i in range(11)]
grid_Omega0 = [(50 + 10 * i) * RPM for i in range(9)]
fig = growth_rate_map(
    stability_map(case, grid_W0, grid_Omega0), sweep=sweep, overlay="stick_fraction"
)
