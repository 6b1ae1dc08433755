"""Numerics: the set-valued force laws and their proximal operators, the compiled time-stepping
kernel (`kernel`, the only numba module) and the integrator that drives it.

May import `drillstring.physics` and the base modules (`errors`, `_version`).
"""
