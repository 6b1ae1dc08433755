# %% [markdown]
# # Your first drill-string simulation
#
# This tutorial simulates the paper's headline case (Wildemans et al. 2019, section
# 3.3): a vertical well drilled with a nominal weight on bit W0 = 192 kN at 80 RPM, once
# with the 2-DOF benchmark drill string and once with the anti-stall tool (AST). It
# shows the time responses and explains what the two performance measures mean. It runs
# in a few seconds.
#
# Every input is in SI units: forces in N, speeds in rad/s (`ds.RPM` converts), angles
# of the well and of the AST in degrees.

# %%
# %matplotlib inline
import drillstring as ds

benchmark = ds.simulate("benchmark", W0=192e3, Omega0=80 * ds.RPM)
ast = ds.simulate("ast", W0=192e3, Omega0=80 * ds.RPM)
for result in (benchmark, ast):
    print(
        f"{result.model.name:9s}  status {result.status}  "
        f"ROP {result.measures.rop:.3e} m/s  "
        f"efficiency {result.measures.efficiency:.3f}"
    )

# %% [markdown]
# `simulate` starts from the paper's initial condition (steady drilling plus a tiny
# perturbation), lets the vibrations grow into a stick-slip limit cycle and stops as
# soon as that limit cycle has settled. The status says whether the result is valid
# (`ok`) or which assumption of the model it left (see [Limits of
# validity](../../theory/#8-limits-of-validity)).
#
# ## What the measures mean
#
# Both measures are averages over whole torsional limit cycles (eq. 52 of the paper), so
# they do not depend on where in a cycle the run stopped:
#
# * **rate of penetration** (ROP), the mean axial bit velocity ⟨U̇_b⟩ in m/s;
# * **drilling efficiency** η = ⟨T^c⟩ / (⟨T^c⟩ + ⟨T^f⟩): the share of the torque on bit
# that goes into cutting rock (T^c) rather than into friction at the wearflats of the
# bit (T^f).
#
# The paper reports ROP = 3.94e-3 m/s, η = 0.28 for the benchmark and 6.08e-3 m/s, η =
# 0.37 with the AST:

# %%
paper = {"benchmark": (3.94e-3, 0.28), "ast": (6.08e-3, 0.37)}
for result in (benchmark, ast):
    rop, eta = paper[result.model.name]
    print(
        f"{result.model.name:9s}  ROP {result.measures.rop / rop - 1:+.1%} "
        f"against the paper, efficiency {result.measures.efficiency:.3f} "
        f"(paper {eta})"
    )
rop_gain = ast.measures.rop / benchmark.measures.rop - 1
eta_gain = ast.measures.efficiency / benchmark.measures.efficiency - 1
print(f"the AST raises ROP by {rop_gain:.0%} and the efficiency by {eta_gain:.0%}")

# %% [markdown]
# ## Time responses
#
# `result.trajectory` holds the recorded time series (time `t` in s, `bit_axial_speed`
# in m/s, `bit_speed` in rad/s, weight `wob` in N and torque `tob` in N m on the bit,
# and more). `drillstring.plotting.responses.time_response` draws them; the shaded band
# is the window of whole limit cycles the measures were averaged over, and the right
# column zooms on the last cycles.

# %%
from drillstring.plotting.responses import time_response

fig = time_response([benchmark, ast])
fig.set_size_inches(9, 8.5)  # the page's width: its labels stay readable
fig.set_dpi(144)  # and sharp
fig

# %% [markdown]
# The bit sticks (bit speed 0) and slips in the benchmark model: torsional stick-slip,
# the vibration that the AST is designed to reduce. With the AST the torque on bit stays
# closer to its mean and the bit keeps turning.
#
# The trajectory's arrays work with NumPy directly, e.g. the share of time the bit is
# stuck and the range of its speed in the averaging window:

# %%
import numpy as np

for result in (benchmark, ast):
    tr = result.trajectory
    late = tr.t >= tr.t[-1] - 15.0
    stuck = np.mean(np.abs(tr.bit_speed[late]) < 1e-3)
    low, high = tr.bit_speed[late].min() / ds.RPM, tr.bit_speed[late].max() / ds.RPM
    print(
        f"{result.model.name:9s}  stuck {stuck:.0%} of the last 15 s, "
        f"bit speed {low:.0f} to {high:.0f} RPM"
    )

# %% [markdown]
# ## Your own well
#
# The keywords of `simulate` are the operating conditions (W0, Omega0, inclination of
# the well in degrees, Delta: the share of stabilizer friction above the tool) and the
# AST design (lead_angle in degrees, K_b in N/m). A 60° well with a softer tool:

# %%
mine = ds.simulate(
    "ast",
    W0=180e3,
    Omega0=60 * ds.RPM,
    inclination=60.0,
    Delta=1.0,
    lead_angle=30.0,
    K_b=800e3,
)
print(
    mine.status,
    f"ROP {mine.measures.rop:.3e} m/s",
    f"efficiency {mine.measures.efficiency:.3f}",
)

# %% [markdown]
# Next: [Does the anti-stall tool help in my well?](../anti_stall_tool/) maps the
# measures over operating conditions and tool designs.
