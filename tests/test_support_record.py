"""The record at a support instant on the span a magnet is leaving (issue 11, "What the peer
codes need"; ``maglevsim.solver.leaving``, ``SolverSettings.support_record``).

References, stated in each test:

* the old record: the same run with ``support_record="entering"`` (the kernel's stage-1
  values, what every run recorded before): every state and every other sample bit for bit;
* the left-hand limit itself: the interface force, the guideway input and the magnet's
  acceleration evaluated in the test from the recorded state with the closed-form mode shapes
  of the leaving unit at its end (``phi_n(L_u)``, ``phi_n'(L_u)``) and the vehicle's matrices,
  to round-off (1e-10 of the static magnet load; the jump being tested is 1e-2..1 of it);
* the reported peaks: max |y''| of the magnets moves by at most the largest change at a
  support sample (the reverse triangle inequality of the max norm); the car bodies'
  accelerations, hence every comfort index, do not depend on u and stay bit for bit.
"""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

import maglevsim as ms
from maglevsim.model.guideway import Guideway
from maglevsim.model.viaduct import SpeedProfile, Viaduct
from maglevsim.runs.passage import simulate_passage
from maglevsim.solver import System, advance_chunk, choose_step, get_scheme, slots_needed
from maglevsim.solver.model import (
    build_model,
    explicit_interface,
    gap_integral,
    no_extensions,
    profile_input,
)

_spec = importlib.util.spec_from_file_location(
    "golden_cases", Path(__file__).parent / "golden" / "cases.py")
golden = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(golden)
GOLDEN = golden.cases()

#: round-off bound of an evaluation of F (N) relative to the static magnet load: ~20 terms of
#: at most that size at 1.1e-16 each give ~2e-15; 1e-10 leaves room and is 1e8 below a jump
RTOL = 1e-10


def _entering(case):
    return case.with_solver(support_record="entering")


def _ends(g: Guideway, xi: float) -> tuple[np.ndarray, np.ndarray]:
    """Closed-form shapes and slopes of ``g``'s modes at ``xi`` = 0 or the unit's end:
    simply supported ``amp sin(lam x / L)``; the two-span unit's symmetric modes
    ``amp (sin(lam s) - sin(lam) (a - b) / d)``, ``s = x / L`` mirrored about the middle
    support (``a = exp(lam (s - 1))``, ``b = exp(-lam (s + 1))``, ``d = 1 - exp(-2 lam)``),
    hence at both ends ``phi = 0``, ``phi' = +-amp lam / L (1 - 2 sin(lam) exp(-lam) / d)``."""
    md, L = g.modes, g.span_length
    phi, dphi = np.zeros(md.lam.size), np.zeros(md.lam.size)
    at_end = xi > 0.5 * g.unit_length
    for n, (kind, lam, amp) in enumerate(zip(md.kind, md.lam, md.amp, strict=True)):
        if kind == 0:
            x = g.unit_length if at_end else 0.0
            phi[n] = amp * math.sin(lam * x / L)
            dphi[n] = amp * lam / L * math.cos(lam * x / L)
        else:
            d = 1.0 - math.exp(-2.0 * lam)
            dphi[n] = (-1.0 if at_end else 1.0) * amp * lam / L * (
                1.0 - 2.0 * math.sin(lam) * math.exp(-lam) / d)
    return phi, dphi


def _expected(veh, y, yd, d, m, u, ud, *, sees=True, extra_accel=None):
    """F (N) and y''_d (m/s^2) of magnet m from the vehicle's M, C, K: the linear primary
    ``F = k_p (y_d - u) + c_p (y_d' - u')`` and ``M y'' = -K y - C y' + G + (k_p u + c_p u')``
    on the magnet's row (K, C hold k_p, c_p)."""
    M, C, K = veh.matrices()
    kp, cp = veh.primary_stiffness, veh.primary_damping
    f = kp * (y[d] - u) + cp * (yd[d] - ud) if sees else veh.static_magnet_forces()[m]
    acc = (-(K[d] @ y) - (C[d] @ yd) + veh.gravity_load()[d] + kp * u + cp * ud) / M[d, d]
    return f, acc


def _support_samples(x_front, offs, unit_len, step_travel):
    """(i, m, k): sample i where magnet m is on the support at k unit lengths (front-magnet
    positions ``x_front``)."""
    out = []
    for m, dm in enumerate(offs):
        x = x_front - dm
        k = np.rint(x / unit_len)
        for i in np.flatnonzero((np.abs(x - k * unit_len) <= 1e-6 * step_travel) & (k >= 0)):
            out.append((int(i), m, int(k[i])))
    return out


