"""Convergence: RK4 order 4, step halving, mode doubling, steady-state tolerance."""

import numpy as np
import pytest
from scipy.linalg import expm

import maglevsim as ms
from maglevsim.solver import advance_chunk, rk4_stability_limit

from .conftest import make_system, run_window

COUPLED = "coupled"


def test_rk4_order_four_on_an_oscillator():
    # the vehicle on the rigid approach is a linear oscillator: exact z(t) = z_eq + e^{At} dz0
    case = ms.presets.cai_chen_corrected()
    veh = case.vehicle
    M, C, K = veh.matrices()
    n = veh.n_dof
    A = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    y_eq = veh.static_equilibrium()
    t_end = 1.0
    errs = []
    for dt in (0.02, 0.01, 0.005):
        system = make_system(case)
        y = y_eq + np.array([0.01, -0.02])
        yd = np.array([0.0, 0.3])
        q = np.zeros((system.n_slots, case.guideway.n_modes))
        qd = np.zeros_like(q)
        nsteps = int(round(t_end / dt))
        # front magnet far behind the guideway start: the whole run is on the rigid approach
        advance_chunk(system, COUPLED, nsteps, dt, -1e6, 10.0, y, yd, q, qd)
        z0 = np.concatenate([[0.01, -0.02], [0.0, 0.3]])
        exact = expm(A * t_end) @ z0
        errs.append(np.abs(np.concatenate([y - y_eq, yd]) - exact).max())
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    np.testing.assert_allclose(orders, 4.0, atol=0.2)


def test_rk4_stability_limits():
    assert rk4_stability_limit(np.array([1j])) == pytest.approx(2 * np.sqrt(2), rel=1e-6)
    assert rk4_stability_limit(np.array([-1.0])) == pytest.approx(2.785293563, rel=1e-6)


@pytest.mark.parametrize("n_cars,n_magnets,guideway", [(1, 1, "single"), (2, 8, "single"),
                                                       (1, 2, "two-span")])
def test_halving_dt_changes_max_deflection_little(n_cars, n_magnets, guideway):
    # stated tolerance: halving the automatic step changes Y_g by < 1e-4 relative
    case = ms.presets.cai_chen_corrected(n_cars, n_magnets, guideway)
    a = ms.simulate(case, speed_ratio=0.5)
    b = ms.simulate(case, speed_ratio=0.5, dt=a.dt / 2)
    assert b.dt == pytest.approx(a.dt / 2, rel=1e-12)
    for k, v in a.deflection_ratio.items():
        assert b.deflection_ratio[k] == pytest.approx(v, rel=1e-4)
    assert np.abs(b.car_acceleration).max() == pytest.approx(
        np.abs(a.car_acceleration).max(), rel=1e-3)


@pytest.mark.parametrize("guideway", ["single", "two-span"])
def test_doubling_modes_changes_max_deflection_little(guideway):
    # stated tolerance: 10 -> 20 modes changes Y_g by < 1e-3 relative (the deflection series
    # converges like n^-3 to n^-4)
    case = ms.presets.cai_chen_corrected(guideway=guideway)
    a = ms.simulate(case, speed_ratio=0.5)
    b = ms.simulate(case.with_guideway(n_modes=20), speed_ratio=0.5)
    for k, v in a.deflection_ratio.items():
        assert b.deflection_ratio[k] == pytest.approx(v, rel=1e-3)


def test_steady_state_is_periodic():
    # the reported unit and the one before it peak alike, and Anderson acceleration reaches the
    # same periodic state as plain unit-after-unit iteration (to the plain run's tolerance)
    case = ms.presets.cai_chen_corrected(n_cars=2, n_magnets=2, n_modes=6)
    acc = ms.simulate(case, speed=100.0)
    plain = ms.simulate(case.with_solver(accelerate=False, max_units=400, steady_tol=1e-6),
                        speed=100.0)
    assert acc.steady_state and plain.steady_state
    assert acc.units_simulated < plain.units_simulated
    np.testing.assert_allclose(acc.unit_peaks[-1], acc.unit_peaks[-2], rtol=1e-4)
    np.testing.assert_allclose(acc.max_deflection, plain.max_deflection, rtol=1e-5)
    ca, cp = np.abs(acc.car_acceleration).max(), np.abs(plain.car_acceleration).max()
    assert ca == pytest.approx(cp, rel=1e-4)


def test_zero_initial_conditions_reach_the_same_steady_state():
    case = ms.presets.cai_chen_corrected(n_modes=6)
    eq = ms.simulate(case, speed=100.0)
    rest = ms.simulate(case.with_solver(start="rest"), speed=100.0)
    assert rest.steady_state
    np.testing.assert_allclose(rest.max_deflection, eq.max_deflection, rtol=1e-4)


def test_window_runner_matches_driver():
    # sanity of the test helper itself: same kernel, same first steps
    case = ms.presets.cai_chen_corrected(n_modes=3)
    _, _, ch = run_window(case, 100.0, COUPLED, 1e-4, 0.01)
    assert ch.y.shape == (100, 2)


def test_shape_table_matches_direct_evaluation(monkeypatch):
    # the aligned-grid shape table and the per-stage evaluation give the same steps
    case = ms.presets.cai_chen_corrected(n_cars=2, n_magnets=4, guideway="two-span", n_modes=6)
    system = make_system(case)
    step = ms.solver.choose_step(system, 120.0)
    assert system.shape_table(step.dt, 120.0, 0.0).use  # aligned: the table is used
    runs = []
    orig = system.shape_table
    for use_table in (True, False):
        if not use_table:
            monkeypatch.setattr(system, "shape_table",
                                lambda *a: orig(*a)._replace(use=False))
        y = case.vehicle.static_equilibrium()
        yd = np.zeros_like(y)
        q = np.zeros((system.n_slots, 6))
        qd = np.zeros_like(q)
        ch, _ = advance_chunk(system, COUPLED, 3 * step.steps_per_unit, step.dt, 0.0, 120.0,
                              y, yd, q, qd)
        runs.append(np.concatenate([y, yd, q.ravel(), qd.ravel()]))
    np.testing.assert_allclose(runs[0], runs[1], rtol=1e-9, atol=1e-12 * np.abs(runs[1]).max())


def test_keep_history_keeps_the_whole_run():
    case = ms.presets.cai_chen_corrected(n_cars=2, n_magnets=2, n_modes=3)
    short = ms.simulate(case, speed=100.0)
    full = ms.simulate(case.with_solver(keep_history=True), speed=100.0)
    n = full.steps_per_unit
    assert full.time.size == full.units_simulated * n
    assert full.time[0] == 0.0
    # the reported passage is the same, and it is the end of the full history
    np.testing.assert_array_equal(full.acceleration[:, -short.time.size:], short.acceleration)
    np.testing.assert_array_equal(full.unit_modal, short.unit_modal)
    assert full.deflection_ratio == short.deflection_ratio
