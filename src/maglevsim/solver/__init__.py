"""Time stepping: state layout, compiled RK4 kernels, the four coupling schemes, dt selection
and the steady-state driver. Never imports plotting, configuration or the CLI.

The names below are imported on first use: ``maglevsim.solver.schemes`` (the scheme registry,
for the CLI's choices) does not import numba; ``run_steady`` and the kernels do.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

#: public name -> the submodule that defines it
_NAMES = {
    "SCHEMES": "schemes", "Scheme": "schemes", "get_scheme": "schemes",
    "register_scheme": "schemes",
    "Chunk": "steady", "SteadyRun": "steady", "advance_chunk": "steady", "run_steady": "steady",
    "System": "system", "slots_needed": "system",
    "StepChoice": "timestep", "choose_step": "timestep", "rk4_amplification": "timestep",
    "rk4_stability_limit": "timestep",
}

__all__ = ["SCHEMES", "Scheme", "get_scheme", "register_scheme", "Chunk", "SteadyRun",
           "advance_chunk", "run_steady",
           "System", "slots_needed",
           "StepChoice", "choose_step", "rk4_amplification", "rk4_stability_limit"]

if TYPE_CHECKING:  # pragma: no cover - for type checkers and IDEs only
    from .schemes import SCHEMES, Scheme, get_scheme, register_scheme
    from .steady import Chunk, SteadyRun, advance_chunk, run_steady
    from .system import System, slots_needed
    from .timestep import StepChoice, choose_step, rk4_amplification, rk4_stability_limit


def __getattr__(name: str) -> Any:
    """Import a public name on first use and keep it."""
    if name not in _NAMES:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{_NAMES[name]}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
