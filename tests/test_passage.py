"""Single passages over a viaduct as built, and variable speed (issue 11).

Each test names its independent reference and why its tolerance is what it is.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import maglevsim as ms
from maglevsim.errors import ParameterError
from maglevsim.model.guideway import Guideway
from maglevsim.model.viaduct import SpeedProfile, Viaduct
from maglevsim.runs.passage import simulate_passage


def _with_solver(case, **kw):
    return dataclasses.replace(case, solver=dataclasses.replace(case.solver, **kw))


# ------------------------------------------------------------------ identical units -> steady
def test_identical_units_tend_to_the_steady_state():
    """Reference: ``simulate``'s steady state (tolerance 1e-9, far below what is checked).

    A long viaduct of identical units is what the steady state stands for: the single
    passage's per-unit peak tends to it unit by unit, as the vehicle's transient from the
    rigid approach decays. With the secondary damping 5x Table 1's (so that the transient
    decays within the test's 48 units; the corrected preset) the largest deviation of each
    block of 6 units must fall by at least 2x from block to block (measured 3.5-8x: the
    slowest vehicle mode's decay) and reach 1e-6 relative in the last block (measured 2.7e-7).
    """
    case = ms.presets.cai_chen_corrected(n_modes=3)
    case = case.with_vehicle(secondary_damping=5 * case.vehicle.secondary_damping)
    case = _with_solver(case, steady_tol=1e-9, max_units=400)
    v = 100.0
    steady = ms.simulate(case, speed=v)
    assert steady.steady_state
    res = simulate_passage(case, Viaduct.series(case.guideway, 48), speed=v)
    peaks = np.array([u.max_deflection[0] for u in res.units])
    dev = np.abs(peaks / steady.max_deflection[0] - 1.0).reshape(8, 6).max(axis=1)
    assert np.all(dev[1:] < dev[:-1] / 2.0), dev
    assert dev[-1] < 1e-6


# ------------------------------------------------------------------ moving force (Fryba)
def _moving_force_modal(P, g, v, t):
    """Closed-form modal coordinates of a constant force P (N, upward positive) crossing a
    simply supported span at speed v from t = 0, then its free vibration (Fryba 1972, ch. 1,
    the modal series of Eq. 1.23 with damping): per mode, the response of a damped oscillator
    to ``(P / (m L)) sqrt(2) sin(Omega t)`` from rest, Omega = n pi v / L, then free."""
    L, md = g.span_length, g.modes
    out = np.zeros((md.lam.size, t.size))
    T = L / v
    for n, (lam, w, z) in enumerate(zip(md.lam, md.freq_rad, md.damping_ratio, strict=True)):
        A = P * np.sqrt(2.0) / (g.mass_per_length * L)
        Om = lam * v / L
        wd = w * np.sqrt(1 - z * z)
        den = (w * w - Om * Om) ** 2 + (2 * z * w * Om) ** 2
        C = A * (w * w - Om * Om) / den
        D = -A * 2 * z * w * Om / den
        E = -D
        G = (z * w * E - C * Om) / wd

        def q(tt, C=C, D=D, E=E, G=G, Om=Om, wd=wd, w=w, z=z):
            return (C * np.sin(Om * tt) + D * np.cos(Om * tt)
                    + np.exp(-z * w * tt) * (E * np.cos(wd * tt) + G * np.sin(wd * tt)))

        def qd(tt, C=C, D=D, E=E, G=G, Om=Om, wd=wd, w=w, z=z):
            env = np.exp(-z * w * tt)
            return (C * Om * np.cos(Om * tt) - D * Om * np.sin(Om * tt)
                    + env * (-z * w * (E * np.cos(wd * tt) + G * np.sin(wd * tt))
                             - E * wd * np.sin(wd * tt) + G * wd * np.cos(wd * tt)))

        on = t <= T
        out[n, on] = q(t[on])
        q0, v0 = q(T), qd(T)
        s = t[~on] - T
        b = (v0 + z * w * q0) / wd
        out[n, ~on] = np.exp(-z * w * s) * (q0 * np.cos(wd * s) + b * np.sin(wd * s))
    return out


def test_moving_force_against_the_closed_form():
    """Reference: Fryba's modal series of a moving constant force over a simply supported
    span, during the passage and in the free vibration after it (closed form per mode, same
    modes). Uncoupled scheme: the guideway sees the static magnet load. The only error is
    RK4's: 1e-6 of the peak at the chosen step, and fourth order (halving dt divides the
    error by >= 10; 16 in the limit)."""
    case = ms.presets.cai_chen(n_modes=4)
    g = case.guideway
    P = float(case.vehicle.static_magnet_forces()[0])
    v = 0.4 * g.critical_speed
    errs = []
    for dt in (None, "half"):
        kw = {} if dt is None else {"dt": errs[0][1] / 2}
        res = simulate_passage(case, Viaduct((g,), exit=10.0), speed=v, coupling="uncoupled",
                               **kw)
        u = res.units[0]
        ref = _moving_force_modal(P, g, v, u.unit_time - u.unit_time[0])
        w = u.deflection(0.5)[0]
        w_ref = g.deflection(ref, 0.5 * g.span_length)[0]
        errs.append((np.abs(w - w_ref).max() / np.abs(w_ref).max(), res.dt[0]))
        assert u.unit_time[0] == 0.0 and u.released_at == pytest.approx(g.span_length / v)
        # the free vibration is included: at least one fundamental period after the release
        assert u.unit_time[-1] > u.released_at + 0.99 * 2 * np.pi / g.modes.freq_rad[0]
    assert errs[0][0] < 1e-6
    assert errs[0][0] / errs[1][0] > 10.0


# ------------------------------------------------------------------ speed profiles
def test_constant_profiles_are_the_constant_speed_run_bit_for_bit():
    """Reference: the run at ``speed=v``. A profile whose speed does not vary (constant, zero
    acceleration, a table of equal speeds) must take the constant-speed path exactly."""
    case = ms.presets.cai_chen(2, 2, n_modes=3)
    g2 = Guideway(30.0, 9e9, 2000.0, span_type="two-span", n_modes=4)
    via = Viaduct((case.guideway, g2, case.guideway), approach=12.0, exit=3.0)
    base = simulate_passage(case, via, speed=90.0)
    for prof in (SpeedProfile.constant(90.0), SpeedProfile.accelerating(90.0, 0.0),
                 SpeedProfile.table(t=[0.0, 1.0], v=[90.0, 90.0]),
                 SpeedProfile.table(x=[-5.0, 50.0], v=[90.0, 90.0])):
        res = simulate_passage(case, via, profile=prof)
        assert np.array_equal(res.displacement, base.displacement)
        assert np.array_equal(res.magnet_force, base.magnet_force)
        for a, b in zip(res.units, base.units, strict=True):
            assert np.array_equal(a.unit_modal, b.unit_modal)


@pytest.mark.parametrize("prof", [SpeedProfile.constant(1.0),
                                  SpeedProfile.accelerating(0.5, 0.05),
                                  SpeedProfile.table(t=[0.0, 10.0, 30.0], v=[0.5, 1.5, 1.0]),
                                  SpeedProfile.table(x=[0.0, 25.0], v=[1.5, 0.6])])
def test_static_limit_any_profile(prof):
    """Reference: the static midspan deflection under the vehicle's weight by the same modal
    series (``Guideway.static_deflection``). At v <= 2 m/s, v / v_c <= 0.008: the dynamic
    excess of a moving load is O(v / v_c) (Fryba), so 2e-3 (a quarter of it; measured 1-2e-4)
    bounds it whatever the profile."""
    case = ms.presets.cai_chen(n_modes=3)
    g = case.guideway
    ref = abs(g.static_deflection(0.5 * g.span_length, 0.5 * g.span_length,
                                  -case.vehicle.weight)[0])
    res = simulate_passage(case, Viaduct((g,), approach=5.0, exit=5.0), profile=prof)
    assert res.units[0].max_deflection[0] == pytest.approx(ref, rel=2e-3)


def _energy_terms(res):
    """Vertical energy E(t) (J) of vehicle + units at the recorded samples, and the work W(t)
    (J) of the power ``P = -sum_m F_m v w'(x_m)`` the propulsion puts into it, by the
    trapezoidal rule over each step with w' of the unit the magnet is on over that step (the
    unit of the step's midpoint, as the kernel takes it: P jumps at a support)."""
    veh = res.case.vehicle
    M, _, K = veh.matrices()
    G = veh.gravity_load()
    y, yd, u = res.displacement, res.velocity, res.guideway_input
    kp = veh.primary_stiffness
    yp = y[veh.magnet_dof]
    E = (0.5 * np.einsum("it,ij,jt->t", yd, M, yd) + 0.5 * np.einsum("it,ij,jt->t", y, K, y)
         - G @ y - kp * (yp * u).sum(axis=0) + 0.5 * kp * (u * u).sum(axis=0))
    t, x, v, F = res.time, res.position, res.speed, res.magnet_force
    mid = 0.5 * (x[1:] + x[:-1])
    p_start = np.zeros(t.size - 1)
    p_end = np.zeros(t.size - 1)
    for un in res.units:
        g = un.guideway
        k = np.minimum(np.searchsorted(un.unit_time, t), un.unit_time.size - 1)
        here = un.unit_time[k] == t
        after = t >= un.released_at
        md = g.modes
        q, qd = un.unit_modal[:, k], un.unit_modal_velocity[:, k]
        e_u = 0.5 * g.mass_per_length * g.span_length * (
            (qd**2).sum(0) + ((md.freq_rad[:, None] * q) ** 2).sum(0))
        e_u[after] = _energy_at_release(un)
        E = E + np.where(here | after, e_u, 0.0)
        for m, d in enumerate(veh.magnet_offsets):
            xm = mid - d - un.start
            on = (xm >= 0) & (xm < g.unit_length)  # the step's unit, by its midpoint
            if not on.any():
                continue
            i = np.flatnonzero(on)
            for ends, arr in ((i, p_start), (i + 1, p_end)):
                assert np.all(here[ends])
                _, dphi = g.shapes(x[ends] - d - un.start)
                slope = (dphi * q[:, ends]).sum(axis=0)
                arr[i] += -F[m, ends] * v[ends] * slope
    W = np.concatenate([[0.0], np.cumsum(0.5 * (p_start + p_end) * np.diff(t))])
    scale = np.sum(0.5 * np.abs(p_start + p_end) * np.diff(t))
    return E, W, scale


