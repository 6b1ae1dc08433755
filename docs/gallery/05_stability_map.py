"""A linear-stability map

`drillstring.plotting.stability.growth_rate_map`: the growth rate of the rightmost characteristic
root of steady drilling over rotary speed and weight on bit, red unstable, blue stable, with the
stability boundary Re s = 0 where the map crosses it. Here the benchmark model with a strongly
damped string, so that the boundary lies inside the map."""

from drillstring import RPM, load_parameters
from drillstring.plotting.stability import growth_rate_map
from drillstring.stability.maps import StabilityCase, stability_map

damped = load_parameters().with_values(D=3e6, D_Phi=200.0)
case = StabilityCase(model="benchmark", params=damped)
grid_W0 = [160e3 + 5e3 * i for i in range(14)]
grid_Omega0 = [(30 + 10 * i) * RPM for i in range(13)]
fig = growth_rate_map(stability_map(case, grid_W0, grid_Omega0))
