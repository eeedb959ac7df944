"""The verdict on a periodic steady state from the spectral radius of its unit-to-unit map.

One rule for every place that reports it (``maglevsim run``'s stability line,
:func:`maglevsim.stability.monodromy.monodromy`, ``maglevsim stability --speed``, the studies'
``stable``); standard library only, so :mod:`maglevsim.stability.periodic` imports it without
the solver's numerics.
"""

from __future__ import annotations

import math

__all__ = ["MARGINAL_TOL", "verdict_of"]

#: |rho - 1| up to this is "marginal": within the resolution of the computed rho (the two
#: methods' values of the same map differ by up to ~1e-7 on the presets;
#: ``tests/test_steady_stability.py`` pins that they agree to ``MARGINAL_TOL / 10``)
MARGINAL_TOL = 1e-6


def verdict_of(rho: float) -> str:
    """``"stable"`` when ``rho < 1 - MARGINAL_TOL``, ``"unstable"`` when ``rho > 1 +
    MARGINAL_TOL`` or not finite (a runaway unit period is ``inf``), ``"marginal"`` between:
    the one rule of ``maglevsim run``, ``maglevsim stability --speed`` and the studies."""
    if not math.isfinite(rho) or rho > 1.0 + MARGINAL_TOL:
        return "unstable"
    if rho < 1.0 - MARGINAL_TOL:
        return "stable"
    return "marginal"
