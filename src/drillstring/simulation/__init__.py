"""Simulation: one operating point from problem to solution: running the integrator until the
limit cycle has settled, the analysis of the records (limit cycles, ROP, efficiency) and the
result with its status.

May import `drillstring.numerics`, `drillstring.physics` and the base modules.
"""
