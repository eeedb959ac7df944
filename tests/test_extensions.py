"""The kernel's five extension points (``solver/model.py``, ``solver/hooks.py``), each against an
independent reference (closed forms, ``scipy.integrate``, quadrature of the recorded
histories, finite differences of ``Guideway.shapes``), never against the kernel itself; and
their no-op defaults against the kernel run without a model.

Tolerances follow from the numerics and are stated at each check:

* RK4's global error is estimated by step halving (Richardson): at order 4,
  ``err(dt) ~ |z(dt) - z(2 dt)| / 15``; checks allow twice that plus the reference's own error;
* DOP853 at ``rtol = 1e-10`` (on the dynamic part, about the static equilibrium): allowed
  ``1e-10`` of the state's scale;
* a profile sampled every ``dx`` and interpolated linearly: ``|dr| <= A (k dx)^2 / 8``, and the
  slope (central differences, interpolated) ``|dr'| <= A k (k dx)^2 (1/6 + 1/8)``;
* round-off: a few hundred ulps of the state's scale.

Conventions (``rk4.py``): displacements upward positive; F is the magnet's force on the
guideway, upward positive (negative at rest), and the modal load is ``+F phi_n / (m L)``.
"""

from __future__ import annotations

import dataclasses
from functools import cache

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import maglevsim as ms
from maglevsim.model.vehicle import GRAVITY
from maglevsim.solver import System, advance_chunk, get_scheme, slots_needed
from maglevsim.solver import model as mdl

EPS = np.finfo(float).eps
SCHEMES = ["coupled", "uncoupled", "staggered", "iterated"]


# ------------------------------------------------------------------ helpers
@cache
def _system(case: ms.Case) -> System:
    return System(case.vehicle, case.guideway, slots_needed(case.vehicle, case.guideway))


def _run(case, scheme, dt, n, x0, v, *, ext=None, accel=0.0, y=None, q=None,
         iter_tol=1e-13, max_iter=100):
    """``n`` steps of ``case`` from ``x0`` (m) at ``v`` (m/s); ``ext``: an Extensions
    (None: ``advance_chunk`` builds its own default model). Returns the chunk and final e."""
    system = _system(case)
    veh, gw = case.vehicle, case.guideway
    y = veh.static_equilibrium() if y is None else np.array(y, dtype=float)
    yd = np.zeros(veh.n_dof)
    q = np.zeros((system.n_slots, gw.n_modes)) if q is None else np.array(q, dtype=float)
    qd = np.zeros_like(q)
    if ext is None:
        ch, done = advance_chunk(system, scheme, n, dt, x0, v, y, yd, q, qd, accel=accel,
                                 iter_tol=iter_tol, max_iter=max_iter)
        e = np.zeros(0)
    else:
        m = mdl.build_model(veh, gw, system.n_slots, get_scheme(scheme), dt,
                            iter_tol=iter_tol, max_iter=max_iter, extensions=ext)
        e = np.zeros(veh.n_magnets_total * m.extra.per_magnet)
        ch, done = advance_chunk(system, scheme, n, dt, x0, v, y, yd, q, qd, model=m, e=e,
                                 accel=accel)
    assert done == n
    return ch, e


def _ext(case, **given):
    return mdl.no_extensions(case.vehicle.n_magnets_total, case.guideway.n_modes, **given)


# A train of 2 cars x 2 magnets (offsets 0, 12.5, 25, 37.5 m) on 25 m spans, 3 slots. At
# 100 m/s and dt = 2.5e-4 s every magnet offset and support is a whole number of steps, and
# 2000 steps (0.5 s, 50 m) end before the rear magnet leaves the first unit.
MULTI = ms.presets.cai_chen_corrected(n_cars=2, n_magnets=2, n_modes=4)
V_MULTI, DT_MULTI, N_MULTI = 100.0, 2.5e-4, 2000


def _simpson_cumulative(g, h):
    """Composite Simpson integral of samples ``g`` (spacing ``h``) at the even samples."""
    ev = np.arange(0, g.shape[0], 2)
    panels = h / 3.0 * (g[ev[1:] - 2] + 4.0 * g[ev[1:] - 1] + g[ev[1:]])
    return ev, np.concatenate([np.zeros((1,) + g.shape[1:]), np.cumsum(panels, axis=0)])


