"""The verdict rules with the report's own numbers; the two readings of Table 1; the
peak-to-peak window; the free-vibration continuation of Figs. 4 and 6; the K21 slip."""

import numpy as np
import pytest

import maglevsim as ms
from maglevsim.config.case import apply_overrides, case_from_dict
from maglevsim.errors import ParameterError
from maglevsim.paper import verdicts


@pytest.mark.parametrize("numbers,expected", [
    # the full report (96 speed ratios, 10 modes): uncoupled 1.659 at 0.60 vs "about 1.7 at
    # 0.6"; coupled 1.637 at 0.60 vs "1.5 at 0.4" (issue 9: it was marked confirmed)
    ((1.659, 0.60, 1.7, 0.6), "confirmed"),
    ((1.637, 0.60, 1.5, 0.4), "not confirmed"),
    ((1.52, 0.60, 1.5, 0.4), "not confirmed"),   # the value alone is not enough
    ((1.637, 0.40, 1.5, 0.4), "not confirmed"),  # nor the location alone
    ((1.65, 0.55, 1.7, 0.6), "confirmed"),        # both on the tolerance (0.05): inside
    ((1.6499, 0.6, 1.7, 0.6), "not confirmed"),
])
def test_peak_rule(numbers, expected):
    assert verdicts.peak_at(*numbers) == expected


def test_other_rules():
    # the Fig. 8 line at v/L of the printed preset: 1 car 2.95e-05, then flat (+0.0 %)
    assert verdicts.decreasing([2.95e-5, 1.68e-5, 1.68e-5, 1.68e-5]) == "not confirmed"
    assert verdicts.decreasing([3.0, 2.0, 1.5]) == "confirmed"
    assert verdicts.increasing([0.63, 0.88, 1.12, 1.37]) == "confirmed"
    assert verdicts.increasing([0.63, 0.88, 1.10, 1.09]) == "not confirmed"
    assert verdicts.all_below([0.0885, 7.42], [0.152, 11.9]) == "confirmed"
    assert verdicts.all_below([38.2], [22.0]) == "not confirmed"
    assert verdicts.at_most(0.0114, 0.05) == "confirmed"
    assert verdicts.at_least(-0.02, 0.5) == "not confirmed"
    assert verdicts.not_all_decreasing([[3, 2, 1], [1, 2, 3]]) == "confirmed"
    assert verdicts.not_all_decreasing([[3, 2, 1]]) == "not confirmed"
    assert verdicts.judge("not_checkable", {}) == "not checkable"
    assert "0.05" in verdicts.rule_text("peak_at", {})


def _two_dof_frequencies(m_s, m_p, k_s, k_p):
    """Undamped heave frequencies (Hz) of a car body m_s on k_s over a magnet m_p on k_p:
    det(K - w^2 M) = 0 solved as a quadratic in w^2 (closed form)."""
    a = m_s * m_p
    b = -(m_s * (k_s + k_p) + m_p * k_s)
    c = k_s * k_p
    w2 = np.array([(-b - np.sqrt(b * b - 4 * a * c)) / (2 * a),
                   (-b + np.sqrt(b * b - 4 * a * c)) / (2 * a)])
    return np.sqrt(w2) / (2 * np.pi)


@pytest.mark.parametrize("table1,factor", [("per-car", 1), ("per-magnet", 8)])
def test_table1_readings(table1, factor):
    t = {**ms.presets.TABLE1, **ms.presets.CORRECTIONS}
    case = ms.presets.cai_chen_corrected(n_magnets=8, table1=table1)
    m, _, k = case.vehicle.matrices()
    # the vehicle's own matrices (magnets on k_p to a rigid guideway) against the two-DOF
    # closed form with the car's totals: Table 1 (per car) or 8 x Table 1 (per magnet);
    # the 8 magnets move together in the lowest mode: the frequencies agree to 1e-9
    w2 = np.sort(np.linalg.eigvals(np.linalg.solve(m, k)).real)
    ref = _two_dof_frequencies(t["car_body_mass"], factor * t["magnet_mass"],
                               factor * t["secondary_stiffness"],
                               factor * t["primary_stiffness"])
    assert np.sqrt(w2[0]) / (2 * np.pi) == pytest.approx(ref[0], rel=1e-9)
    # issue 9: the car-body heave on its secondary suspension, sqrt(N k_s / m_s) / 2 pi,
    # about 0.35 Hz per car vs about 1.0 Hz per magnet (corrected preset, 8 magnets)
    f_s = np.sqrt(factor * t["secondary_stiffness"] / t["car_body_mass"]) / (2 * np.pi)
    assert f_s == pytest.approx({"per-car": 0.354, "per-magnet": 1.001}[table1], abs=1e-3)
    assert ref[0] < f_s  # the primary suspension in series lowers it


