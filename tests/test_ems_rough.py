"""EMS levitation over a rough guideway (issue 13: the gap includes r(x); extension point 3).

References and tolerances:

* a zero profile (``scale = 0``): the run is the smooth EMS transit, bit for bit (adding
  ``r = 0`` and ``v r' = 0`` changes no arithmetic);
* the input matrices of the linear model (``ems/response.py``, R1): on a flexible guideway
  the irregularity enters exactly where the deflection ``Phi q`` does, so the state matrix's
  columns for ``q`` and ``q'`` (``ems/linear.py``, checked against finite differences in
  ``tests/test_ems_linear.py``) equal ``B_r Phi`` and ``B_rdot Phi`` in every row but the
  guideway's own kinematics, stiffness and damping (to round-off, 1e-12 of the column's scale);
* a small harmonic irregularity on a rigid guideway: the steady harmonic amplitude (complex:
  amplitude and phase) of the gap and of the car-body acceleration from the nonlinear time
  run, fitted over its last 10 periods, equals the linear model's frequency response
  (R2) within 2e-5 relative. Budget: the magnet's nonlinearity at a / delta0 = 1e-3 (second
  harmonics are orthogonal to the fit; the fundamental moves by O((a / delta0)^2), measured
  2e-6), the profile's linear interpolation (sinc^2(k dx / 2): 3.3e-6 at dx = lambda/1000),
  RK4 ((w dt)^4 / 120 ~ 1e-11) and the start transient (decay exp(-7.2 / s x 6 s) ~ 1e-19);
* the statistics are :func:`maglevsim.runs.rough.ride_statistics` of the run's car acceleration
  (the same call, exactly) and the gap margin / current of the recorded histories.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from click.testing import CliRunner

import maglevsim as ms
from maglevsim.config import case as config
from maglevsim.ems import EmsMagnet, EmsSuspension, GapController
from maglevsim.errors import ParameterError
from maglevsim.model.irregularity import Irregularity
from maglevsim.runs.ems import transit
from maglevsim.runs.ems_rough import STATISTICS, rough_transit
from maglevsim.stability import ems as linear
from maglevsim.stability.ems_response import harmonic_response, input_matrices

MAGNET = dict(turns=270, pole_area=0.115, nominal_gap=0.010, gap_min=0.001, gap_max=0.025,
              resistance=1.0, current_max=60.0, voltage_max=300.0)


def _case(ctl: dict | None = None) -> ms.Case:
    """One car on one EMS magnet (issue 13's magnet and gains) over the 24 m test beam."""
    base = ms.presets.cai_chen(n_magnets=1).with_vehicle(
        car_body_mass=2437.5, magnet_mass=300.0, secondary_stiffness=2.0e7,
        secondary_damping=5000.0, car_length=4.8).with_guideway(
        span_length=24.0, mass_per_length=400.0, bending_stiffness=1.68e9,
        damping_ratio=0.02, n_modes=2)
    law = ctl or dict(law="pd", kp=5500.0, kd=50.0, current_gain=65.0)
    return dataclasses.replace(base, ems=EmsSuspension(EmsMagnet(**MAGNET),
                                                       GapController(**law)))


def test_zero_profile_is_the_smooth_run_bit_for_bit():
    case = _case()
    irr = Irregularity(harmonic=(1e-3, 12.0), scale=0.0, units=14, settle=0.0)
    rough = rough_transit(dataclasses.replace(case, irregularity=irr), 60.0)
    r = rough.result
    every = int(round((r.time[1] - r.time[0]) / r.dt))
    smooth = transit(case, 60.0, 14, record_every=every)
    assert r.status == smooth.status == "ok"
    for name in ("time", "gap", "gap_rate", "current", "voltage", "magnet_force",
                 "displacement", "velocity", "acceleration", "modal", "electrical_input"):
        np.testing.assert_array_equal(getattr(r, name), getattr(smooth, name), err_msg=name)
    # the statistics: rough.py's own function on the run's car acceleration, and the gaps
    from maglevsim.runs.rough import ride_statistics

    st = rough.statistics
    ride = ride_statistics(r.time, r.car_acceleration, 0.0)
    for key, value in ride.items():
        assert np.array_equal(np.asarray(st[key]), np.asarray(value)), key
    assert set(st) == set(STATISTICS) | set(ride)
    assert st["min_gap_margin"][0] == r.min_gap_margin()[0]  # settle = 0: the whole run
    assert st["current_rms"][0] == pytest.approx(np.sqrt(np.mean(r.current[0] ** 2)),
                                                 rel=1e-15)
    assert r.stability.verdict == "not computed" and "rough" in r.stability.reason


@pytest.mark.parametrize("ctl", [None, dict(law="pid", kp=5500.0, kd=50.0, ki=2000.0,
                                            derivative_filter=1e-3, current_lag=2e-3,
                                            rate="gap")])
def test_input_matrices_are_the_deflection_columns(ctl):
    case = _case(ctl)
    lin = linear.linearise(case.vehicle, case.ems.magnet, case.ems.controller,
                           case.guideway, x_front=14.4)
    Br, Brd = input_matrices(lin)
    p = lin.parts
    nd, nq = p.nd, p.nq
    Q, QD = slice(2 * nd, 2 * nd + nq), slice(2 * nd + nq, 2 * nd + 2 * nq)
    A = lin.A.copy()
    # the guideway's own kinematics, modal stiffness and damping are not a gap input
    A[Q, QD] -= np.eye(nq)
    A[QD, Q] += np.diag(p.omega**2)
    A[QD, QD] += np.diag(2.0 * p.zeta * p.omega)
    for cols, B in ((Q, Br), (QD, Brd)):
        scale = np.abs(A[:, cols]).max()
        np.testing.assert_allclose(A[:, cols], B @ p.Phi, rtol=0, atol=1e-12 * scale)


def test_harmonic_response_of_the_time_run_is_the_linear_frequency_response():
    case = _case()
    v, lam, a = 60.0, 12.0, 1e-5  # 5 Hz; a / delta0 = 1e-3
    irr = Irregularity(harmonic=(a, lam), units=20, settle=0.0, rigid_guideway=True,
                       dx=lam / 1000)
    r = rough_transit(dataclasses.replace(case, irregularity=irr), v).result
    assert r.status == "ok"
    lin = linear.linearise(case.vehicle, case.ems.magnet, case.ems.controller, None)
    assert linear.analyse(lin).margin > 5.0  # stable: the transient decays (1/s)
    h = harmonic_response(lin, v, a, lam)
    w = 2 * np.pi * v / lam
    sel = r.time >= r.time[-1] - 10 * 2 * np.pi / w
    t = r.time[sel]
    X = np.column_stack([np.ones(t.size), np.cos(w * t), np.sin(w * t)])

    def amplitude(y):  # y ~ c + Re(C e^{i w t}): C = A - i B for A cos + B sin
        c = np.linalg.lstsq(X, y[sel], rcond=None)[0]
        return c[1] - 1j * c[2]

    car = case.vehicle.dof_labels.index("car1")
    gap = amplitude(r.gap[0] - MAGNET["nominal_gap"])
    acc = amplitude(r.car_acceleration[0])
    assert abs(gap / h.gap[0] - 1) <= 2e-5
    assert abs(acc / h.acceleration[car] - 1) <= 2e-5
    assert abs(h.gap[0]) > 0.5 * a  # a real response, not a vanishing one


def test_bad_input_and_events():
    case = _case()
    with pytest.raises(ParameterError, match="irregularity"):
        rough_transit(case, 60.0)
    irr = Irregularity(harmonic=(1e-3, 12.0), units=2, samples=3)
    with pytest.raises(ParameterError, match="samples=3"):
        rough_transit(dataclasses.replace(case, irregularity=irr), 60.0)
    # a 20 mm bump on a rigid guideway: the gap closes below gap_min, the run ends there
    irr = Irregularity(harmonic=(0.02, 24.0), units=4, settle=0.0, rigid_guideway=True)
    out = rough_transit(dataclasses.replace(case, irregularity=irr), 60.0)
    assert out.result.status != "ok" and out.statistics == {}
    assert out.summary()["rough"]["statistics"] == {}
    assert np.isfinite(out.result.gap).all()


def test_cli_runs_an_ems_case_over_its_irregularity(tmp_path):
    from maglevsim.cli import cli

    irr = Irregularity(harmonic=(1e-4, 12.0), units=14, settle=24.0)
    case = dataclasses.replace(_case(), irregularity=irr)
    path = tmp_path / "rough-ems.toml"
    path.write_text(config.case_to_toml(case) + "\n")
    run = CliRunner()
    res = run.invoke(cli, ["run", str(path), "--speed", "60", "--json"])
    assert res.exit_code == 0, res.output
    got = json.loads(res.stdout)
    ref = rough_transit(config.load_case(path), 60.0).summary()
    assert got == json.loads(json.dumps(ref))
    assert got["rough"]["statistics"]["a_w"][0] > 0
    res = run.invoke(cli, ["run", str(path), "--speed", "60", "--out", str(tmp_path / "o")])
    assert res.exit_code == 0, res.output
    assert "min gap margin" in res.stdout and "status: ok" in res.stdout
    assert (tmp_path / "o" / "result.nc").exists()
    res = run.invoke(cli, ["run", str(path), "--hover"])
    assert res.exit_code != 0 and "not yet" in res.output
    assert "Traceback" not in res.output
