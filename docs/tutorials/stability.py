# %% [markdown]
# # Is steady drilling stable here?
#
# Steady drilling, the bit turning at the top-drive speed and advancing at a constant
# rate, is a solution of the model (the nominal solution, eq. 32 of the paper). Whether
# the string stays there or vibrates into stick-slip is decided by the roots of its
# linearised delay equation ([theory
# §9](../../theory/#9-linear-stability-of-steady-drilling)). This tutorial maps the
# growth rate of the rightmost root over weight on bit and rotary speed, puts simulated
# results on top of the map, and checks one point against a simulation.

# %%
# %matplotlib inline
import os

import numpy as np

import drillstring as ds
from drillstring.plotting.stability import growth_rate_map
from drillstring.stability.maps import StabilityCase, stability_map
from drillstring.studies import run_study, sweep_study

QUICK = os.environ.get("DRILLSTRING_DOCS_QUICK") == "1"
size = 10 if QUICK else 30
W0_grid = np.linspace(160e3, 225e3, size)
Omega0_grid = np.linspace(30, 150, size) * ds.RPM

# %% [markdown]
# ## The map at the paper's parameters
#
# Red is unstable (small vibrations grow), blue stable; the black line, where present,
# is the stability boundary Re s = 0. A map of 30 x 30 points takes about a second.

# %%
case = StabilityCase(model="benchmark", inclination=0.0)
growth = stability_map(case, W0_grid, Omega0_grid)
print(
    f"growth rate from {float(growth['growth_rate'].min()):.2f} to "
    f"{float(growth['growth_rate'].max()):.2f} 1/s"
)
fig = growth_rate_map(growth)
fig.set_dpi(144)  # sharp at the page's width
fig

# %% [markdown]
# Steady drilling is unstable over the paper's whole range: the axial mode grows within
# a second, so every simulation ends in a limit cycle. The simulated stick fraction of a
# sweep, drawn on top, shows how strongly the bit sticks in the limit cycle that
# follows.

# %%
W0_axis = [170e3, 200e3] if QUICK else [165e3, 185e3, 205e3, 225e3]
rpm_axis = [60.0, 120.0] if QUICK else [40.0, 70.0, 100.0, 140.0]
sweep = run_study(
    sweep_study(
        W0=W0_axis,
        Omega0=[r * ds.RPM for r in rpm_axis],
        inclinations=[0.0],
        cases=["benchmark"],
        max_duration=300.0 if QUICK else 600.0,
    ),
    jobs=1,
)
fig = growth_rate_map(growth, sweep=sweep, overlay="stick_fraction")
fig

# %% [markdown]
# ## Where steady drilling is stable
#
# Much more damping along the string (D = 3 MN s/m, D_Φ = 200 N m s/rad) moves the
# boundary into the map: at low speed and low weight on bit steady drilling becomes
# stable.

# %%
damped = ds.load_parameters().with_values(D=3e6, D_Phi=200.0)
damped_growth = stability_map(
    StabilityCase(model="benchmark", params=damped), W0_grid, Omega0_grid
)
fig = growth_rate_map(damped_growth)
fig

# %% [markdown]
# ## Checked by a simulation
#
# At a stable point a simulation from the paper's initial perturbation returns to steady
# drilling: the deviation of the bit speed from the top-drive speed decays at the
# predicted rate.

# %%
W0, Omega0 = 192e3, 80 * ds.RPM
point = damped_growth.sel(W0=W0, Omega0=Omega0, method="nearest")
sigma = float(point["growth_rate"])
run = ds.simulate(
    "benchmark",
    W0=float(point["W0"]),
    Omega0=float(point["Omega0"]),
    params=damped,
    duration=20.0,
)
tr = run.trajectory
deviation = np.abs(tr.bit_speed - float(point["Omega0"]))
early, late = deviation[(tr.t > 9) & (tr.t < 11)].max(), deviation[tr.t > 18].max()
print(
    f"predicted growth rate {sigma:.3f} 1/s: the deviation should shrink by about "
    f"{np.exp(sigma * 8.5):.1e} from t = 10 s to t = 18.5 s; "
    f"simulated {late / early:.1e}"
)