def _energy_at_release(un):
    g = un.guideway
    k = np.searchsorted(un.unit_time, un.released_at)
    q, qd = un.unit_modal[:, k], un.unit_modal_velocity[:, k]
    return 0.5 * g.mass_per_length * g.span_length * ((qd**2).sum()
                                                      + ((g.modes.freq_rad * q)**2).sum())


def test_energy_balance_undamped_with_propulsion_work():
    """Reference: conservation of energy with all damping zero. The propulsion force the
    profile implies is ``F_x = M_tot a + sum_m F_m w'(x_m)`` (inertia, and the horizontal
    component of each interface force on the sloping deck); its work equals the change of
    ``M_tot v^2 / 2 + E_vertical``. The horizontal part is exact by construction; the vertical
    one is integrated from the recorded samples by the trapezoidal rule (``_energy_terms``),
    whose second-order error dominates RK4's fourth-order one: the imbalance is bounded by
    2e-5 of the energy exchanged (the integral of |P|) at the chosen step (measured 3.7e-6)
    and falls by at least 3x when dt is halved (measured 3.9x; 4 for second order). A step
    straddling a support would leave a first-order error (measured 5.7e-4 before the driver
    ended a step on every support crossing): this test is what shows it does not.
    Two magnets, three units of two kinds, braking from 120 m/s at 40 m/s^2."""
    case = ms.presets.cai_chen(1, 2, n_modes=4)
    case = case.with_vehicle(primary_damping=0.0, secondary_damping=0.0)
    g1 = dataclasses.replace(case.guideway, damping_ratio=0.0)
    g2 = Guideway(30.0, 1.2e10, 2200.0, span_type="two-span", n_modes=4, damping_ratio=0.0)
    via = Viaduct((g1, g2, g1), approach=2.0, exit=2.0)
    prof = SpeedProfile.accelerating(120.0, -40.0)
    out = []
    for f in (1.0, 0.5):
        kw = {} if f == 1.0 else {"dt": out[0][1] * f}
        res = simulate_passage(case, via, profile=prof, **kw)
        E, W, scale = _energy_terms(res)
        t = res.time
        m_tot = case.vehicle.total_mass
        kin = 0.5 * m_tot * res.speed**2
        w_inertia = m_tot * np.concatenate([[0.0], np.cumsum(0.5 * (
            res.accel[1:] * res.speed[1:] + res.accel[:-1] * res.speed[:-1]) * np.diff(t))])
        # the inertia part: exact for constant acceleration (the trapezoid of a v is exact)
        assert np.allclose(kin - kin[0], w_inertia, rtol=0, atol=1e-9 * kin[0])
        out.append((np.abs((E - E[0]) - W).max() / scale, res.dt[0]))
    assert out[0][0] < 2e-5, out
    assert out[0][0] / out[1][0] > 3.0, out


