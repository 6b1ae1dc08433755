"""drillstring: coupled axial-torsional drill-string dynamics with set-valued bit-rock and
stabilizer friction laws, the anti-stall tool (AST), and design studies.

Reference: Wildemans, Aribowo, Detournay & van de Wouw, Nonlinear Dynamics 98 (2019) 2631-2650.
"""

__version__ = "0.1.0"

from .errors import InputError  # noqa: E402
from .parameters import Parameters, load_parameters  # noqa: E402
from .scenario import RPM, OperatingConditions  # noqa: E402
from .models import MODELS, Model  # noqa: E402
from .stepper import SolverSettings  # noqa: E402
from .simulation import SimulationResult, build_model, simulate  # noqa: E402

__all__ = ["InputError", "MODELS", "Model", "OperatingConditions", "Parameters", "RPM",
           "SimulationResult", "SolverSettings", "build_model", "load_parameters", "simulate",
           "__version__"]