# ------------------------------------------------------------------ (a) the golden cases
@pytest.mark.parametrize("name", sorted(GOLDEN))
def test_only_support_samples_change_and_states_are_bit_for_bit(name):
    """Reference: the same run recording the entering span (the old record). States,
    deflections, modal histories and the car bodies' accelerations bit for bit; the
    acceleration, force and input differ only at samples where a magnet is on a support
    (found here from the positions), and the acceleration only on magnet DOFs. Without the
    convective term u' = sum q' phi has no jump (phi = 0 at both ends), so nothing need
    change there."""
    case, ratio = GOLDEN[name]
    for scheme in golden.SCHEMES:
        new = ms.simulate(case, speed_ratio=ratio, coupling=scheme)
        old = ms.simulate(_entering(case), speed_ratio=ratio, coupling=scheme)
        for f in ("displacement", "velocity", "unit_modal", "unit_time", "max_deflection",
                  "unit_peaks", "time", "car_acceleration"):
            assert np.array_equal(getattr(new, f), getattr(old, f)), (scheme, f)
        veh = case.vehicle
        sup = _support_samples(new.speed * new.time, veh.magnet_offsets,
                               case.guideway.unit_length, new.speed * new.dt)
        assert sup, "every run has support instants"
        allowed = np.zeros(new.magnet_force.shape, dtype=bool)  # (magnet, time)
        for i, m, _ in sup:
            allowed[m, i] = True
        for f in ("magnet_force", "guideway_input"):
            changed = getattr(new, f) != getattr(old, f)
            assert not (changed & ~allowed).any(), (scheme, f)
        changed = new.acceleration != old.acceleration
        dof_ok = np.zeros(changed.shape, dtype=bool)
        dof_ok[veh.magnet_dof] = allowed
        assert not (changed & ~dof_ok).any(), scheme
        if scheme != "uncoupled" and case.solver.convective:  # without v w', u' has no jump
            assert (new.magnet_force != old.magnet_force).any(), scheme


# ------------------------------------------------------------------ (b) the left limit
def _drive(case, v, units, scheme, *, kernel="auto", extensions=None, profile=None):
    """Unit after unit as the steady driver does (release at each boundary), both records;
    yields (b, chunk_leaving, chunk_entering, q_at_start, qd_at_start, system, dt) where the
    start arrays hold every slot's state before the releases at the chunk's start (kept
    here, independently of the driver's own helper)."""
    veh, gw = case.vehicle, case.guideway
    system = System(veh, gw, slots_needed(veh, gw))
    ns, nm = system.n_slots, gw.n_modes
    step = choose_step(system, v)
    n, dt, Lu = step.steps_per_unit, step.dt, gw.unit_length
    model = None
    if extensions is not None:
        model = build_model(veh, gw, ns, get_scheme(scheme), dt,
                            convective=case.solver.convective, extensions=extensions)
    e = np.zeros(veh.n_magnets_total * (model.extra.per_magnet if model else 0))
    y, yd = veh.static_equilibrium(), np.zeros(veh.n_dof)
    q, qd = np.zeros((ns, nm)), np.zeros((ns, nm))
    q_start, qd_start = q.copy(), qd.copy()
    released = 0
    for b in range(units):
        st = (y.copy(), yd.copy(), q.copy(), qd.copy(), e.copy())
        conv = case.solver.convective
        ent, _ = advance_chunk(system, scheme, n, dt, b * Lu, v, *st[:4], model=model,
                               e=st[4], kernel=kernel, convective=conv)
        lea, done = advance_chunk(system, scheme, n, dt, b * Lu, v, y, yd, q, qd,
                                  model=model, e=e, kernel=kernel, convective=conv,
                                  support_record="leaving",
                                  start=(q_start, qd_start))
        assert done == n
        for a, c in ((y, st[0]), (yd, st[1]), (q, st[2]), (qd, st[3]), (e, st[4])):
            assert np.array_equal(a, c)  # the integration does not depend on the record
        yield b, lea, ent, q_start.copy(), qd_start.copy(), system, dt
        q_start, qd_start = q.copy(), qd.copy()
        x_rear = (b + 1) * Lu - veh.length_loaded
        while (released + 1) * Lu <= x_rear + 1e-9 * Lu:
            s = released % ns
            q_start[s], qd_start[s] = q[s], qd[s]  # the state at release
            q[s] = 0.0
            qd[s] = 0.0
            released += 1


