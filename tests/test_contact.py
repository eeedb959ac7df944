"""The rigid contact (``maglevsim.model.contact``, the kernel's ``INTERFACE_RIGID``): a constraint
solved every stage, against independent references.

* **Consistency** (the constraint is the guideway's motion): the contact's recorded
  acceleration equals the second time derivative of the recorded deflection under it, by
  central differences of the history, ``u'' ~ (u_{i+1} - 2 u_i + u_{i-1}) / dt^2`` with error
  ``dt^2 u'''' / 12``; the check allows the measured fourth difference's bound
  ``|d^4 u| / (12 dt^2)`` twice, plus round-off ``16 eps |u| / dt^2``. And the contact force
  is ``F = -m (g + u'')`` at every step (the moving mass), with the same dt as the moving
  force (``simulate``'s choice for the library's moving force on the same guideway).
* **DOP853**: the moving mass, the sprung mass on a massless contact, Biggs' two-mass vehicle
  and a train of two moving masses, integrated in this file in the mass-matrix form
  ``(I + sum_j (m_j / (m L)) phi_j phi_j^T) q'' = Q + (1/(m L)) sum_j (G_j - m_j c_j) phi_j``
  (``c_j = 2 v phi_j'.q' + v^2 phi_j''.q``; Fryba 1999, Ch. 7-8; a route other than the
  kernel's solve for the contact forces), rtol 1e-11. RK4's error is estimated by step
  halving (``max |z(dt) - z(dt/2)| / 15``, max norms over the passage); allowed: twice that
  plus 1e-8 of the scale (measured: the error is 1.0-1.02 x the estimate, 2e-6 of the scale
  at 1600 steps per unit).
* **Low mass ratio, first-order correction**: the moving mass against the moving force plus
  the response to the mass's inertia on the moving force's path (both by DOP853 here): the
  residual is O(eps^2) (test docstring).
* **Low mass ratio**: a moving mass of ``eps`` times the span's mass tends to the moving force
  (Fryba's closed-form series) linearly in eps: the difference divided by eps changes by less
  than 10 % when eps is halved (first order; measured 1.354 at eps = 1e-2 .. 2.5e-4), and is
  below ``4 eps`` of the peak.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import maglevsim as ms
from maglevsim.errors import ParameterError
from maglevsim.model import contact, vehicles
from maglevsim.model.contact import RigidContactVehicle
from maglevsim.model.guideway import Guideway
from maglevsim.model.vehicle import GRAVITY
from maglevsim.runs.contact import passage

GW = Guideway(span_length=25.0, bending_stiffness=7.16e9, mass_per_length=1820.0, n_modes=6,
              damping_ratio=0.03)
EPS = np.finfo(float).eps


# Fryba's closed form (the same as in test_vehicles.py; test modules do not import each other)
def fryba_modal(n: int, t: np.ndarray, force: float, speed: float, gw: Guideway) -> np.ndarray:
    """q_n(t) of mode n (0-based) of a simply supported beam at rest at t = 0 under a force
    ``force`` (N, upward positive) entering at x = 0 at t = 0 with ``speed``:
    ``q'' + 2 z w q' + w^2 q = (F / (m L)) sqrt(2) sin(W t)``, ``W = (n+1) pi v / L``
    (Fryba 1999, Ch. 1), particular solution plus the damped homogeneous one, q(0) = q'(0) = 0.
    Valid while the force is on the span (0 <= t <= L / v)."""
    w = float(gw.modes.freq_rad[n])
    z = float(gw.modes.damping_ratio[n])
    L, m = gw.span_length, gw.mass_per_length
    W = (n + 1) * np.pi * speed / L
    A = force * np.sqrt(2.0) / (m * L)
    den = (w**2 - W**2) ** 2 + (2 * z * w * W) ** 2
    qp = A * ((w**2 - W**2) * np.sin(W * t) - 2 * z * w * W * np.cos(W * t)) / den
    qp0 = -A * 2 * z * w * W / den
    qpd0 = A * (w**2 - W**2) * W / den
    wd = w * np.sqrt(1 - z * z)
    c1 = -qp0
    c2 = (z * w * c1 - qpd0) / wd
    return qp + np.exp(-z * w * t) * (c1 * np.cos(wd * t) + c2 * np.sin(wd * t))


def fryba_midspan(t: np.ndarray, force: float, speed: float, gw: Guideway) -> np.ndarray:
    """Midspan deflection (m) of the modal series, the force on the span (t in [0, L/v])."""
    phi_mid = gw.shapes(0.5 * gw.span_length)[0][:, 0]
    return sum(fryba_modal(n, t, force, speed, gw) * phi_mid[n] for n in range(gw.n_modes))


def test_moving_mass_force_is_m_g_minus_the_contact_acceleration_at_the_moving_force_dt():
    v = 0.3 * GW.critical_speed
    p = passage("moving-mass", GW, v)
    mf = vehicles.get("moving-force")
    ref = ms.simulate(ms.Case(vehicle=mf.vehicle, guideway=GW), speed=v, coupling=mf.coupling)
    assert p.dt == ref.dt  # dt does not shrink for the constraint
    m = contact.RIGID_LIBRARY["moving-mass"].contact_mass
    u, a, f = p.u[:, 0], p.ydd[:, 0], p.force[:, 0]
    np.testing.assert_array_equal(p.y[:, 0], u)  # the contact DOF is the guideway's deflection
    # every recorded step: F = -m (g + u'') (N; the identity of the constraint, round-off)
    assert np.abs(f + m * (GRAVITY + a)).max() <= 64 * EPS * np.abs(f).max()
    # u'' is the second time derivative of the recorded deflection (interior steps)
    fd = (u[2:] - 2 * u[1:-1] + u[:-2]) / p.dt**2
    d4 = np.abs(u[4:] - 4 * u[3:-1] + 6 * u[2:-2] - 4 * u[1:-3] + u[:-4]).max()
    bound = 2 * d4 / (12 * p.dt**2) + 16 * EPS * np.abs(u).max() / p.dt**2
    assert np.abs(fd - a[1:-1]).max() <= bound
    assert bound <= 1e-3 * np.abs(a).max()  # the check is not vacuous


def _rhs(veh: RigidContactVehicle, gw: Guideway, v: float):
    """The reference ODE (module docstring): state [y_s (bodies), y_s', q, q']."""
    L, mL, nm = gw.span_length, gw.mass_per_length * gw.span_length, gw.n_modes
    k = np.pi * np.arange(1, nm + 1) / L
    w, z = gw.modes.freq_rad, gw.modes.damping_ratio
    nb = veh.n_contacts if veh.has_body else 0
    mc = veh.contact_mass

    def parts(t, s):
        ys, vs = s[:nb], s[nb:2 * nb]
        q, qd = s[2 * nb:2 * nb + nm], s[2 * nb + nm:]
        x = v * t - np.array(veh.offsets)
        on = (x >= 0) & (x <= L)
        phi = np.where(on[:, None], np.sqrt(2) * np.sin(np.outer(x, k)), 0.0)
        dphi = np.where(on[:, None], np.sqrt(2) * k * np.cos(np.outer(x, k)), 0.0)
        u, ud = phi @ q, phi @ qd + v * (dphi @ q)
        c = 2 * v * (dphi @ qd) - v * v * ((phi * k**2) @ q)
        G = np.full(veh.n_contacts, -mc * GRAVITY)
        accs = np.zeros(nb)
        if nb:
            fs = veh.stiffness * (ys - u) + veh.damping * (vs - ud)
            G = G + fs
            accs = -fs / veh.body_mass - GRAVITY
        Q = -2 * z * w * qd - w**2 * q
        M = np.eye(nm) + (mc / mL) * phi.T @ phi
        qdd = np.linalg.solve(M, Q + phi.T @ (G - mc * c) / mL)
        F = G - mc * (phi @ qdd + c)
        return np.concatenate([vs, accs, qd, qdd]), F, u

    return parts


CASES = {
    "moving-mass": contact.RIGID_LIBRARY["moving-mass"],
    "sprung-mass": contact.RIGID_LIBRARY["sprung-mass"],
    "biggs": contact.RIGID_LIBRARY["biggs"],
    "two-masses": RigidContactVehicle(20000.0, offsets=(0.0, 12.5), name="two-masses"),
}


@pytest.mark.parametrize("name", list(CASES))
def test_rigid_contact_models_match_dop853(name):
    veh = CASES[name]
    v = 0.3 * GW.critical_speed
    n = 800  # steps per unit; the 12.5 m spacing is a whole number of steps
    runs = [passage(veh, GW, v, dt=GW.span_length / (v * k)) for k in (n, 2 * n)]
    coarse, fine = runs
    parts = _rhs(veh, GW, v)
    nb = veh.n_contacts if veh.has_body else 0
    s0 = np.concatenate([veh.static_state()[:nb], np.zeros(nb), np.zeros(2 * GW.n_modes)])
    T = GW.span_length / v  # up to the front contact's exit (the reference has one span)
    sol = solve_ivp(lambda t, s: parts(t, s)[0], (0.0, T), s0, method="DOP853", rtol=1e-11,
                    atol=1e-13, dense_output=True)
    ti = coarse.time[coarse.time <= T * (1 + 1e-12)][1:-1]  # away from the exit instant
    ic = np.searchsorted(coarse.time, ti)
    jf = np.searchsorted(fine.time, ti)
    assert np.allclose(fine.time[jf], ti, rtol=1e-12)
    ref_f = np.array([parts(t, sol.sol(t))[1] for t in ti])
    ref_q = sol.sol(ti)[2 * nb:2 * nb + GW.n_modes].T
    for key, ref, scale in (("force", ref_f, np.abs(ref_f).max()),
                            ("q", ref_q, np.abs(ref_q).max())):
        zc = getattr(coarse, key)[ic]
        zf = getattr(fine, key)[jf]
        rich = np.abs(zc - zf).max() / 15  # max norms: pointwise, both change sign
        err = np.abs(zf - ref).max()
        assert err <= 2 * rich + 1e-8 * scale, (key, err, rich, scale)
        assert err <= 1e-5 * scale  # and small: RK4 at 800-1600 steps per unit


def test_light_moving_mass_tends_to_the_moving_force_linearly():
    v = 0.3 * GW.critical_speed
    mL = GW.mass_per_length * GW.span_length
    diffs = []
    for eps in (1e-3, 5e-4):
        veh = RigidContactVehicle(eps * mL)
        p = passage(veh, GW, v)
        w = p.q @ GW.shapes(0.5 * GW.span_length)[0][:, 0]
        ref = fryba_midspan(p.time, veh.static_loads[0], v, GW)
        diffs.append(np.abs(w - ref).max() / np.abs(ref).max() / eps)
    assert diffs[0] <= 4.0  # first order in eps, with a modest constant
    assert abs(diffs[1] / diffs[0] - 1) <= 0.1  # linear: the error over eps is constant


def test_light_moving_mass_is_the_moving_force_plus_its_first_order_correction():
    # perturbation in the mass ratio eps = m / (m_b L): w = w0 + w1 + O(eps^2) relative, w0
    # the moving force m g (order eps^0 relative), w1 the beam's response to the extra moving
    # force -m u0''(t) at x = v t, u0'' = w0_tt + 2 v w0_xt + v^2 w0_xx along the path (the
    # inertia of the mass on the zeroth-order path: Fryba 1999, Ch. 7, the first approximation
    # of a moving mass). Both orders integrated here by DOP853 (decoupled linear modal ODEs,
    # rtol 1e-12): an independent route. Checks: the residual is second order, residual /
    # eps^2 constant to 5 % under halving (measured 3.89, 3.93, 3.94), and below 5 eps^2.
    v = 0.3 * GW.critical_speed
    L, nm = GW.span_length, GW.n_modes
    mL = GW.mass_per_length * L
    k = np.pi * np.arange(1, nm + 1) / L
    w, z = GW.modes.freq_rad, GW.modes.damping_ratio
    phim = np.sqrt(2) * np.sin(k * L / 2)

    def rhs(t, s):  # per unit moving mass: q0 ~ m, q1 ~ m^2
        q0, q0d, q1, q1d = s[:nm], s[nm:2 * nm], s[2 * nm:3 * nm], s[3 * nm:]
        phi = np.sqrt(2) * np.sin(k * v * t)
        dphi = np.sqrt(2) * k * np.cos(k * v * t)
        q0dd = -2 * z * w * q0d - w**2 * q0 - GRAVITY * phi / mL
        a0 = phi @ q0dd + 2 * v * (dphi @ q0d) - v * v * ((k**2 * phi) @ q0)
        q1dd = -2 * z * w * q1d - w**2 * q1 - phi * a0 / mL
        return np.concatenate([q0d, q0dd, q1d, q1dd])

    res = []
    for eps in (0.02, 0.01):
        m = eps * mL
        p = passage(RigidContactVehicle(m), GW, v)
        t = p.time[p.time <= L / v * (1 + 1e-12)]
        sol = solve_ivp(rhs, (0.0, t[-1]), np.zeros(4 * nm), method="DOP853", rtol=1e-12,
                        atol=1e-16, t_eval=t)
        w0 = (m * sol.y[:nm].T) @ phim
        w1 = (m * m * sol.y[2 * nm:3 * nm].T) @ phim
        wk = p.q[:t.size] @ phim
        res.append(np.abs(wk - w0 - w1).max() / np.abs(w0).max() / eps**2)
    assert res[0] <= 5.0 and res[1] <= 5.0
    assert abs(res[1] / res[0] - 1) <= 0.05


def test_support_instant_is_recorded_on_the_span_it_is_leaving():
    v = 0.3 * GW.critical_speed
    p = passage("biggs", GW, v)
    # the last record is the rear contact exactly on the exit support: deflection 0 and the
    # velocity along the leaving span's slope, v w'(L) (the entering span is at rest: 0)
    q = p.q[-1]
    dphi_L = GW.shapes(GW.span_length)[1][:, 0]
    assert p.u[-1, 0] == pytest.approx(0.0, abs=1e-12 * np.abs(p.u).max())
    assert p.yd[-1, 1] != 0.0
    parts = _rhs(contact.RIGID_LIBRARY["biggs"], GW, v)
    del parts
    # the leaving span's velocity: sum q' phi(L) + v sum q phi'(L), phi(L) = 0
    assert p.yd[-1, 1] == pytest.approx(v * (q @ dphi_L), rel=1e-12)
    # and continuous with the history before it (one step earlier, O(dt) away)
    assert abs(p.yd[-1, 1] - p.yd[-2, 1]) <= 0.05 * np.abs(p.yd[:, 1]).max()


def test_rigid_contact_bad_input():
    two = Guideway(span_type="two-span", span_length=25.0, bending_stiffness=7.16e9,
                   mass_per_length=1820.0, n_modes=4)
    with pytest.raises(ParameterError, match=r"^guideway=.*not yet"):
        passage("moving-mass", two, 50.0)
    with pytest.raises(ParameterError, match=r"^coupling="):
        passage("moving-mass", GW, 50.0, coupling="staggered")
    with pytest.raises(ParameterError, match=r"^vehicle="):
        passage("moving-mas", GW, 50.0)
    with pytest.raises(ParameterError, match=r"^contact_mass="):
        RigidContactVehicle(0.0)
    with pytest.raises(ParameterError, match=r"^stiffness="):
        RigidContactVehicle(1.0, body_mass=10.0)
    with pytest.raises(ParameterError, match=r"^offsets="):
        RigidContactVehicle(1.0, offsets=(0.0, 0.0))
