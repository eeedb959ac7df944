"""Time stepping: state layout, compiled RK4 kernels, the four coupling schemes, dt selection
and the steady-state driver. Never imports plotting, configuration or the CLI."""

from .schemes import SCHEMES, Scheme, get_scheme, register_scheme
from .steady import Chunk, SteadyRun, advance_chunk, run_steady
from .system import System, slots_needed
from .timestep import StepChoice, choose_step, rk4_amplification, rk4_stability_limit

__all__ = ["SCHEMES", "Scheme", "get_scheme", "register_scheme", "Chunk", "SteadyRun",
           "advance_chunk", "run_steady",
           "System", "slots_needed",
           "StepChoice", "choose_step", "rk4_amplification", "rk4_stability_limit"]
