"""The current and voltage limits of the "pid" gap controller with anti-windup (issue 13:
"current and voltage limits with anti-windup"; ems/magnet.py, hooks.ems_law).

One car on one magnet under the rigid approach (u = 0), started far enough from its
equilibrium that the controller's output saturates, with ``stop_at_limits=False`` so the run
goes on, limited. References and tolerances:

* **while saturated** (every RK4 stage of a step on the limit, the error pushing further
  into it), the anti-windup law sets d(integral)/dt = 0: the gap-error integral is *exactly*
  constant over those steps (no arithmetic touches it: 0 tolerance); without anti-windup it
  grows by the integral of the gap error over them (the trapezoidal rule on the recorded gap
  error, whose error is bounded by ``T dt^2 max|e''| / 12``, e'' by second differences);
* **the whole run, saturation and recovery**: the same clamped law with anti-windup written
  out here by hand and integrated by ``scipy.integrate.solve_ivp`` (DOP853, rtol 1e-11): the
  switches of the limits and of the integrator make the right-hand side non-smooth, so the
  kernel's fixed-step RK4 is of order 1 across them (measured: the error halves with dt); its
  error is estimated by step halving, ``|z(dt) - z(dt/2)|`` (order 1: the error of the finer
  run), and the finer run must be within twice that plus the reference's own error (1e-9 of
  each history's scale).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.constants import mu_0
from scipy.integrate import solve_ivp

import maglevsim as ms
from maglevsim.ems import EmsMagnet, EmsSuspension, GapController
from maglevsim.model.vehicle import GRAVITY
from maglevsim.runs.ems import hover

# the magnet of issue 13 (Li et al. 2015 as quoted there); test values for the rest
MAGNET = dict(turns=270, pole_area=0.115, nominal_gap=0.010, gap_min=0.001, gap_max=0.025,
              resistance=1.0, current_max=60.0)
PID = dict(law="pid", kp=5500.0, kd=50.0, ki=2000.0, derivative_filter=1e-3, current_lag=2e-3)
MS, MP, KS, CS = 2437.5, 300.0, 2.0e7, 5000.0

#: limit -> (initial gap error m, voltage_max V, timer column of EMS_STATES):
#: 6 mm low needs i_ref = i0 + 33 A = 65 A > 60 A (the current limit); 1 mm low asks a
#: voltage L (i_ref - i) / T_c ~ 1.4 kV > 300 V (the voltage limit)
SCENARIOS = {"current": (6e-3, 1.0e5, 5), "voltage": (1e-3, 300.0, 6)}


def _case(voltage_max: float, anti_windup: bool = True) -> ms.Case:
    base = ms.presets.cai_chen(n_magnets=1).with_vehicle(
        car_body_mass=MS, magnet_mass=MP, secondary_stiffness=KS, secondary_damping=CS,
        car_length=4.8).with_guideway(span_length=24.0, mass_per_length=400.0,
                                      bending_stiffness=1.68e9, damping_ratio=0.02,
                                      n_modes=2)
    ems = EmsSuspension(EmsMagnet(**MAGNET, voltage_max=voltage_max),
                        GapController(**PID, anti_windup=anti_windup))
    return dataclasses.replace(base, ems=ems)


def _reference(case: ms.Case, err0: float, t_eval: np.ndarray) -> np.ndarray:
    """Body y_s, magnet y_p (from its equilibrium), current i, integral z, filtered rate r
    of the clamped PID law with anti-windup, written from ems/magnet.py (C3, C4, limits)."""
    mag, c = case.ems.magnet, case.ems.controller
    ce = mu_0 * mag.turns**2 * mag.pole_area / 4
    d0 = mag.nominal_gap
    i0 = d0 * math.sqrt((MS + MP) * GRAVITY / ce)

    def rhs(t, s):
        ys, vs, yp, vp, i, z, rf = s
        gap, rate = d0 - yp, -vp
        err = gap - d0
        raw = i0 + c.kp * err + c.ki * z + c.kd * rf
        iref = min(max(raw, 0.0), mag.current_max)
        u = (mag.resistance * i - 2 * ce * i / gap**2 * rate
             + (2 * ce / gap) * (iref - i) / c.current_lag)
        usat = abs(u) > mag.voltage_max
        u = min(max(u, -mag.voltage_max), mag.voltage_max)
        dz = err
        if c.anti_windup and ((err > 0 and (raw > mag.current_max or (usat and u > 0)))
                              or (err < 0 and (raw < 0 or (usat and u < 0)))):
            dz = 0.0
        di = (u - mag.resistance * i + 2 * ce * i / gap**2 * rate) / (2 * ce / gap)
        f = ce * i * i / (gap * gap)
        return [vs, (-KS * (ys - yp) - CS * (vs - vp)) / MS - GRAVITY, vp,
                (KS * (ys - yp) + CS * (vs - vp) + f) / MP - GRAVITY, di, dz,
                (rate - rf) / c.derivative_filter]

    s0 = [-MS * GRAVITY / KS, 0.0, -err0, 0.0, i0, 0.0, 0.0]
    atol = [1e-13, 1e-11, 1e-13, 1e-11, 1e-9, 1e-14, 1e-11]
    sol = solve_ivp(rhs, (0.0, float(t_eval[-1])), s0, method="DOP853", rtol=1e-11,
                    atol=atol, t_eval=t_eval)
    assert sol.success
    return sol.y


def _histories(res) -> dict[str, np.ndarray]:
    st = res.extra["states"][:, 0, :]
    return {"gap": res.gap[0], "current": res.current[0], "integral": st[:, 1]}


@pytest.mark.parametrize("limit", sorted(SCENARIOS))
def test_integrator_holds_while_saturated_and_grows_without_anti_windup(limit):
    err0, umax, col = SCENARIOS[limit]
    dt = 1e-4
    runs = {aw: hover(_case(umax, aw), -1.0, 0.3, dt=dt, gap_error=err0,
                      stop_at_limits=False) for aw in (True, False)}
    for aw, res in runs.items():
        assert res.status == "ok", (aw, res.message)
        st = res.extra["states"][:, 0, :]
        gap_err = res.gap[0] - MAGNET["nominal_gap"]
        c = res.case.ems.controller
        raw = (res.extra["params"][0, 3] + c.kp * gap_err + c.ki * st[:, 1]
               + c.kd * st[:, 2])  # the current demand before its limit (C3)
        # steps entirely on the limit (its timer grew by the whole step), at both ends on
        # its upper side (demand above current_max / voltage at +voltage_max) with the
        # error pushing further into it (> 0: the magnet too low asks more of both); on
        # the lower side with a positive error the law integrates (conditional integration)
        upper = raw > MAGNET["current_max"] if limit == "current" else res.voltage[0] >= umax
        full = np.diff(st[:, col]) >= dt * (1 - 1e-9)
        push = (gap_err[:-1] > 0) & (gap_err[1:] > 0) & upper[:-1] & upper[1:]
        held = np.nonzero(full & push)[0]
        assert held.size >= 20, (limit, aw, held.size)  # the scenario does saturate
        dz = st[held + 1, 1] - st[held, 1]
        if aw:
            assert np.all(dz == 0.0), limit  # exactly: d(integral)/dt = 0 there
        else:  # it integrates the gap error: trapezoid of the recorded error, error bound
            trap = 0.5 * dt * (gap_err[held] + gap_err[held + 1])
            e2 = np.abs(np.diff(gap_err, 2)).max() / dt**2
            bound = dt**3 * e2 / 12 + 1e-15
            assert np.abs(dz - trap).max() <= bound, limit
            assert np.all(dz > 0.0)
    # the limit was left again: the run recovers (the reference comparison below)
    timer = runs[True].extra["states"][:, 0, col]
    assert timer[-1] < runs[True].time[-1] / 2


@pytest.mark.parametrize("limit", sorted(SCENARIOS))
def test_saturation_and_recovery_against_solve_ivp(limit):
    err0, umax, _ = SCENARIOS[limit]
    case = _case(umax)
    t_end = 0.3
    runs = {dt: hover(case, -1.0, t_end, dt=dt, gap_error=err0, stop_at_limits=False)
            for dt in (1e-4, 5e-5)}
    fine, coarse = runs[5e-5], runs[1e-4]
    ref = _reference(case, err0, fine.time)
    mine = _histories(fine)
    theirs = {"gap": MAGNET["nominal_gap"] - ref[2], "current": ref[4], "integral": ref[5]}
    halved = {k: v[: 1 + (v.size - 1) // 2] for k, v in _histories(coarse).items()}
    for key, a in mine.items():
        b = halved[key]
        estimate = np.abs(a[::2][: b.size] - b).max()  # order 1 across the switches
        scale = np.abs(theirs[key]).max()
        err = np.abs(a - theirs[key]).max()
        assert err <= 2 * estimate + 1e-9 * scale, (limit, key, err, estimate)
        assert err <= 1e-3 * scale, (limit, key, err)  # and the histories are close
