"""The run-time warning for a vehicle no one could build (Table 1 as printed)."""

import warnings

import pytest
from click.testing import CliRunner

import maglevsim as ms
from maglevsim.cli import cli
from maglevsim.model import plausibility
from maglevsim.model.plausibility import GRAVITY, PlausibilityWarning


def test_printed_table1_sags_51_m():
    t = ms.presets.TABLE1
    q = plausibility.quantities(ms.presets.cai_chen(n_magnets=8).vehicle)
    # closed forms from Table 1's totals (per car: independent of N)
    sec = t["car_body_mass"] * GRAVITY / t["secondary_stiffness"]
    pri = (t["car_body_mass"] + t["magnet_mass"]) * GRAVITY / t["primary_stiffness"]
    assert q["secondary_deflection"] == pytest.approx(sec, rel=1e-12)
    assert q["primary_deflection"] == pytest.approx(pri, rel=1e-12)
    assert sec + pri == pytest.approx(51.4, abs=0.1)  # issue 9: "about 51 m below"
    assert q["secondary_frequency"] == pytest.approx(0.112, abs=1e-3)  # "0.11 Hz"
    found = plausibility.check_vehicle(ms.presets.cai_chen().vehicle)
    assert any(f.startswith("vehicle.secondary_stiffness=") for f in found)
    assert any(f.startswith("vehicle.primary_stiffness=") for f in found)


@pytest.mark.parametrize("table1", ["per-car", "per-magnet"])
def test_corrected_preset_is_plausible(table1):
    case = ms.presets.cai_chen_corrected(n_magnets=8, table1=table1)
    assert plausibility.check_vehicle(case.vehicle) == []


def test_simulate_warns_once_in_one_line():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ms.simulate(ms.presets.cai_chen(n_modes=2), speed=100.0, coupling="uncoupled")
        ms.simulate(ms.presets.cai_chen_corrected(n_modes=2), speed=100.0,
                    coupling="uncoupled")
    ours = [w for w in caught if issubclass(w.category, PlausibilityWarning)]
    assert len(ours) == 1 and "\n" not in str(ours[0].message)
    assert "vehicle.secondary_stiffness=22600 N/m" in str(ours[0].message)
    assert ours[0].filename == __file__  # points at the caller


def test_a_sweep_does_not_repeat_it_at_every_point():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ms.sweep(ms.presets.cai_chen(n_modes=2), speed=[60.0, 80.0, 100.0],
                 coupling="uncoupled")
    assert not any(issubclass(w.category, PlausibilityWarning) for w in caught)


def test_cli_run_shows_one_warning_line():
    r = CliRunner().invoke(cli, ["run", "--preset", "cai-chen", "--cars", "1", "--magnets", "1",
                                 "--modes", "2", "--speed", "100", "--coupling", "uncoupled"])
    assert r.exit_code == 0, r.output
    lines = [ln for ln in r.output.splitlines() if "implausible vehicle" in ln]
    assert len(lines) == 1 and lines[0].startswith("warning: ")
    assert "Traceback" not in r.output
