"""Bridge quantities of single passages over a viaduct (maglevsim.bridge.passage_quantities).

References, one per test: Fryba's closed-form modal series of a moving constant force
(``tests/test_bridge.py::_fryba_moment`` for the passage, ``tests/test_passage.py::
_moving_force_modal`` for the free vibration after it); the textbook statics of the simple span
(P L / 4, P / 2) and of the two-span continuous beam (11/16 P at the middle support under a
load at midspan of one span) as v -> 0; the unit's equilibrium (sum of the reactions = weight
plus the inertia of vehicle and guideway, the guideway's from differences of its recorded q');
the steady-run path of ``maglevsim.bridge.quantities`` for a one-unit constant-speed passage
of a moving force; the low-level ``bridge.history.modal_history`` fed with the recorded
positions by hand.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import json
import math
from pathlib import Path

import numpy as np
import pytest

import maglevsim as ms
from maglevsim.bridge import beam
from maglevsim.bridge.history import modal_history
from maglevsim.bridge.quantities import static_envelope
from maglevsim.errors import BudgetExceeded, ParameterError
from maglevsim.model import vehicles
from maglevsim.model.guideway import Guideway
from maglevsim.model.viaduct import SpeedProfile, Viaduct

HERE = Path(__file__).resolve().parent


def _helper(module: str, name: str):
    """A closed-form helper of another test module (imported, not copied)."""
    spec = importlib.util.spec_from_file_location(f"_pb_{module}", HERE / f"{module}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return getattr(mod, name)


L = 25.0  # the span of test_bridge's series helper (its module constant)
MF = vehicles.get("moving-force")  # one magnet, run "uncoupled": a moving constant force


def _table1(n_modes, span_type="single", span=L, ei=7.16e9, m=1820.0, zeta=0.03):
    return Guideway(span, ei, m, span_type=span_type, n_modes=n_modes, damping_ratio=zeta)


def _mf_case(g):
    return ms.Case(vehicle=MF.vehicle, guideway=g)


# --------------------------------------------------------------------------- Fryba
@pytest.fixture(scope="module")
def fryba_runs():
    out = {}
    for nm in (3, 10):
        g = _table1(nm)
        v = 0.2 * g.critical_speed
        out[nm] = ms.simulate_passage(_mf_case(g), Viaduct((g,), exit=5.0), speed=v,
                                      coupling="uncoupled")
    return out


def test_moving_force_midspan_moment_against_frybas_series(fryba_runs):
    """A moving force over a one-unit viaduct: M(L/2, t) against Fryba's series.

    (1) Passage: the N-mode modal sum equals the series truncated at N (3 and 10 modes) to
    2e-5 of the peak, RK4's global error at w_N dt <= 0.31 (as in tests/test_bridge.py;
    measured 6.9e-6 and 1.3e-7);
    with the static correction, 3 modes against the converged series (4000 terms) to 3e-3
    (the truncated modes' dynamic part, of order alpha / n: test_bridge measured 0.14 %).
    (2) Free vibration after the force has left: the modal sum against the closed form of
    each mode's free vibration from its exact state at the exit (same modes), 2e-5 of the
    peak (RK4's error carried by the free vibration, which decay.py solves exactly).
    """
    fryba_moment = _helper("test_bridge", "_fryba_moment")
    mf_modal = _helper("test_passage", "_moving_force_modal")
    force = float(MF.vehicle.static_magnet_forces()[0])
    for nm, res in fryba_runs.items():
        g = res.units[0].guideway
        v = float(res.speed[0])
        b = ms.bridge.passage_quantities(res, x=[L / 2])
        u = b.units[0]
        tau = u.time - u.time[0]
        m = u.history.moment[0]
        on = np.flatnonzero(tau <= L / v * (1 + 1e-12))
        sel = on[::max(1, on.size // 600)]  # ~600 instants: the 4000-term series is costly
        ref_n = fryba_moment(g, force, v, tau[sel], L / 2, nm)
        scale = np.abs(ref_n).max()
        assert np.abs(m[sel] - ref_n).max() < 2e-5 * scale
        if nm == 3:
            mc = ms.bridge.passage_quantities(res, x=[L / 2], static_correction=True)
            ref = fryba_moment(g, force, v, tau[sel], L / 2, 4000)
            err = np.abs(mc.units[0].history.moment[0, sel] - ref).max() / np.abs(ref).max()
            assert err < 3e-3
        # the free vibration: M = EI sum q_n phi_n''(L/2), phi_n'' = -sqrt2 (n pi/L)^2 sin
        free = np.flatnonzero(tau > L / v * (1 + 1e-9))
        assert free.size > 100  # the free vibration until its envelope is below the peak
        q = mf_modal(force, g, v, tau[free])
        n = np.arange(1, nm + 1)
        curv = -np.sqrt(2) * (n * np.pi / L) ** 2 * np.sin(n * np.pi / 2)
        m_free = g.bending_stiffness * (curv @ q)
        assert np.abs(m[free] - m_free).max() < 2e-5 * scale


# --------------------------------------------------------------------------- v -> 0
@pytest.fixture(scope="module")
def slow_run():
    """A very slow moving force over a simple span and a two-span unit of another EI and
    mass (alpha = v / v_c <= 0.01 on both)."""
    g1 = _table1(3)
    g2 = _table1(3, "two-span", span=20.0, ei=1.1e10, m=2100.0)
    alpha = 0.01
    v = alpha * min(g1.critical_speed, g2.critical_speed)
    res = ms.simulate_passage(_mf_case(g1), Viaduct((g1, g2)), speed=v, coupling="uncoupled")
    return res, alpha


def test_static_limit_dafs_and_the_two_span_middle_reaction(slow_run):
    """v -> 0 with the static correction: every DAF -> 1, M(L/2) -> P L / 4 and R -> P / 2
    on the simple span, reactions 13/32, 11/16, -3/32 P on the two-span unit under the load at
    midspan of its first span, and 11/16 P again at midspan of its second (symmetry).
    Tolerance 2 alpha (of P for the reactions): the quasi-static deviation of a moving force is
    of order alpha / (1 - alpha^2) in the first mode (Fryba's undamped series), the same again
    for the free vibration started at entry (as tests/test_bridge.py). The load sits at the
    sample nearest the point: at most v dt away (3e-6 of the span, negligible). Measured: the
    DAFs within 1e-4 to 4e-4 of 1 (the damping has taken most of the entry transient)."""
    res, alpha = slow_run
    tol = 2 * alpha
    p = -float(MF.vehicle.static_magnet_forces()[0])
    g2 = res.units[1].guideway
    b = ms.bridge.passage_quantities(res, x={0: [L / 2], 1: [10.0, 20.0, 30.0]},
                                     static_correction=True)
    s = b.summary()
    for key in ("daf_deflection", "daf_moment", "daf_moment_sagging", "daf_shear",
                "daf_reaction"):
        assert s[key] == pytest.approx(1.0, abs=tol), key
    assert s["daf_moment_hogging"] == pytest.approx(1.0, abs=tol)  # over the middle support
    assert s["governing_unit_daf_moment_hogging"] == 1
    for u in b.units:
        for q in ("deflection", "moment", "shear", "reactions"):
            assert u.governing_daf(q) == pytest.approx(1.0, abs=tol), (u.index, q)

    def at(unit, a):
        pos = unit.history.load_positions[0]
        i = int(np.abs(pos - a).argmin())
        assert abs(pos[i] - a) < 1e-5 * L
        return i

    u0, u1 = b.units
    i = at(u0, L / 2)
    assert u0.history.moment[0, i] == pytest.approx(p * L / 4, rel=tol)
    assert u0.history.reactions[:, i] == pytest.approx([p / 2, p / 2], rel=tol)
    span = g2.span_length
    r = u1.history.reactions[:, at(u1, span / 2)] / p
    assert r == pytest.approx([13 / 32, 11 / 16, -3 / 32], abs=tol)
    r = u1.history.reactions[:, at(u1, 1.5 * span)] / p
    assert r == pytest.approx([-3 / 32, 11 / 16, 13 / 32], abs=tol)
    # each unit's static envelope is its own span's: P L / 4 at midspan of the simple span;
    # over the two-span unit's middle support the largest hogging moment of a single load,
    # P l / (6 sqrt 3) at a = l / sqrt 3 (textbook: M_B = -P a (l^2 - a^2) / (4 l^2)), to 1e-4
    # (the envelope's grid of train positions, l / 200 apart, misses the optimum by at most
    # l / 400: a second-order error of 1.4e-5)
    assert u0.static["moment_max"][0] == pytest.approx(p * L / 4, rel=1e-12)
    assert u1.static["moment_min"][1] == pytest.approx(-p * span / (6 * np.sqrt(3)), rel=1e-4)


# --------------------------------------------------------------------------- equilibrium
@pytest.fixture(scope="module")
def coupled_run():
    """A coupled one-magnet car braking over a simple span, a two-span unit (other EI, m) and
    a shorter simple span."""
    case = ms.presets.cai_chen_corrected(1, 1, n_modes=6)
    g1 = case.guideway
    g2 = _table1(6, "two-span", span=30.0, ei=1.2e10, m=2100.0)
    g3 = dataclasses.replace(g1, span_length=24.768)
    via = Viaduct((g1, g2, g3), approach=5.0, exit=2.0)
    res = ms.simulate_passage(case, via, profile=SpeedProfile.accelerating(80.0, -4.0))
    return res


@pytest.fixture(scope="module")
def rigid_run():
    """Biggs' vehicle (body on a spring-damper over a rigid contact, maglevsim.model.contact) over
    a simple span and a two-span unit (contact_passage: the rigid contact over a viaduct)."""
    from maglevsim.runs.contact import simulate_passage as simulate_rigid

    g1 = _table1(6)
    g2 = _table1(6, "two-span", span=30.0, ei=1.2e10, m=2100.0)
    return simulate_rigid("biggs", Viaduct((g1, g2), approach=3.0, exit=2.0), speed=60.0)


def _masses(veh) -> np.ndarray:
    """The vehicle's masses in the order of its DOFs (one car: body, then magnet/contact)."""
    if hasattr(veh, "contact_mass"):  # a rigid-contact vehicle
        return np.array([veh.body_mass, veh.contact_mass])
    return np.array([veh.car_body_mass, veh.magnet_mass])


@pytest.mark.parametrize("run", ["coupled_run", "rigid_run"])
def test_reactions_balance_weight_and_inertia_on_every_unit(run, request):
    """At every sample of every unit (loaded phase and free vibration), with the static
    correction:

        sum_k R_k = [magnet on the unit] (W + sum_i m_i y_i'') + m int (w'' + c w') dx

    W and y'' from the vehicle's own recorded histories (one magnet: the whole vehicle is on
    the unit while the magnet is), the guideway's modal acceleration by second-order
    differences of its recorded q' on the (non-uniform) record (np.gradient), independent of
    the modal equations the reactions use. Tolerance 2e-3 W: the difference's error
    (w_n h)^2 / 6 in the top retained mode (w_6 h <= 0.3: 1.5 % of its small inertia);
    samples within two steps of a magnet crossing a support or of the release are left out
    (q'' jumps there, so a difference across it is not the derivative). Measured: 1.5e-4 W.
    The same for Biggs' vehicle on a rigid contact (the contact's recorded acceleration is
    the guideway's u''; measured 1.1e-4 W)."""
    res = request.getfixturevalue(run)
    veh = res.case.vehicle
    b = ms.bridge.passage_quantities(res, x=[0.0], static_correction=True)
    masses = _masses(veh)
    for ub, un in zip(b.units, res.units, strict=True):
        g = un.guideway
        t = ub.time
        qd = un.unit_modal_velocity
        qdd = np.gradient(qd, t, axis=1, edge_order=2)
        xs = np.linspace(0, g.unit_length, 6001)
        phi_int = np.trapezoid(beam.shape_derivatives(g, xs, 0), xs, axis=1)
        md = g.modes
        guide = g.mass_per_length * (phi_int @ (qdd + 2 * (md.damping_ratio * md.freq_rad)[
            :, None] * qd))
        n_pass = int(np.count_nonzero(t < un.released_at))
        i0 = int(np.searchsorted(res.time, t[0]))
        veh_load = np.zeros(t.size)
        on = (ub.history.load_positions[0, :n_pass] >= 0) & (
            ub.history.load_positions[0, :n_pass] <= g.unit_length)
        acc = res.acceleration[:, i0:i0 + n_pass]
        veh_load[:n_pass] = np.where(on, veh.weight + masses @ acc, 0.0)
        resid = ub.history.reactions.sum(axis=0) - veh_load - guide
        pos = ub.history.load_positions[0]
        h = np.diff(t).max()
        speed = float(res.speed.max())
        near = np.zeros(t.size, bool)
        for s in beam.support_positions(g):
            near |= np.abs(pos - s) < 2.5 * speed * h
        near[max(0, n_pass - 3):n_pass + 3] = True
        near[:3] = True
        near[-3:] = True
        assert (~near).sum() > 0.9 * t.size
        assert np.abs(resid[~near]).max() < 2e-3 * veh.weight, ub.index
        # and the recorded forces are what the vehicle's equations say: -F = W + sum m y''
        f = -ub.history.forces[0, :n_pass]
        assert f[on] == pytest.approx(veh_load[:n_pass][on], rel=1e-9)


# --------------------------------------------------------------------------- profiles
def test_varying_profile_uses_the_recorded_positions(coupled_run):
    """Consistency: the passage's quantities of each unit are modal_history fed by hand with
    the unit's modal history and the loads at the RECORDED front positions (the run's
    ``position`` at the unit's samples, found by time) and forces, zero after the release:
    equal to the last bit. The profile brakes by 4 m/s^2, so ``v t`` would be wrong (checked:
    metres off by the last unit)."""
    res = coupled_run
    veh = res.case.vehicle
    d = np.asarray(veh.magnet_offsets)
    b = ms.bridge.passage_quantities(res, static_correction=True)
    for ub, un in zip(b.units, res.units, strict=True):
        t = un.unit_time
        n_pass = int(np.count_nonzero(t < un.released_at))
        idx = np.searchsorted(res.time, t[:n_pass])
        assert np.array_equal(res.time[idx], t[:n_pass])
        pos = ub.history.load_positions.copy()
        pos[:, :n_pass] = res.position[idx][None, :] - d[:, None] - un.start
        forces = np.zeros((d.size, t.size))
        forces[:, :n_pass] = res.magnet_force[:, idx]
        ref = modal_history(un.guideway, t, un.unit_modal, un.unit_modal_velocity, pos, forces,
                            ub.x, un.guideway.n_modes, True)
        for q in ("deflection", "slope", "moment", "shear", "acceleration", "reactions"):
            assert np.array_equal(getattr(ub.history, q), getattr(ref, q)), q
        assert np.array_equal(ub.history.load_positions[:, :n_pass], pos[:, :n_pass])
    last = res.units[-1]
    k = int(np.searchsorted(res.time, last.unit_time[0]))
    assert abs(res.speed[0] * res.time[k] - (res.position[k] - res.position[0])) > 1.0


def test_static_envelope_is_independent_of_the_profile(coupled_run):
    """The static envelopes are the same train's static loads over each unit's influence
    lines: the same arrays for a braking and a constant-speed passage, and those of
    static_envelope on that unit's case."""
    res = coupled_run
    v_mid = 0.5 * float(res.speed.min() + res.speed.max())
    const = ms.simulate_passage(res.case, res.viaduct, speed=v_mid)
    a = ms.bridge.passage_quantities(res)
    c = ms.bridge.passage_quantities(const)
    for ua, uc, un in zip(a.units, c.units, res.units, strict=True):
        ref = static_envelope(dataclasses.replace(res.case, guideway=un.guideway), ua.x)
        for key, val in ref.items():
            assert np.array_equal(ua.static[key], val) and np.array_equal(uc.static[key], val)
    assert a.summary()["speed_max"] - a.summary()["speed_min"] > 5.0


def test_one_unit_constant_speed_passage_equals_the_steady_run_path():
    """Reference: ``maglevsim.bridge.quantities`` of the steady run of the same moving force
    at the same speed and step. A moving force leaves a unit before it enters the next, so
    every unit of the steady run responds as the passage's single unit does from rest; both
    runs take n = L / (v dt) aligned steps over the unit, so their loaded histories agree to
    rounding (1e-9 of the peak). The steady path's q' comes from fourth-order differences of
    q, the passage's is recorded: the deck acceleration (q' enters through the damping term)
    agrees to 1e-6 of its peak ((w_n h)^4 / 30 times zeta). The shear is two-valued under the
    load: where the load is on an evaluation point (to 1e-9 m; one path puts it one ulp left)
    it is left out. The static envelopes are the same function of the same unit: equal to
    the bit."""
    g = _table1(4)
    v = 0.3 * g.critical_speed
    n = 1000
    dt = L / (v * n)
    case = _mf_case(g)
    steady = ms.simulate(case, speed=v, coupling="uncoupled", dt=dt)
    res = ms.simulate_passage(case, Viaduct((g,)), speed=v, coupling="uncoupled", dt=dt)
    assert res.dt[0] == pytest.approx(dt, rel=1e-12)
    sb = ms.bridge.quantities(steady, static_correction=True)
    pb = ms.bridge.passage_quantities(res, static_correction=True).units[0]
    assert np.array_equal(sb.x, pb.x)
    for key, val in sb.static.items():
        assert np.array_equal(pb.static[key], val), key
    n_on = n  # the loaded samples: the force on the unit
    under = np.abs(sb.x[:, None] - sb.history.load_positions[0][None, :n_on]) < 1e-9
    assert under.sum() == sb.x.size - 1  # the load passes every point once (not x = L)
    for q in ("deflection", "moment", "shear", "reactions"):
        a = sb.history.reactions if q == "reactions" else sb.history.get(q)
        c = pb.history.reactions if q == "reactions" else pb.history.get(q)
        a, c = a[:, :n_on], c[:, :n_on]
        scale = np.abs(a).max()
        diff = np.abs(a - c)
        if q == "shear":
            diff = np.where(under, 0.0, diff)
        assert diff.max() < 1e-9 * scale, q
    acc_s = sb.history.acceleration[:, 2:n_on - 2]
    acc_p = pb.history.acceleration[:, 2:n_on - 2]
    assert np.abs(acc_s - acc_p).max() < 1e-6 * np.abs(acc_s).max()
    # the DAFs of both paths (the free vibration is sampled on the same step)
    for q in ("deflection", "moment", "shear"):
        assert pb.governing_daf(q) == pytest.approx(sb.governing_daf(q), rel=1e-6), q


# --------------------------------------------------------------------------- bad input
def test_bad_input_one_line_naming_the_parameter(fryba_runs, tmp_path):
    res = fryba_runs[3]
    bad = tmp_path / "limits.csv"
    bad.write_text("name,quantity,value,units,source\nx,deflection,3800,m,somewhere\n")
    cases = [
        (dict(x=[30.0]), "x=30.0 is not allowed", "unit 0 (single, 25 m)"),
        (dict(x={0: [-1.0]}), "x[0]=-1.0 is not allowed", "unit 0"),
        (dict(x={3: [1.0]}), "x=", "a mapping from evaluated units"),
        (dict(units=[1]), "units[0]=1 is not allowed", "unit indices, 0 to 0"),
        (dict(n_modes=4), "n_modes=4 is not allowed", "from 1 to 3"),
        (dict(static_correction=1), "static_correction=", "true or false"),
        (dict(checks=[bad]), "limits.csv", "missing column limit_kind"),
    ]
    for kw, head, words in cases:
        with pytest.raises(ParameterError) as info:
            ms.bridge.passage_quantities(res, **kw)
        msg = str(info.value)
        assert "\n" not in msg and head in msg and words in msg, msg
    with pytest.raises(ParameterError, match="passage_result=") as info:
        ms.bridge.passage_quantities(object())
    small = dataclasses.replace(res, case=dataclasses.replace(
        res.case, solver=dataclasses.replace(res.case.solver, max_memory=1e5)))
    with pytest.raises(BudgetExceeded) as info:
        ms.bridge.passage_quantities(small)
    msg = str(info.value)
    assert msg.startswith("x=41 points on 1 units") and "solver.max_memory" in msg, msg


def test_summary_is_flat_and_documented(coupled_run):
    """The summary a sweep uses as metrics: floats, ints and strings only; its keys are the
    documented patterns; the governing values are the units' own (max over the units)."""
    b = ms.bridge.passage_quantities(coupled_run, static_correction=True,
                                     checks=ms.bridge.checks.list_checks())
    s = b.summary()
    assert all(isinstance(v, (int, float, str)) and not isinstance(v, bool)
               for v in s.values())
    for key in ("daf_deflection", "daf_moment_sagging", "daf_moment_hogging", "daf_shear",
                "max_moment_sagging", "max_reaction", "max_deck_acceleration",
                "governing_unit_daf_moment", "min_margin_cjjt262-deflection"):
        assert key in s, key
    rows = b.to_dataframe("peaks")
    assert s["daf_moment_sagging"] == rows["daf_moment_sagging"].max()
    assert s["governing_unit_daf_moment_sagging"] == int(
        rows["unit"][rows["daf_moment_sagging"].idxmax()])
    assert s["max_reaction"] == max(float(u.history.reactions.max()) for u in b.units)
    assert s["min_margin_cjjt262-deflection"] == pytest.approx(min(
        L_u / 3800 - float(np.abs(u.history.deflection).max())
        for L_u, u in ((u.case.guideway.span_length, u) for u in b.units)), rel=1e-12)
    # single spans have no static hogging: NaN, the two-span unit governs it
    assert math.isnan(rows["daf_moment_hogging"][0]) and s["governing_unit_daf_moment_hogging"] == 1
    env = b.to_dataframe("envelope")
    assert set(env["unit"]) == {0, 1, 2}
    assert np.allclose(env["x_global"], env["x"] + np.array([coupled_run.units[k].start
                                                             for k in env["unit"]]), rtol=0,
                       atol=1e-12)
    assert len(b.to_dataframe("reactions")) == 2 + 3 + 2
    one = ms.bridge.passage_quantities(coupled_run, units=[1], static_correction=True)
    assert [u.index for u in one.units] == [1] and one.summary()["n_units"] == 1
    assert np.array_equal(one.unit(1).history.moment, b.unit(1).history.moment)
    json.dumps(s)  # JSON-able (NaN as NaN)


# --------------------------------------------------------------------------- files
def test_netcdf_round_trip(coupled_run, tmp_path):
    """save_passage_bridge / load_passage_bridge: every array and the summary come back equal
    (netCDF stores float64: to the bit); a file of another kind is one line naming it."""
    from maglevsim.io import load_passage_bridge, save_passage_bridge

    b = ms.bridge.passage_quantities(coupled_run, static_correction=True,
                                     checks=["maglev-deflection"])
    path = save_passage_bridge(b, tmp_path / "bridge.nc", histories=True)
    ds = load_passage_bridge(path)
    env = b.to_dataframe("envelope")
    for col in ("moment_max", "moment_min", "moment_static_max", "shear_daf",
                "acceleration_max", "x_global"):
        key = "point_x_global" if col == "x_global" else col
        assert np.array_equal(ds[key].values, env[col].to_numpy(), equal_nan=True), col
    rea = b.to_dataframe("reactions")
    assert np.array_equal(ds["reaction_max"].values, rea["max"].to_numpy())
    peaks = b.to_dataframe("peaks")
    assert np.array_equal(ds["daf_moment_hogging"].values, peaks["daf_moment_hogging"],
                          equal_nan=True)
    assert list(ds["span_type"].values) == list(peaks["span_type"])
    for u in b.units:
        k = u.index
        assert np.array_equal(ds[f"unit{k}_reactions"].values, u.history.reactions)
        assert np.array_equal(ds[f"unit{k}_moment"].values, u.history.moment)
        assert np.array_equal(ds[f"unit{k}_time"].values, u.time)
    got = json.loads(ds.attrs["summary_json"])
    want = b.summary()
    assert got.keys() == want.keys()
    for k, v in want.items():
        assert got[k] == v or (isinstance(v, float) and math.isnan(v) and math.isnan(got[k]))
    small = save_passage_bridge(b, tmp_path / "small.nc")  # default: no (x, t) histories
    assert "unit0_moment" not in load_passage_bridge(small)
    other = tmp_path / "other.nc"
    ms.io.save_bridge(ms.bridge.quantities(ms.simulate(
        ms.presets.cai_chen_corrected(1, 1, n_modes=2), speed_ratio=0.2,
        coupling="uncoupled")), other)
    with pytest.raises(ParameterError) as info:
        load_passage_bridge(other)
    assert str(info.value).startswith(str(other)) and "PassageBridge" in str(info.value)


def test_plots_draw_every_unit(coupled_run):
    """Each plot draws one curve (or contour set) per unit along the whole viaduct."""
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from maglevsim.plotting import bridge as pbp

    b = ms.bridge.passage_quantities(coupled_run, checks=["en1990-a2-deck-acceleration"])
    for name, draw in pbp.PASSAGE_BRIDGE_PLOTS.items():
        ax = draw(b)
        if "envelope" in name and "acceleration" not in name:
            assert len(ax.lines) >= 4 * len(b.units), name  # dynamic and static max, min
            xs = np.concatenate([ln.get_xdata() for ln in ax.lines[:4 * len(b.units)]])
            assert xs.max() == pytest.approx(coupled_run.viaduct.bounds[-1])
        plt.close(ax.figure)


# --------------------------------------------------------------------------- CLI
VIADUCT = Path(ms.__file__).parent / "data" / "cases" / "viaduct.toml"


def _invoke(args):
    from click.testing import CliRunner

    from maglevsim.cli import cli

    return CliRunner().invoke(cli, [str(a) for a in args])


def test_cli_one_command_writes_tables_plots_and_netcdf(tmp_path):
    """``maglevsim run viaduct.toml --passage --bridge ... --out DIR --json`` on the shipped
    case (3 modes to keep it quick): the files are written, bridge.nc round-trips, and the
    numbers are the library's for the same case (the JSON summary equal to passage_quantities
    of the same passage, NaN as null)."""
    import tomllib

    from maglevsim.config.overrides import apply_overrides
    from maglevsim.config.passage import load_passage, passage_from_dict
    from maglevsim.io import load_passage_bridge

    out = tmp_path / "res"
    res = _invoke(["run", VIADUCT, "--passage", "--bridge", "--static-correction",
                   "--checks", "maglev-deflection", "--modes", "3", "--out", out, "--json"])
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    for name in ("bridge.nc", "bridge_summary.json", "bridge_peaks.csv",
                 "bridge_envelope.csv", "bridge_reactions.csv", "bridge_moment_envelope.png",
                 "bridge_shear_envelope.png", "bridge_deflection_envelope.png",
                 "bridge_acceleration_envelope.png", "bridge_moment_xt.png",
                 "bridge_reactions.png", "passage.nc", "peaks.csv"):
        assert (out / name).is_file(), name
    case, _, prof = load_passage(VIADUCT)
    case = apply_overrides(case, n_modes=3)
    via, _ = passage_from_dict(tomllib.loads(VIADUCT.read_text())["passage"], case.guideway)
    api = ms.bridge.passage_quantities(ms.simulate_passage(case, via, profile=prof),
                                       static_correction=True, checks=["maglev-deflection"])
    want = api.summary()
    assert doc["bridge"].keys() == want.keys()
    for k, v in want.items():
        got = doc["bridge"][k]
        assert got == v or (got is None and math.isnan(v)), k
    ds = load_passage_bridge(out / "bridge.nc")
    assert json.loads(ds.attrs["summary_json"])["daf_moment"] == want["daf_moment"]
    assert ds["point_unit"].size == sum(u.x.size for u in api.units)
    peaks = (out / "bridge_peaks.csv").read_text().splitlines()
    assert len(peaks) == 1 + len(via.units) and "daf_moment_sagging" in peaks[0]
    assert "x_global" in (out / "bridge_envelope.csv").read_text().splitlines()[0]


def test_cli_tables_and_bad_input_one_line(tmp_path):
    """The printed tables (per-unit DAFs, peaks, margins, governing values); a checks file
    with a missing column and a memory budget below the histories' are one error line each
    (the checks file before the run)."""
    bad = tmp_path / "limits.csv"
    bad.write_text("name,quantity,value,units,source\nx,deflection,3800,m,somewhere\n")
    res = _invoke(["run", VIADUCT, "--bridge", "--checks", bad, "--modes", "2"])
    assert res.exit_code == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and "limits.csv" in lines[0]
    assert "missing column limit_kind" in lines[0] and "compil" not in res.stderr
    res = _invoke(["run", VIADUCT, "--bridge", "--modes", "2", "--max-memory", "1e7"])
    assert res.exit_code == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: x=") and "max_memory" in lines[0]
    res = _invoke(["run", VIADUCT, "--bridge", "--modes", "2"])
    assert res.exit_code == 0, res.output
    for words in ("DAF per unit", "peaks per unit", "code-check margins per unit",
                  "governing values over the viaduct", "DAF moment_hogging",
                  "note: moments, shears and reactions are the plain sum"):
        assert words in res.stdout, words
    # a rigid-contact vehicle of the library over the same viaduct (contact_passage)
    res = _invoke(["run", VIADUCT, "--vehicle", "biggs", "--bridge", "--modes", "2", "--json"])
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)["bridge"]
    assert doc["n_units"] == 9 and doc["governing_unit_daf_moment_hogging"] == 5


def test_deck_acceleration_against_the_recorded_deck_velocity(coupled_run):
    """Deck acceleration (modal equations with the recorded forces and positions) against the
    time derivative of the recorded deck velocity ``sum q_n' phi_n`` (the kernel integrates q'
    itself), by second-order differences on the non-uniform record (np.gradient), at three
    points of every unit. Tolerance 1 % of the unit's peak acceleration: the difference's error
    (w_n h)^2 / 6 is 1.5 % of the top mode's part at w_6 h <= 0.3 and less for the modes that
    carry the acceleration (measured 4e-4 to 3.6e-3). The first and last two samples are left
    out (one-sided)."""
    b = ms.bridge.passage_quantities(coupled_run)
    for ub, un in zip(b.units, coupled_run.units, strict=True):
        g = un.guideway
        xs = np.array([0.25, 0.5, 0.8]) * g.unit_length
        phi = beam.shape_derivatives(g, xs, 0)
        vel = phi.T @ un.unit_modal_velocity
        fd = np.gradient(vel, ub.time, axis=1, edge_order=2)[:, 2:-2]
        acc = ms.bridge.passage_quantities(coupled_run, x=xs, units=[ub.index]).units[0]
        a = acc.history.acceleration[:, 2:-2]
        assert np.abs(fd - a).max() < 1e-2 * np.abs(a).max(), ub.index


def test_simple_spans_only_have_no_hogging_daf(fryba_runs):
    """No static hogging moment on a simple span: the hogging DAF is NaN, its unit -1."""
    s = ms.bridge.passage_quantities(fryba_runs[3]).summary()
    assert math.isnan(s["daf_moment_hogging"]) and s["governing_unit_daf_moment_hogging"] == -1
    assert math.isnan(s["governing_x_daf_moment_hogging"])
    assert s["daf_moment"] == s["daf_moment_sagging"]


def test_user_modal_data_units_are_refused_before_the_run():
    """Units given by user modal data have no closed-form shape derivatives here (not yet):
    the library names the unit, the CLI refuses --bridge in one line before the run."""
    from maglevsim.bridge.passage import check_built_in
    from maglevsim.config.passage import load_passage

    path = VIADUCT.parent / "modal-viaduct.toml"
    _, via, _ = load_passage(path)
    with pytest.raises(ParameterError, match="unit 1 is a ModalGuideway"):
        check_built_in(via.units)
    check_built_in(via.units, [0])  # the built-in unit alone is fine
    res = _invoke(["run", path, "--bridge"])
    assert res.exit_code == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: --bridge=True is not allowed")
    assert "compil" not in res.stderr  # refused before the run
