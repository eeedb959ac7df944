"""Plots. This package is the only part of maglevsim that imports matplotlib; every function
takes ``ax=`` and returns it, and never calls ``plt.show()``.

* :mod:`.results` - one run (:class:`maglevsim.Result`): histories.
* :mod:`.sweeps` - a speed sweep (:class:`maglevsim.batch.sweep.SweepResult`) against v / v_c.
"""

from .results import (
    KINDS,
    plot_car_acceleration,
    plot_magnet_acceleration,
    plot_midspan_deflection,
    plot_result,
)
from .sweeps import (
    SWEEP_KINDS,
    plot_sweep,
    plot_sweep_car_acceleration,
    plot_sweep_deflection_ratio,
    plot_sweep_magnet_acceleration,
)

__all__ = ["KINDS", "plot_result", "plot_midspan_deflection", "plot_car_acceleration",
           "plot_magnet_acceleration",
           "SWEEP_KINDS", "plot_sweep", "plot_sweep_deflection_ratio",
           "plot_sweep_car_acceleration", "plot_sweep_magnet_acceleration"]