# ------------------------------------------------------------------ 1: extra states
@pytest.mark.parametrize("scheme", ["coupled", "uncoupled", "iterated"])
def test_gap_integral_is_the_integral_of_the_recorded_gap(scheme):
    # e_m(t) = int_0^t [(y_p - u)_m - y_p,static] dt, against composite Simpson of the recorded
    # histories. Every magnet enters a unit at an even step (offsets 0, 500, 1000, 1500 steps),
    # so the kinks of u where a magnet passes a support lie on Simpson's panel boundaries.
    # Bound: |e - S| <= RK4 global error of e + T * RK4 error of the integrand + Simpson's
    # error, the first two by step halving (x 16/15), Simpson's by |S_h - S_2h| / 15.
    # (staggered is left out: its vehicle pass, e included, sees the guideway frozen at the
    # step start, so e integrates the lagged gap, which differs from the recorded one by O(dt).)
    veh = MULTI.vehicle
    y0 = veh.static_equilibrium()[veh.magnet_dof]
    ext = _ext(MULTI, extra=mdl.gap_integral(veh))
    T = N_MULTI * DT_MULTI
    runs = {}
    for k in (1, 2):
        dt = DT_MULTI / k
        ch, _ = _run(MULTI, scheme, dt, k * N_MULTI + 1, 0.0, V_MULTI, ext=ext)
        g = (ch.y[:, veh.magnet_dof] - ch.u) - y0
        ev, S = _simpson_cumulative(g, dt)
        _, S2 = _simpson_cumulative(g[::2], 2 * dt)
        runs[k] = (ch, g, float(np.abs(ch.e[ev] - S).max()),
                   float(np.abs(S[::2] - S2).max()) / 15.0)
    (ch1, g1, err1, simp1), (ch2, g2, err2, _) = runs[1], runs[2]
    rk4_e = 16 / 15 * np.abs(ch1.e - ch2.e[::2]).max()
    rk4_g = 16 / 15 * np.abs(g1 - g2[::2]).max() * T
    assert np.abs(ch1.e).max() > 1e-4          # the integral is not trivially zero (m s)
    assert err1 <= rk4_e + rk4_g + simp1 + 100 * EPS * np.abs(ch1.e).max()
    # and the discrepancy is RK4's: it falls by 2^4 when dt halves
    assert 12.0 < err1 / err2 < 20.0


@pytest.mark.parametrize("scheme", SCHEMES)
def test_extra_states_do_not_feed_back(scheme):
    base, _ = _run(MULTI, scheme, DT_MULTI, N_MULTI, 0.0, V_MULTI, ext=_ext(MULTI))
    ext = _ext(MULTI, extra=mdl.gap_integral(MULTI.vehicle))
    ch, e = _run(MULTI, scheme, DT_MULTI, N_MULTI, 0.0, V_MULTI, ext=ext)
    assert np.abs(e).max() > 0
    for name in ("y", "yd", "ydd", "q", "qd", "force", "u", "passes"):
        assert np.array_equal(getattr(ch, name), getattr(base, name)), name


# ------------------------------------------------------------------ 2: interface
@pytest.mark.parametrize("scheme", SCHEMES)
def test_explicit_interface_is_the_linear_primary(scheme):
    # the same spring-damper, evaluated as a force; only the rounding differs (k_p y_p summed
    # in the matrices or in the force), so 1e-12 of the dynamic scale over 2000 steps
    veh = MULTI.vehicle
    nmag = veh.n_magnets_total
    base, _ = _run(MULTI, scheme, DT_MULTI, N_MULTI, 0.0, V_MULTI, ext=_ext(MULTI))
    ch, _ = _run(MULTI, scheme, DT_MULTI, N_MULTI, 0.0, V_MULTI,
                 ext=_ext(MULTI, interface=mdl.explicit_interface(nmag)))
    ys = veh.static_equilibrium()
    scale_y = np.abs(base.y - ys).max()
    scale_q = np.abs(base.q).max()
    assert scale_y > 1e-3 and scale_q > 1e-3   # the train did load the guideway
    np.testing.assert_allclose(ch.y, base.y, rtol=0, atol=1e-12 * scale_y)
    np.testing.assert_allclose(ch.yd, base.yd, rtol=0, atol=1e-12 * np.abs(base.yd).max())
    np.testing.assert_allclose(ch.q, base.q, rtol=0, atol=1e-12 * scale_q)
    np.testing.assert_allclose(ch.force, base.force, rtol=0,
                               atol=1e-12 * np.abs(base.force).max())