# ------------------------------------------------------------------ bad input
G25 = Guideway(25.0, 7.16e9, 1820.0)


@pytest.mark.parametrize("make, name, words", [
    (lambda: Viaduct((G25, G25), starts=(0.0, 26.0)), "starts[1]", "units must connect"),
    (lambda: Viaduct((G25, G25), starts=(0.0, 24.0)), "starts[1]", "units must connect"),
    (lambda: Guideway(0.0, 7.16e9, 1820.0), "span_length", "> 0"),
    (lambda: Viaduct(()), "units", "non-empty"),
    (lambda: Viaduct((G25, "x")), "units[1]", "a Guideway"),
    (lambda: Viaduct((G25,), approach=-1.0), "approach", ">= 0"),
    (lambda: SpeedProfile.table(x=[0.0, 10.0, 10.0], v=[1.0, 2.0, 3.0]), "x[2]",
     "increasing in x"),
    (lambda: SpeedProfile.table(t=[0.0, 2.0, 1.0], v=[1.0, 2.0, 3.0]), "t[2]",
     "increasing in t"),
    (lambda: SpeedProfile.table(t=[0.0, 2.0], v=[1.0, -2.0]), "v[1]", ">= 0"),
    (lambda: SpeedProfile.table(t=[0.0, 2.0], v=[1.0]), "v", "one speed per t point"),
    (lambda: SpeedProfile("constant", speed=-3.0), "speed", "> 0"),
    (lambda: SpeedProfile("warp", speed=3.0), "kind", "constant"),
])
def test_bad_input_one_line_naming_the_parameter(make, name, words):
    with pytest.raises(ParameterError) as info:
        make()
    msg = str(info.value)
    assert info.value.name == name and words in msg and "\n" not in msg


