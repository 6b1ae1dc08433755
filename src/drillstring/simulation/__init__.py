"""Simulation: one operating point from problem to solution: the `Problem` and its stopping rule
(problem), the registry of solution methods (methods), `solve` and `simulate` driving a method
until the limit cycle has settled (runner), the analysis of the records (limit cycles, ROP,
efficiency) and the result with its `Status` (status).

May import `drillstring.numerics`, `drillstring.physics` and the base modules.
"""