# ------------------------------------------------------------------ 3: guideway input
# One car on one magnet (Table 1 corrected, secondary damping raised to zeta_s ~ 0.5 so that
# the transient decays within the run) over r = A sin(k x) on the rigid approach (x < 0: the
# magnet sees u = r only). Step 1 ms at 50 m/s; profile sampled every 1 mm.
_C1 = ms.presets.cai_chen_corrected(n_modes=2)
PROFILE_CASE = dataclasses.replace(
    _C1, vehicle=dataclasses.replace(_C1.vehicle, secondary_damping=1.0e5))
V_P, LAM_P, A_P, DX_P, DT_P, T_P = 50.0, 50.0, 5e-3, 1e-3, 1e-3, 30.0
K_P = 2 * np.pi / LAM_P
X0_P = -(V_P * T_P + 10.0)


def _profile(x_lo, x_hi, dx=DX_P):
    xs = x_lo + dx * np.arange(int(round((x_hi - x_lo) / dx)) + 1)
    return xs, A_P * np.sin(K_P * xs)


def _interp_bound(dx=DX_P):
    """Bounds on the sampled profile's errors: r (m) and its rate v r' (m/s)."""
    kd2 = (K_P * dx) ** 2
    return A_P * kd2 / 8.0, V_P * A_P * K_P * kd2 * (1 / 6 + 1 / 8)


def _two_dof(veh):
    """Hand-written 2-DOF vehicle (car body, magnet): masses, springs, dampers."""
    return (veh.car_body_mass, veh.magnet_mass, veh.secondary_stiffness,
            veh.secondary_damping, veh.primary_stiffness, veh.primary_damping)


def _state_matrix(veh):
    ms_, mp, ks, cs, kp, cp = _two_dof(veh)
    Mm = np.diag([ms_, mp])
    Kk = np.array([[ks, -ks], [-ks, ks + kp]])
    Cc = np.array([[cs, -cs], [-cs, cs + cp]])
    return np.block([[np.zeros((2, 2)), np.eye(2)],
                     [-np.linalg.solve(Mm, Kk), -np.linalg.solve(Mm, Cc)]])


def _interp_response(veh):
    """Bound on the response (m, per DOF) to the sampled profile's error.

    The error acts as a force k_p dr + c_p d(v r') on the magnet, so |dy(t)| <= ||h||_1 k_p
    (dr + (c_p / k_p) d(v r')), h the impulse response from a unit force on the magnet to y
    (modal form over 40 s, by then decayed to below 1e-18; a rectangle sum plus one sample).
    """
    lam, V = np.linalg.eig(_state_matrix(veh))
    c = np.linalg.solve(V, [0, 0, 0, 1.0 / veh.magnet_mass])
    t = np.arange(0.0, 40.0, 1e-3)
    h = np.real((V[:2, :, None] * (c[:, None] * np.exp(lam[:, None] * t))[None]).sum(axis=1))
    l1 = (np.abs(h).sum(axis=1) + np.abs(h).max(axis=1)) * 1e-3
    dr, dvr = _interp_bound()
    return l1 * (veh.primary_stiffness * dr + veh.primary_damping * dvr)


def _impedance(veh, w):
    ms_, mp, ks, cs, kp, cp = _two_dof(veh)
    z = 1j * w * cs + ks
    return np.array([[-w**2 * ms_ + z, -z], [-z, -w**2 * mp + z + 1j * w * cp + kp]])