def test_table1_option_in_case_files_and_overrides():
    case = case_from_dict({"preset": "cai-chen",
                           "preset_options": {"n_magnets": 4, "table1": "per-magnet"}})
    assert case.vehicle.magnet_mass == ms.presets.TABLE1["magnet_mass"]
    # a changed magnet count keeps the reading (each magnet still has Table 1's values)
    assert apply_overrides(case, n_magnets=2).vehicle.magnet_mass == 1016.0
    # the default is per car: Table 1's values divided among the magnets
    assert ms.presets.cai_chen(n_magnets=4).vehicle.magnet_mass == 1016.0 / 4
    # N = 1: both readings are the same vehicle
    assert ms.presets.cai_chen(table1="per-magnet") == ms.presets.cai_chen()
    with pytest.raises(ParameterError, match="table1='per-axle' is not allowed: expected "
                                             "one of 'per-car', 'per-magnet'"):
        ms.presets.cai_chen(table1="per-axle")
    with pytest.raises(ParameterError, match="preset_options.table1"):
        case_from_dict({"preset": "cai-chen", "preset_options": {"table1": "per-axle"}})


def test_peak_to_peak_over_the_last_steady_period():
    # reference: the same run converged 1e4 times tighter; over the last period the default
    # tolerance (1e-4) gives its peak to peak within 1e-3 relative (10x the tolerance: the
    # test compares deflection peaks, accelerations follow them to the same order)
    case = ms.presets.cai_chen_corrected(n_cars=2, n_magnets=2, n_modes=3)
    res = ms.simulate(case, speed=100.0)
    tight = ms.simulate(case.with_solver(steady_tol=1e-8), speed=100.0)
    n = res.steps_per_unit
    assert res.last_period == slice(res.time.size - n, res.time.size)
    np.testing.assert_allclose(res.car_acceleration_peak_to_peak,
                               tight.car_acceleration_peak_to_peak, rtol=1e-3)
    assert res.summary()["car_acceleration_peak_to_peak"] == \
        res.car_acceleration_peak_to_peak.tolist()
    # the whole reported passage spans more than one period and bounds the last one
    assert res.time.size > n
    assert np.all(np.ptp(res.car_acceleration, axis=1)
                  >= res.car_acceleration_peak_to_peak)


def test_free_vibration_continuation_matches_the_integration():
    # the continuation q_n = exp(-zeta w tau) (A cos w_d tau + B sin w_d tau) fitted to the
    # last two recorded samples, run backwards, reproduces the RK4 free vibration recorded
    # before them (the unit is released: no load) to 1e-6 of the peak
    from maglevsim.paper.reproduce import deflection_history

    res = ms.simulate(ms.presets.cai_chen(n_modes=3, n_magnets=2), speed=100.0)
    t, w = deflection_history(res)
    n = res.unit_time.size
    assert np.array_equal(w[:n], res.deflection(0.5)[0])
    gw = res.case.guideway
    z, om = gw.modes.damping_ratio, gw.modes.freq_rad
    wd = om * np.sqrt(1 - z ** 2)
    q, ut = res.unit_modal, res.unit_time
    h = ut[-1] - ut[-2]
    a = q[:, -1]
    b = (a * np.cos(wd * h) - q[:, -2] * np.exp(-z * om * h)) / np.sin(wd * h)
    back = 20
    tau = ut[-1 - back:] - ut[-1]
    pred = np.exp(-np.outer(z * om, tau)) * (a[:, None] * np.cos(np.outer(wd, tau))
                                             + b[:, None] * np.sin(np.outer(wd, tau)))
    np.testing.assert_allclose(pred, q[:, -1 - back:], atol=1e-6 * np.abs(q).max())
    # continued until every mode has decayed to 5 %: ln(20) / min(zeta w) after the record
    assert t[-1] - (ut[-1] - ut[0]) == pytest.approx(np.log(20) / np.min(z * om),
                                                     rel=0.05)


def test_k21_factor_two_is_statically_unstable():
    from maglevsim.paper.variants import k21_factor2_stiffness

    k, smallest = k21_factor2_stiffness()
    t = ms.presets.TABLE1
    ws2 = t["secondary_stiffness"] / t["car_body_mass"]
    wp2 = t["primary_stiffness"] / t["magnet_mass"]
    beta = t["secondary_stiffness"] / t["primary_stiffness"]
    # det K = w_s^2 w_p^2 (1 - beta_k) (closed form), negative for the printed beta_k = 1.56
    assert np.linalg.det(k) == pytest.approx(ws2 * wp2 * (1 - beta), rel=1e-12)
    assert beta > 1 and smallest < 0
