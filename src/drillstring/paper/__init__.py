"""Paper: the reproduction of Wildemans et al. (2019): its figures, its statements next to the
simulated values, and the report.

May import `drillstring.plotting` and the layers below it.
"""
