"""The monodromy of the unit-to-unit map (maglevsim.stability.monodromy)."""

from __future__ import annotations

import numpy as np
import pytest

import maglevsim as ms
from maglevsim.errors import ParameterError
from maglevsim.stability.monodromy import UnitMap, monodromy

SPEED = 50.0  # m/s: 0.5 s per 25 m unit, the car body's mode decays by ~9 % per unit


def _case(n_cars=1, n_magnets=1, **solver):
    case = ms.presets.cai_chen_corrected(n_cars=n_cars, n_magnets=n_magnets, n_modes=3)
    return case.with_solver(**solver) if solver else case


def test_uncoupled_multipliers_are_the_vehicle_eigenvalues_over_one_unit():
    # "uncoupled": the guideway does not feel the vehicle, so the map's linear part on the
    # vehicle is its free flow over T_u, exp(A T_u), whose multipliers are exp(lambda T_u) for
    # the eigenvalues lambda of the vehicle on a rigid guideway (Vehicle.eigenvalues: an
    # independent dense eigen-solve). RK4's error per unit is ~T_u |lambda|^5 dt^4 / 120,
    # < 1e-9 here; tolerance 1e-7 absolute on each multiplier.
    case = _case()
    m = monodromy(case, SPEED, "uncoupled")
    expected = np.exp(case.vehicle.eigenvalues() * m.unit_time)
    nonzero = m.eigenvalues[np.abs(m.eigenvalues) > 1e-6]
    assert nonzero.size == expected.size
    for mu in expected:
        assert np.min(np.abs(nonzero - mu)) <= 1e-7
    assert m.spectral_radius == pytest.approx(np.abs(expected).max(), abs=1e-7)


@pytest.mark.parametrize("shape", [(1, 1), (2, 2)])
def test_passive_spectral_radius_matches_the_decay_of_the_steady_driver(shape):
    # the plain (not accelerated) steady iteration's unit-to-unit changes decay as rho^b: the
    # log-slope of change_history over units 15-55 (the map periodic, far above round-off)
    # gives rho to within 1 %: the max-norm of a decaying rotation (the dominant multipliers
    # are a complex pair) oscillates by a bounded factor, so the fit over ~7 of its periods
    # carries an error of about 0.5 % (measured)
    case = _case(*shape, accelerate=False, steady_tol=1e-13, max_units=60)
    m = monodromy(case, SPEED)
    assert m.verdict == "stable" and m.spectral_radius < 1.0
    res = ms.simulate(case, SPEED)
    ch = res.solver.change_history
    b = np.arange(ch.size)
    fitted = float(np.exp(np.polyfit(b[15:55], np.log(ch[15:55]), 1)[0]))
    assert abs(fitted - m.spectral_radius) <= 0.01 * m.spectral_radius
    assert m.rate == pytest.approx(np.log(m.spectral_radius) / (25.0 / SPEED), rel=1e-12)


def test_map_is_affine_and_its_fixed_point_is_the_periodic_state():
    # the passive map is affine: G(z1) - G(z2) = Phi (z1 - z2) for arbitrary states, to
    # round-off (1e-9 of the states' size); G(z*) = z* at the fixed point found by Newton
    case = _case(2, 2)
    m = monodromy(case, SPEED)
    G = UnitMap(case, SPEED)
    rng = np.random.default_rng(1)
    z1, z2 = rng.normal(size=G.size), rng.normal(size=G.size)
    lhs = G(z1) - G(z2)
    assert np.abs(lhs - m.matrix @ (z1 - z2)).max() <= 1e-9 * np.abs(lhs).max()
    assert np.abs(G(m.fixed_point) - m.fixed_point).max() <= 1e-9


def test_arnoldi_agrees_with_columns():
    # ARPACK from map applications against the dense eigenvalues of the columns' matrix;
    # tolerance 1e-7 (the difference step is exact for the affine map; ARPACK tol 1e-10)
    case = _case(2, 2)
    a = monodromy(case, SPEED, method="arnoldi", n_eigenvalues=4)
    c = monodromy(case, SPEED)
    assert a.spectral_radius == pytest.approx(c.spectral_radius, abs=1e-7)
    for mu in a.eigenvalues:
        assert np.min(np.abs(c.eigenvalues - mu)) <= 1e-7


def test_bad_arguments():
    case = _case()
    with pytest.raises(ParameterError, match="method"):
        monodromy(case, SPEED, method="power")
    with pytest.raises(ParameterError, match="step"):
        monodromy(case, SPEED, step=0.0)


