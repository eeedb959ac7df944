"""Literature: published moving-force values (DESIGN.md section 6, from the closed form of
Fryba, "Vibration of Solids and Structures under Moving Loads", ch. 1, whole modal series with
the free vibration after the load leaves).

Tolerance 0.3 % (the issue's): our 10-mode truncation, the RK4 step and the free-vibration
sampling each contribute well under 1e-4 (see test_convergence.py), so 0.3 % is a loose bound
on a value we reproduce to ~1e-4; the two-span and N-magnet values are printed to 3 digits,
so 0.3 % is about their rounding.
"""

import pytest

import maglevsim as ms

ALPHAS = [0.10, 0.20, 0.30, 0.40, 0.50, 0.60, 1.00]
TABLE = {
    0.0: [1.0965, 1.0653, 1.4105, 1.6129, 1.7054, 1.7311, 1.5480],
    0.03: [1.0571, 1.0405, 1.3671, 1.5530, 1.6371, 1.6586, 1.4778],
}


@pytest.mark.parametrize("zeta", [0.0, 0.03])
@pytest.mark.parametrize("i", range(len(ALPHAS)))
def test_moving_force_single_span(zeta, i):
    case = ms.presets.cai_chen(damping_ratio=zeta)
    res = ms.simulate(case, speed_ratio=ALPHAS[i], coupling="uncoupled")
    assert res.steady_state
    assert res.deflection_ratio[0.5] == pytest.approx(TABLE[zeta][i], rel=3e-3)


def test_moving_force_undamped_peak():
    # undamped maximum 1.7317 at alpha = 0.617 (the often quoted 1.743 is the one-mode value)
    case = ms.presets.cai_chen(damping_ratio=0.0)
    res = ms.simulate(case, speed_ratio=0.617, coupling="uncoupled")
    assert res.deflection_ratio[0.5] == pytest.approx(1.7317, rel=3e-3)
    one = ms.simulate(case.with_guideway(n_modes=1), speed_ratio=0.617, coupling="uncoupled")
    assert one.deflection_ratio[0.5] == pytest.approx(1.743, rel=3e-3)


@pytest.mark.parametrize("alpha,y05,y15", [(0.1, 0.733, 0.728), (0.3, 0.878, 0.833),
                                           (0.5, 1.043, 0.951)])
def test_moving_force_two_span(alpha, y05, y15):
    case = ms.presets.cai_chen(guideway="two-span")
    res = ms.simulate(case, speed_ratio=alpha, coupling="uncoupled")
    assert res.deflection_ratio[0.5] == pytest.approx(y05, rel=3e-3)
    assert res.deflection_ratio[1.5] == pytest.approx(y15, rel=3e-3)


@pytest.mark.parametrize("n_magnets,expected", [(1, 1.555), (2, 0.782), (4, 0.720), (8, 0.708)])
def test_n_equal_forces_over_a_car(n_magnets, expected):
    # N equal forces (total W) spread over a 25 m car, Table 1 span, zeta 3 %, 100 m/s
    case = ms.presets.cai_chen(n_magnets=n_magnets)
    res = ms.simulate(case, speed=100.0, coupling="uncoupled")
    assert res.deflection_ratio[0.5] == pytest.approx(expected, rel=3e-3)