@pytest.mark.parametrize("prof, name", [
    (SpeedProfile.accelerating(20.0, -5.0), "accel"),        # stops after 40 m of 75 m
    (SpeedProfile.table(t=[0.0, 1.0, 2.0], v=[20.0, 0.0, 10.0]), "v[1]"),
    (SpeedProfile.table(x=[0.0, 30.0], v=[20.0, 0.0]), "v[1]"),
])
def test_speed_reaching_zero_before_the_train_leaves(prof, name):
    case = ms.presets.cai_chen(n_modes=2)
    with pytest.raises(ParameterError) as info:
        simulate_passage(case, Viaduct((G25, G25)), profile=prof)
    assert info.value.name == name and "before the front magnet reaches" in str(info.value)


def test_braking_to_a_stop_after_the_train_has_left_is_allowed():
    case = ms.presets.cai_chen(n_modes=2)
    res = simulate_passage(case, Viaduct((G25,), exit=5.0),
                           profile=SpeedProfile.table(x=[0.0, 30.0, 60.0],
                                                      v=[30.0, 20.0, 0.0]))
    assert res.speed.min() > 0 and res.position[-1] < 30.0


# ------------------------------------------------------------------ the kernel's per-slot path
def test_per_slot_kernel_with_equal_units_is_the_series_kernel_bit_for_bit():
    """Reference: the scalar core on the series of identical units (shapes evaluated in place,
    as for unaligned steps). With every slot holding the same unit and integer unit lengths
    (boundaries ``u L`` exact in floating point), the per-slot path performs the same
    operations: the same bits."""
    from maglevsim.solver import System, choose_step, get_scheme, slots_needed
    from maglevsim.solver.model import (
        Motion,
        State,
        build_model,
        new_history,
        viaduct_guideway_model,
    )
    from maglevsim.solver.rk4 import advance

    case = ms.presets.cai_chen(2, 3, "two-span", n_modes=5)
    veh, gw = case.vehicle, case.guideway
    ns = slots_needed(veh, gw)
    system = System(veh, gw, ns)
    v = 110.0
    step = choose_step(system, v)
    sch = get_scheme("coupled")
    series = build_model(veh, gw, ns, sch, step.dt)
    bounds = np.arange(8) * gw.unit_length
    via = series._replace(guideway=viaduct_guideway_model([gw] * 7, bounds, ns))
    n = 3 * step.steps_per_unit
    out = []
    for model in (series, via):
        st = State(veh.static_equilibrium(), np.zeros(veh.n_dof), np.zeros((ns, 5)),
                   np.zeros((ns, 5)), np.zeros(0))
        h = new_history(n, veh.n_dof, ns, 5, veh.n_magnets_total)
        m = model._replace(motion=Motion(0, 0.7 * gw.unit_length, v, 0.0))
        assert advance(m, n, st, h) == n
        out.append((h, st))
    (h1, s1), (h2, s2) = out
    for a, b in zip((*h1, *s1), (*h2, *s2), strict=True):
        assert np.array_equal(a, b)
    assert np.abs(h1.q).max() > 0  # the guideway was loaded


