# %% [markdown]
# # Does the anti-stall tool help in my well?
#
# Take a well inclined at 45°, drilled at 150-210 kN and 50-120 RPM. This tutorial
# compares the benchmark drill string with the AST over those operating conditions (a
# sweep, as in the paper's Figs. 8-10) and then looks for the best AST design at the
# rotary speed of the well (a design map, as in Figs. 12-13).
#
# The grids here are small so that the page builds quickly; set the environment variable
# `DRILLSTRING_DOCS_QUICK=1` for the tiny grids the documentation build uses, or enlarge
# the axes for real answers (every point is one simulation of a fraction of a second;
# give `run_study` a `store=` file to keep finished points and `jobs=` to use more
# cores).

# %%
import os
import tempfile

import numpy as np
from IPython.display import Image, display

import drillstring as ds
from drillstring.plotting.studies import plot_dataset
from drillstring.studies import design_study, run_study, sweep_study

QUICK = os.environ.get("DRILLSTRING_DOCS_QUICK") == "1"
INCLINATION = 45.0  # deg
# weights on bit [N]
W0_AXIS = [160e3, 185e3, 210e3] if QUICK else [150e3, 165e3, 180e3, 195e3, 210e3]
RPM_AXIS = [60.0, 100.0] if QUICK else [50.0, 70.0, 90.0, 120.0]  # RPM
out = tempfile.mkdtemp()

# %% [markdown]
# ## The sweep: with and without the tool
#
# `sweep_study` varies W0 at a fixed rotary speed and the rotary speed at a fixed W0.
# The case `ast_delta1` is the AST with the stabilizer friction above the tool (Δ = 1),
# `ast_delta0` below it.

# %%
sweep = run_study(
    sweep_study(
        W0=W0_AXIS,
        Omega0=[r * ds.RPM for r in RPM_AXIS],
        W0_fixed=185e3,
        Omega0_fixed=80 * ds.RPM,
        inclinations=[INCLINATION],
        cases=["benchmark", "ast_delta1"],
    ),
    jobs=1,
)
for path in plot_dataset(sweep, out, stem="sweep_"):
    display(Image(filename=str(path)))

# %% [markdown]
# The dataset holds every measure over (inclination, case, W0) and (inclination, case,
# Omega0), with a status per point; only points whose status is `ok` are valid results
# (the others are drawn hatched). The gain of the tool at each weight on bit, where both
# points are valid:

# %%
at = sweep.sel(inclination=INCLINATION)
for W0 in at["W0"].values:
    point = at.sel(W0=W0)
    status = {
        case: str(point["status_vs_W0"].sel(case=case).values)
        for case in ("benchmark", "ast_delta1")
    }
    if set(status.values()) != {"ok"}:
        print(f"W0 = {W0 / 1e3:5.0f} kN: no comparison, statuses {status}")
        continue
    eta = point["efficiency_vs_W0"]
    rop = point["rop_vs_W0"]
    eta_gain = float(eta.sel(case="ast_delta1") / eta.sel(case="benchmark")) - 1
    rop_gain = float(rop.sel(case="ast_delta1") / rop.sel(case="benchmark")) - 1
    print(
        f"W0 = {W0 / 1e3:5.0f} kN: with the AST the efficiency changes by "
        f"{eta_gain:+.0%}, the ROP by {rop_gain:+.0%}"
    )

# %% [markdown]
# ## The design map: which tool?
#
# `design_study` maps the AST over its lead angle β and spring stiffness K_b (the
# current design, 45° and 1522.5 kN/m, is always added as a grid point) at the well's
# conditions.

# %%
design = run_study(
    design_study(
        lead_angle=[30.0, 60.0] if QUICK else [20.0, 30.0, 40.0, 60.0],
        K_b=[200e3, 5000e3] if QUICK else [100e3, 400e3, 3000e3],
        Omega0s=[80 * ds.RPM],
        inclinations=[INCLINATION],
        W0=185e3,
    ),
    jobs=1,
)
for path in plot_dataset(design, out, stem="design_"):
    display(Image(filename=str(path)))

# %% [markdown]
# The best design among the points that are `ok`, against the current one:

# %%
eta = design["efficiency"].sel(Omega0=80 * ds.RPM, inclination=INCLINATION)
valid = eta.where(
    design["status"].sel(Omega0=80 * ds.RPM, inclination=INCLINATION) == "ok"
)
best = valid.where(valid == valid.max(), drop=True)
beta, K_b = float(best["lead_angle"][0]), float(best["K_b"][0])
# the current design (NaN if that point is not ok)
current = float(valid.sel(lead_angle=45.0, K_b=1522.5e3))
top = float(valid.max())
print(
    f"best: lead angle {beta:g} deg, K_b = {K_b / 1e3:g} kN/m, efficiency {top:.3f}"
    f" ({top / current - 1:+.1%} over the current design, {current:.3f})"
)
failed = int(np.sum(np.isnan(valid.values)))
print(f"{failed} of {valid.size} points were not ok and are ignored")

# %% [markdown]
# **Reading the answer.** The sweep says how much the tool gains over the plain string
# at this inclination, per weight on bit and rotary speed; the design map says which
# lead angle and stiffness to choose. On these coarse grids the numbers are indicative;
# in the paper's full design study (`drillstring design`, [the
# reproduction](../../reproduction/)) the best lead angle at 50 RPM is 30° at every
# inclination. Points that fail (hatched) are regimes outside the model (e.g. bit
# bouncing) or limit cycles that did not settle within `max_duration`.
