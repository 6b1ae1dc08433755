"""Physics: parameter sets (data with units and sources), operating conditions, the mechanical
models (mass matrix, smooth forces, force-law directions) and the nominal drilling solution.

Owns everything that is a statement about the drilling system rather than about a numerical
method. May import only `drillstring.errors` and `drillstring._version`.
"""