_CORRECTED = ms.presets.cai_chen_corrected


@pytest.mark.parametrize("label, case, scheme, kernel, ext", [
    ("2x4 coupled vector", _CORRECTED(n_cars=2, n_magnets=4, n_modes=5), "coupled", "vector",
     None),
    ("2x4 staggered scalar", _CORRECTED(n_cars=2, n_magnets=4, n_modes=5), "staggered",
     "scalar", None),
    ("1x1 uncoupled", _CORRECTED(n_modes=4), "uncoupled", "auto", None),
    ("two-span 1x2", _CORRECTED(n_magnets=2, guideway="two-span", n_modes=6), "iterated",
     "auto", None),
    ("1x3 no convective", _CORRECTED(n_magnets=3, n_modes=3).with_solver(convective=False),
     "coupled", "auto", None),
    ("1x2 explicit + profile + gap integral", _CORRECTED(n_magnets=2, n_modes=4), "coupled",
     "scalar", "hooks"),
])
def test_support_samples_equal_the_closed_form_on_the_leaving_span(label, case, scheme,
                                                                    kernel, ext):
    """Reference: u, u', F, y'' of each magnet exactly on a support evaluated here from the
    recorded y, y' and the leaving unit's recorded q, q' (at a chunk's first step: its state
    at release) with the closed-form shapes at the unit's end (:func:`_ends`) and M, C, K
    (:func:`_expected`); a magnet entering from the rigid approach: u = u' = 0 (plus the
    profile r, r'). Tolerance RTOL of the static load (round-off). The entering record is
    checked the same way against the entering unit at xi = 0, and the two differ (the jump
    is real: >= 1e-4 of the load at some sample)."""
    veh, gw = case.vehicle, case.guideway
    v = 80.0
    conv = case.solver.convective
    r_fn = dr_fn = None
    extensions = None
    if ext == "hooks":
        xs = np.linspace(-30.0, 6 * gw.unit_length + 30.0, 4001)
        r = 2e-3 * np.sin(2 * np.pi * xs / 7.3) + 1e-3 * np.cos(2 * np.pi * xs / 3.1)
        prof = profile_input(xs, r)
        extensions = no_extensions(veh.n_magnets_total, gw.n_modes,
                                   interface=explicit_interface(veh.n_magnets_total),
                                   extra=gap_integral(veh), input=prof)

        def r_fn(x):
            return np.interp(x, xs, r)

        def dr_fn(x):
            return np.interp(x, xs, np.gradient(r, prof.dx))
    scale = float(np.abs(veh.static_magnet_forces()).max())
    phiL, dphiL = _ends(gw, gw.unit_length)
    phi0, dphi0 = _ends(gw, 0.0)
    jumps = []
    checked = 0
    for b, lea, ent, q0, qd0, system, dt in _drive(case, v, 4, scheme, kernel=kernel,
                                                   extensions=extensions):
        ns = system.n_slots
        x_front = b * gw.unit_length + np.arange(lea.y.shape[0]) * (v * dt)
        sup = _support_samples(x_front, veh.magnet_offsets, gw.unit_length, v * dt)
        for i, m, k in sup:
            d = veh.magnet_dof[m]
            xm = x_front[i] - veh.magnet_offsets[m]
            rr = r_fn(xm) if r_fn else 0.0
            drr = dr_fn(xm) if dr_fn else 0.0
            for h, left in ((lea, True), (ent, False)):
                unit = k - 1 if left else k
                if unit < 0:
                    u, ud = 0.0, 0.0
                else:
                    s = unit % ns
                    qq, qqd = (q0[s], qd0[s]) if (i == 0 and left) else (h.q[i, s], h.qd[i, s])
                    ph, dph = (phiL, dphiL) if left else (phi0, dphi0)
                    u = qq @ ph
                    ud = qqd @ ph + (v if conv else 0.0) * (qq @ dph)
                u, ud = u + rr, ud + v * drr
                f, acc = _expected(veh, h.y[i], h.yd[i], d, m, u, ud,
                                   sees=scheme != "uncoupled")
                assert h.u[i, m] == pytest.approx(u, abs=RTOL * scale / veh.primary_stiffness)
                assert abs(h.force[i, m] - f) <= RTOL * scale, (label, i, m, left)
                assert abs(h.ydd[i, d] - acc) <= RTOL * scale / veh.magnet_mass, (label, i, m)
            jumps.append(abs(lea.ydd[i, d] - ent.ydd[i, d]) * veh.magnet_mass / scale)
            checked += 1
        # every other sample bit for bit
        mask = np.ones(lea.force.shape, dtype=bool)
        for i, m, _ in sup:
            mask[i, m] = False
        assert np.array_equal(lea.force[mask], ent.force[mask])
        assert np.array_equal(lea.u[mask], ent.u[mask])
        dmask = np.ones(lea.ydd.shape, dtype=bool)
        dmask[:, veh.magnet_dof] = mask
        assert np.array_equal(lea.ydd[dmask], ent.ydd[dmask])
    assert checked >= veh.n_magnets_total  # at least each magnet once (D < 3 units)
    if conv:  # the jump is v (w'(L-) - w'(0+)): none without the convective term
        assert max(jumps) > 1e-4
    else:
        assert max(jumps) <= RTOL