def test_magnets_off_the_units_see_a_rigid_guideway():
    """On the approach and the exit the guideway input is exactly zero. (The instant a magnet
    is exactly on the exit support is recorded on the unit it leaves, ``support_record``:
    u = sum q phi(L), zero but for the round-off of sin(n pi).)"""
    case = ms.presets.cai_chen(1, 2, n_modes=2)
    res = simulate_passage(case, Viaduct((case.guideway,), approach=20.0, exit=40.0),
                           speed=80.0)
    offs = case.vehicle.magnet_offsets
    L = case.guideway.unit_length
    for m, d in enumerate(offs):
        x = res.position - d
        at_exit = np.abs(x - L) <= 1e-9 * res.speed * res.dt
        off = ((x < 0.0) | (x >= L)) & ~at_exit
        assert np.all(res.guideway_input[m, off] == 0.0)
        assert at_exit.sum() == 1
        assert np.all(np.abs(res.guideway_input[m, at_exit]) <= 1e-15)
        assert np.all(res.guideway_input[m, ~off][1:-1] != 0.0)


@pytest.mark.parametrize("setting, name", [({"max_steps": 100}, "max_steps"),
                                           ({"max_memory": 1e4}, "max_memory")])
def test_budgets_refuse_before_the_run(setting, name):
    case = _with_solver(ms.presets.cai_chen(n_modes=2), **setting)
    with pytest.raises(ms.errors.BudgetExceeded) as info:
        simulate_passage(case, Viaduct((G25, G25)), speed=50.0)
    assert info.value.name == name


