"""drillstring: coupled axial-torsional drill-string dynamics with set-valued bit-rock and
stabilizer friction laws, the anti-stall tool (AST), and design studies.

Reference: Wildemans, Aribowo, Detournay & van de Wouw, Nonlinear Dynamics 98 (2019) 2631-2650.
"""

from ._version import __version__
from .errors import InputError
from .parameters import Parameters, load_parameters
from .scenario import RPM, OperatingConditions
from .models import MODELS, Model
from .stepper import SolverSettings
from .simulation import SimulationResult, build_model, simulate

__all__ = ["InputError", "MODELS", "Model", "OperatingConditions", "Parameters", "RPM",
           "SimulationResult", "SolverSettings", "build_model", "load_parameters", "simulate",
           "__version__"]
