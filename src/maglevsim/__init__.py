"""maglevsim: maglev vehicle / flexible guideway interaction and ride comfort.

>>> import maglevsim as ms
>>> case = ms.presets.cai_chen(n_cars=2, n_magnets=8)
>>> round(case.guideway.critical_speed, 1)
249.2

``import maglevsim`` is cheap: the names below are imported when first used (``ms.simulate``
imports the solver and numba, ``ms.presets`` only the data classes), so that the command line
starts at once (docs/architecture.md, "Start-up").
"""

from __future__ import annotations

import importlib
import sys
import types
from typing import TYPE_CHECKING, Any

from . import _compat
from ._version import __version__

#: public name -> the module that defines it (None: the name is the module itself)
_NAMES = {
    "presets": ("model.presets", None),
    "Case": ("model.case", "Case"), "SolverSettings": ("model.case", "SolverSettings"),
    "MaglevsimError": ("errors", "MaglevsimError"), "ParameterError": ("errors", "ParameterError"),
    "SimulationDiverged": ("errors", "SimulationDiverged"),
    "Guideway": ("model.guideway", "Guideway"),
    "Result": ("runs.result", "Result"), "SolverInfo": ("runs.result", "SolverInfo"),
    "simulate": ("runs.steady", "simulate"),
    "SweepResult": ("batch.sweep_result", "SweepResult"), "sweep": ("batch.sweep", "sweep"),
    "Vehicle": ("model.vehicle", "Vehicle"),
    "simulate_passage": ("runs.passage", "simulate_passage"),
    "Viaduct": ("model.viaduct", "Viaduct"), "SpeedProfile": ("model.viaduct", "SpeedProfile"),
}

#: submodules that are attributes too (``ms.solver``, ``ms.io``, ...): imported on first use
_SUBMODULES = frozenset({
    "budget", "cli", "comfort", "config", "errors", "files", "io", "model",
    "plotting", "paper", "solver", "runs", "stability", "bridge"})

#: names that are both a function and a submodule: the attribute is always the function
_SHADOWED = frozenset({"simulate", "sweep"})

_compat.install()

__all__ = ["presets", "Case", "SolverSettings", "Guideway", "Vehicle", "Result", "SolverInfo",
           "simulate", "sweep", "SweepResult",
           "MaglevsimError", "ParameterError", "SimulationDiverged", "__version__",
           "simulate_passage", "Viaduct", "SpeedProfile"]

if TYPE_CHECKING:  # pragma: no cover - for type checkers and IDEs only
    from .batch.sweep import SweepResult, sweep
    from .errors import MaglevsimError, ParameterError, SimulationDiverged
    from .model import presets
    from .model.case import Case, SolverSettings
    from .model.guideway import Guideway
    from .model.vehicle import Vehicle
    from .model.viaduct import SpeedProfile, Viaduct
    from .runs.passage import simulate_passage
    from .runs.result import Result, SolverInfo
    from .runs.steady import simulate


def __getattr__(name: str) -> Any:
    """Import a public name (or a submodule) on first use and keep it."""
    if name in _NAMES:
        module_name, attr = _NAMES[name]
        value: Any = importlib.import_module(f"{__name__}.{module_name}")
        if attr is not None:
            value = getattr(value, attr)
    elif name in _SUBMODULES or f"{__name__}.{name}" in _compat.MOVED:  # (an old path warns)
        value = importlib.import_module(f"{__name__}.{name}")
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__) | _SUBMODULES)


class _Package(types.ModuleType):
    """The package's module type, while the deprecated old paths exist (:mod:`._compat`):
    importing the old path ``maglevsim.simulate`` (or ``maglevsim.sweep``) does not replace the
    function ``maglevsim.simulate`` by the module (the import system sets a submodule as an
    attribute of its package). Goes with the old paths."""

    def __setattr__(self, name: str, value: Any) -> None:
        if name in _SHADOWED and isinstance(value, types.ModuleType):
            return  # the module stays reachable as sys.modules["maglevsim.<name>"]
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package