# ------------------------------------------------------------------ single passage
@pytest.mark.parametrize("profile", [SpeedProfile.constant(70.0),
                                     SpeedProfile.accelerating(80.0, -3.0)])
def test_single_passage_records_the_leaving_unit_and_the_exit(profile):
    """Reference: as above, per unit of a viaduct as built (single spans of 25 m and 24.768 m
    and a two-span unit of 2 x 30 m, rigid approach and exit), at constant speed and braking
    (crossings at short steps off the grid): at every sample where a magnet is on a unit
    boundary, u, F, y'' from the leaving unit's own modal history (``UnitResponse``, its q, q'
    at that instant) and its closed-form end slopes; the last unit's end for the magnets going
    onto the rigid exit, the rigid side for those entering from the approach. States and
    every other sample bit for bit with the entering record."""
    case = _CORRECTED(n_magnets=2, n_modes=4)
    g1 = case.guideway
    g2 = Guideway(30.0, 9e9, 2000.0, span_type="two-span", n_modes=4)
    g3 = Guideway(24.768, 7.16e9, 1820.0, n_modes=3)
    via = Viaduct((g1, g2, g3), approach=6.0, exit=30.0)  # both magnets leave before the end
    new = simulate_passage(case, via, profile=profile)
    old = simulate_passage(_entering(case), via, profile=profile)
    assert np.array_equal(new.displacement, old.displacement)
    assert np.array_equal(new.velocity, old.velocity)
    for a, b in zip(new.units, old.units, strict=True):
        assert np.array_equal(a.unit_modal, b.unit_modal)
        assert np.array_equal(a.unit_modal_velocity, b.unit_modal_velocity)
    veh = case.vehicle
    scale = float(np.abs(veh.static_magnet_forces()).max())
    bounds = via.bounds
    travel = new.speed * new.dt
    seen = {"approach": 0, "between": 0, "exit": 0}
    mask = np.ones(new.magnet_force.shape, dtype=bool)  # (magnet, time)
    for m, dm in enumerate(veh.magnet_offsets):
        xm = new.position - dm
        for j, xb in enumerate(bounds):
            for i in np.flatnonzero(np.abs(xm - xb) <= 1e-9 * travel):
                mask[m, i] = False
                d = veh.magnet_dof[m]
                if j == 0:
                    u = ud = 0.0
                    seen["approach"] += 1
                else:
                    un = new.units[j - 1]
                    k = int(np.argmin(np.abs(un.unit_time - new.time[i])))
                    assert abs(un.unit_time[k] - new.time[i]) <= 1e-12 * new.time[i]
                    ph, dph = _ends(un.guideway, un.guideway.unit_length)
                    u = un.unit_modal[:, k] @ ph
                    ud = un.unit_modal_velocity[:, k] @ ph + new.speed[i] * (
                        un.unit_modal[:, k] @ dph)
                    seen["exit" if j == len(bounds) - 1 else "between"] += 1
                f, acc = _expected(veh, new.displacement[:, i], new.velocity[:, i], d, m, u,
                                   ud)
                assert abs(new.magnet_force[m, i] - f) <= RTOL * scale, (m, j, i)
                assert abs(new.acceleration[d, i] - acc) <= RTOL * scale / veh.magnet_mass
    assert seen["approach"] == seen["exit"] == 2 and seen["between"] == 4, seen
    assert np.array_equal(new.magnet_force[mask], old.magnet_force[mask])
    dmask = np.ones(new.acceleration.shape, dtype=bool)
    dmask[veh.magnet_dof] = mask
    assert np.array_equal(new.acceleration[dmask], old.acceleration[dmask])
    assert (new.magnet_force != old.magnet_force).any()


