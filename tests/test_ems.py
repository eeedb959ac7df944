"""EMS magnets in the time domain (issue 13, part C), each against an independent reference.

References and tolerances (stated at each check):

* closed forms of the magnet (``C_e = mu0 N^2 A / 4``, ``i0``, ``-2F/delta0``, ``2F/i0``): to a
  few ulps, or to the O(h^2) error of a central difference;
* the same ODEs written here by hand and integrated by ``scipy.integrate.solve_ivp`` (DOP853,
  rtol 1e-12): the kernel's RK4 error estimated by step halving (Richardson, order 4:
  ``|z(dt) - z(dt/2)| / 15``), allowed twice that plus the reference's error;
* the roots of the closed-loop characteristic polynomial written out by hand: the fitted rate
  and frequency of small-perturbation runs (see the test for the error budget);
* energy: electrical input - resistive loss = magnetic + mechanical energy change + damping
  losses, the residual shrinking like dt^4 (RK4 and Simpson's rule, both order 4).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.constants import mu_0
from scipy.integrate import simpson, solve_ivp

import maglevsim as ms
from maglevsim.ems import EmsMagnet, EmsSuspension, GapController
from maglevsim.errors import ParameterError
from maglevsim.model.vehicle import GRAVITY
from maglevsim.runs.ems import hover, transit
from maglevsim.stability.growth import fit_growth

# the numbers: Li et al. 2015 (magnet, gains), Wang et al. 2026 (masses, spring,
# beam); the test only needs a plausible magnet, the presets carry the sources
MAGNET = dict(turns=270, pole_area=0.115, nominal_gap=0.010, gap_min=0.001, gap_max=0.025,
              resistance=1.0, current_max=60.0, voltage_max=300.0)
PD = dict(law="pd", kp=5500.0, kd=50.0, current_gain=65.0)
MS, MP, KS, CS = 2437.5, 300.0, 2.0e7, 5000.0


def _case(n_magnets: int = 1, ctl: dict | None = None, mag: dict | None = None,
          **guideway) -> ms.Case:
    gw = dict(span_length=24.0, mass_per_length=400.0, bending_stiffness=1.68e9,
              damping_ratio=0.02, n_modes=5) | guideway
    base = ms.presets.cai_chen(n_magnets=n_magnets).with_vehicle(
        car_body_mass=MS * n_magnets, magnet_mass=MP, secondary_stiffness=KS,
        secondary_damping=CS, car_length=4.8,
        magnet_positions=None if n_magnets == 1 else (0.0, 4.8)).with_guideway(**gw)
    ems = EmsSuspension(EmsMagnet(**(MAGNET | (mag or {}))), GapController(**(ctl or PD)))
    return dataclasses.replace(base, ems=ems)


# ------------------------------------------------------------------ closed forms
def test_magnet_closed_forms():
    m = EmsMagnet(**MAGNET)
    ce = mu_0 * 270**2 * 0.115 / 4
    assert m.coefficient == pytest.approx(ce, rel=4 * np.finfo(float).eps)
    w = 26854.875
    i0 = m.equilibrium_current(w)
    assert i0 == pytest.approx(0.010 * math.sqrt(4 * w / (mu_0 * 270**2 * 0.115)), rel=1e-15)
    assert m.force(i0, 0.010) == pytest.approx(w, rel=1e-15)  # it holds the load exactly
    assert m.inductance(0.010) == pytest.approx(2 * ce / 0.010, rel=1e-15)
    # -2F/delta0 and 2F/i0 against central differences of F (error h^2 F'''/6: rel ~ 1e-9)
    h = 1e-7
    dfdg = (m.force(i0, 0.010 + h) - m.force(i0, 0.010 - h)) / (2 * h)
    assert m.open_loop_stiffness(w) == -2 * w / 0.010
    assert m.open_loop_stiffness(w) == pytest.approx(dfdg, rel=1e-7)
    hi = 1e-5
    dfdi = (m.force(i0 + hi, 0.010) - m.force(i0 - hi, 0.010)) / (2 * hi)
    assert m.current_gain(w) == 2 * w / i0
    assert m.current_gain(w) == pytest.approx(dfdi, rel=1e-8)


# ------------------------------------------------------------------ bad input
@pytest.mark.parametrize("cls, changes, param", [
    (EmsMagnet, {"turns": 0}, "turns"),
    (EmsMagnet, {"turns": 2.5}, "turns"),
    (EmsMagnet, {"pole_area": -0.1}, "pole_area"),
    (EmsMagnet, {"nominal_gap": 0.0}, "nominal_gap"),
    (EmsMagnet, {"nominal_gap": 0.030}, "nominal_gap"),
    (EmsMagnet, {"nominal_gap": 0.001}, "nominal_gap"),
    (EmsMagnet, {"gap_max": 0.0005}, "gap_max"),
    (EmsMagnet, {"resistance": 0.0}, "resistance"),
    (EmsMagnet, {"current_max": float("nan")}, "current_max"),
    (GapController, {"kp": -5500.0}, "kp"),
    (GapController, {"kd": -1.0}, "kd"),
    (GapController, {"current_gain": 0.0}, "current_gain"),
    (GapController, {"law": "lqr"}, "law"),
    (GapController, {"rate": "speed"}, "rate"),
    (GapController, {"ki": 10.0}, "ki"),
    (GapController, {"law": "pid", "current_gain": 0.0, "derivative_filter": 0.0,
                     "current_lag": 0.005}, "derivative_filter"),
])
def test_bad_input_names_the_parameter(cls, changes, param):
    base = MAGNET if cls is EmsMagnet else PD
    with pytest.raises(ParameterError) as exc:
        cls(**(base | changes))
    assert exc.value.param == param
    assert str(exc.value).startswith(f"{param}=") and "\n" not in str(exc.value)


def test_load_beyond_current_max_names_magnet_and_shortfall():
    case = _case(mag={"current_max": 25.0})  # i0 = 31.9 A is needed
    with pytest.raises(ParameterError) as exc:
        hover(case, -1.0, 0.01, dt=1e-4)
    text = str(exc.value)
    assert exc.value.name == "ems.magnet.current_max"
    assert "magnet 1 of car 1" in text and "short by 6.93 A" in text


def test_budget_refuses_a_run_before_it_starts():
    from maglevsim.errors import BudgetExceeded

    case = _case().with_solver(max_memory=1e6)  # ~500 bytes a step: 1 s at 1e-4 s is 5 MB
    with pytest.raises(BudgetExceeded, match="record_every") as exc:
        hover(case, -1.0, 1.0, dt=1e-4)
    assert exc.value.name == "duration"
    with pytest.raises(BudgetExceeded, match="max_steps"):
        hover(_case().with_solver(max_steps=1000), -1.0, 1.0, dt=1e-4)


def test_passive_case_needs_no_ems_and_keeps_its_dict():
    case = ms.presets.cai_chen()
    assert case.ems is None and "ems" not in case.to_dict()
    with pytest.raises(ParameterError, match="case.ems"):
        hover(case, 0.0, 0.1)


# ------------------------------------------------------------------ the ODEs by hand
def _reference(case: ms.Case, gap0: float, t_end: float, t_eval: np.ndarray) -> np.ndarray:
    """One car with one magnet under a rigid rail: body y_s, magnet y_p, current i (and the
    PID's integral z and filtered rate r), written from ems/magnet.py's equations."""
    mag, c = case.ems.magnet, case.ems.controller
    ce = mu_0 * mag.turns**2 * mag.pole_area / 4
    w = (MS + MP) * GRAVITY
    d0 = mag.nominal_gap
    i0 = d0 * math.sqrt(w / ce)

    def rhs(t, s):
        ys, vs, yp, vp, i, z, rf = s
        gap = d0 - yp  # y_p measured from its equilibrium, rail rigid at u = 0
        rate = -vp
        f = ce * i * i / (gap * gap)
        err = gap - d0
        if c.law == "pd":
            iref = min(max(i0 + c.kp * err + c.kd * rate, 0.0), mag.current_max)
            u = mag.resistance * i + c.current_gain * (iref - i)
            dz = drf = 0.0
        else:
            iref = min(max(i0 + c.kp * err + c.ki * z + c.kd * rf, 0.0), mag.current_max)
            lind = 2 * ce / gap
            u = mag.resistance * i - 2 * ce * i / gap**2 * rate + lind * (iref - i) / c.current_lag
            dz, drf = err, (rate - rf) / c.derivative_filter
        u = min(max(u, -mag.voltage_max), mag.voltage_max)
        di = (u - mag.resistance * i + 2 * ce * i / gap**2 * rate) / (2 * ce / gap)
        return [vs, (-KS * (ys - yp) - CS * (vs - vp)) / MS - GRAVITY, vp,
                (KS * (ys - yp) + CS * (vs - vp) + f) / MP - GRAVITY, di, dz, drf]

    s0 = [-MS * GRAVITY / KS, 0.0, d0 - gap0, 0.0, i0, 0.0, 0.0]
    sol = solve_ivp(rhs, (0.0, t_end), s0, method="DOP853", rtol=1e-12, atol=1e-15,
                    t_eval=t_eval)
    return sol.y


@pytest.mark.parametrize("law", ["pd", "pid"])
def test_single_magnet_on_rigid_rail_against_solve_ivp(law):
    ctl = PD if law == "pd" else dict(law="pid", kp=5500.0, kd=50.0, ki=2.0e3,
                                      derivative_filter=1e-3, current_lag=2e-3)
    case = _case(ctl=ctl)
    # a 4 % (pd) / 1 % (pid) gap error: the nonlinear force and inductance matter and no limit
    # is reached (a limit makes the right-hand side non-smooth: RK4's order, hence the
    # Richardson estimate, would fail there)
    err0 = 4e-4 if law == "pd" else 1e-4
    t_end = 0.3
    runs = {dt: hover(case, -1.0, t_end, dt=dt, gap_error=err0) for dt in (2e-4, 1e-4)}
    fine = runs[1e-4]
    assert fine.status == "ok"
    assert math.isnan(fine.voltage_limit[0]) and math.isnan(fine.current_limit[0])
    y_ref = _reference(case, 0.010 + err0, t_end, fine.time)
    y0 = fine.displacement[:, :1]
    # the statics by hand: the body hangs m_s g / k_s below its magnet's equilibrium (the
    # magnet starts err0 below it)
    yp_eq = y0[1, 0] + err0
    assert y0[0, 0] - yp_eq == pytest.approx(-MS * GRAVITY / KS, rel=1e-12)
    ours = {"gap": fine.gap[0], "current": fine.current[0],
            "body": fine.displacement[0] - yp_eq}
    ref = {"gap": 0.010 - y_ref[2], "current": y_ref[4], "body": y_ref[0]}
    coarse = runs[2e-4]
    c_vals = {"gap": coarse.gap[0], "current": coarse.current[0],
              "body": coarse.displacement[0] - yp_eq}
    for key in ours:
        a = ours[key]
        b = c_vals[key][: 1 + (a.size - 1) // 2]
        richardson = np.abs(a[::2][: b.size] - b).max() / 15
        scale = np.abs(ref[key]).max()
        tol = 2 * richardson + 1e-10 * scale
        assert np.abs(a - ref[key]).max() <= tol, key


# ------------------------------------------------------------------ rates vs eigenvalues
def _dominant_root(kp: float, kd: float, k_i: float) -> complex:
    """The closed-loop characteristic polynomial of the rigid-rail unit, linearised:
    magnet ``(m_p s^2 + c_s s + k_s - 2F/delta0) Y_p - (c_s s + k_s) Y_s = k_F I``,
    body ``(m_s s^2 + c_s s + k_s) Y_s = (c_s s + k_s) Y_p``,
    coil and loop ``(L0 s + k_I) I = -(k_I k_p + (k_I k_d + k_F) s) Y_p``
    (``k_F = 2F/i0``; the back-EMF coefficient 2 C_e i0 / delta0^2 equals k_F)."""
    mag = EmsMagnet(**MAGNET)
    w = (MS + MP) * GRAVITY
    i0 = mag.equilibrium_current(w)
    kf, kneg, l0 = 2 * w / i0, 2 * w / mag.nominal_gap, mag.inductance(mag.nominal_gap)
    magnet = np.polymul([MP, CS, KS - kneg], [l0, k_i])
    magnet = np.polyadd(magnet, kf * np.array([k_i * kd + kf, k_i * kp]))
    p = np.polysub(np.polymul(magnet, [MS, CS, KS]),
                   np.polymul(np.polymul([CS, KS], [CS, KS]), [l0, k_i]))
    roots = np.roots(p)
    return complex(roots[np.argmax(roots.real)])


@pytest.mark.parametrize("kd, window, err0", [
    (50.0, (0.6, 1.2), 1e-5),   # stable: -7.20 +- 37.1j; next root -20.2 +- 323j
    (5.0, (1.6, 2.6), 1e-8),    # unstable: +2.83 +- 34.2j; next root -3.72 +- 281j
])
def test_fitted_rate_matches_characteristic_root(kd, window, err0):
    lam = _dominant_root(5500.0, kd, 65.0)
    case = _case(ctl=PD | {"kd": kd})
    res = hover(case, -1.0, window[1], dt=2e-4, gap_error=err0)
    assert res.status == "ok"
    sel = res.time >= window[0]
    fit = fit_growth(res.time[sel], res.gap[0, sel], offset=0.010)
    # Error budget: the next root has decayed relative to the dominant one by
    # exp(-(Re l1 - Re l2) t0) < 5e-4 at the window start and oscillates 8-9x faster (nearly
    # orthogonal in the least-squares fit); the amplitude stays below 1.2e-5 m = 1.2e-3 delta0,
    # and the quadratic terms, whose mean over a cycle is what shifts the rate, are of that
    # order squared; RK4's phase and amplitude errors per unit time are ~|l| (|l| dt)^4 / 120
    # ~ 1e-10 |l|. Allowed: 1e-4 |lambda| (measured 3e-6 to 9e-6).
    tol = 1e-4 * abs(lam)
    assert abs(fit.sigma - lam.real) <= tol
    assert abs(fit.omega - abs(lam.imag)) <= tol
    assert fit.residual < 1e-2
    assert (fit.sigma > 0) == (lam.real > 0)


# ------------------------------------------------------------------ energy balance
def _pieces(f: np.ndarray, t: np.ndarray, breaks: tuple = ()) -> float:
    """Simpson's rule over the pieces between sample indices ``breaks`` (each piece an even
    number of intervals; a kink or jump of the integrand at a break costs no order)."""
    edges = [0, *breaks, t.size - 1]
    pairs = zip(edges[:-1], edges[1:], strict=True)
    return float(sum(simpson(f[a:b + 1], x=t[a:b + 1]) for a, b in pairs))


def _energy_residual(res, case: ms.Case, breaks: tuple = ()) -> tuple[float, float]:
    """(electrical input - resistive loss) - (magnetic + mechanical energy change + damping
    losses) at the last recorded step, and the scale (largest term)."""
    veh, gw = case.vehicle, case.guideway
    M, C, K = veh.matrices()
    dof = veh.magnet_dof
    K[dof, dof] -= veh.primary_stiffness  # the EMS magnets replace the primary
    C[dof, dof] -= veh.primary_damping
    y, yd = res.displacement, res.velocity
    fg = veh.gravity_load()
    e_veh = 0.5 * np.einsum("it,ij,jt->t", yd, M, yd) + 0.5 * np.einsum(
        "it,ij,jt->t", y, K, y) - fg @ y
    md = gw.modes
    ml = gw.mass_per_length * gw.span_length
    q, qd = res.modal, res.modal_velocity  # (slots, modes, t)
    w = md.freq_rad[None, :, None]
    e_gw = 0.5 * ml * (qd**2 + w**2 * q**2).sum(axis=(0, 1))
    ce = case.ems.magnet.coefficient
    e_mag = (ce * res.current**2 / res.gap).sum(axis=0)  # 1/2 L i^2 with L = 2 C_e / delta
    p_loss = np.einsum("it,ij,jt->t", yd, C, yd) + ml * (
        2 * md.damping_ratio[None, :, None] * w * qd**2).sum(axis=(0, 1))
    losses = _pieces(p_loss, res.time, breaks)
    electrical = (res.electrical_input - res.resistive_loss).sum(axis=0)
    stored = (e_veh - e_veh[0]) + (e_gw - e_gw[0]) + (e_mag - e_mag[0])
    resid = electrical[-1] - stored[-1] - losses
    scale = max(abs(electrical[-1]), abs(e_veh[-1] - e_veh[0]), abs(losses))
    return float(resid), float(scale)


def test_energy_balance_at_hover_converges_with_dt4():
    case = _case(n_magnets=2)
    out = {}
    for dt in (4e-4, 2e-4):  # 0.2 s: 500 and 1000 steps (Simpson needs an odd count)
        # through the voltage limit (the balance holds for the limited controller too)
        res = hover(case, 14.4, 0.2 + dt, dt=dt, gap_error=1e-3, stop_at_limits=False)
        assert res.status == "ok" and res.time.size % 2 == 1
        out[dt] = _energy_residual(res, case)
    (r1, scale), (r2, _) = out[4e-4], out[2e-4]
    # order 4: halving dt divides the residual by ~16 (allowed 10-22: higher-order terms);
    # closed to 1e-6 of the largest term at the finer step
    assert 10 < abs(r1 / r2) < 22
    assert abs(r2) < 1e-6 * scale


# ------------------------------------------------------------------ static equilibrium
def test_static_equilibrium_is_exact():
    """Two magnets at rest on the flexible span, without and with a guideway input r = 4 mm
    (extension point 3): nothing moves. Round-off only: the static state's derivatives are
    zero to a few ulps of the loads, and over the 1100 steps of 0.2 s the gaps stay within
    1e-11 delta0 and the currents within 1e-12 i0 (1100 steps x eps = 2.4e-13); the input
    adds exactly r to what the magnets see."""
    from maglevsim.solver.model import profile_input

    xs = np.linspace(0.0, 30.0, 31)
    case = _case(n_magnets=2)
    i0 = case.ems.magnet.equilibrium_current(float(-case.vehicle.static_magnet_forces()[0]))
    runs = [hover(case, 14.4, 0.2, guideway_input=rough) for rough in
            (None, profile_input(xs, np.full(xs.size, 0.004)))]
    for res in runs:
        assert res.status == "ok"
        assert np.abs(res.gap - 0.010).max() < 1e-11 * 0.010
        assert np.abs(res.current - i0).max() < 1e-12 * i0
    shift = runs[1].guideway_input - runs[0].guideway_input
    assert np.abs(shift - 0.004).max() < 1e-14


# ------------------------------------------------------------------ instability, events
def test_tiny_beam_mass_self_excited_vibration_grows():
    # absolute-velocity feedback: stable on the test beam (400 kg/m), self-excited on a beam
    # 10x lighter with the same frequencies (EI / 10): the span vibration grows until
    # levitation is lost (the linear side: ems-stability's eigenvalues)
    ctl = PD | {"rate": "absolute"}
    heavy = hover(_case(ctl=ctl), 12.0, 2.0, gap_error=1e-7, stop_at_limits=False)
    light = hover(_case(ctl=ctl, mass_per_length=40.0, bending_stiffness=1.68e8), 12.0, 2.0,
                  gap_error=1e-7, stop_at_limits=False)
    sel = heavy.time > 1.0
    fit_heavy = fit_growth(heavy.time[sel], heavy.gap[0, sel], offset=0.010)
    sel = (light.time > 0.2) & (light.time < 0.5)  # amplitude still < 1e-5 m: linear
    fit_light = fit_growth(light.time[sel], light.gap[0, sel], offset=0.010)
    assert heavy.status == "ok" and fit_heavy.sigma < 0
    assert fit_light.sigma > 0 and fit_light.residual < 0.05
    assert light.status == "loss_of_levitation"


def test_loss_of_levitation_ends_the_run_with_time_and_magnet():
    case = _case()
    # 10 mm too low: i_ref = i0 + 55 A is held at 60 A, which carries only C_e (60/0.02)^2
    # = 23.7 kN < 26.9 kN at 20 mm: the magnet falls away from the rail (the run goes on
    # past the current limit only when told to)
    res = hover(case, -1.0, 1.0, dt=2e-4, gap_error=0.010, stop_at_limits=False)
    assert res.status == "loss_of_levitation" and res.event_magnet == 0
    assert res.gap[0, -1] > 0.025 >= res.gap[0, -2]
    assert res.event_time == pytest.approx(res.time[-1], abs=1e-12)
    assert res.current_limit[1] == 0 and res.current_limit[0] < res.event_time
    assert np.isfinite(res.gap).all() and "loss_of_levitation" in res.message
    assert "magnet 1 of car 1" in res.message


def test_current_limit_ends_the_run_by_default():
    """The issue's event list: a coil at its current limit ends the run with that status,
    its time and magnet, the histories ending at that step (no NaN); the same run with
    ``stop_at_limits=False`` reaches the limit at the same time and goes on."""
    case = _case()
    on = hover(case, -1.0, 1.0, dt=2e-4, gap_error=0.010)
    off = hover(case, -1.0, 1.0, dt=2e-4, gap_error=0.010, stop_at_limits=False)
    assert on.status == "current_limit" and on.event_magnet == 0
    assert "current demand" in on.message and "magnet 1 of car 1" in on.message
    n = on.time.size
    # the same steps as the run that goes on, up to the step that starts on the limit
    np.testing.assert_array_equal(on.gap, off.gap[:, :n])
    np.testing.assert_array_equal(on.current, off.current[:, :n])
    assert on.event_time == pytest.approx(on.time[-1], abs=1e-12)
    assert on.current_limit == off.current_limit and on.current_limit[0] < on.event_time
    assert np.isfinite(on.gap).all() and off.time.size > n


def test_contact_below_gap_min():
    # k_p below 2 W / (delta0 k_F) = 3190 A/m: statically unstable, the magnet closes the gap
    case = _case(ctl=PD | {"kp": 2000.0})
    res = hover(case, -1.0, 2.0, dt=2e-4, gap_error=-1e-4)
    assert res.status == "contact" and res.gap[0, -1] < 0.001 <= res.gap[0, -2]


# ------------------------------------------------------------------ at speed
@pytest.mark.parametrize("slope", [0.0, 1e-3])
def test_energy_balance_at_speed(slope):
    """With v > 0 the attraction F also works through the convective slope term:
    electrical net input = stored + losses - integral(sum_m F_m v (w'(x_m) + r'(x_m)) dt)
    (one unit: no unit is released). The rear magnet enters the span at step ``per / 5``
    (aligned steps): the quadrature is split there, where its slope term jumps. With
    ``slope``, the guideway input r(x) = slope x (extension point 3: a rough guideway's path;
    a linear profile is interpolated exactly, r and r' agree to round-off)."""
    from maglevsim.solver.ems import guideway_rates
    from maglevsim.solver.model import profile_input

    case = _case(n_magnets=2)
    v = 50.0
    xs = np.linspace(-10.0, 40.0, 501)
    rough = profile_input(xs, slope * xs) if slope else None
    out = {}
    for per in (500, 1000):  # steps per unit, multiples of 5: the 4.8 m spacing is aligned
        res = transit(case, v, 1, dt=24.0 / (v * per), guideway_input=rough)
        assert res.status == "ok"
        entry = per // 5
        n = res.time.size - (res.time.size - 1 - entry) % 2  # even intervals after the entry
        x = v * res.time[:n, None] - case.vehicle.magnet_offsets[None, :]
        q = np.moveaxis(res.modal[..., :n], -1, 0)
        _, slope_rate = guideway_rates(case.guideway, x, v, q, np.zeros_like(q))  # v w'
        conv = (res.magnet_force[:, :n].T * (slope_rate + v * slope))
        cut = dataclasses.replace(res, **{k: getattr(res, k)[..., :n] for k in (
            "time", "displacement", "velocity", "gap", "current", "electrical_input",
            "resistive_loss", "modal", "modal_velocity")})
        r, scale = _energy_residual(cut, case, (entry,))
        # before its entry the rear magnet works only through r' (w' = 0 on the approach)
        rear = conv[:, 1].copy()
        rear[:entry + 1] = res.magnet_force[1, :entry + 1] * v * slope
        work = (_pieces(conv[:, 0], cut.time, (entry,))
                + simpson(rear[:entry + 1], x=cut.time[:entry + 1])
                + simpson(conv[entry:, 1], x=cut.time[entry:]))
        out[per] = (r + work, scale)
    (r1, scale), (r2, _) = out[500], out[1000]
    # at least order 4 (halving dt divides the residual by >= 10; measured 37: the RK4 and
    # Simpson errors partly cancel) and closed to 1e-6 of the largest term
    assert abs(r1 / r2) > 10
    assert abs(r2) < 1e-6 * scale


def test_simulate_refuses_an_ems_case():
    """simulate() is the passive steady state: an EMS case is refused in one error naming
    ems, not run with the equivalent linear primary."""
    from maglevsim.model.ems_presets import ems_preset

    case = ems_preset("ems-two-point").case()
    with pytest.raises(ParameterError, match="ems"):
        ms.simulate(case, speed=30.0)
