"""Numerics: the steady state (`nominal`), the compiled time-stepping kernel (`kernel`, with the
force laws' compiled solves of `drillstring.laws`) and the integrators that drive it.

May import `drillstring.laws`, `drillstring.physics` and the base modules (`errors`, `_version`).
"""
