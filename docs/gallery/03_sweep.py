"""An operating-condition sweep (the paper's Figs. 8-10)

`drillstring.plotting.studies.sweep_figure`: ROP and drilling efficiency against the weight on bit
and against the rotary speed, one line per case, at one inclination. A 3 x 3 grid of a vertical
well here (the paper's figures: 8 x 7 points, three inclinations)."""

from drillstring import RPM
from drillstring.plotting.studies import sweep_figure
from drillstring.studies import run_study, sweep_study

study = sweep_study(
    W0=[170e3, 190e3, 210e3],
    Omega0=[60 * RPM, 90 * RPM, 120 * RPM],
    inclinations=[0.0],
    cases=["benchmark", "ast_delta1"],
    max_duration=200.0,
)
sweep = run_study(study, jobs=1)
fig = sweep_figure(sweep, inclination=0.0)