@cache
def _profile_runs():
    veh = PROFILE_CASE.vehicle
    ms_, mp, ks, cs, kp, cp = _two_dof(veh)
    # static equilibrium by hand: the magnet carries the whole weight, the body its own
    yp0 = -(ms_ + mp) * GRAVITY / kp
    ys0 = yp0 - ms_ * GRAVITY / ks
    y0 = np.array([ys0, yp0])
    xs, r = _profile(X0_P - 5.0, 0.0)
    ext = _ext(PROFILE_CASE, input=mdl.profile_input(xs, r))
    out = {}
    for k in (1, 2):
        n = int(round(T_P / (k * DT_P)))
        out[k], _ = _run(PROFILE_CASE, "coupled", k * DT_P, n + 1, X0_P, V_P, ext=ext, y=y0)
    assert np.abs(out[1].q).max() == 0.0        # never on the flexible guideway

    def rhs(t, s):   # deviations from the static equilibrium (gravity balanced)
        zs, zp, vs, vp = s
        x = X0_P + V_P * t
        rr = A_P * np.sin(K_P * x)
        rd = V_P * A_P * K_P * np.cos(K_P * x)
        fs = ks * (zs - zp) + cs * (vs - vp)
        f = kp * (zp - rr) + cp * (vp - rd)
        return [vs, vp, -fs / ms_, (fs - f) / mp]

    t = np.arange(out[1].y.shape[0]) * DT_P
    sol = solve_ivp(rhs, (0.0, t[-1]), np.zeros(4), method="DOP853", rtol=1e-10, atol=1e-14,
                    t_eval=t)
    assert sol.success
    return y0, t, out[1], out[2], sol.y[:2].T


def test_profile_response_matches_the_two_dof_ode():
    # the kernel's history against DOP853 on the hand-written 2-DOF ODE, base excitation
    # F = k_p (y_p - r) + c_p (y_p' - v r'); tol = RK4 (step halving) + DOP853 (1e-10 of the
    # response) + the response to the sampled profile's error
    y0, t, ch, ch2, z_ref = _profile_runs()
    z = ch.y - y0
    scale = np.abs(z_ref).max(axis=0)
    assert np.all(scale > 0.2 * A_P)            # a real response
    rich = 2 * np.abs(ch.y[::2] - ch2.y).max(axis=0) / 15
    tol = rich + 1e-10 * scale + _interp_response(PROFILE_CASE.vehicle)
    err = np.abs(z - z_ref).max(axis=0)
    assert np.all(err <= tol), (err, tol)


def test_profile_steady_amplitude_matches_the_frequency_response():
    # complex amplitude of y - y0 on [sin(k x), cos(k x)] over the last 5 periods vs the
    # closed form Z(w) Y = [0, (k_p + i w c_p) A], w = k v. Residual transient <= 10 e^{-s t1}
    # (s: the slowest decay rate of the 2-DOF system, t1 the fit window's start); RK4 by step
    # halving of the fitted amplitude; the profile's interpolation error as above.
    y0, t, ch, ch2, _ = _profile_runs()
    veh = PROFILE_CASE.vehicle
    w = K_P * V_P
    Y = np.linalg.solve(_impedance(veh, w),
                        [0, (veh.primary_stiffness + 1j * w * veh.primary_damping) * A_P])

    def fit(c, tt):
        sel = tt >= T_P - 5 * 2 * np.pi / w
        th = K_P * (X0_P + V_P * tt[sel])
        X = np.c_[np.sin(th), np.cos(th), np.ones(th.size)]
        coef, *_ = np.linalg.lstsq(X, c.y[sel] - y0, rcond=None)
        return coef[0] + 1j * coef[1], float(tt[sel][0])

    amp, t1 = fit(ch, t)
    amp2, _ = fit(ch2, t[::2])
    sigma = -np.linalg.eigvals(_state_matrix(veh)).real.max()
    # a least-squares sine coefficient of an error bounded by B is at most 2 B
    tol = (10 * np.exp(-sigma * t1) + 2 * np.abs(amp - amp2) / 15 / np.abs(Y)
           + 2 * _interp_response(veh) / np.abs(Y) + 1e-10)
    assert np.all(np.abs(amp / Y - 1) <= tol), (np.abs(amp / Y - 1), tol)
    # the body is isolated above its 0.35 Hz mode, the magnet follows the profile
    assert abs(Y[0]) < 0.5 * A_P < abs(Y[1])