# ------------------------------------------------------------------ rough guideway driver
def test_rough_driver_changes_only_support_samples():
    """Reference: the rough-guideway driver (``solver.passage.run_units``) with the entering
    record: states bit for bit, force and acceleration changed only at support samples (from
    the positions), and some changed (the irregularity's r is continuous: only the modal
    slope jumps)."""
    from maglevsim.solver.passage import run_units

    case = _CORRECTED(n_magnets=2, n_modes=3)
    veh, gw = case.vehicle, case.guideway
    system = System(veh, gw, slots_needed(veh, gw))
    v = 90.0
    step = choose_step(system, v)
    xs = np.linspace(-40.0, 5 * gw.unit_length + 40.0, 3001)
    ext = no_extensions(veh.n_magnets_total, gw.n_modes,
                        input=profile_input(xs, 1e-3 * np.sin(xs / 2.7)))
    obs = np.array([0.5])
    runs = [run_units(system, v, "coupled", step, c.solver, 4, obs, extensions=ext)
            for c in (case, _entering(case))]
    new, old = runs
    assert np.array_equal(new.y, old.y) and np.array_equal(new.yd, old.yd)
    assert np.array_equal(new.unit_peaks, old.unit_peaks)
    t = np.arange(new.y.shape[0]) * step.dt
    sup = _support_samples(v * t, veh.magnet_offsets, gw.unit_length, v * step.dt)
    mask = np.ones(new.force.shape, dtype=bool)
    for i, m, _ in sup:
        mask[i, m] = False
    assert np.array_equal(new.force[mask], old.force[mask])
    assert np.array_equal(new.u[mask], old.u[mask])
    assert (new.force != old.force).any()


# ------------------------------------------------------------------ (c) the reported peaks
@pytest.mark.parametrize("name", ["single-2x4-corrected", "two-span-1x2", "unaligned-1x3"])
def test_reported_peaks_move_by_at_most_the_jump(name):
    """Reference: the entering record's ``summary()`` and ``comfort()``. Only the magnets'
    accelerations change, at support samples, so max |y''_magnet| moves by at most the
    largest change there (|max|a| - max|b|| <= max|a - b|; that change is the primary
    damper's share of the slope jump, c_p v |sum q phi'(L) - sum q' phi'(0)| / m_p, checked
    sample by sample above); every other summary value and every comfort index (car bodies)
    is the same bits."""
    case, ratio = GOLDEN[name]
    new = ms.simulate(case, speed_ratio=ratio)
    old = ms.simulate(_entering(case), speed_ratio=ratio)
    s_new, s_old = new.summary(), old.summary()
    moved = {"max_magnet_acceleration", "max_magnet_acceleration_g", "max_magnet_accel",
             "max_magnet_accel_g"}
    for key in s_new:
        if key not in moved:
            assert s_new[key] == s_old[key], key
    jump = float(np.abs(new.magnet_acceleration - old.magnet_acceleration).max())
    assert abs(s_new["max_magnet_acceleration"] - s_old["max_magnet_acceleration"]) <= jump
    assert jump > 0.0
    for a, b in zip(new.comfort(), old.comfort(), strict=True):
        assert a.keys() == b.keys()
        for key in a:
            x, y = a[key], b[key]
            if hasattr(x, "psd"):
                assert np.array_equal(x.psd, y.psd) and np.array_equal(x.freq, y.freq), key
            elif isinstance(x, np.ndarray):
                assert np.array_equal(x, y), key
            else:
                assert x == y, key


def test_support_record_is_checked():
    """Bad input: one error naming the parameter and the choices (the params table)."""
    from maglevsim.errors import ParameterError

    with pytest.raises(ParameterError, match="support_record.*leaving.*entering"):
        ms.presets.cai_chen().with_solver(support_record="left")


def test_support_record_from_a_case_file(tmp_path):
    """The case file's ``[solver] support_record`` reaches the run's settings, and a written
    case file keeps it (its round trip)."""
    from maglevsim.config import case as config

    path = tmp_path / "case.toml"
    path.write_text('preset = "cai-chen-corrected"\n[solver]\nsupport_record = "entering"\n')
    case = config.load_case(path)
    assert case.solver.support_record == "entering"
    out = tmp_path / "written.toml"
    out.write_text(config.case_to_toml(case))
    assert config.load_case(out).solver.support_record == "entering"
    path.write_text('preset = "cai-chen-corrected"\n[solver]\nsupport_record = "left"\n')
    with pytest.raises(ms.errors.ParameterError, match="support_record"):
        config.load_case(path)
