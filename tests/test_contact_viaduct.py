"""Rigid-contact vehicles over a viaduct as built (``maglevsim.runs.contact``, issue 11).

Each test names its independent reference and why its tolerance is what it is.

* **One unit = ``contact.passage``**: the single-passage driver with the per-slot kernel over
  a one-unit viaduct against the one-unit path of ``contact.passage`` (same step, same
  positions): equal to round-off (the per-row curvature ``phi''`` is evaluated in a different
  order of operations than the sine modes' ``-(lam/L)^2 phi``).
* **DOP853** of the mass-matrix form written here (``_reference``), with each unit's modes:
  shapes and slopes from ``Guideway.shapes``, curvatures from ``bridge.beam.shape_derivatives``
  (closed forms independent of the kernel's), integrated piece by piece between the support
  crossings (no kink inside a DOP853 step), rtol 1e-11.
* **Light moving mass -> moving force**, linearly in the mass ratio, on a two-span unit (the
  moving force by DOP853 of its decoupled modal equations).
* **Constant-speed profiles** = the constant-speed run, bit for bit.
* **Energy balance** with all damping zero and a braking profile, including the propulsion
  work (as ``test_passage.py::test_energy_balance_undamped_with_propulsion_work``).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import maglevsim as ms
from maglevsim.bridge.beam import shape_derivatives
from maglevsim.errors import ParameterError
from maglevsim.model.contact import RigidContactVehicle
from maglevsim.model.guideway import Guideway
from maglevsim.model.vehicle import GRAVITY
from maglevsim.model.viaduct import SpeedProfile, Viaduct
from maglevsim.runs import contact as contact
from maglevsim.runs.contact import RigidCase, passage_step, simulate_passage

EPS = np.finfo(float).eps
GW = Guideway(span_length=25.0, bending_stiffness=7.16e9, mass_per_length=1820.0, n_modes=6,
              damping_ratio=0.03)
G30 = Guideway(span_length=30.0, bending_stiffness=1.1e10, mass_per_length=2100.0, n_modes=4,
               damping_ratio=0.02)
TWO = Guideway(span_length=20.0, bending_stiffness=6.0e9, mass_per_length=1900.0,
               span_type="two-span", n_modes=6, damping_ratio=0.025)


# ------------------------------------------------------------------ one unit: contact.passage
@pytest.mark.parametrize("veh, n_units", [(contact.RIGID_LIBRARY["biggs"], 1),
                                          (RigidContactVehicle(20000.0, offsets=(0.0, 12.5)),
                                           2)])
def test_one_unit_viaduct_is_contact_passage_to_round_off(veh, n_units):
    """Reference: :func:`contact.passage` (one unit from rest, the front contact at x = 0 at
    t = 0), the same step (the moving force's) and positions. The samples of the viaduct run
    (step starts) are those of ``contact.passage`` but its last (the exit instant, recorded
    there on the leaving span). ``contact.passage`` runs on the series of identical units: a
    front contact that has left the unit loads the next one, at rest; for a train of two
    contacts the viaduct therefore has that second unit too (compared while the rear contact
    is on the first). Tolerance 1e-13 of each quantity's scale: a few hundred round-offs,
    the curvature being evaluated per row (``-amp k^2 sin``) instead of as ``-k^2 phi``,
    over ~600-900 steps (measured ~3e-16)."""
    v = 0.3 * GW.critical_speed
    ref = contact.passage(veh, GW, v)
    res = simulate_passage(veh, Viaduct((GW,) * n_units), v)
    n = ref.time.size - 1
    assert res.time.size >= n and res.dt[0] == ref.dt
    if n_units == 1:
        assert res.time.size == n
    np.testing.assert_allclose(res.time[:n], ref.time[:n], rtol=1e-13, atol=0)
    u = res.units[0]
    for got, want in ((res.magnet_force, ref.force[:n].T), (res.displacement, ref.y[:n].T),
                      (res.velocity, ref.yd[:n].T), (res.acceleration, ref.ydd[:n].T),
                      (res.guideway_input, ref.u[:n].T), (u.unit_modal, ref.q[:n].T)):
        got = got[:, :n]
        assert np.abs(got - want).max() <= 1e-13 * np.abs(want).max()
    assert isinstance(res.case, RigidCase) and res.case.vehicle is veh


def test_the_step_is_the_moving_force_s():
    """Reference: ``contact.moving_force_step`` (the step ``simulate`` takes for the library's
    moving force): the constraint adds no stiffness, the massless contact included."""
    via = Viaduct((GW, G30, TWO))
    v = 60.0
    want = min(contact.moving_force_step(g, v)[0] for g in via.units)
    for name in contact.RIGID_LIBRARY:
        assert passage_step(contact.RIGID_LIBRARY[name], via, v) == want


def test_kernel_curvatures_per_row_are_the_beam_s_closed_forms():
    """Reference: ``bridge.beam.shape_derivatives(order=2)`` (closed forms written apart from
    the kernel's) at three stage positions of two contacts on a single span and a two-span
    unit, both spans of the latter: agreement to 1e-12 of the largest curvature (round-off of
    a few operations on exp/sin)."""
    from maglevsim.solver import rk4
    from maglevsim.solver.model import viaduct_guideway_model

    via = Viaduct((GW, TWO))
    gm = viaduct_guideway_model(via.units, via.bounds, 2)
    offs = np.array([0.0, 17.3])
    nm = gm.s_lam.shape[1]
    for front in (20.0, 33.7, 49.1, 62.9):
        xs = front + np.array([0.0, 0.05, 0.1])
        SL = np.full(2, -1, dtype=np.int64)
        ROW = np.zeros((3, 2), dtype=np.int64)
        TAB, DTAB, DD = (np.zeros((6, nm)) for _ in range(3))
        rk4._shapes_viaduct(xs, offs, gm.bounds, 2, gm.s_span, gm.s_kind, gm.s_lam, gm.s_amp,
                            gm.s_slam, SL, ROW, TAB, DTAB, gm.s_tn, gm.s_tx, gm.s_tc)
        rk4._rigid_curv_viaduct(xs, offs, gm.bounds, 2, gm.s_span, gm.s_kind, gm.s_lam,
                                gm.s_amp, gm.s_slam, SL, ROW, DD)
        for m in range(2):
            u = int(np.searchsorted(via.bounds, xs[1] - offs[m], side="right") - 1)
            assert SL[m] == u
            g = via.units[u]
            for p in range(3):
                ref = shape_derivatives(g, xs[p] - offs[m] - via.bounds[u], 2)[:, 0]
                got = DD[ROW[p, m], :g.n_modes]
                assert np.abs(got - ref).max() <= 1e-12 * np.abs(ref).max(), (front, m, p)


# ------------------------------------------------------------------ DOP853 reference
def _reference(veh: RigidContactVehicle, via: Viaduct, v: float, t_end: float):
    """DOP853 of the mass-matrix form for one contact of mass m (and its body, if any) at
    ``x = v t`` over the viaduct's units (Fryba 1999, Ch. 7-8)::

        (I + (m / (m_u L_u)) phi phi^T) q_u'' = Q_u + (1/(m_u L_u)) phi (G - m c),
        c = 2 v phi'.q_u' + v^2 phi''.q_u,   F = G - m (phi.q_u'' + c)

    for the unit u under the contact (``Q = -2 zeta w q' - w^2 q``; the others free), ``G``
    the body's spring-damper force on the contact plus ``-m g``. Returns (sol per piece, the
    piece's unit, the pieces' end times) and ``parts(t, s, u) -> (ds, F)``."""
    assert veh.n_contacts == 1
    bounds = via.bounds
    nb = 1 if veh.has_body else 0
    sizes = [g.n_modes for g in via.units]
    off = np.concatenate([[0], np.cumsum(sizes)])
    nq = int(off[-1])
    mc = veh.contact_mass

    def parts(t, s, u):
        ys, vs = s[:nb], s[nb:2 * nb]
        q, qd = s[2 * nb:2 * nb + nq], s[2 * nb + nq:]
        qdd = np.zeros(nq)
        for k, g in enumerate(via.units):
            md = g.modes
            sl = slice(off[k], off[k + 1])
            qdd[sl] = -2 * md.damping_ratio * md.freq_rad * qd[sl] - md.freq_rad**2 * q[sl]
        G = -mc * GRAVITY
        uu = ud = 0.0
        if u >= 0:
            g = via.units[u]
            sl = slice(off[u], off[u + 1])
            xi = v * t - bounds[u]
            phi, dphi = (a[:, 0] for a in g.shapes(xi))
            ddphi = shape_derivatives(g, xi, 2)[:, 0]
            uu = phi @ q[sl]
            ud = phi @ qd[sl] + v * (dphi @ q[sl])
        accs = np.zeros(nb)
        if nb:
            fs = veh.stiffness * (ys[0] - uu) + veh.damping * (vs[0] - ud)
            G = G + fs
            accs[0] = -fs / veh.body_mass - GRAVITY
        F = G
        if u >= 0:
            mL = g.mass_per_length * g.span_length
            c = 2 * v * (dphi @ qd[sl]) + v * v * (ddphi @ q[sl])
            M = np.eye(g.n_modes) + (mc / mL) * np.outer(phi, phi)
            qdd[sl] = np.linalg.solve(M, qdd[sl] + phi * (G - mc * c) / mL)
            F = G - mc * (phi @ qdd[sl] + c)
        return np.concatenate([vs, accs, qd, qdd]), F

    s = np.concatenate([veh.static_state()[:nb], np.zeros(nb), np.zeros(2 * nq)])
    ends = [b / v for b in bounds[1:]]
    ends = [e for e in ends if e < t_end] + [t_end]
    sols, t0 = [], 0.0
    for t1 in ends:
        u = int(np.searchsorted(bounds, v * 0.5 * (t0 + t1), side="right") - 1)
        u = u if u < via.n_units else -1
        sol = solve_ivp(lambda t, z, u=u: parts(t, z, u)[0], (t0, t1), s, method="DOP853",
                        rtol=1e-11, atol=1e-14, dense_output=True)
        sols.append((t0, t1, u, sol))
        s, t0 = sol.y[:, -1], t1
    return sols, parts, off, nb


@pytest.mark.parametrize("units", [(GW, G30), (TWO,)], ids=["two-single-spans", "two-span"])
@pytest.mark.parametrize("name", ["moving-mass", "biggs"])
def test_moving_mass_over_a_viaduct_matches_dop853(units, name):
    """Reference: :func:`_reference` (DOP853, rtol 1e-11). The contact force and every unit's
    modal coordinates at the kernel's samples, while the contact is on the viaduct (samples
    at a support crossing left out: the force jumps there). RK4's error at the automatic
    step (the moving force's: 200 steps per unit crossing here) is below 1e-4 of the force's
    scale and 1e-5 of the modal coordinates' (measured up to 4.7e-5 and 1.3e-6: the
    contact force carries the highest modes' accelerations), and falls by >= 10x when dt is
    halved (fourth order: 16; measured 15.9-16.1; the reference's own error, rtol 1e-11, is
    far below)."""
    veh = contact.RIGID_LIBRARY[name]
    via = Viaduct(units)
    v = 0.35 * min(g.critical_speed for g in units)
    t_end = via.length / v
    sols, parts, off, nb = _reference(veh, via, v, t_end)
    errs = []
    for half in (False, True):
        kw = {"dt": errs[0][2] / 2} if half else {}
        res = simulate_passage(veh, via, v, **kw)
        t = res.time
        keep = t < t_end * (1 - 1e-9)
        for _, t1, _, _ in sols:
            keep &= np.abs(t - t1) > 1e-9 * t_end
        keep[0] = False
        ef, eq, sf, sq = 0.0, 0.0, 0.0, 0.0
        for ti, f in zip(t[keep], res.magnet_force[0, keep], strict=True):
            t0, t1, u, sol = next(p for p in sols if p[0] <= ti < p[1])
            f_ref = parts(ti, sol.sol(ti), u)[1]
            ef, sf = max(ef, abs(f - f_ref)), max(sf, abs(f_ref))
        for k, un in enumerate(res.units):
            on = un.unit_time < min(un.released_at, t_end * (1 - 1e-9))
            for ti, q in zip(un.unit_time[on], un.unit_modal[:, on].T, strict=True):
                sol = next(p for p in sols if p[0] <= ti < p[1])[3]
                q_ref = sol.sol(ti)[2 * nb + off[k]:2 * nb + off[k + 1]]
                eq, sq = max(eq, np.abs(q - q_ref).max()), max(sq, np.abs(q_ref).max())
        errs.append((ef / sf, eq / sq, res.dt[0]))
    (f1, q1, _), (f2, q2, _) = errs
    assert f1 < 1e-4 and q1 < 1e-5, errs
    assert f1 / f2 > 10 and q1 / q2 > 10, errs


def test_light_moving_mass_tends_to_the_moving_force_linearly_on_a_two_span_unit():
    """Reference: the moving force ``-m g`` over the two-span unit, DOP853 of its decoupled
    modal equations ``q'' = Q + (1/(m L)) phi(v t) F`` (rtol 1e-12). A moving mass of eps
    times the unit's modal mass differs from it by O(eps) relative (the mass's inertia): the
    difference over eps, c1 + O(eps), is below 2 (measured 1.046) and changes by less than
    1 % when eps is halved (first order: the O(eps) part is ~1e-3 relative here; measured
    0.03 %)."""
    g = TWO
    v = 0.3 * g.critical_speed
    mL = g.mass_per_length * g.span_length
    md = g.modes
    T = g.unit_length / v

    def rhs(t, s, F):
        n = g.n_modes
        q, qd = s[:n], s[n:]
        phi = g.shapes(v * t)[0][:, 0]
        return np.concatenate([qd, -2 * md.damping_ratio * md.freq_rad * qd
                               - md.freq_rad**2 * q + phi * F / mL])

    phim = g.shapes(np.array([0.5, 1.5]) * g.span_length)[0]  # both midspans
    ratios = []
    for eps in (1e-3, 5e-4):
        veh = RigidContactVehicle(eps * mL)
        res = simulate_passage(veh, Viaduct((g,)), v)
        un = res.units[0]
        on = un.unit_time < T * (1 - 1e-9)
        t = un.unit_time[on]
        sol = solve_ivp(rhs, (0.0, T), np.zeros(2 * g.n_modes), method="DOP853", rtol=1e-12,
                        atol=1e-16, t_eval=t, args=(float(veh.static_loads[0]),))
        w = phim.T @ un.unit_modal[:, on]
        w_ref = phim.T @ sol.y[:g.n_modes]
        ratios.append(np.abs(w - w_ref).max() / np.abs(w_ref).max() / eps)
    assert ratios[0] <= 2.0, ratios
    assert abs(ratios[1] / ratios[0] - 1) <= 0.01, ratios


# ------------------------------------------------------------------ speed profiles
def test_constant_profiles_are_the_constant_speed_run_bit_for_bit():
    """Reference: the run at ``speed=v``: a profile whose speed does not vary takes the
    constant-speed path exactly."""
    via = Viaduct((GW, TWO, G30), approach=7.0, exit=3.0)
    veh = contact.RIGID_LIBRARY["biggs"]
    base = simulate_passage(veh, via, 70.0)
    for prof in (SpeedProfile.constant(70.0), SpeedProfile.accelerating(70.0, 0.0),
                 SpeedProfile.table(t=[0.0, 1.0], v=[70.0, 70.0])):
        res = simulate_passage(veh, via, profile=prof)
        for key in ("time", "displacement", "velocity", "acceleration", "magnet_force"):
            assert np.array_equal(getattr(res, key), getattr(base, key)), key
        for a, b in zip(res.units, base.units, strict=True):
            assert np.array_equal(a.unit_modal, b.unit_modal)


def _energy_balance(res):
    """Vertical energy E (J) of vehicle and units at the samples, the work W (J) of the power
    ``-sum_m F_m v w'(x_m)`` (the propulsion's share in the vertical motion, as in
    ``test_passage.py``; trapezoid over each step with the slope of the step's unit) and the
    energy the constraint takes at each support crossing of a contact with mass: its velocity
    jumps from the leaving span's ``v w'(x-)`` to the entering span's ``v w'(x+)``
    (``0.5 m_c (u'_+^2 - u'_-^2)``: the kink's impulse is not modelled, as documented).
    Returns (E - E0 - W - jumps, the energy exchanged)."""
    veh = res.case.vehicle
    nb = veh.n_contacts if veh.has_body else 0
    y, yd = res.displacement, res.velocity
    yc, vc = y[nb:], yd[nb:]
    E = (0.5 * veh.contact_mass * (vc**2).sum(0) + veh.contact_mass * GRAVITY * yc.sum(0))
    if nb:
        E = E + (0.5 * veh.body_mass * (yd[:nb]**2).sum(0) + veh.body_mass * GRAVITY
                 * y[:nb].sum(0) + 0.5 * veh.stiffness * ((y[:nb] - yc)**2).sum(0))
    t, x, v, F = res.time, res.position, res.speed, res.magnet_force
    mid = 0.5 * (x[1:] + x[:-1])
    p0, p1 = np.zeros(t.size - 1), np.zeros(t.size - 1)
    jumps = np.zeros(t.size)
    for un in res.units:
        g = un.guideway
        k = np.minimum(np.searchsorted(un.unit_time, t), un.unit_time.size - 1)
        here = un.unit_time[k] == t
        after = t >= un.released_at
        md = g.modes
        q, qd = un.unit_modal[:, k], un.unit_modal_velocity[:, k]
        e_u = 0.5 * g.mass_per_length * g.span_length * ((qd**2).sum(0)
                                                         + ((md.freq_rad[:, None] * q)**2).sum(0))
        j = np.searchsorted(un.unit_time, un.released_at)
        e_rel = 0.5 * g.mass_per_length * g.span_length * (
            (un.unit_modal_velocity[:, j]**2).sum() + ((md.freq_rad * un.unit_modal[:, j])**2)
            .sum())
        E = E + np.where(after, e_rel, np.where(here, e_u, 0.0))
        for m, d in enumerate(veh.magnet_offsets):
            xm = mid - d - un.start
            on = (xm >= 0) & (xm < g.unit_length)
            i = np.flatnonzero(on)
            if not i.size:
                continue
            for ends, arr in ((i, p0), (i + 1, p1)):
                assert np.all(here[ends])
                slope = (g.shapes(x[ends] - d - un.start)[1] * q[:, ends]).sum(0)
                arr[i] += -F[m, ends] * v[ends] * slope
            # leaving this unit at its end (phi = phi'' = 0 there): the contact's velocity and
            # acceleration on the leaving span, u'_- = v w'(L_u), u''_- = (2 v q' + a q).phi',
            # so its force F_- = F_+ + m_c (u''_+ - u''_-) (the sample holds the entering
            # span's: the step that ends there takes F_- in its trapezoid)
            out = i[-1] + 1
            if out < t.size and abs(x[out] - d - un.start - g.unit_length) < 1e-9:
                dL = g.shapes(g.unit_length)[1][:, 0]
                j = np.searchsorted(un.unit_time, t[out])
                qo, qdo = un.unit_modal[:, j], un.unit_modal_velocity[:, j]
                u_minus = v[out] * (dL @ qo)
                a_minus = dL @ (2 * v[out] * qdo + res.accel[out - 1] * qo)
                f_minus = F[m, out] + veh.contact_mass * (res.acceleration[nb + m, out]
                                                          - a_minus)
                p1[out - 1] += -(f_minus - F[m, out]) * v[out] * (dL @ qo)
                jumps[out] += 0.5 * veh.contact_mass * (vc[m, out]**2 - u_minus**2)
    W = np.concatenate([[0.0], np.cumsum(0.5 * (p0 + p1) * np.diff(t))])
    scale = np.sum(0.5 * np.abs(p0 + p1) * np.diff(t))
    return (E - E[0]) - W - np.cumsum(jumps), scale


@pytest.mark.parametrize("name", ["sprung-mass", "biggs", "moving-mass"])
def test_energy_balance_undamped_braking_with_propulsion_work(name):
    """Reference: conservation of energy with all damping zero (units and suspension), the
    train braking from 90 m/s at 30 m/s^2 over a single span, a two-span unit and another
    single span. The work integral is the trapezoidal rule over the samples (second order),
    so the imbalance is bounded by 2e-5 of the energy exchanged at the chosen step (measured
    0.4-3.4e-6) and falls by >= 3x when dt is halved (4 for second order; measured 3.9-4.0);
    the kink energy at
    the crossings of a contact with mass is accounted for (:func:`_energy_balance`)."""
    veh = dataclasses.replace(contact.RIGID_LIBRARY[name], damping=0.0)
    via = Viaduct(tuple(dataclasses.replace(g, damping_ratio=0.0) for g in (GW, TWO, G30)),
                  approach=2.0, exit=2.0)
    prof = SpeedProfile.accelerating(90.0, -30.0)
    out = []
    for f in (1.0, 0.5):
        kw = {} if f == 1.0 else {"dt": out[0][1] * f}
        res = simulate_passage(veh, via, profile=prof, **kw)
        resid, scale = _energy_balance(res)
        out.append((np.abs(resid).max() / scale, res.dt[0]))
    assert out[0][0] < 2e-5, out
    assert out[0][0] / out[1][0] > 3.0, out


# ------------------------------------------------------------------ results and bad input
def test_result_fields_mean_what_the_cai_chen_passage_s_do():
    """Reference: the constraint itself. The contact's recorded displacement is the guideway
    input under it and the moving mass's force is ``-m (g + u'')`` at every step (to 64
    round-offs of the force); the units include their free vibration after release."""
    veh = contact.RIGID_LIBRARY["moving-mass"]
    res = simulate_passage(veh, Viaduct((GW, TWO), exit=5.0), 50.0)
    assert res.dof_labels == ("contact1",)
    np.testing.assert_array_equal(res.displacement[0], res.guideway_input[0])
    f, a = res.magnet_force[0], res.acceleration[0]
    assert np.abs(f + veh.contact_mass * (GRAVITY + a)).max() <= 64 * EPS * np.abs(f).max()
    for un in res.units:
        assert un.unit_time[-1] > un.released_at
    np.testing.assert_array_equal(res.case.vehicle.magnet_offsets, [0.0])
    assert "[rigid_vehicle]" in res.case.to_toml()
    s = res.summary()
    assert s["units"] == 2 and s["max_deflection"] > 0


@pytest.mark.parametrize("call, name, words", [
    (lambda: simulate_passage("moving-mas", Viaduct((GW,)), 50.0), "vehicle", "moving-mass"),
    (lambda: simulate_passage("biggs", GW, 50.0), "viaduct", "Viaduct"),
    (lambda: simulate_passage("biggs", Viaduct((GW,)), 50.0, coupling="staggered"),
     "coupling", "'coupled'"),
    (lambda: simulate_passage("biggs", Viaduct((GW,))), "speed", "exactly one"),
    (lambda: simulate_passage("biggs", Viaduct((GW,)), -3.0), "speed", "> 0"),
    (lambda: simulate_passage("biggs", Viaduct((GW,)), 50.0,
                              solver=ms.SolverSettings(convective=False)), "convective", "true"),
    (lambda: simulate_passage("biggs", Viaduct((GW,)), 50.0, dt=1.0), "dt", "stability"),
    (lambda: simulate_passage("biggs", Viaduct((GW,)), profile=SpeedProfile.accelerating(
        10.0, -5.0)), "accel", "before the front magnet reaches"),
    (lambda: simulate_passage("biggs", Viaduct((GW,)), 50.0,
                              solver=ms.SolverSettings(max_steps=10)), "max_steps", ">="),
])
def test_bad_input_one_line_naming_the_parameter(call, name, words):
    with pytest.raises(ParameterError) as info:
        call()
    msg = str(info.value)
    assert info.value.name == name and words in msg and "\n" not in msg, msg


def test_user_modal_data_units_are_refused_naming_the_unit():
    from maglevsim.model.modal_data import modal_guideway
    from maglevsim.runs.contact import _check_units

    x = np.linspace(0.0, 25.0, 41)
    mg = modal_guideway(x, np.sqrt(2) * np.sin(np.pi * x / 25.0)[None, :], [4.0],
                        span_length=25.0, mass_per_length=1820.0)

    class _Via:  # Viaduct refuses modal data itself today; the rigid path names the unit too
        units = (GW, mg)

    with pytest.raises(ParameterError) as info:
        _check_units(_Via())  # type: ignore[arg-type]
    assert info.value.name == "units[1]" and "not yet" in str(info.value)


# ------------------------------------------------------------------ CLI
SMALL = """preset = "cai-chen"

[preset_options]
n_cars = 1
n_magnets = 2

[guideway]
n_modes = 3

[passage]
approach = 2.0
exit = 2.0

[[passage.units]]
count = 1

[[passage.units]]
span_type = "two-span"
span_length = 20.0
"""


def _cli(args):
    from click.testing import CliRunner

    from maglevsim.cli import cli

    return CliRunner().invoke(cli, [str(a) for a in args])


def _small_case(tmp_path):
    from maglevsim.config.case import load_case
    from maglevsim.config.passage import passage_from_dict

    path = tmp_path / "small.toml"
    path.write_text(SMALL)
    import tomllib

    case = load_case(path)
    viaduct, _ = passage_from_dict(tomllib.loads(SMALL)["passage"], case.guideway)
    return path, case, viaduct


def test_cli_run_rigid_vehicle_passage_prints_and_writes(tmp_path):
    """Reference: the Python API on the same viaduct (``passage_from_dict`` of the file):
    the printed JSON numbers are the API's, exactly (same computation); the files are
    written and the netCDF file records the rigid vehicle."""
    import json

    import xarray as xr

    path, _, viaduct = _small_case(tmp_path)
    out = tmp_path / "out"
    res = _cli(["run", path, "--vehicle", "moving-mass", "--passage", "--speed", "60",
                "--out", out, "--json"])
    assert res.exit_code == 0, res.output
    doc = json.loads(res.output)
    ref = simulate_passage("moving-mass", viaduct, 60.0)
    assert doc["summary"]["max_deflection"] == ref.summary()["max_deflection"]
    assert [r["max_deflection"] for r in doc["units"]] == [r["max_deflection"]
                                                           for r in ref.peaks()]
    for name in ("summary.json", "peaks.csv", "histories.csv", "passage.nc"):
        assert (out / name).is_file(), name
    assert "contact1_acc_m_s2" in (out / "histories.csv").read_text().splitlines()[0]
    with xr.open_dataset(out / "passage.nc") as ds:
        assert "[rigid_vehicle]" in ds.attrs["case"]
        np.testing.assert_array_equal(ds["magnet_force"].values, ref.magnet_force)
    table = _cli(["run", path, "--vehicle", "biggs", "--passage", "--speed", "60"])
    assert table.exit_code == 0 and "1 rigid contact" in table.output, table.output


def test_cli_run_spring_library_vehicle_passage_is_the_api_s(tmp_path):
    """Reference: ``simulate_passage`` of the case with the library's moving force, with its
    ``uncoupled`` scheme: the same numbers."""
    import json

    from maglevsim.model import vehicles
    from maglevsim.runs.passage import simulate_passage as passage_api

    path, case, viaduct = _small_case(tmp_path)
    res = _cli(["run", path, "--vehicle", "moving-force", "--passage", "--speed", "60",
                "--json"])
    assert res.exit_code == 0, res.output
    lib = vehicles.get("moving-force")
    ref = passage_api(vehicles.with_vehicle(case, lib), viaduct, 60.0, coupling=lib.coupling)
    doc = json.loads(res.output)
    assert doc["summary"]["coupling"] == "uncoupled"
    assert doc["summary"]["max_deflection"] == ref.summary()["max_deflection"]


@pytest.mark.parametrize("args, start", [
    (["--vehicle", "biggs", "--passage", "--speed", "60", "--coupling", "staggered"],
     "error: --coupling='staggered'"),
    (["--vehicle", "biggs", "--passage", "--speed", "60", "--cars", "2"], "error: --cars=2"),
    (["--vehicle", "moving-mas", "--passage", "--speed", "60"], "error: --vehicle='moving-mas'"),
    (["--vehicle", "biggs", "--passage", "--speed", "60", "--dt", "1"], "error: --dt=1.0"),
    (["--vehicle", "biggs", "--passage"], "error: --speed"),
])
def test_cli_rigid_passage_bad_input_is_one_error_line(tmp_path, args, start):
    path, _, _ = _small_case(tmp_path)
    res = _cli(["run", path, *args])
    assert res.exit_code == 2
    lines = res.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(start), res.output


def test_cli_steady_state_of_a_rigid_vehicle_is_refused_naming_passage():
    res = _cli(["run", "--preset", "cai-chen", "--vehicle", "sprung-mass", "--speed", "100"])
    assert res.exit_code == 2
    lines = res.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: --vehicle='sprung-mass'")
    assert "not yet" in lines[0] and "--passage" in lines[0]


def test_cli_presets_lists_the_rigid_vehicles_with_passage():
    res = _cli(["presets"])
    assert res.exit_code == 0
    for name in contact.RIGID_LIBRARY:
        line = next(ln for ln in res.output.splitlines() if ln.startswith(name + " "))
        assert "--passage" in line, line