def test_profile_magnets_see_delayed_copies():
    # 1 car x 4 magnets (offsets 0, 6.25, 12.5, 18.75 m) on the rigid approach: magnet m sees
    # r(x_front(t) - d_m): exactly the linear interpolant of the samples (round-off), and the
    # sine to within the interpolation bound A (k dx)^2 / 8.
    case = ms.presets.cai_chen_corrected(n_magnets=4, n_modes=2)
    veh = case.vehicle
    dt, T = 1e-3, 2.0
    n = int(round(T / dt))
    x0 = -(V_P * T + 30.0)
    xs, r = _profile(x0 - 30.0, 0.0, dx=4e-3)
    ch, _ = _run(case, "coupled", dt, n, x0, V_P, ext=_ext(case, input=mdl.profile_input(xs, r)))
    t = np.arange(n) * dt
    xm = x0 + V_P * t[:, None] - veh.magnet_offsets[None, :]
    lin = np.interp(xm, xs, r)
    np.testing.assert_allclose(ch.u, lin, rtol=0, atol=1e3 * EPS * A_P * K_P * abs(x0))
    np.testing.assert_allclose(ch.u, A_P * np.sin(K_P * xm), rtol=0,
                               atol=A_P * (K_P * 4e-3) ** 2 / 8 + 1e-12 * A_P)
    # the delay of magnet m is d_m / v = 125 m steps
    for m, d in enumerate(veh.magnet_offsets):
        s = int(round(d / (V_P * dt)))
        np.testing.assert_allclose(ch.u[s:, m], ch.u[:n - s, 0], rtol=0,
                                   atol=1e3 * EPS * A_P * K_P * abs(x0))


def test_profile_adds_to_the_guideway_deflection():
    # on the flexible guideway u = w(x_m) + r(x_m): the recorded u minus the deflection from
    # the recorded modal history and Guideway.shapes is the interpolated profile
    case = ms.presets.cai_chen_corrected(n_magnets=2, n_modes=4)
    veh, gw = case.vehicle, case.guideway
    system = _system(case)
    v, dt, n = V_MULTI, DT_MULTI, 1000
    x0 = -10.0
    xs, r = _profile(-40.0, 80.0, dx=4e-3)
    ch, _ = _run(case, "coupled", dt, n, x0, v, ext=_ext(case, input=mdl.profile_input(xs, r)))
    t = np.arange(n) * dt
    w = np.zeros((n, veh.n_magnets_total))
    for m, d in enumerate(veh.magnet_offsets):
        x = x0 + v * t - d
        on = x >= 0
        unit = np.floor(x[on] / gw.unit_length).astype(int)
        phi, _ = gw.shapes(x[on] - unit * gw.unit_length)
        w[on, m] = np.einsum("nt,tn->t", phi, ch.q[on, unit % system.n_slots])
    assert np.abs(w).max() > 1e-3
    xm = x0 + v * t[:, None] - veh.magnet_offsets[None, :]
    np.testing.assert_allclose(ch.u - w, np.interp(xm, xs, r), rtol=0,
                               atol=1e3 * EPS * (np.abs(w).max() + A_P * K_P * 80.0))


# ------------------------------------------------------------------ 4: motion
def test_motion_tiny_acceleration_converges_to_constant_speed():
    # the accelerating path (shapes evaluated at the stage positions) against the constant
    # speed path (shape table): the difference is linear in a (first-order sensitivity), and
    # at a = 1e-12 only round-off remains
    base, _ = _run(MULTI, "coupled", DT_MULTI, 1600, 0.0, V_MULTI)
    d = {}
    for a in (1e-3, 1e-4, 1e-12):
        ch, _ = _run(MULTI, "coupled", DT_MULTI, 1600, 0.0, V_MULTI, accel=a)
        d[a] = np.abs(ch.q - base.q).max()
    assert d[1e-3] > 0
    assert abs(d[1e-3] / d[1e-4] - 10.0) < 0.01
    sens = d[1e-4] / 1e-4                      # m per (m/s^2)
    assert d[1e-12] <= sens * 1e-12 + 100 * EPS * np.abs(base.q).max()


