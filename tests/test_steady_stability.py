"""The stability of the periodic steady state reported with a steady-state Result and an EMS
transit (issue 13: "report it with every steady-state result").

References:

* the number: :func:`maglevsim.stability.monodromy.monodromy` called here on the same case,
  speed, coupling and step argument: the same numbers, exactly (the monodromy itself is
  checked against Floquet's exp(lambda T_u), the steady iteration's decay and the EMS
  transit in ``tests/test_monodromy.py``);
* the verdict rule (:func:`maglevsim.stability.periodic.verdict_of`): its band
  ``|rho - 1| <= MARGINAL_TOL`` on both sides, and an undamped vehicle (no primary or secondary
  damping) whose Floquet multipliers lie on the unit circle (|exp(i w T)| = 1): marginal;
* the band's justification: the two methods (difference columns, ARPACK) agree on the same
  map to ``MARGINAL_TOL / 10``;
* nothing else changes: the Result's other fields are bit for bit those of the run without
  the stability (the golden files are checked by ``tests/test_golden.py``, default off).
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

import maglevsim as ms
from maglevsim import io
from maglevsim.config import case as config
from maglevsim.errors import ParameterError
from maglevsim.runs import schema
from maglevsim.stability.monodromy import monodromy
from maglevsim.stability.periodic import (
    MARGINAL_TOL,
    PeriodicStability,
    periodic_stability,
    verdict_of,
)


def _small():
    return ms.presets.get("cai-chen-corrected", n_cars=1, n_magnets=1, n_modes=3)


def test_result_carries_the_monodromy_of_its_speed(tmp_path):
    case = _small()
    res = ms.simulate(case, speed_ratio=0.3, coupling="uncoupled", stability=True)
    ref = monodromy(case, res.speed, "uncoupled", method="columns")
    st = res.stability
    assert st.spectral_radius == ref.spectral_radius and st.rate == ref.rate
    assert st.unit_periods == ref.applications and st.method == "columns"
    assert st.verdict == "stable" and ref.spectral_radius < 1 - MARGINAL_TOL
    assert st.fixed_point_found and st.reason == ""
    # the cost estimate (2 n + 3 for the affine map) is what was spent
    assert st.estimated_unit_periods >= st.unit_periods
    # the summary, the repr and the file carry it
    doc = res.summary()["stability"]
    assert doc["spectral_radius"] == ref.spectral_radius and doc["verdict"] == "stable"
    assert "spectral radius of the unit-to-unit map" in repr(res)
    back = io.load(io.save(res, tmp_path / "r.nc"))
    assert back == res and back.stability == st
    # nothing else changes: the run without it is the same, bit for bit
    plain = ms.simulate(case, speed_ratio=0.3, coupling="uncoupled")
    assert plain.solver == res.solver
    for f in schema.RESULT_FIELDS:
        assert schema.values_equal(getattr(plain, f.name), getattr(res, f.name)), f.name
    assert plain.stability.verdict == "not computed"
    assert "not requested" in plain.stability.reason
    assert math.isnan(plain.stability.spectral_radius)
    assert plain.summary()["stability"]["spectral_radius"] is None  # JSON null, not NaN
    assert io.load(io.save(plain, tmp_path / "p.nc")) == plain


def test_auto_computes_within_its_bound_and_says_why_not_beyond(monkeypatch):
    from maglevsim.stability import periodic as ss

    case = _small()
    v = 0.3 * case.guideway.critical_speed
    auto = ms.simulate(case, v, stability="auto")
    assert auto.stability.computed  # 2 n + 3 = 23 unit periods, within 200
    assert auto.stability == periodic_stability(case, v, mode=True,
                                                units_run=auto.units_simulated)
    monkeypatch.setattr(ss, "AUTO_MAX_UNIT_PERIODS", 10)
    over = ms.simulate(case, v, stability="auto")
    assert over.stability.verdict == "not computed"
    assert "exceeds the bound of 10" in over.stability.reason
    assert over.stability.estimated_unit_periods == auto.stability.estimated_unit_periods
    with pytest.raises(ParameterError, match="stability='yes'"):
        ms.simulate(case, v, stability="yes")


def test_unconverged_run_reports_no_stability():
    case = _small().with_solver(max_units=2)
    res = ms.simulate(case, speed_ratio=0.3, stability=True)
    assert not res.steady_state and res.stability.verdict == "not computed"
    assert "steady state was not found" in res.stability.reason


def test_verdict_rule_and_its_band():
    assert verdict_of(1.0 - 2 * MARGINAL_TOL) == "stable"
    assert verdict_of(1.0 + 2 * MARGINAL_TOL) == "unstable"
    assert verdict_of(1.0 - 0.5 * MARGINAL_TOL) == "marginal"
    assert verdict_of(1.0 + 0.5 * MARGINAL_TOL) == "marginal"
    assert verdict_of(math.inf) == "unstable"
    # an undamped vehicle on the uncoupled guideway: multipliers exp(+-i w T_u) on the unit
    # circle (RK4 and the differences move them by ~1e-8, within the band)
    case = _small().with_vehicle(primary_damping=0.0, secondary_damping=0.0)
    v = 0.3 * case.guideway.critical_speed
    st = periodic_stability(case, v, "uncoupled", mode=True)
    assert st.verdict == "marginal" and abs(st.spectral_radius - 1) <= MARGINAL_TOL
    # the band is above the resolution of rho: the two methods agree to MARGINAL_TOL / 10
    case = _small()
    a = monodromy(case, v, method="arnoldi").spectral_radius
    c = monodromy(case, v, method="columns").spectral_radius
    assert abs(a - c) <= MARGINAL_TOL / 10


def test_equality_and_summary_of_a_not_computed_stability():
    assert [f.name for f in dataclasses.fields(PeriodicStability)] == [
        f.name for f in schema.STABILITY_FIELDS]
    a = PeriodicStability("not computed", reason="x")
    assert a == PeriodicStability("not computed", reason="x")  # NaN fields compare equal
    assert a != PeriodicStability("not computed", reason="y")
    assert json.loads(json.dumps(a.summary()))["rate"] is None


# ---------------------------------------------------------------------------------- EMS
MAGNET = dict(turns=270, pole_area=0.115, nominal_gap=0.010, gap_min=0.001, gap_max=0.025,
              resistance=1.0, current_max=60.0, voltage_max=300.0)


def _ems_case(kp: float = 5500.0) -> ms.Case:
    """One car on one EMS magnet (issue 13's Li et al. magnet and gains, Wang et al.
    masses) over the 24 m test beam with two modes: a small map (9 states)."""
    from maglevsim.ems import EmsMagnet, EmsSuspension, GapController

    base = ms.presets.cai_chen(n_magnets=1).with_vehicle(
        car_body_mass=2437.5, magnet_mass=300.0, secondary_stiffness=2.0e7,
        secondary_damping=5000.0, car_length=4.8).with_guideway(
        span_length=24.0, mass_per_length=400.0, bending_stiffness=1.68e9,
        damping_ratio=0.02, n_modes=2)
    ctl = GapController(law="pd", kp=kp, kd=50.0, current_gain=65.0)
    return dataclasses.replace(base, ems=EmsSuspension(EmsMagnet(**MAGNET), ctl))


@pytest.mark.parametrize("kp, verdict", [(5500.0, "stable"), (2000.0, "unstable")])
def test_ems_transit_reports_the_monodromy_at_its_speed(kp, verdict):
    from maglevsim.runs.ems import transit
    from maglevsim.solver import ems as control

    case = _ems_case(kp)
    res = transit(case, 60.0, 2, stability=True)
    ref = monodromy(case, 60.0, dt=control.default_step(case)[0], method="columns")
    assert res.stability.spectral_radius == ref.spectral_radius
    assert res.stability.verdict == verdict
    if verdict == "unstable":  # k_p below 2 W / (delta0 k_F): a unit period runs away
        assert res.status == "contact" and math.isinf(ref.spectral_radius)
    doc = res.summary()["stability"]
    assert doc["verdict"] == verdict
    if verdict == "unstable":  # strict JSON: no Infinity
        assert doc["spectral_radius"] is None and "ran away" in res.stability.text()
    assert transit(case, 60.0, 1).stability.verdict == "not computed"  # default off


def test_cli_reports_it_by_default_and_skips_it_on_request(tmp_path):
    from maglevsim.cli import cli

    run = CliRunner()
    args = ["run", "--preset", "cai-chen-corrected", "--cars", "1", "--magnets", "1",
            "--modes", "3", "--speed", "80"]
    res = run.invoke(cli, args + ["--json"])
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)["stability"]
    case = ms.presets.get("cai-chen-corrected", n_cars=1, n_magnets=1, n_modes=3)
    assert doc["spectral_radius"] == monodromy(case, 80.0).spectral_radius
    assert doc["verdict"] == "stable"
    res = run.invoke(cli, args + ["--no-stability", "--out", str(tmp_path / "o")])
    assert res.exit_code == 0, res.output
    assert "not computed: not requested" in res.stdout
    back = io.load(tmp_path / "o" / "result.nc")
    assert back.stability.verdict == "not computed"
    text = run.invoke(cli, args).stdout
    assert "spectral radius of the" in text and "stable" in text


def test_cli_ems_transit_prints_its_stability(tmp_path):
    from maglevsim.cli import cli

    case = _ems_case()
    path = tmp_path / "ems.toml"
    path.write_text(config.case_to_toml(case) + "\n")
    res = CliRunner().invoke(cli, ["run", str(path), "--speed", "60", "--json", "--out",
                                   str(tmp_path / "o")])
    assert res.exit_code == 0, res.output
    from maglevsim.solver import ems as control

    ref = monodromy(case, 60.0, dt=control.default_step(case)[0])
    assert json.loads(res.stdout)["stability"]["spectral_radius"] == ref.spectral_radius
    back = io.load_ems(tmp_path / "o" / "result.nc")
    assert back.stability.spectral_radius == ref.spectral_radius
    assert np.isfinite(back.gap).all()
