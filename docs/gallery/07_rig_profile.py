"""A rig's string in its well

`drillstring.plotting.rigs.rig_profile`: a rig file's well path with the string's nodes and wall
contacts, the axial tension along the string and the soft-string normal force per length, all at
the nominal drilling state (docs/rigs.md). Here the built-in deviated example with its AST, cut
into elements of about 50 m."""

from drillstring.physics.discretisation import Discretisation
from drillstring.physics.rig import load_rig
from drillstring.physics.string_model import build
from drillstring.plotting.rigs import rig_profile

deviated = build(load_rig("deviated_ast"), Discretisation(element_length=50.0))
fig = rig_profile(deviated)
