"""Analytical limits: v -> 0, rigid guideway, vanishing vehicle mass, partitioned -> coupled."""

import numpy as np
import pytest

import maglevsim as ms

from .conftest import run_window

COUPLED, STAGGERED, ITERATED = "coupled", "staggered", "iterated"


def test_slow_vehicle_gives_static_deflection():
    # Y_g -> 1 as v -> 0 (coupled 2-DOF vehicle): the dynamic excess shrinks with the speed
    case = ms.presets.cai_chen_corrected()
    excess = []
    for alpha in (0.02, 0.01):
        res = ms.simulate(case, speed_ratio=alpha)
        assert res.steady_state
        excess.append(res.deflection_ratio[0.5] - 1.0)
    # within 1 % of static at alpha = 0.01, and closer than at alpha = 0.02
    assert abs(excess[1]) < 1e-2
    assert abs(excess[1]) < abs(excess[0])


def test_rigid_guideway_leaves_vehicle_at_rest():
    # EI x 1e4: the guideway deflects 1e-4 as much; the vehicle stays in its equilibrium
    case = ms.presets.cai_chen_corrected(n_cars=2, n_magnets=2, n_modes=2)
    flexible = ms.simulate(case, speed=100.0)
    rigid = ms.simulate(case.with_guideway(bending_stiffness=7.16e13), speed=100.0)
    y_eq = case.vehicle.static_equilibrium()
    dev = np.abs(rigid.displacement - y_eq[:, None]).max()
    assert dev < 1e-4 * flexible.static_deflection
    ratio = np.abs(rigid.car_acceleration).max() / np.abs(flexible.car_acceleration).max()
    assert ratio < 1e-3
    assert np.abs(rigid.magnet_acceleration).max() < 1e-3 * np.abs(
        flexible.magnet_acceleration).max()


def _scaled_vehicle(case, eps):
    v = case.vehicle
    return case.with_vehicle(
        car_body_mass=v.car_body_mass * eps, magnet_mass=v.magnet_mass * eps,
        primary_stiffness=v.primary_stiffness * eps, primary_damping=v.primary_damping * eps,
        secondary_stiffness=v.secondary_stiffness * eps,
        secondary_damping=v.secondary_damping * eps,
        intercar_stiffness=v.intercar_stiffness * eps, intercar_damping=v.intercar_damping * eps)


def test_vanishing_vehicle_mass_makes_coupled_equal_uncoupled():
    # scaling every mass and constant by eps keeps the vehicle's frequencies; the interaction
    # (inertia forces / weight ~ deflection ~ eps) vanishes linearly with eps
    base = ms.presets.cai_chen_corrected()
    diffs = []
    for eps in (1e-1, 1e-2, 1e-3):
        case = _scaled_vehicle(base, eps)
        c = ms.simulate(case, speed_ratio=0.5, coupling="coupled").deflection_ratio[0.5]
        u = ms.simulate(case, speed_ratio=0.5, coupling="uncoupled").deflection_ratio[0.5]
        diffs.append(abs(c - u) / u)
    assert diffs[-1] < 1e-3
    assert diffs[0] / diffs[1] == pytest.approx(10, rel=0.3)
    assert diffs[1] / diffs[2] == pytest.approx(10, rel=0.3)


def _final_state(case, scheme, dt, t_end=0.2, speed=150.0):
    _, (y, yd, q, qd), ch = run_window(case, speed, scheme, dt, t_end)
    return np.concatenate([y, q.ravel()]), ch


def test_staggered_converges_to_coupled_first_order():
    # the staggered scheme lags the guideway by one step: its difference from the coupled RK4
    # halves with dt (order 1); shown over one crossing with the corrected (stiffer) vehicle
    case = ms.presets.cai_chen_corrected(n_cars=1, n_magnets=2, n_modes=4)
    diffs = []
    for dt in (4e-4, 2e-4, 1e-4):
        a, _ = _final_state(case, COUPLED, dt)
        b, _ = _final_state(case, STAGGERED, dt)
        diffs.append(np.abs(a - b).max())
    orders = np.log2(np.array(diffs[:-1]) / np.array(diffs[1:]))
    np.testing.assert_allclose(orders, 1.0, atol=0.15)


def test_iterated_equals_coupled():
    # at convergence of the stage iteration the step is the coupled RK4 step (to round-off)
    case = ms.presets.cai_chen_corrected(n_cars=2, n_magnets=2, n_modes=4, guideway="two-span")
    a, _ = _final_state(case, COUPLED, 2e-4)
    b, ch = _final_state(case, ITERATED, 2e-4)
    scale = np.abs(a).max()
    assert np.abs(a - b).max() < 1e-10 * scale
    assert ch.passes.max() > 1


def test_schemes_agree_at_steady_state():
    # coupled and iterated agree to round-off, staggered to O(dt) (uncoupled differs by the
    # physics of the interaction; its limit is test_vanishing_vehicle_mass_...)
    case = ms.presets.cai_chen_corrected(n_modes=6)
    res = {s: ms.simulate(case, speed_ratio=0.3, coupling=s).deflection_ratio[0.5]
           for s in ("coupled", "iterated", "staggered", "uncoupled")}
    assert res["iterated"] == pytest.approx(res["coupled"], rel=1e-9)
    assert res["staggered"] == pytest.approx(res["coupled"], rel=1e-3)
    assert abs(res["uncoupled"] - res["coupled"]) > 10 * abs(res["staggered"] - res["coupled"])
