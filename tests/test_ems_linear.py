"""The linear EMS analysis (maglevsim.stability.ems) against independent references."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from maglevsim.ems import EmsMagnet, GapController
from maglevsim.errors import ParameterError
from maglevsim.model.ems_presets import EMS_PRESETS, STATUSES, ems_preset, preset_data
from maglevsim.model.guideway import Guideway
from maglevsim.model.vehicle import GRAVITY, Vehicle
from maglevsim.stability import ems as L

MAGNET = EmsMagnet(270, 0.115, 0.010, 0.001, 0.025, 1.0, 60.0, 1e4)
PD = GapController("pd", kp=5500.0, kd=50.0, current_gain=65.0)


def one_car(ms=2000.0, mp=300.0, ks=2e6, cs=5e3, **kw) -> Vehicle:
    return Vehicle(car_body_mass=ms, magnet_mass=mp, primary_stiffness=1e6, primary_damping=0.0,
                   secondary_stiffness=ks, secondary_damping=cs, **kw)


def hand_polynomial(ms, mp, ks, cs, ctrl: GapController, magnet: EmsMagnet) -> np.ndarray:
    """det(s I - A) of a car body on one "pd" magnet over a rigid guideway, by hand.

    Linearised (y_s, y_p, di; gap change -y_p; k_F = 2F/i0, k_d = 2F/delta0,
    a = k_I delta0 / (2 C_e), b = i0 / delta0):
        m_s s^2 Y_s = -(c_s s + k_s)(Y_s - Y_p)
        m_p s^2 Y_p = (c_s s + k_s)(Y_s - Y_p) + k_d Y_p + k_F I
        (s + a) I = -(a k_p + (a k_d + b) s) Y_p      (rate "gap": d(gap)/dt = -s Y_p)
    The determinant, expanded along the current's column:
        (s + a) [(m_s s^2 + c_s s + k_s)(m_p s^2 + c_s s + k_s - k_d) - (c_s s + k_s)^2]
        + k_F (m_s s^2 + c_s s + k_s)(a k_p + (a k_d + b) s)
    (coefficients highest power first).
    """
    F = (ms + mp) * GRAVITY
    i0 = magnet.nominal_gap * np.sqrt(F / magnet.coefficient)
    kF, kdel = 2 * F / i0, 2 * F / magnet.nominal_gap
    a = ctrl.current_gain * magnet.nominal_gap / (2 * magnet.coefficient)
    b = i0 / magnet.nominal_gap
    body = np.array([ms, cs, ks])
    mag = np.array([mp, cs, ks - kdel])
    link = np.array([cs, ks])
    mech = np.polysub(np.polymul(body, mag), np.polymul(link, link))
    return np.polyadd(np.polymul([1.0, a], mech),
                      kF * np.polymul(body, [a * ctrl.kd + b, a * ctrl.kp]))


@pytest.mark.parametrize("kp, kd", [(5500.0, 50.0), (3000.0, 20.0), (40000.0, 10.0)])
def test_rigid_single_magnet_roots_of_hand_polynomial(kp, kd):
    # the 5 eigenvalues are the roots of the polynomial written out by hand; tolerance 1e-7
    # relative to |lambda|: np.roots of a quintic with separated roots is accurate to about
    # eps times the roots' condition number (1e-9 here); 1e-7 leaves room
    ms, mp, ks, cs = 2000.0, 300.0, 2e6, 5e3
    ctrl = replace(PD, kp=kp, kd=kd)
    lin = L.linearise(one_car(ms, mp, ks, cs), MAGNET, ctrl)
    assert lin.n_states == 5
    roots = np.roots(hand_polynomial(ms, mp, ks, cs, ctrl, MAGNET))
    eig = L.analyse(lin).eigenvalues
    for r in roots:
        assert np.min(np.abs(eig - r)) <= 1e-7 * abs(r)


@pytest.mark.parametrize("rate", ["gap", "absolute"])
def test_rigid_single_magnet_pid_roots_of_hand_polynomial(rate):
    # "pid" (C3-C4): I (1 + T_c s) = -Y_p [k_p + k_i / s + k_d s / (1 + T_f s)] (gap change
    # -Y_p; on a rigid guideway both rates are -s Y_p). Times s (1 + T_f s)(1 + T_c s):
    #   [(m_s s^2 + c_s s + k_s)(m_p s^2 + c_s s + k_s - k_d) - (c_s s + k_s)^2]
    #       s (1 + T_f s)(1 + T_c s)
    #   + k_F (m_s s^2 + c_s s + k_s) [k_p s (1 + T_f s) + k_i (1 + T_f s) + k_d s^2] = 0
    # 7 roots = the 7 eigenvalues; tolerance as for "pd"
    ms, mp, ks, cs = 2000.0, 300.0, 2e6, 5e3
    ctrl = GapController("pid", kp=6000.0, kd=40.0, rate=rate, ki=2e4,
                         derivative_filter=2e-3, current_lag=5e-3)
    lin = L.linearise(one_car(ms, mp, ks, cs), MAGNET, ctrl)
    F = (ms + mp) * GRAVITY
    i0 = MAGNET.nominal_gap * np.sqrt(F / MAGNET.coefficient)
    kF, kdel = 2 * F / i0, 2 * F / MAGNET.nominal_gap
    tf, tc = ctrl.derivative_filter, ctrl.current_lag
    body = np.array([ms, cs, ks])
    mech = np.polysub(np.polymul(body, [mp, cs, ks - kdel]), np.polymul([cs, ks], [cs, ks]))
    lags = np.polymul([1.0, 0.0], np.polymul([tf, 1.0], [tc, 1.0]))
    law = np.polyadd(np.polyadd(ctrl.kp * np.array([tf, 1.0, 0.0]),
                                ctrl.ki * np.array([tf, 1.0])), [ctrl.kd, 0.0, 0.0])
    poly = np.polyadd(np.polymul(mech, lags), kF * np.polymul(body, law))
    roots = np.roots(poly)
    eig = L.analyse(lin).eigenvalues
    assert lin.n_states == roots.size == 7
    for r in roots:
        assert np.min(np.abs(eig - r)) <= 1e-7 * abs(r)


def test_routh_condition_of_a_stiff_secondary():
    # with a very stiff secondary the car body and magnet move as one mass m: the cubic
    # m s^3 + m a s^2 + k_F a k_d s + a (k_F k_p - k_d) (k_F b = k_d cancels the s term's
    # back-EMF) is stable iff k_p > i0/delta0 and a k_d > k_p - i0/delta0 (Routh-Hurwitz).
    # 10 % either side of each boundary the verdict flips (the stiff secondary shifts the
    # boundaries by O((w_loop / w_secondary)^2) < 1 %).
    veh = one_car(ks=1e9, cs=0.0)  # secondary mode 1800 rad/s, far above the loop's
    F = veh.total_mass * GRAVITY
    i0 = MAGNET.nominal_gap * np.sqrt(F / MAGNET.coefficient)
    edge = i0 / MAGNET.nominal_gap
    assert L.analyse(L.linearise(veh, MAGNET, replace(PD, kp=1.1 * edge))).verdict == "stable"
    assert L.analyse(L.linearise(veh, MAGNET, replace(PD, kp=0.9 * edge))).verdict == \
        "unstable"
    # the dynamic boundary a k_d = k_p - i0/delta0, k_d fixed: k_p = edge + a k_d
    a = PD.current_gain * MAGNET.nominal_gap / (2 * MAGNET.coefficient)
    top = edge + a * PD.kd
    assert L.analyse(L.linearise(veh, MAGNET, replace(PD, kp=0.9 * top))).verdict == "stable"
    assert L.analyse(L.linearise(veh, MAGNET, replace(PD, kp=1.1 * top))).verdict == \
        "unstable"


CONTROLLERS = [
    PD,
    GapController("pd", kp=5500.0, kd=50.0, rate="absolute", current_gain=80.0),
    GapController("pid", kp=6000.0, kd=40.0, ki=2e4, derivative_filter=2e-3, current_lag=5e-3),
    GapController("pid", kp=6000.0, kd=40.0, rate="absolute", ki=2e4, derivative_filter=2e-3,
                  current_lag=5e-3),
]


@pytest.mark.parametrize("ctrl", CONTROLLERS, ids=lambda c: f"{c.law}-{c.rate}")
@pytest.mark.parametrize("flexible", [False, True])
def test_analytic_jacobian_matches_finite_differences(ctrl, flexible):
    # central differences of the independent nonlinear rhs: truncation O(h^2 f''') with
    # h = 1e-6 of each state's scale, round-off eps |f| / h; both below 1e-7 of a column's
    # largest entry (measured 2e-10 .. 3e-9); tolerance 1e-6 relative per column
    p = ems_preset("ems-two-point", n_modes=4)
    veh = replace(p.vehicle, pitch=True)
    lin = L.linearise(veh, p.magnet, ctrl, p.guideway if flexible else None, x_front=p.x_front)
    J = L.finite_difference_jacobian(lin)
    scale = np.maximum(np.abs(lin.A).max(axis=0), np.abs(J).max(axis=0))
    assert np.all(np.abs(J - lin.A).max(axis=0) <= 1e-6 * np.maximum(scale, 1e-300))
    # the nonlinear rhs vanishes at the equilibrium (to round-off of g and the loads)
    f0 = L.rhs(lin.parts, lin.z0, lin.i0, lin.gap_ref)
    assert np.abs(f0).max() <= 1e-9 * GRAVITY


def test_static_state_on_a_flexible_span_is_the_kernels_start():
    # the magnets carry the whole weight (sum F = W); the deflection under each magnet is the
    # guideway's own static series under the static loads (Guideway.static_deflection); the
    # state, currents and gap references are those the EMS kernel starts from
    # (ems.control.static_state). Tolerance 1e-10 relative (sums of the same series).
    from maglevsim.solver import ems as control
    from maglevsim.solver import slots_needed

    p = ems_preset("ems-train", n_modes=6)
    lin = L.linearise(p.vehicle, p.magnet, p.controller, p.guideway, x_front=p.x_front)
    assert abs(lin.forces.sum() - p.vehicle.weight) <= 1e-10 * p.vehicle.weight
    parts = lin.parts
    nd, nq = parts.nd, parts.nq
    q = lin.z0[2 * nd:2 * nd + nq]
    gw = p.guideway
    x = L.magnet_positions(p.vehicle, p.x_front)
    unit = np.floor(x / gw.unit_length)
    for j in range(x.size):
        on = unit == unit[j]
        w = sum(gw.static_deflection(x[j] - unit[j] * gw.unit_length,
                                     x[k] - unit[k] * gw.unit_length, -lin.forces[k])[0]
                for k in np.flatnonzero(on))
        assert abs(w - (parts.Phi @ q)[j]) <= 1e-10 * abs(w)
    case = p.case()
    y, qk, u, params, e = control.static_state(case, p.x_front,
                                               slots_needed(p.vehicle, p.guideway))
    np.testing.assert_allclose(lin.z0[:nd], y, rtol=0, atol=0)
    np.testing.assert_allclose(parts.Phi @ q, u, rtol=1e-12, atol=1e-15)
    col = control.EMS_PARAMS.index
    np.testing.assert_allclose(lin.i0, params[:, col("i0")], rtol=1e-14)
    np.testing.assert_allclose(lin.gap_ref, params[:, col("gap_ref")], rtol=1e-12)
    # i0 exact: delta0 sqrt(F / C_e)
    np.testing.assert_allclose(lin.i0, p.magnet.nominal_gap
                               * np.sqrt(lin.forces / p.magnet.coefficient), rtol=1e-15)


def test_nonlinear_small_perturbation_matches_dominant_eigenvalue():
    # an independent time integration (scipy's DOP853, rtol 1e-10) of the nonlinear rhs from
    # the equilibrium plus 1e-7 of the dominant eigenvector: the fitted growth / decay rate
    # and frequency equal the dominant eigenvalue's. A stable (the preset on its beam) and an
    # unstable (k_p = 2e4 A/m) configuration. Tolerance 2 % on the rate and 1 % on the
    # frequency: the fit over 4-6 periods includes the next modes' small residue.
    from scipy.integrate import solve_ivp

    p = ems_preset("ems-two-point", n_modes=3)
    for kp in (5500.0, 2e4):
        lin = L.linearise(p.vehicle, p.magnet, replace(p.controller, kp=kp), p.guideway,
                          x_front=p.x_front)
        st = L.analyse(lin)
        lam = st.eigenvalues[0] if st.eigenvalues[0].imag >= 0 else st.eigenvalues[1]
        vec = st.shape
        dof = lin.labels.index("y:magnet1.1")
        scale = 1e-7 / abs(vec[dof])
        z_init = lin.z0 + scale * np.real(vec)
        T = 2 * np.pi / abs(lam.imag)
        t_end = 5 * T
        def f(t, z, lin=lin):
            return L.rhs(lin.parts, z, lin.i0, lin.gap_ref)

        sol = solve_ivp(f, (0, t_end), z_init, method="DOP853", rtol=1e-10, atol=1e-16,
                        dense_output=True)
        t = np.linspace(T, t_end, 4001)
        x = sol.sol(t)[dof] - lin.z0[dof]
        # peaks of the oscillation: their log-slope is Re(lambda), their spacing the period
        k = np.flatnonzero((x[1:-1] > x[:-2]) & (x[1:-1] >= x[2:])) + 1
        tp, xp = t[k], x[k]
        rate = np.polyfit(tp, np.log(xp), 1)[0]
        period = np.mean(np.diff(tp))
        assert (st.verdict == "stable") == (kp == 5500.0)
        assert abs(rate - lam.real) <= 0.02 * abs(lam.real)
        assert abs(2 * np.pi / period - abs(lam.imag)) <= 0.01 * abs(lam.imag)


def test_tiny_beam_mass_is_unstable():
    # absolute-velocity feedback does not see the beam move: on a heavy beam (1000 kg/m) the
    # preset's gains hold, on a beam 10x lighter than the preset's (40 kg/m, same EI) a beam
    # mode grows (its shape is led by the first beam mode)
    p = ems_preset("ems-two-point", n_modes=3)
    ctrl = replace(p.controller, rate="absolute")
    verdicts = {}
    for m in (1000.0, 40.0):
        gw = replace(p.guideway, mass_per_length=m)
        st = L.analyse(L.linearise(p.vehicle, p.magnet, ctrl, gw, x_front=p.x_front))
        verdicts[m] = st.verdict
    assert verdicts == {1000.0: "stable", 40.0: "unstable"}
    assert st.shape_table(1)[0][0] == "q:u0.m1"


def test_root_locus_rows_are_the_eigenvalues_at_each_gain():
    p = ems_preset("ems-two-point", n_modes=2)

    def build(ctrl):
        return L.linearise(p.vehicle, p.magnet, ctrl, p.guideway, x_front=p.x_front)

    gains = [4000.0, 5500.0, 2e4]
    rows = L.root_locus(build, p.controller, "kp", gains)
    assert rows.shape == (3, build(p.controller).n_states)
    for g, row in zip(gains, rows, strict=True):
        direct = L.analyse(build(replace(p.controller, kp=g))).eigenvalues
        np.testing.assert_allclose(row, direct, rtol=0, atol=0)
    with pytest.raises(ParameterError, match="gain"):
        L.root_locus(build, p.controller, "kq", gains)


# ---------------------------------------------------------------------- presets
ISSUE_NUMBERS = {  # issue 13's numbers, as quoted there
    ("mechanics", "magnet_mass"): 300.0, ("mechanics", "bracket_mass"): 330.0,
    ("mechanics", "bracket_mass_table1"): 450.0, ("mechanics", "car_body_share"): 2437.5,
    ("mechanics", "frame_stiffness"): 2.0e7, ("mechanics", "frame_damping"): 5000.0,
    ("magnet", "turns"): 270, ("magnet", "pole_area"): 0.115, ("magnet", "nominal_gap"): 0.010,
    ("magnet", "gap_min"): 0.001, ("magnet", "gap_max"): 0.025,
    ("magnet", "current_max"): 60.0, ("controller", "kp"): 5500.0,
    ("controller", "kd"): 50.0, ("controller", "current_gain"): 65.0,
    ("controller", "current_gain_alt"): 80.0, ("beam", "span_length"): 24.0,
    ("beam", "mass_per_length"): 400.0, ("beam", "bending_stiffness"): 1.68e9,
    ("beam", "damping_ratio"): 0.02, ("beam", "point_front"): 14.4,
    ("beam", "point_rear"): 9.6,
}


def test_preset_files_have_a_source_for_every_number():
    for name in EMS_PRESETS:
        data = preset_data(name)

        def entries(t):
            for v in t.values():
                if isinstance(v, dict):
                    yield from ([v] if "value" in v else entries(v))

        found = list(entries(data))
        assert found
        for e in found:
            assert e["status"] in STATUSES and e["source"].strip()
    data = preset_data("ems-two-point")
    for (table, key), value in ISSUE_NUMBERS.items():
        assert data[table][key]["value"] == value, (table, key)


def test_two_point_preset_maps_onto_the_vehicle():
    p = ems_preset("ems-two-point")
    v = p.vehicle
    assert (v.car_body_mass, v.magnet_mass, v.n_magnets) == (330.0 + 2437.5, 300.0, 2)
    assert ems_preset("ems-two-point", bracket="table1").vehicle.car_body_mass == 2887.5
    np.testing.assert_allclose(L.magnet_positions(v, p.x_front), [14.4, 9.6], rtol=1e-15)
    assert (v.secondary_stiffness, v.secondary_damping) == (2.0e7, 5000.0)
    # i0, the open-loop stiffness and the current gain exact (EmsMagnet, M3-M4)
    W = (v.car_body_mass / 2 + v.magnet_mass) * GRAVITY
    lin = L.linearise(v, p.magnet, p.controller)
    np.testing.assert_allclose(lin.forces, W, rtol=1e-14)
    assert lin.i0[0] == pytest.approx(0.010 * np.sqrt(W / p.magnet.coefficient), rel=1e-15)
    assert p.vehicle.primary_stiffness == pytest.approx(
        p.magnet.current_gain(W) * 5500.0 + p.magnet.open_loop_stiffness(W), rel=1e-14)


def test_train_preset_gains_and_loads():
    hs = ems_preset("ems-train", gains="high-speed")
    ml = ems_preset("ems-train")
    assert (hs.controller.kp, hs.controller.kd) == (3500.0, 17.5)
    assert (ml.controller.kp, ml.controller.kd) == (7500.0, 52.5)
    v = ml.vehicle
    assert v.magnet_mass == pytest.approx(1016.0 / 8) and v.n_magnets == 8
    # high-speed gains: k_p = 3500 < i0/delta0 = 4664 A/m, statically unstable (module doc)
    assert L.analyse(L.linearise(hs.vehicle, hs.magnet, hs.controller)).verdict == "unstable"
    assert L.analyse(L.linearise(ml.vehicle, ml.magnet, ml.controller)).verdict == "stable"
    with pytest.raises(ParameterError, match="current_max.*short by"):
        ems_preset("ems-train", n_magnets=4)
    with pytest.raises(ParameterError, match="gains"):
        ems_preset("ems-train", gains="fast")
    with pytest.raises(ParameterError, match="bracket"):
        ems_preset("ems-two-point", bracket="450")
    with pytest.raises(ParameterError):
        ems_preset("ems-two-point", kq=1.0)
    with pytest.raises(ParameterError, match="x_front"):
        L.linearise(v, ml.magnet, ml.controller, ml.guideway)


def test_guideway_at_rest_spanning_two_units_has_both_units_modes():
    p = ems_preset("ems-train", n_modes=3)
    lin = L.linearise(p.vehicle, p.magnet, p.controller, p.guideway, x_front=p.x_front)
    units = set(lin.parts.unit_of_mode.tolist())
    x = L.magnet_positions(p.vehicle, p.x_front)
    assert units == set(np.floor(x / p.guideway.unit_length).astype(int).tolist())
    assert len(units) >= 2
    assert isinstance(p.guideway, Guideway)
