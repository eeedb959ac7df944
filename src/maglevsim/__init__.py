"""maglevsim: maglev vehicle / flexible guideway interaction and ride comfort.

>>> import maglevsim as ms
>>> case = ms.presets.cai_chen(n_cars=2, n_magnets=8)
>>> round(case.guideway.critical_speed, 1)
249.2
"""

from . import presets
from .case import Case, SolverSettings
from .errors import MaglevsimError, ParameterError, SimulationDiverged
from .guideway import Guideway
from .results import Result, SolverInfo
from .simulate import simulate
from .sweep import SweepResult, sweep
from .vehicle import Vehicle

__version__ = "0.1.0"

__all__ = ["presets", "Case", "SolverSettings", "Guideway", "Vehicle", "Result", "SolverInfo",
           "simulate", "sweep", "SweepResult",
           "MaglevsimError", "ParameterError", "SimulationDiverged", "__version__"]
