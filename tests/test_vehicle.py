"""Analytical tests of the vehicle model: matrix structure, statics."""

import numpy as np
import pytest

import maglevsim as ms
from maglevsim.model.vehicle import GRAVITY


@pytest.mark.parametrize("n_cars,n_magnets,pitch", [(1, 1, False), (2, 8, False), (3, 4, False),
                                                     (4, 2, True), (1, 3, True)])
def test_matrices_symmetric_positive(n_cars, n_magnets, pitch):
    v = ms.presets.cai_chen_corrected(n_cars, n_magnets, pitch=pitch).vehicle
    M, C, K = v.matrices()
    n = n_cars * (2 if pitch else 1) + n_cars * n_magnets
    assert M.shape == C.shape == K.shape == (n, n)
    assert v.n_dof == n and len(v.dof_labels) == n
    np.testing.assert_array_equal(M, M.T)
    np.testing.assert_allclose(C, C.T, atol=0)
    np.testing.assert_allclose(K, K.T, atol=0)
    assert np.all(np.linalg.eigvalsh(M) > 0)
    assert np.all(np.linalg.eigvalsh(K) > 0)  # primary springs ground the vehicle
    assert np.all(np.linalg.eigvalsh(C) >= -1e-9 * np.abs(C).max())


def test_matrix_entries_two_cars():
    # hand assembly of DESIGN.md section 2 for M = 2, N = 2
    v = ms.Vehicle(n_cars=2, n_magnets=2, car_body_mass=10.0, magnet_mass=1.0,
                   primary_stiffness=100.0, primary_damping=1.0, secondary_stiffness=10.0,
                   secondary_damping=0.5, intercar_stiffness=3.0, intercar_damping=0.2)
    M, C, K = v.matrices()
    ks, kv, kp = 10.0, 3.0, 100.0
    Kx = np.array([
        [2 * ks + kv, -kv, -ks, -ks, 0, 0],
        [-kv, 2 * ks + kv, 0, 0, -ks, -ks],
        [-ks, 0, ks + kp, 0, 0, 0],
        [-ks, 0, 0, ks + kp, 0, 0],
        [0, -ks, 0, 0, ks + kp, 0],
        [0, -ks, 0, 0, 0, ks + kp],
    ])
    np.testing.assert_allclose(K, Kx)
    np.testing.assert_allclose(np.diag(M), [10, 10, 1, 1, 1, 1])
    assert C[0, 1] == pytest.approx(-0.2) and C[0, 0] == pytest.approx(2 * 0.5 + 0.2)


def test_static_forces_carry_the_weight():
    case = ms.presets.cai_chen(n_cars=3, n_magnets=4)
    v = case.vehicle
    F = v.static_magnet_forces()
    np.testing.assert_allclose(F, -(v.car_body_mass / 4 + v.magnet_mass) * GRAVITY, rtol=1e-9)
    assert F.sum() == pytest.approx(-v.weight, rel=1e-12)


def test_pitch_static_forces_with_uneven_magnets():
    v = ms.Vehicle(n_cars=1, n_magnets=2, car_body_mass=1000.0, magnet_mass=10.0,
                   primary_stiffness=1e6, primary_damping=0.0, secondary_stiffness=1e5,
                   secondary_damping=0.0, magnet_positions=(5.0, 25.0), pitch=True)
    F = v.static_magnet_forces()
    # lever rule about the centre (12.5 m): loads 7.5 m ahead, 12.5 m behind
    body = 1000.0 * GRAVITY
    np.testing.assert_allclose(-F, [body * 12.5 / 20 + 10 * GRAVITY,
                                    body * 7.5 / 20 + 10 * GRAVITY], rtol=1e-9)


def test_preset_scaling_keeps_weight_and_frequencies():
    base = ms.presets.cai_chen(n_magnets=1).vehicle
    for n in (2, 4, 8):
        v = ms.presets.cai_chen(n_magnets=n).vehicle
        assert v.total_mass == pytest.approx(base.total_mass, rel=1e-14)
        f0, f = base.uncoupled_frequencies(), v.uncoupled_frequencies()
        for k in f0:
            assert f[k] == pytest.approx(f0[k], rel=1e-12)


def test_magnet_offsets():
    v = ms.presets.cai_chen(n_cars=2, n_magnets=4).vehicle
    np.testing.assert_allclose(v.magnet_offsets, np.arange(8) * 6.25)
    assert v.length_loaded == pytest.approx(43.75)