def test_accelerating_moving_force_matches_the_modal_ode():
    # uncoupled: the span carries the static load P = (m_s + m_p) g (downward) at
    # x(t) = v0 t + a t^2 / 2, so q_n'' + 2 zeta w_n q_n' + w_n^2 q_n = -(P / (m L)) phi_n(x(t)),
    # phi_n = sqrt(2) sin(n pi x / L); the load stays on the first span (x(0.8 s) = 22.4 m)
    case = ms.presets.cai_chen_corrected(n_modes=4)
    veh, gw = case.vehicle, case.guideway
    v0, a, T, dt = 20.0, 20.0, 0.8, 2e-4
    n = int(round(T / dt))
    ch, _ = _run(case, "uncoupled", dt, n + 1, 0.0, v0, accel=a)
    ch2, _ = _run(case, "uncoupled", 2 * dt, n // 2 + 1, 0.0, v0, accel=a)
    L = gw.span_length
    mL = gw.mass_per_length * L
    P = (veh.car_body_mass + veh.magnet_mass) * GRAVITY
    j = np.arange(1, 5)
    wn = (j * np.pi / L) ** 2 * np.sqrt(gw.bending_stiffness / gw.mass_per_length)
    zeta = gw.damping_ratio

    def rhs(t, s):
        q, qd = s[:4], s[4:]
        x = v0 * t + 0.5 * a * t * t
        return np.r_[qd, -2 * zeta * wn * qd - wn**2 * q
                     - P / mL * np.sqrt(2) * np.sin(j * np.pi * x / L)]

    t = np.arange(n + 1) * dt
    sol = solve_ivp(rhs, (0.0, T), np.zeros(8), method="DOP853", rtol=1e-10, atol=1e-16,
                    t_eval=t)
    q_ref = sol.y[:4].T
    scale = np.abs(q_ref).max(axis=0)
    assert q_ref[-1, 0] < 0 and scale[0] > 1e-2           # the span sags under the load
    rich = 2 * np.abs(ch.q[::2, 0] - ch2.q[:, 0]).max(axis=0) / 15
    err = np.abs(ch.q[:, 0] - q_ref).max(axis=0)
    assert np.all(err <= rich + 1e-10 * scale), (err, rich)
    # with a = 0 the load would be elsewhere: the reference does distinguish the motion
    ch0, _ = _run(case, "uncoupled", dt, n + 1, 0.0, v0)
    assert np.abs(ch0.q[:, 0] - q_ref).max() > 1e3 * err.max()


def test_accelerating_over_a_profile_matches_the_two_dof_ode():
    # the motion's speed enters the interface through v(t) r'(x): the car of the profile
    # tests accelerating over the sine on the rigid approach, x(t) = x0 + v0 t + a t^2 / 2,
    # against DOP853 on the 2-DOF ODE with r(x(t)) and d/dt r = (v0 + a t) r'(x(t)); tol as in
    # the profile tests (the sampled profile's bound taken at the final speed)
    veh = PROFILE_CASE.vehicle
    ms_, mp, ks, cs, kp, cp = _two_dof(veh)
    yp0 = -(ms_ + mp) * GRAVITY / kp
    y0 = np.array([yp0 - ms_ * GRAVITY / ks, yp0])
    v0, a, T, dt = 20.0, 8.0, 5.0, 1e-3
    x0 = -(v0 * T + 0.5 * a * T**2 + 10.0)
    xs, r = _profile(x0 - 5.0, 0.0)
    ext = _ext(PROFILE_CASE, input=mdl.profile_input(xs, r))
    n = int(round(T / dt))
    ch, _ = _run(PROFILE_CASE, "coupled", dt, n + 1, x0, v0, ext=ext, y=y0, accel=a)
    ch2, _ = _run(PROFILE_CASE, "coupled", 2 * dt, n // 2 + 1, x0, v0, ext=ext, y=y0, accel=a)

    def rhs(t, s):
        zs, zp, vs, vp = s
        x = x0 + v0 * t + 0.5 * a * t * t
        rr = A_P * np.sin(K_P * x)
        rd = (v0 + a * t) * A_P * K_P * np.cos(K_P * x)
        fs = ks * (zs - zp) + cs * (vs - vp)
        f = kp * (zp - rr) + cp * (vp - rd)
        return [vs, vp, -fs / ms_, (fs - f) / mp]

    t = np.arange(n + 1) * dt
    sol = solve_ivp(rhs, (0.0, T), np.zeros(4), method="DOP853", rtol=1e-10, atol=1e-14,
                    t_eval=t)
    z_ref = sol.y[:2].T
    scale = np.abs(z_ref).max(axis=0)
    rich = 2 * np.abs(ch.y[::2] - ch2.y).max(axis=0) / 15
    v_end = v0 + a * T
    tol = rich + 1e-10 * scale + _interp_response(veh) * max(1.0, v_end / V_P)
    err = np.abs(ch.y - y0 - z_ref).max(axis=0)
    assert np.all(err <= tol), (err, tol)


# ------------------------------------------------------------------ 5: probes
@pytest.mark.parametrize("span_type", ["single", "two-span"])
def test_probes_are_the_modal_sums(span_type):
    case = ms.presets.cai_chen_corrected(n_magnets=2, guideway=span_type, n_modes=4)
    gw = case.guideway
    xi = np.array([0.0, 0.25, 0.5, 0.8]) if span_type == "single" else \
        np.array([0.0, 0.3, 0.5, 1.0, 1.5, 1.9])
    ch, _ = _run(case, "coupled", DT_MULTI, 1000, 0.0, V_MULTI,
                 ext=_ext(case, probes=mdl.probes_at(gw, xi)))
    phi, dphi = gw.shapes(xi * gw.span_length)             # (nm, n_probes)
    w = np.einsum("tsn,nj->tsj", ch.q, phi)
    dw = np.einsum("tsn,nj->tsj", ch.q, dphi)
    assert np.abs(w).max() > 1e-3
    np.testing.assert_allclose(ch.probe[..., 0], w, rtol=0, atol=100 * EPS * np.abs(w).max())
    np.testing.assert_allclose(ch.probe[..., 1], dw, rtol=0, atol=100 * EPS * np.abs(dw).max())
    ddw = np.einsum("tsn,nj->tsj", ch.q, mdl.mode_curvatures(gw, xi * gw.span_length))
    np.testing.assert_allclose(ch.probe[..., 2], ddw, rtol=0,
                               atol=100 * EPS * np.abs(ddw).max())


@pytest.mark.parametrize("span_type", ["single", "two-span"])
def test_mode_curvatures_are_derivatives_of_the_slopes(span_type):
    # central difference of Guideway.shapes' slopes, h = 1 mm: truncation h^2 / 6 |phi''''|
    # <= h^2 / 3 A (lam/L)^4 (the two-span symmetric mode's sinh part at most doubles it),
    # round-off ~ eps |phi'| / h. At the two-span's middle support phi''' jumps (the support
    # reaction), so there the central difference is first order: h/4 |jump phi'''| with
    # |phi'''(L-)| = 2 A (lam/L)^3 |cos lam| for a symmetric mode (tan lam = tanh lam).
    case = ms.presets.cai_chen_corrected(guideway=span_type, n_modes=8)
    gw = case.guideway
    md = gw.modes
    L = gw.span_length
    h = 1e-3
    x = np.linspace(0.05, gw.unit_length - 0.05, 211)
    x = x[np.abs(x - L) > 2 * h] if span_type == "two-span" else x
    _, dp = gw.shapes(x + h)
    _, dm = gw.shapes(x - h)
    fd = (dp - dm) / (2 * h)
    kl = (md.lam / L)[:, None]
    amp = md.amp[:, None]
    tol = h**2 / 3 * amp * kl**4 + 10 * EPS * 2 * amp * kl / h
    curv = mdl.mode_curvatures(gw, x)
    assert np.all(np.abs(curv - fd) <= tol)
    assert np.abs(curv).max() > 0.1 * (md.lam[-1] / L) ** 2
    if span_type == "two-span":
        for xs in (L - 1e-9, L, L + 1e-9):   # continuous across the middle support
            _, dp = gw.shapes(xs + h)
            _, dm = gw.shapes(xs - h)
            fd = (dp - dm)[:, 0] / (2 * h)
            jump = np.where(md.kind == 1, 4 * md.amp * (md.lam / L) ** 3 * np.abs(np.cos(md.lam)),
                            0.0)
            tol = h / 4 * jump + h**2 / 3 * md.amp * (md.lam / L) ** 4 + 1e-10
            assert np.all(np.abs(mdl.mode_curvatures(gw, xs)[:, 0] - fd) <= tol)


def test_probe_bending_moment_of_a_point_load():
    # a simply supported span under P (downward) at a = 0.3 L, N = 100 modes: static modal
    # coordinates q_n = F phi_n(a) / (m L w_n^2), F = -P, put in the slot; the kernel records
    # w and w'' at the probes at the first step's start. M = EI w'' against P a b / L (and
    # P b x / L, P a (L - x) / L off the load). Truncation of the moment series
    # sum 2 P L / (n pi)^2 sin(n pi a/L) sin(n pi x/L): tail <= 2 P L / (pi^2 N) (0.2 % of
    # P L, 1 % of the peak moment); of the deflection series: <= 2 P L^3 / (3 pi^4 EI N^3).
    N = 100
    case = ms.presets.cai_chen_corrected(n_modes=N)
    gw = case.guideway
    L, EI = gw.span_length, gw.bending_stiffness
    P, a = 1.0e5, 0.3 * gw.span_length
    b = L - a
    n = np.arange(1, N + 1)
    wn = (n * np.pi / L) ** 2 * np.sqrt(EI / gw.mass_per_length)
    q = -P * np.sqrt(2) * np.sin(n * np.pi * a / L) / (gw.mass_per_length * L * wn**2)
    system = _system(case)
    qs = np.zeros((system.n_slots, N))
    qs[0] = q
    xi = np.array([0.1, 0.2, 0.3, 0.5, 0.7, 0.9])
    ch, _ = _run(case, "coupled", 1e-7, 1, -50.0, 10.0, q=qs,
                 ext=_ext(case, probes=mdl.probes_at(gw, xi)))
    x = xi * L
    M_exact = np.where(x <= a, P * b * x / L, P * a * (L - x) / L)
    w_exact = np.where(x <= a, -P * b * x * (L**2 - b**2 - x**2) / (6 * L * EI),
                       -P * a * (L - x) * (L**2 - a**2 - (L - x) ** 2) / (6 * L * EI))
    M = EI * ch.probe[0, 0, :, 2]
    assert np.abs(M - M_exact).max() <= 2 * P * L / (np.pi**2 * N)
    assert np.abs(M[2] - P * a * b / L) <= 2 * P * L / (np.pi**2 * N)
    np.testing.assert_allclose(ch.probe[0, 0, :, 0], w_exact, rtol=0,
                               atol=2 * P * L**3 / (3 * np.pi**4 * EI * N**3))


# ------------------------------------------------------------------ no-op defaults
@pytest.mark.parametrize("scheme", SCHEMES)
def test_no_op_defaults_are_bit_identical(scheme):
    # model = None (advance_chunk's own) against: the explicit no_extensions(); every kind-0
    # container holding junk data (kind 0 must ignore it); a zero profile; probes (outputs
    # only); accel = 0 given explicitly
    case = MULTI
    nmag = case.vehicle.n_magnets_total
    rng = np.random.default_rng(1)
    base, _ = _run(case, scheme, DT_MULTI, 600, 0.0, V_MULTI)
    xs = np.linspace(-10.0, 100.0, 1101)
    variants = {
        "no_extensions": _ext(case),
        "junk kind 0": _ext(
            case, interface=mdl.Interface(mdl.INTERFACE_LINEAR, rng.normal(size=(nmag, 2))),
            extra=mdl.ExtraStates(mdl.EXTRA_NONE, 0, rng.normal(size=(nmag, 1))),
            input=mdl.GuidewayInput(mdl.INPUT_NONE, -10.0, 0.1, rng.normal(size=1101),
                                    rng.normal(size=1101))),
        "zero profile": _ext(case, input=mdl.profile_input(xs, np.zeros_like(xs))),
        "probes": _ext(case, probes=mdl.probes_at(case.guideway, [0.0, 0.5, 1.0])),
    }
    for label, ext in variants.items():
        ch, _ = _run(case, scheme, DT_MULTI, 600, 0.0, V_MULTI, ext=ext, accel=0.0)
        for name in ("y", "yd", "ydd", "q", "qd", "force", "u", "passes"):
            assert np.array_equal(getattr(ch, name), getattr(base, name)), (label, name)


def test_csr_arrays_are_scipys():
    """The kernel's CSR arrays (numpy only, ``solver.model._csr``) are scipy's
    ``csr_matrix`` with sorted indices, bit for bit, zeros and signed zeros dropped."""
    import scipy.sparse as sp

    from maglevsim.solver.model import _csr

    rng = np.random.default_rng(1)
    for _ in range(20):
        a = rng.standard_normal((7, 9)) * (rng.random((7, 9)) < 0.4)
        a[0] = 0.0
        a[:, 2] = -0.0
        ref = sp.csr_matrix(a)
        ref.sort_indices()
        ptr, idx, val = _csr(a)
        assert np.array_equal(ptr, ref.indptr) and np.array_equal(idx, ref.indices)
        assert np.array_equal(val, ref.data)
