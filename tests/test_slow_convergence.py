"""Slow convergence studies (``make test-slow``): step halving and mode adding, tight tolerance.

The quick tests of ``test_convergence.py`` halve the step once and double the modes once at the
default steady-state tolerance (1e-4). Here the steady state is converged to 1e-9, the step is
halved twice and the modes doubled twice, and the stated tolerances are 10-20x tighter.
"""

from __future__ import annotations

import numpy as np
import pytest

import maglevsim as ms

pytestmark = pytest.mark.slow

TIGHT = {"steady_tol": 1e-9, "max_units": 200}


def _rel(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.abs(a - b).max() / np.abs(b).max())


@pytest.mark.parametrize("n_cars,n_magnets,guideway", [(1, 1, "single"), (2, 8, "single"),
                                                       (1, 2, "two-span")])
def test_step_halving_twice_changes_little(n_cars, n_magnets, guideway):
    # stated tolerance: dt -> dt/2 -> dt/4 changes Y_g and the peak car acceleration by
    # < 1e-5 relative (today at most 3.3e-6 and 1.7e-6)
    case = ms.presets.cai_chen_corrected(n_cars, n_magnets, guideway).with_solver(**TIGHT)
    runs = [ms.simulate(case, speed_ratio=0.5)]
    runs += [ms.simulate(case, speed_ratio=0.5, dt=runs[0].dt / k) for k in (2, 4)]
    assert all(r.steady_state for r in runs)
    assert runs[2].steps_per_unit == 4 * runs[0].steps_per_unit
    for a, b in zip(runs[:-1], runs[1:], strict=True):
        assert _rel(a.max_deflection, b.max_deflection) < 1e-5
        assert _rel(np.abs(a.car_acceleration).max(), np.abs(b.car_acceleration).max()) < 1e-5


def test_adding_modes_converges_single_span():
    # stated: 10 -> 20 -> 40 modes, the change of Y_g shrinks (series ~ n^-3 to n^-4; today
    # 4.5e-5 then 3.0e-6) and 20 -> 40 changes it by < 1e-5 relative
    case = ms.presets.cai_chen_corrected().with_solver(**TIGHT)
    Y = [ms.simulate(case.with_guideway(n_modes=n), speed_ratio=0.5).max_deflection
         for n in (10, 20, 40)]
    d1, d2 = _rel(Y[0], Y[2]), _rel(Y[1], Y[2])
    assert d2 < 1e-5
    assert d1 > 4 * d2


def test_adding_modes_converges_two_span():
    # stated: 20 -> 40 -> 80 modes per two-span unit change Y_g by < 2e-4 and < 3e-5 relative
    # (today about 1e-4 and 1e-5; the 10 -> 20 quick test allows 1e-3)
    case = ms.presets.cai_chen_corrected(guideway="two-span").with_solver(**TIGHT)
    Y = [ms.simulate(case.with_guideway(n_modes=n), speed_ratio=0.5).max_deflection
         for n in (20, 40, 80)]
    assert _rel(Y[0], Y[1]) < 2e-4
    assert _rel(Y[1], Y[2]) < 3e-5