def test_ems_uncoupled_multipliers_are_the_linear_eigenvalues_over_one_unit():
    # EMS magnets (the EMS kernel, ems-core) at 60 m/s, "uncoupled" on a stiff beam (EI x 100):
    # the map's linear part is the vehicle's flow over T_u about its periodic state, which
    # tends to the flow about the static equilibrium as the beam's periodic deflection (here
    # y_m / delta0 = 6e-3) vanishes; so its multipliers are exp(lambda T_u) of the linear
    # analysis on a rigid guideway (ems/linear.py, independent of the kernel). Tolerance
    # 2e-5 absolute: the offset scales with the periodic gap variation (measured 2.8e-6 here,
    # 1.6e-7 at EI x 1e4), RK4 at |lambda| dt <= 0.05 adds < 1e-8.
    from dataclasses import replace

    from maglevsim.ems import EmsSuspension
    from maglevsim.model.ems_presets import ems_preset
    from maglevsim.solver import ems as control
    from maglevsim.stability import ems as L

    p = ems_preset("ems-two-point", n_modes=3)
    ctrl = replace(p.controller, kd=30.0)
    case = replace(p.case(), guideway=replace(p.guideway, bending_stiffness=1.68e11),
                   ems=EmsSuspension(p.magnet, ctrl))
    m = monodromy(case, 60.0, "uncoupled", dt=control.default_step(case)[0])
    lam = L.analyse(L.linearise(p.vehicle, p.magnet, ctrl)).eigenvalues
    expected = np.exp(lam * m.unit_time)
    for mu in expected[np.abs(expected) > 1e-9]:
        assert np.min(np.abs(m.eigenvalues - mu)) <= 2e-5
    assert m.verdict == "stable"
    assert m.spectral_radius == pytest.approx(np.abs(expected).max(), abs=2e-5)


def test_ems_runaway_unit_is_unstable():
    # k_p = 2e4 A/m: unstable at rest (tests/test_ems_linear.py); at speed a unit period from
    # the equilibrium's entry state runs away: rho = inf, unstable (not an exception)
    from dataclasses import replace

    from maglevsim.ems import EmsSuspension
    from maglevsim.model.ems_presets import ems_preset
    from maglevsim.solver import ems as control

    p = ems_preset("ems-two-point", n_modes=3)
    case = replace(p.case(), ems=EmsSuspension(p.magnet, replace(p.controller, kp=2e4)))
    m = monodromy(case, 20.0, dt=control.default_step(case)[0])
    assert m.verdict == "unstable" and m.spectral_radius == np.inf


@pytest.mark.parametrize("kd, speed", [(30.0, 60.0), (50.0, 100.0)])
def test_ems_spectral_radius_matches_the_decay_of_a_transit(kd, speed):
    # the EMS kernel's own driver (ems.run.transit, from the rigid approach over 14 units):
    # the vehicle's state (displacements, velocities, currents) at successive unit
    # boundaries changes by amounts that decay as rho^k; their log-slope over units 3-11
    # gives rho within 5 %: the dominant multipliers are a complex pair (the max-norm of a
    # decaying rotation oscillates: measured 3 % and 2 %)
    from dataclasses import replace

    from maglevsim.ems import EmsSuspension
    from maglevsim.model.ems_presets import ems_preset
    from maglevsim.runs.ems import transit
    from maglevsim.solver import ems as control

    p = ems_preset("ems-two-point", n_modes=3)
    case = replace(p.case(), ems=EmsSuspension(p.magnet, replace(p.controller, kd=kd)))
    dt = control.default_step(case)[0]
    m = monodromy(case, speed, dt=dt)
    r = transit(case, speed, n_units=14, dt=dt)
    assert r.status == "ok", r.message
    per = int(round(p.guideway.unit_length / (speed * r.dt)))
    idx = np.arange(0, r.time.size, per)
    X = np.vstack([r.displacement[:, idx], r.velocity[:, idx] / 50.0,
                   r.current[:, idx] / 2500.0])  # comparable sizes: m, m/(50/s), A/(2500 A/m)
    d = np.abs(np.diff(X, axis=1)).max(axis=0)
    k = np.arange(d.size)
    fitted = float(np.exp(np.polyfit(k[3:12], np.log(d[3:12]), 1)[0]))
    assert m.converged and m.verdict == "stable"
    assert abs(fitted - m.spectral_radius) <= 0.05 * m.spectral_radius
