"""Frequency-domain response of the vehicle to irregularity on a rigid guideway.

References: the single-magnet two-DOF closed form (written out below), a dense solve assembled
here from the equations of motion, the pure time shift of identical uncoupled cars, the
quasi-static limit, a direct numerical integration (scipy) of the two-DOF equations, and the
change of variables Omega = 2 pi f / v. Tolerances are stated where they are used.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import maglevsim as ms
from maglevsim.errors import ParameterError
from maglevsim.model.roughness import default_band, get_spectrum
from maglevsim.runs.frequency import (
    carbody_acceleration_psd,
    carbody_response,
    carbody_rms,
    input_psd,
)

MS, MP, KS, CS, KP, CP = 30000.0, 1500.0, 3.0e5, 2.0e4, 3.0e6, 4.0e4


def one_car_one_magnet(**kw):
    return ms.Vehicle(car_body_mass=MS, magnet_mass=MP, secondary_stiffness=KS,
                      secondary_damping=CS, primary_stiffness=KP, primary_damping=CP,
                      n_cars=1, n_magnets=1, **kw)


def test_single_magnet_two_dof_closed_form():
    # m_s y_s'' = -Zs (y_s - y_p), m_p y_p'' = Zs (y_s - y_p) - Zp (y_p - u), u = e^{iwt},
    # Zs = k_s + i w c_s, Zp = k_p + i w c_p. From the first: Y_s = Zs Y_p / (Zs - w^2 m_s);
    # into the second: Y_p [Zs + Zp - w^2 m_p - Zs^2 / (Zs - w^2 m_s)] = Zp.
    # Accelerations -w^2 Y. Rounding only: 1e-10.
    veh = one_car_one_magnet()
    f = np.array([0.3, 0.8, 1.5, 4.0, 12.0, 40.0])
    H = carbody_response(veh, f, 80.0)
    w = 2 * np.pi * f
    zs, zp = KS + 1j * w * CS, KP + 1j * w * CP
    yp = zp / (zs + zp - w**2 * MP - zs**2 / (zs - w**2 * MS))
    ys = zs * yp / (zs - w**2 * MS)
    np.testing.assert_allclose(H[0], -w**2 * ys, rtol=1e-10)
    np.testing.assert_allclose(H[1], -w**2 * yp, rtol=1e-10)
    # one magnet: no delay, so the speed does not matter
    np.testing.assert_allclose(carbody_response(veh, f, 20.0), H, rtol=1e-13)


def test_harmonic_steady_state_by_direct_integration():
    # Integrate the two-DOF equations (scipy RK45, rtol 1e-9) with u = sin(w t) for 40 periods
    # of the slowest decay; the last periods' car-body acceleration amplitude and phase must be
    # those of H: 1e-4 (the transient has decayed by exp(-40) and more).
    veh = one_car_one_magnet()
    f0 = 1.2
    w = 2 * np.pi * f0
    H = carbody_response(veh, [f0], 50.0)[0, 0]

    def rhs(t, s):
        ys, yp, vs, vp = s
        u, du = math.sin(w * t), w * math.cos(w * t)
        fs = KS * (ys - yp) + CS * (vs - vp)
        return [vs, vp, -fs / MS, (fs - KP * (yp - u) - CP * (vp - du)) / MP]

    t_end = 60.0
    t = np.linspace(t_end - 5 / f0, t_end, 2001)
    sol = solve_ivp(rhs, (0.0, t_end), [0, 0, 0, 0], t_eval=t, rtol=1e-10, atol=1e-13,
                    method="DOP853")
    acc = np.array([rhs(ti, si)[2] for ti, si in zip(sol.t, sol.y.T, strict=True)])
    expected = np.imag(H * np.exp(1j * w * t))      # response to Im(e^{iwt}) = sin(wt)
    assert np.max(np.abs(acc - expected)) < 1e-4 * abs(H)


def test_multi_magnet_train_dense_solve():
    # A 3-car x 4-magnet train with intercar coupling and pitch: the response assembled here
    # from the vehicle matrices and an input vector built magnet by magnet (delay d_m / v)
    # solved densely; rounding only: 1e-10.
    veh = ms.presets.cai_chen(n_cars=3, n_magnets=4).vehicle
    veh = ms.Vehicle(**{**{k: getattr(veh, k) for k in (
        "car_body_mass", "magnet_mass", "primary_stiffness", "primary_damping",
        "secondary_stiffness", "secondary_damping", "intercar_stiffness", "intercar_damping",
        "n_cars", "n_magnets", "car_length")}, "pitch": True, "car_gap": 1.5})
    v = 90.0
    f = np.array([0.5, 1.0, 2.5, 7.0])
    H = carbody_response(veh, f, v)
    M, C, K = veh.matrices()
    labels = veh.dof_labels
    for i, fi in enumerate(f):
        w = 2 * np.pi * fi
        F = np.zeros(veh.n_dof, dtype=complex)
        for car in range(3):
            for j in range(4):
                dof = labels.index(f"magnet{car + 1}.{j + 1}")
                d = car * (veh.car_length + 1.5) + veh.positions_in_car[j] \
                    - veh.positions_in_car[0]
                F[dof] = (veh.primary_stiffness + 1j * w * veh.primary_damping) \
                    * np.exp(-1j * w * d / v)
        Y = np.linalg.solve(K - w**2 * M + 1j * w * C, F)
        np.testing.assert_allclose(H[:, i], -w**2 * Y, rtol=1e-10, atol=1e-14)


def test_delay_is_a_pure_phase_for_identical_uncoupled_cars():
    # Without intercar coupling each car responds alone; car i sees car 1's input delayed by
    # D_i / v (D_i: distance of its first magnet behind the front), so H_i = H_1 e^{-i w D_i/v}.
    # Rounding only: 1e-10.
    base = ms.presets.cai_chen(n_cars=3, n_magnets=2).vehicle
    veh = ms.Vehicle(car_body_mass=base.car_body_mass, magnet_mass=base.magnet_mass,
                     primary_stiffness=base.primary_stiffness,
                     primary_damping=base.primary_damping,
                     secondary_stiffness=base.secondary_stiffness,
                     secondary_damping=base.secondary_damping, n_cars=3, n_magnets=2,
                     car_length=base.car_length, car_gap=2.0)
    v = 70.0
    f = np.linspace(0.2, 20.0, 37)
    H = carbody_response(veh, f, v)
    w = 2 * np.pi * f
    for i in (1, 2):
        D = i * (veh.car_length + 2.0)
        np.testing.assert_allclose(H[i], H[0] * np.exp(-1j * w * D / v), rtol=1e-10)


def test_quasi_static_limit():
    # At f -> 0 the vehicle follows the guideway: Y -> 1 on every DOF (K 1 = k_p on the magnet
    # rows), so H -> -w^2, with a relative correction O(f^2) (the first-order terms, delay and
    # damping, are imaginary). The preset vehicle is very soft (lowest mode 0.073 Hz, primary
    # zeta 4.5): the correction is ~2e-3 at 1e-3 Hz, and must shrink 100-fold at 1e-4 Hz
    # (f^2: the ratio within 1 %).
    veh = ms.presets.cai_chen(n_cars=2, n_magnets=4).vehicle

    def deviation(f):
        H = carbody_response(veh, [f], 100.0)[:, 0]
        w = 2 * np.pi * f
        return np.max(np.abs(H.real / -w**2 - 1))

    d3, d4 = deviation(1e-3), deviation(1e-4)
    assert d4 < 1e-4
    assert d3 / d4 == pytest.approx(100.0, rel=0.01)
    assert np.all(carbody_response(veh, [0.0], 100.0) == 0)


def test_acceleration_psd_is_h2_times_input_psd():
    veh = ms.presets.cai_chen(n_cars=2, n_magnets=4).vehicle
    spec = get_spectrum("german-high")
    v = 100.0
    f = np.linspace(0.1, 100.0, 500)
    band = default_band(veh, v)                  # 1.25 .. 200 m: 0.5 .. 80 Hz
    S = carbody_acceleration_psd(veh, spec, v, f)
    H = carbody_response(veh, f, v)[veh.car_dof]
    omega = 2 * np.pi * f / v
    st = spec.psd(omega) * 2 * np.pi / v
    inside = (f >= v / band[1]) & (f <= v / band[0])
    np.testing.assert_allclose(S[:, inside], (np.abs(H) ** 2 * st)[:, inside], rtol=1e-12)
    assert np.all(S[:, ~inside] == 0)
    assert S.shape == (2, f.size)
    S1 = carbody_acceleration_psd(veh, spec, v, f, dof=[int(veh.magnet_dof[0])], band=band)
    assert S1.shape == (1, f.size)


def test_input_psd_carries_the_spatial_variance():
    # integral S_t(f) df over v/lambda_max .. v/lambda_min = integral S(Omega) dOmega over the
    # band (Omega = 2 pi f / v): trapezoid on 200001 log-spaced points, 1e-6.
    spec = get_spectrum("fra-6")
    v, band = 60.0, (1.0, 120.0)
    f = np.geomspace(v / band[1], v / band[0], 200001)
    st = input_psd(spec, v, f, band)
    assert np.trapezoid(st, f) == pytest.approx(spec.variance(band), rel=1e-6)


@pytest.mark.parametrize("make,name", [
    (lambda: carbody_response("car", [1.0], 10.0), "vehicle"),
    (lambda: carbody_response(one_car_one_magnet(), [-1.0], 10.0), "freq"),
    (lambda: carbody_response(one_car_one_magnet(), [1.0], 0.0), "speed"),
    (lambda: carbody_acceleration_psd(one_car_one_magnet(), get_spectrum("fra-1"), 10.0,
                                      [1.0], dof=[5]), "dof"),
    (lambda: carbody_acceleration_psd(one_car_one_magnet(), "fra-1", 10.0, [1.0]),
     "spectrum"),
    (lambda: carbody_acceleration_psd(one_car_one_magnet(), get_spectrum("fra-1"), 10.0,
                                      [1.0], band=(5.0, 1.0)), "band"),
])
def test_bad_input(make, name):
    with pytest.raises(ParameterError) as exc:
        make()
    assert exc.value.name == name and "\n" not in str(exc.value)


def test_kernel_on_the_rigid_approach_follows_the_frequency_response():
    # The time-domain kernel (coupled RK4) with the profile r = A sin(k x) as its guideway
    # input (extension point 3), a 2-car x 4-magnet train with intercar coupling running 40 s
    # on the rigid approach (x < 0: u = r only): over the last 5 periods every DOF is
    # Im(Y A e^{i (k x0 + w t)}), Y = H / -w^2 of carbody_response. Bounds: the transient
    # 10 e^{-sigma t1} (sigma the slowest decay rate); the linear interpolation of the profile
    # sampled every 2 mm, (k dx)^2 (1/8 + 1/6 + 1/8) ~ 4e-8 relative; RK4's phase error
    # w^5 dt^4 T / 120 ~ 1.5e-8; so 1e-7 (x 2: 2e-7) plus the transient.
    import dataclasses

    from maglevsim.solver import System, advance_chunk, get_scheme, slots_needed
    from maglevsim.solver import model as mdl

    c = ms.presets.cai_chen_corrected(n_cars=2, n_magnets=4, n_modes=2)
    veh = dataclasses.replace(c.vehicle, secondary_damping=1.0e5, intercar_damping=2.0e4)
    gw = c.guideway
    system = System(veh, gw, slots_needed(veh, gw))
    v, lam, amp, dx, dt, T = 50.0, 37.0, 5e-3, 2e-3, 1e-3, 40.0
    k = 2 * np.pi / lam
    w = k * v
    n = int(round(T / dt))
    x0 = -(v * T + veh.length_loaded + 20.0)
    lo = x0 - veh.length_loaded - 10.0
    xs = lo + dx * np.arange(int(round(-lo / dx)) + 1)
    ext = mdl.no_extensions(veh.n_magnets_total, gw.n_modes,
                            input=mdl.profile_input(xs, amp * np.sin(k * xs)))
    m = mdl.build_model(veh, gw, system.n_slots, get_scheme("coupled"), dt, extensions=ext)
    y0 = veh.static_equilibrium()
    q = np.zeros((system.n_slots, gw.n_modes))
    ch, done = advance_chunk(system, "coupled", n, dt, x0, v, y0.copy(), np.zeros(veh.n_dof), q,
                             np.zeros_like(q), model=m, e=np.zeros(0))
    assert done == n and np.abs(ch.q).max() == 0.0          # never on the flexible guideway
    t = np.arange(n) * dt
    Y = carbody_response(veh, [w / (2 * np.pi)], v)[:, 0] / -w**2
    sel = t >= T - 5 * 2 * np.pi / w
    pred = np.imag(Y[None, :] * amp * np.exp(1j * (k * x0 + w * t[sel]))[:, None])
    err = np.abs(ch.y[sel] - y0 - pred).max(axis=0) / np.abs(Y * amp)
    M, C, K = veh.matrices()
    n_dof = veh.n_dof
    A = np.block([[np.zeros((n_dof, n_dof)), np.eye(n_dof)],
                  [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    sigma = -np.linalg.eigvals(A).real.max()
    tol = 10 * np.exp(-sigma * float(t[sel][0])) + 2e-7
    assert np.all(err <= tol), (err, tol)


def _stiff(n_magnets):
    # suspensions so stiff (natural frequencies > 3 kHz) that below 10 Hz the body follows
    # the mean of its magnets' inputs (correction (f / f_n)^2 < 1e-5)
    return ms.Vehicle(car_body_mass=1000.0, magnet_mass=100.0, secondary_stiffness=1e12,
                      secondary_damping=1e3, primary_stiffness=1e12, primary_damping=1e3,
                      n_cars=1, n_magnets=n_magnets, car_length=25.0)


def test_rms_of_a_stiff_vehicle_on_the_a_over_omega2_spectrum():
    # One magnet: H = -w^2, S_a = w^4 S_t; with S = A / Omega^2, Omega = w / v:
    # integral S_a df = v^4 integral Omega^4 S dOmega = v^4 A (Omega_2^3 - Omega_1^3) / 3.
    # Trapezoid on 4001 log points: 1e-5 in the mean square, so 2e-5 on the rms.
    spec = get_spectrum("snyder-wormley", A=1e-6)
    v, band = 20.0, (2.0, 40.0)                  # 0.5 .. 10 Hz
    w1, w2 = 2 * np.pi / band[1], 2 * np.pi / band[0]
    expected = math.sqrt(v**4 * 1e-6 * (w2**3 - w1**3) / 3)
    veh = _stiff(1)
    rms = carbody_rms(veh, spec, v, band)
    np.testing.assert_allclose(rms, expected, rtol=2e-5)
    # weighted: below 10 Hz 0.4 < |Wk| < 1.06, so a_w lies between those multiples
    aw = carbody_rms(veh, spec, v, band, weighting="Wk")
    assert np.all((0.4 * rms < aw) & (aw < 1.06 * rms))
    with pytest.raises(ParameterError, match="weighting"):
        carbody_rms(veh, spec, v, band, weighting="Wz")


def test_two_magnets_filter_the_wavelengths_their_spacing_cancels():
    # Two magnets D = 12.5 m apart under a stiff body: H = -w^2 (1 + e^{-i w D / v}) / 2, so
    # |H|^2 = w^4 cos^2(Omega D / 2) and the mean square is v^4 A integral Omega^2 (1 +
    # cos(Omega D)) / 2 dOmega, with integral Omega^2 cos(a Omega) = Omega^2 sin / a
    # + 2 Omega cos / a^2 - 2 sin / a^3. Tolerance as above.
    spec = get_spectrum("snyder-wormley", A=1e-6)
    v, band, D = 20.0, (2.0, 40.0), 12.5
    w1, w2 = 2 * np.pi / band[1], 2 * np.pi / band[0]

    def prim(x):
        return x**3 / 6 + 0.5 * (x**2 * np.sin(D * x) / D + 2 * x * np.cos(D * x) / D**2
                                 - 2 * np.sin(D * x) / D**3)

    expected = math.sqrt(v**4 * 1e-6 * (prim(w2) - prim(w1)))
    np.testing.assert_allclose(carbody_rms(_stiff(2), spec, v, band), expected, rtol=2e-5)
