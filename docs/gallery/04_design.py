"""An AST design map (the paper's Figs. 12-13)

`drillstring.plotting.studies.design_figure`: drilling efficiency over lead angle x spring
stiffness, one panel per inclination, the best design as a red dot, the current design
(45°, 1522.5 kN/m, always on the grid) marked. A 3 x 3 grid here; points that do not settle
within `max_duration` are drawn hatched as failed."""

from drillstring import RPM
from drillstring.plotting.studies import design_figure
from drillstring.studies import design_study, run_study

study = design_study(
    lead_angle=[30.0, 60.0],
    K_b=[200e3, 5000e3],
    Omega0s=[80 * RPM],
    inclinations=[0.0],
    max_duration=120.0,
)
design = run_study(study, jobs=1)
fig = design_figure(design, Omega0=80 * RPM)
