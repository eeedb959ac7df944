"""The vehicle library (``maglevsim.model.vehicles``), each preset against an independent reference.

References and tolerances:

* **moving force** (Fryba 1999, "Vibration of solids and structures under moving loads",
  3rd ed., Ch. 1; reference data also in Olsson 1991, J. Sound Vib. 145(2) 299-307): the modal
  series of a damped simply supported beam under a constant force entering it at rest, each
  mode's Duhamel integral in closed form (written out below, not taken from the library). With
  the same number of modes the only difference is RK4's truncation error, ``O((w_max dt)^4)``:
  for 10 modes at the automatic step ``w_max dt`` is about 0.04, so ``1e-7`` of the peak is a
  generous bound (measured 3e-9).
* **moving-force moment** at midspan (M = -EI w'', the kernel's probes) against the same
  series' moment; RK4's error by step halving (the moment weighs the high modes more).
* **train of moving forces**: the superposition of the single-force closed form, each force
  entering at its own time (linearity; Fryba 1999, Ch. 1); same tolerance.
* **quarter car**: the same equations (two vehicle DOFs, Eq. 25 modal beam) integrated by
  ``scipy.integrate.solve_ivp`` (DOP853, rtol 1e-11) in this file, over one unit from the static
  equilibrium on the rigid approach; RK4's error is estimated by step halving (order 4:
  ``|z(dt) - z(dt/2)| * 16/15``) and the check allows twice that plus DOP853's ``1e-9`` of scale
  (measured: 3e-12 to 5e-10 of each group's scale, below the estimates).

The rigid-contact models (moving mass, sprung mass with no unsprung mass, Biggs) are not in the
library yet: ``get`` refuses them by name (tested).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import maglevsim as ms
from maglevsim.errors import ParameterError
from maglevsim.model import vehicles
from maglevsim.model.guideway import Guideway
from maglevsim.model.vehicle import GRAVITY
from maglevsim.solver import System, advance_chunk, slots_needed

GW = Guideway(span_length=25.0, bending_stiffness=7.16e9, mass_per_length=1820.0, n_modes=10,
              damping_ratio=0.03)  # Cai & Chen Table 1 guideway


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


def test_moving_force_midspan_deflection_is_frybas_series():
    p = vehicles.get("moving-force")
    case = ms.Case(vehicle=p.vehicle, guideway=GW)
    v = 0.5 * GW.critical_speed
    res = ms.simulate(case, speed=v, coupling=p.coupling)
    t = res.unit_time - res.unit_time[0]  # the force enters the reported unit at its start
    on = t <= GW.span_length / v * (1 + 1e-12)
    w = res.deflection(0.5)[0][on]
    ref = fryba_midspan(t[on], -p.static_load, v, GW)
    assert np.abs(w - ref).max() <= 1e-7 * np.abs(ref).max()  # RK4 truncation (docstring)
    # and the peak is the dynamic one: above the static y_m at half the critical speed
    assert np.abs(ref).max() > 1.2 * res.static_deflection


def test_moving_force_midspan_moment_is_frybas_series():
    # the bending moment M = -EI w'' at midspan (the kernel's probes, extension point 5)
    # against the closed-form series M(L/2, t) = -EI sum_n q_n(t) phi_n''(L/2),
    # phi_n'' = -sqrt(2) (n pi / L)^2 sin(n pi x / L) (Fryba 1999, Ch. 1); same modes, so
    # RK4's truncation only, which weighs the high modes (n^2) more than in the deflection:
    # estimated by step halving (order 4: |M(dt) - M(dt/2)| / 15, max norm), allowed twice
    from maglevsim.solver import model as mdl

    p = vehicles.get("moving-force")
    veh = p.vehicle
    system = System(veh, GW, slots_needed(veh, GW))
    v = 0.5 * GW.critical_speed
    EI, L = GW.bending_stiffness, GW.span_length
    k = np.pi * np.arange(1, GW.n_modes + 1) / L
    curv = -np.sqrt(2) * k**2 * np.sin(k * L / 2)
    runs = []
    for n in (2000, 4000):
        dt = L / (v * n)
        ext = mdl.no_extensions(1, GW.n_modes, probes=mdl.probes_at(GW, [0.5]))
        model = mdl.build_model(veh, GW, system.n_slots, ms.solver.get_scheme(p.coupling), dt,
                                extensions=ext)
        y, yd = veh.static_equilibrium(), np.zeros(veh.n_dof)
        q, qd = np.zeros((system.n_slots, GW.n_modes)), np.zeros((system.n_slots, GW.n_modes))
        ch, done = advance_chunk(system, p.coupling, n, dt, 0.0, v, y, yd, q, qd, model=model)
        assert done == n
        runs.append(-EI * ch.probe[:, 0, 0, 2])
    t = np.arange(4000) * (L / (v * 4000))
    M_ref = -EI * sum(fryba_modal(j, t, -p.static_load, v, GW) * curv[j]
                      for j in range(GW.n_modes))
    rich = np.abs(runs[0] - runs[1][::2]).max() / 15
    err = np.abs(runs[1] - M_ref).max()
    assert err <= 2 * rich + 1e-12 * np.abs(M_ref).max()
    assert err <= 1e-6 * np.abs(M_ref).max()  # and small (measured 1.4e-8, 1.0 x the estimate)
    # the peak is of the order of the static P L / 4 (hogging sign: M = -EI w'', w upward)
    assert 0.5 < np.abs(M_ref).max() / (p.static_load * L / 4) < 2.0


def test_moving_forces_train_is_the_superposition_of_single_forces():
    p = vehicles.get("moving-forces", n_cars=1, n_magnets=4)
    veh = p.vehicle
    case = ms.Case(vehicle=veh, guideway=GW)
    v = 0.4 * GW.critical_speed
    res = ms.simulate(case, speed=v, coupling=p.coupling)
    # the reported unit: the front magnet enters at unit_time[0]; magnet j at d_j / v later.
    # The train (18.75 m) is shorter than the span: up to the front magnet's exit every force
    # that has entered is still on the span, so the closed forms superpose.
    t = res.unit_time - res.unit_time[0]
    on = t <= GW.span_length / v * (1 + 1e-12)
    forces = veh.static_magnet_forces()
    ref = np.zeros(on.sum())
    phi_mid = GW.shapes(0.5 * GW.span_length)[0][:, 0]
    for f, d in zip(forces, veh.magnet_offsets, strict=True):
        tj = t[on] - d / v
        entered = tj >= 0
        for n in range(GW.n_modes):
            ref[entered] += fryba_modal(n, tj[entered], f, v, GW) * phi_mid[n]
    w = res.deflection(0.5)[0][on]
    assert np.abs(w - ref).max() <= 1e-7 * np.abs(ref).max()  # RK4 truncation (docstring)


def _quarter_car_rhs(veh, gw, v):
    """The quarter car on the modal beam, written here from the equations of
    ``maglevsim.model.vehicles`` (not from the library's matrices): state
    [y_s, y_u, y_s', y_u', q_1..q_n, q_1'..q_n'], the unsprung mass at x = v t."""
    ms_, mu = veh.car_body_mass, veh.magnet_mass
    ks, cs = veh.secondary_stiffness, veh.secondary_damping
    kc, cc = veh.primary_stiffness, veh.primary_damping
    L, m, nm = gw.span_length, gw.mass_per_length, gw.n_modes
    w, z = gw.modes.freq_rad, gw.modes.damping_ratio
    lam = np.pi * np.arange(1, nm + 1) / L

    def rhs(t, s):
        ys, yu, vs, vu = s[:4]
        q, qd = s[4:4 + nm], s[4 + nm:]
        x = v * t
        phi = np.sqrt(2) * np.sin(lam * x)
        dphi = np.sqrt(2) * lam * np.cos(lam * x)
        u = q @ phi
        ud = qd @ phi + v * (q @ dphi)
        f = kc * (yu - u) + cc * (vu - ud)  # on the guideway, upward positive
        fs = ks * (ys - yu) + cs * (vs - vu)
        acc_s = -fs / ms_ - GRAVITY
        acc_u = (fs - f) / mu - GRAVITY
        qdd = -2 * z * w * qd - w**2 * q + f * phi / (m * L)
        return np.concatenate([[vs, vu, acc_s, acc_u], qd, qdd])

    return rhs


def test_quarter_car_matches_an_independent_dop853_integration():
    p = vehicles.get("quarter-car")
    veh = p.vehicle
    gw = Guideway(span_length=25.0, bending_stiffness=7.16e9, mass_per_length=1820.0,
                  n_modes=4, damping_ratio=0.03)
    case = ms.Case(vehicle=veh, guideway=gw)
    system = System(veh, gw, slots_needed(veh, gw))
    v = 0.3 * gw.critical_speed
    n = 2000
    T = gw.span_length / v
    y0 = veh.static_equilibrium()
    finals = {}
    for k in (n, 2 * n):
        y, yd = y0.copy(), np.zeros(2)
        q, qd = np.zeros((system.n_slots, 4)), np.zeros((system.n_slots, 4))
        _, done = advance_chunk(system, p.coupling, k, T / k, 0.0, v, y, yd, q, qd,
                                kernel="scalar")
        assert done == k
        finals[k] = np.concatenate([y, yd, q[0], qd[0]])
    s0 = np.concatenate([y0, [0.0, 0.0], np.zeros(8)])
    sol = solve_ivp(_quarter_car_rhs(veh, gw, v), (0.0, T), s0, method="DOP853", rtol=1e-11,
                    atol=1e-14)
    ref = sol.y[:, -1]
    # compare the dynamic parts, each group on its own scale
    rich = np.abs(finals[n] - finals[2 * n]) * 16 / 15
    for sl in (slice(0, 2), slice(2, 4), slice(4, 8), slice(8, 12)):
        scale = np.abs(ref[sl] - s0[sl]).max()
        err = np.abs(finals[2 * n][sl] - ref[sl]).max()
        assert err <= 2 * rich[sl].max() + 1e-9 * scale, (sl, err, rich[sl].max(), scale)
    assert case.vehicle is veh


@pytest.mark.parametrize("name", sorted(vehicles.NOT_YET))
def test_rigid_contact_models_are_refused_as_not_yet(name):
    with pytest.raises(ParameterError, match=r"^vehicle=.*not available yet"):
        vehicles.get(name)


def test_unknown_vehicle_name_is_one_line_naming_the_parameter():
    with pytest.raises(ParameterError) as exc:
        vehicles.get("moving-forse")
    msg = str(exc.value)
    assert msg.startswith("vehicle='moving-forse'") and "\n" not in msg
    assert "moving-force" in msg


def test_library_keywords_are_checked():
    with pytest.raises(ParameterError, match="n_magnet"):
        vehicles.get("moving-forces", n_magnet=3)
    with pytest.raises(ParameterError, match="n_magnets"):
        vehicles.get("moving-forces", n_magnets=0)


# ------------------------------------------------------------------ CLI
def _cli(args):
    from click.testing import CliRunner

    from maglevsim.cli import cli

    return CliRunner().invoke(cli, [str(a) for a in args])


def test_cli_run_vehicle_is_the_library_case_with_its_coupling():
    import json

    res = _cli(["run", "--preset", "cai-chen", "--modes", "4", "--vehicle", "moving-force",
                "--speed", "100", "--json"])
    assert res.exit_code == 0, res.output
    s = json.loads(res.output)
    assert s["coupling"] == "uncoupled" and s["n_magnets"] == 1
    case = vehicles.with_vehicle(ms.presets.cai_chen(n_modes=4), vehicles.get("moving-force"))
    ref = ms.simulate(case, speed=100.0, coupling="uncoupled")
    assert s["max_deflection_ratio"]["0.5"] == ref.deflection_ratio[0.5]


@pytest.mark.parametrize(("args", "start"), [
    (["--vehicle", "moving-forse"], "error: --vehicle='moving-forse'"),
    (["--vehicle", "biggs"], "error: --vehicle='biggs'"),
    (["--vehicle", "moving-force", "--coupling", "coupled"], "error: --coupling='coupled'"),
    (["--vehicle", "quarter-car", "--cars", "2"], "error: --cars=2"),
])
def test_cli_bad_vehicle_is_one_error_line(args, start):
    res = _cli(["run", "--speed", "100", *args])
    assert res.exit_code == 2
    lines = res.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(start), res.output


def test_cli_presets_lists_the_library():
    res = _cli(["presets"])
    assert res.exit_code == 0
    for name in [*vehicles.LIBRARY, *vehicles.NOT_YET]:
        assert any(line.startswith(name + " ") for line in res.output.splitlines()), name


def test_kernel_records_a_magnet_on_a_support_on_the_span_it_enters():
    # what the steady-state kernel records (docs/architecture.md, "What is recorded at a
    # support"): at a step start with the front magnet exactly on the support between unit 0
    # and unit 1, the unit is decided at the step's midpoint, so the recorded u, u' and force
    # are the entering span's (the right-hand limit): u = 0 on both sides, and the primary's
    # force F = k_p (y - u) + c_p (y' - u') with u' = v sum q_1 phi'(0) of unit 1, not
    # v sum q_0 phi'(L) of unit 0 (they differ: the deflected guideway has a kink there).
    case = ms.presets.cai_chen_corrected(n_cars=1, n_magnets=2, n_modes=4)
    veh, gw = case.vehicle, case.guideway
    system = System(veh, gw, slots_needed(veh, gw))
    v, n = 100.0, 1000  # 25 m in 1000 steps: the front magnet reaches x = 25 m at step 1000
    dt = gw.span_length / (v * n)
    y, yd = veh.static_equilibrium(), np.zeros(veh.n_dof)
    q, qd = np.zeros((system.n_slots, 4)), np.zeros((system.n_slots, 4))
    ch, done = advance_chunk(system, "coupled", n + 1, dt, 0.0, v, y, yd, q, qd,
                             kernel="scalar")
    assert done == n + 1
    i, m = n, 0
    d = veh.magnet_dof[m]
    dphi0 = gw.shapes(0.0)[1][:, 0]
    dphiL = gw.shapes(gw.span_length)[1][:, 0]
    q0, q1 = ch.q[i, 0], ch.q[i, 1 % system.n_slots]
    assert ch.u[i, m] == pytest.approx(0.0, abs=1e-15)
    kp, cp = veh.primary_stiffness, veh.primary_damping
    entering = kp * ch.y[i, d] + cp * (ch.yd[i, d] - v * (q1 @ dphi0))
    leaving = kp * ch.y[i, d] + cp * (ch.yd[i, d] - v * (q0 @ dphiL))
    scale = abs(ch.force[i, m])
    assert abs(ch.force[i, m] - entering) <= 1e-12 * scale
    assert abs(leaving - entering) > 1e-6 * scale  # the two limits are distinguishable