def test_iterated_scheme_agrees_with_the_coupled_one():
    """Reference: the monolithic (coupled) scheme. The iterated partitioned scheme converges
    its stage forces to ``iter_tol`` = 1e-10 of the static load per step, so over a passage
    (two kinds of unit, accelerating) the peaks agree to 1e-8 relative."""
    case = ms.presets.cai_chen(1, 2, n_modes=3)
    g2 = Guideway(30.0, 1.2e10, 2100.0, span_type="two-span", n_modes=3)
    via = Viaduct((case.guideway, g2), approach=3.0, exit=3.0)
    prof = SpeedProfile.accelerating(100.0, 5.0)
    a, b = (simulate_passage(case, via, profile=prof, coupling=c)
            for c in ("coupled", "iterated"))
    for ua, ub in zip(a.units, b.units, strict=True):
        assert np.allclose(ub.max_deflection, ua.max_deflection, rtol=1e-8, atol=0)


def test_passage_step_is_not_shortened_for_magnet_alignment():
    """The steady state aligns its steps with the magnet spacing (its half-step shape table);
    a passage evaluates shapes in place and ends steps on every support, so it takes the step
    of the accuracy criterion alone. Reference: the criterion that sets it here, a period of
    the highest guideway mode over STEPS_PER_MODE_PERIOD (aligned, this test fails; on the
    shipped viaduct.toml at constant speed, with its 24.768 m spans, aligning cost 2x the steps
    at 40 m/s and 4x at 80 m/s: dt 5e-5 and 2.5e-5 s against 9.8e-5 s).
    Tolerance: the rounding to whole steps per unit (< 1 %)."""
    from maglevsim.runs.passage import passage_plan
    from maglevsim.solver.timestep import STEPS_PER_MODE_PERIOD

    case = ms.presets.cai_chen_corrected(n_cars=2, n_magnets=4, n_modes=10)
    g = case.guideway
    via = Viaduct((g, dataclasses.replace(g, span_length=24.768)), approach=5.0, exit=5.0)
    crit = min(2 * np.pi / float(u.modes.freq_rad.max()) / STEPS_PER_MODE_PERIOD
               for u in via.units)
    for v in (40.0, 80.0):
        dt = passage_plan(case, via, v).dt
        assert 0.99 * crit <= dt <= crit


def test_progress_reports_the_passage_time_and_changes_nothing():
    """``progress(done, total)``: integers (ms of the passage), never decreasing, ending at
    total = the run's duration; the result is the same bits without it."""
    case = ms.presets.cai_chen(n_modes=2, n_cars=1, n_magnets=2)
    via = Viaduct.series(case.guideway, 2, approach=5.0, exit=5.0)
    calls = []
    res = simulate_passage(case, via, 60.0, progress=lambda d, t: calls.append((d, t)))
    done = [d for d, _ in calls]
    total = {t for _, t in calls}
    assert len(total) == 1 and done == sorted(done) and done[-1] == total.pop()
    assert abs(calls[-1][1] - 1e3 * float(res.time[-1] + res.dt[-1])) <= 1.0
    plain = simulate_passage(case, via, 60.0)
    assert np.array_equal(plain.acceleration, res.acceleration)
    with pytest.raises(ParameterError, match="progress"):
        simulate_passage(case, via, 60.0, progress=3)


def test_record_every_is_refused_not_ignored():
    case = ms.presets.cai_chen(n_modes=2, n_cars=1, n_magnets=2).with_solver(record_every=5)
    via = Viaduct.series(case.guideway, 2)
    with pytest.raises(ParameterError, match="record_every"):
        simulate_passage(case, via, 60.0)
