"""Bounds on the cost counters of two reference runs (issue 7, "Tests").

A slowdown of the steady-state acceleration (more units to steady state) or of the stepping
(more right-hand-side evaluations) fails here. The bounds are about 25 % above today's values
(given in the comments), so an intended change of the numerics that costs more must come with
a new bound and a reason in the commit message.
"""

from __future__ import annotations

import pytest

import maglevsim as ms

#: name -> (case, coupling, max units simulated, max rhs evaluations)
REFERENCE = {
    # Table 1 as printed, 1 car x 1 magnet, single spans; today: 7 units, 56_000 rhs evals
    # (2000 steps per unit, 4 per step)
    "1x1-coupled": (ms.presets.cai_chen(), "coupled", 9, 70_000),
    # 2 cars x 8 magnets (the default case file); today: 14 units, 112_000 rhs evals
    "2x8-coupled": (ms.presets.cai_chen(n_cars=2, n_magnets=8), "coupled", 18, 140_000),
    # the same with the iterated scheme; today: 14 units, 335_992 rhs evals (3 passes a step)
    "2x8-iterated": (ms.presets.cai_chen(n_cars=2, n_magnets=8), "iterated", 18, 420_000),
}


@pytest.mark.parametrize("name", sorted(REFERENCE))
def test_cost_counters_are_bounded(name):
    case, coupling, max_units, max_rhs = REFERENCE[name]
    res = ms.simulate(case, speed_ratio=0.5, coupling=coupling)
    assert res.steady_state
    assert res.units_simulated <= max_units, res.units_simulated
    assert res.rhs_evals <= max_rhs, res.rhs_evals


def test_the_bound_catches_a_slow_steady_state():
    # the plain unit-after-unit iteration (no Anderson acceleration) is what a broken
    # acceleration would cost: far beyond the bound (today 100 units, not converged)
    case, coupling, max_units, max_rhs = REFERENCE["1x1-coupled"]
    plain = ms.simulate(case.with_solver(accelerate=False, max_units=3 * max_units),
                        speed_ratio=0.5, coupling=coupling)
    assert plain.units_simulated > max_units
    assert plain.rhs_evals > max_rhs
