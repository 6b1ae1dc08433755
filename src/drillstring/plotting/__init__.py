"""Plotting: matplotlib figures of time responses, study datasets and stability maps.

May import `drillstring.stability`, `drillstring.studies` and the layers below them.
"""
