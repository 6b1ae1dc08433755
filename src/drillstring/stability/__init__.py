"""Stability: linearisation of the delay equations about steady drilling, rightmost roots of
the characteristic equation and growth-rate maps (run on the study machinery).

May import `drillstring.studies` and the layers below it.
"""
