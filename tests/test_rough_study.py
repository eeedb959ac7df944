"""Rough-guideway studies, result files, plots and file inputs (issue 12, part B)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import maglevsim as ms
from maglevsim.errors import ParameterError
from maglevsim.model.irregularity import Irregularity
from maglevsim.runs.rough import STATISTICS, simulate_rough

BASE = {"preset": "cai-chen", "preset_options": {"n_cars": 2, "n_magnets": 4},
        "guideway": {"n_modes": 3},
        "irregularity": {"spectrum": "fra-4", "rigid_guideway": True, "units": 24,
                         "settle": 200.0, "samples": 2, "master_seed": 3,
                         "sample_rate": 200.0}}


def test_study_over_speed_and_roughness_is_the_monte_carlo_of_each_point():
    from maglevsim import study as st
    from maglevsim.batch.montecarlo import monte_carlo
    from maglevsim.config.case import case_from_dict

    spec = st.parse({"case": BASE, "axes": {"irregularity.spectrum": ["fra-3", "fra-5"],
                                            "speed": [60.0]}})
    ds = st.run(spec)
    assert ds["a_w_samples"].dims == ("irregularity.spectrum", "speed", "sample", "car")
    for name in ("fra-3", "fra-5"):
        d = {**BASE, "irregularity": {**BASE["irregularity"], "spectrum": name}}
        mc = monte_carlo(case_from_dict(d), speed=60.0)
        for stat in STATISTICS:
            got = ds[f"{stat}_samples"].sel({"irregularity.spectrum": name, "speed": 60.0})
            assert np.array_equal(got.values, mc.values[stat]), (name, stat)
            assert np.array_equal(ds[stat].sel({"irregularity.spectrum": name,
                                                "speed": 60.0}).values, mc.mean(stat))
    # rougher track, larger response (FRA class 3 is rougher than class 5)
    assert np.all(ds["rms"].sel({"irregularity.spectrum": "fra-3"}).values
                  > ds["rms"].sel({"irregularity.spectrum": "fra-5"}).values)
    with pytest.raises(ParameterError) as exc:
        st.parse({"case": BASE, "axes": {"irregularity.spectrum": ["fra-33"],
                                         "speed": [60.0]}})
    assert "fra-33" in str(exc.value)
    bad = st.parse({"case": BASE, "axes": {"speed": [60.0]},
                    "limits": {"deflection_limit": "L/800"}})
    with pytest.raises(ParameterError) as exc:
        st.run(bad)
    assert exc.value.name == "limits.deflection_limit"


def _res():
    case = replace(ms.presets.cai_chen(n_cars=2, n_magnets=4, n_modes=3),
                   irregularity=Irregularity(spectrum="fra-4", units=30, settle=100.0, seed=5))
    return simulate_rough(case, speed=60.0)


def test_result_file_round_trip_keeps_profile_seed_spectrum_band(tmp_path):
    from maglevsim import io

    res = _res()
    path = io.save(res, tmp_path / "rough.nc")
    back = io.load(path)
    for name in ("time", "acceleration", "displacement", "guideway_input", "profile_x",
                 "profile_r", "band", "max_deflection"):
        assert np.array_equal(getattr(back, name), getattr(res, name)), name
    assert (back.seed, back.spectrum, back.dx, back.units) == (5, "fra-4", res.dx, 30)
    assert back.case == res.case and back.case.irregularity.seed == 5
    import json

    meta = json.loads(back.profile_metadata)
    assert meta["spectrum"] == "fra-4" and meta["seed"] == 5 and meta["band_m"] == list(res.band)
    assert "Hamid" in meta["spectrum_source"]
    for k in STATISTICS:
        assert np.array_equal(back.statistics[k], res.statistics[k]), k
    assert back.statistics["iso_band"] == res.statistics["iso_band"]
    df = res.to_dataframe()
    assert list(df.index) == [1, 2] and df.attrs["units"]["a_w"] == "m/s^2"


def test_plots_draw():
    import matplotlib

    matplotlib.use("Agg")
    res = _res()
    for kind in ("profile", "profile_psd", "acceleration_psd", "history"):
        ax = res.plot(kind)
        assert ax.lines, kind


def test_psd_file_bad_values_name_the_file_key(tmp_path):
    bad = tmp_path / "psd.csv"
    bad.write_text("wavenumber, psd\n0.1, 1e-4\n0.05, 1e-5\n1.0, 1e-6\n")
    case = replace(ms.presets.cai_chen(n_cars=1, n_magnets=2, n_modes=3),
                   irregularity=Irregularity(psd_file=str(bad), units=30, settle=100.0))
    with pytest.raises(ParameterError) as exc:
        simulate_rough(case, speed=60.0)
    assert exc.value.name == "wavenumber" and "increasing" in str(exc.value)
    neg = tmp_path / "neg.csv"
    neg.write_text("0.05, 1e-4\n0.1, -1e-5\n1.0, 1e-6\n")
    with pytest.raises(ParameterError) as exc:
        simulate_rough(replace(case, irregularity=replace(case.irregularity,
                                                          psd_file=str(neg))), speed=60.0)
    assert exc.value.name == "psd" and ">= 0" in str(exc.value)
    missing = tmp_path / "none.csv"
    with pytest.raises(ParameterError) as exc:
        simulate_rough(replace(case, irregularity=replace(case.irregularity,
                                                          psd_file=str(missing))), speed=60.0)
    assert exc.value.name == "psd_file"


def test_psd_table_file_runs(tmp_path):
    # a PSD table of the FRA-4 formula itself: the same run as the named spectrum to the
    # log-log interpolation between 400 points (relative 1e-3 on the rms)
    from maglevsim.model.roughness import get_spectrum

    w = np.geomspace(0.02, 10.0, 400)
    p = tmp_path / "fra4.csv"
    p.write_text("\n".join(f"{a:.17g}, {b:.17g}" for a, b in zip(w, get_spectrum("fra-4")
                                                                   .psd(w), strict=True)))
    case = replace(ms.presets.cai_chen(n_cars=1, n_magnets=2, n_modes=3),
                   irregularity=Irregularity(psd_file=str(p), units=30, settle=100.0,
                                             rigid_guideway=True, band=(1.0, 100.0)))
    a = simulate_rough(case, speed=60.0)
    b = simulate_rough(replace(case, irregularity=case.irregularity.with_changes(
        spectrum="fra-4")), speed=60.0)
    np.testing.assert_allclose(a.statistics["rms"], b.statistics["rms"], rtol=1e-3)


def test_cli_plot_draws_a_rough_result_file(tmp_path):
    import subprocess
    import sys

    from maglevsim import io

    path = io.save(_res(), tmp_path / "rough.nc")
    for kind in ("acceleration_psd", "profile"):
        done = subprocess.run([sys.executable, "-m", "maglevsim", "plot", str(path), "--out",
                               str(tmp_path / f"{kind}.png"), "--kind", kind],
                              capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, done.stderr
        assert (tmp_path / f"{kind}.png").stat().st_size > 1000


@pytest.mark.parametrize("n_cars, n_magnets, units, rigid", [(2, 4, 200, False),
                                                             (1, 2, 300, True)])
def test_cost_estimate_bounds_the_peak_memory(n_cars, n_magnets, units, rigid):
    # as tests/test_budget.py for the steady driver: the estimate check_cost refuses runs by
    # bounds the tracemalloc peak from above within a factor of 3 (measured 1.8 and 2.7)
    import tracemalloc

    from maglevsim.runs.rough import check_cost, rigid_case
    from maglevsim.solver import System, choose_step, slots_needed

    case = replace(ms.presets.cai_chen(n_cars=n_cars, n_magnets=n_magnets, n_modes=5),
                   irregularity=Irregularity(spectrum="fra-4", units=units, settle=100.0,
                                             rigid_guideway=rigid))
    simulate_rough(replace(case, irregularity=replace(case.irregularity, units=20)),
                   speed=80.0)  # compiled and imported before the measurement
    tracemalloc.start()
    try:
        res = simulate_rough(case, speed=80.0)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    run_case = rigid_case(case) if rigid else case
    system = System(run_case.vehicle, run_case.guideway,
                    slots_needed(run_case.vehicle, run_case.guideway))
    step = choose_step(system, 80.0, coupled=not rigid)
    assert step.dt == res.dt
    est = check_cost(run_case, step, 80.0, units, res.record_every, res.profile_x.size)
    assert peak <= est <= 3 * peak, (peak, est)


@pytest.mark.parametrize("irr", [
    dict(harmonic=(1e-3, 25.0), units=10, settle=5.0, rigid_guideway=True),
    dict(spectrum="german-low", seed=9, band=(2.0, 80.0), dx=0.05, length=1234.5, samples=4,
         master_seed=8, sample=2, scale=0.5, sample_rate=500.0),
    dict(profile_file="/data/p.csv", units=3),
])
def test_case_files_round_trip_the_irregularity(irr):
    import tomllib

    from maglevsim.config.case import case_from_dict, case_to_toml

    case = replace(ms.presets.cai_chen(n_modes=3), irregularity=Irregularity(**irr))
    assert case_from_dict(tomllib.loads(case_to_toml(case))) == case
    assert case_from_dict(case.to_dict()) == case


def test_case_file_paths_are_relative_to_the_case_file(tmp_path):
    from maglevsim.config.case import load_case

    (tmp_path / "c.toml").write_text('preset = "cai-chen"\n[irregularity]\n'
                                     'profile_file = "m/p.csv"\nunits = 3\n')
    case = load_case(tmp_path / "c.toml")
    assert case.irregularity.profile_file == str(tmp_path / "m" / "p.csv")


def test_measured_profile_is_what_each_magnet_sees(tmp_path):
    # rigid guideway: u of each magnet is the linear interpolation of the measured samples
    # at its own position (the kernel's input_at), to round-off; the summary is strict JSON
    import json
    import math

    x = np.arange(-200.0, 2000.0, 0.05)
    p = tmp_path / "measured.csv"
    p.write_text("\n".join(f"{a:.17g}, {1e-3 * math.sin(a / 7.0):.17g}" for a in x))
    case = replace(ms.presets.cai_chen(n_cars=1, n_magnets=2, n_modes=3),
                   irregularity=Irregularity(profile_file=str(p), units=60, settle=200.0,
                                             rigid_guideway=True))
    res = simulate_rough(case, speed=50.0)
    assert np.array_equal(res.profile_r, np.loadtxt(p, delimiter=",")[:, 1])
    for m, off in enumerate(case.vehicle.magnet_offsets):
        want = np.interp(50.0 * res.time - off, res.profile_x, res.profile_r)
        np.testing.assert_allclose(res.guideway_input[m], want, rtol=0, atol=1e-12)
    assert json.loads(json.dumps(res.summary(), allow_nan=False))["band"] is None


def test_cli_study_speed_x_roughness(tmp_path):
    import subprocess
    import sys

    import xarray as xr

    f = tmp_path / "rough_study.toml"
    f.write_text('name = "speed x roughness"\n[case]\npreset = "cai-chen"\n'
                 'preset_options = { n_cars = 2, n_magnets = 4 }\nguideway = { n_modes = 3 }\n'
                 'irregularity = { spectrum = "fra-4", rigid_guideway = true, units = 24, '
                 'settle = 200.0, samples = 2, master_seed = 3, sample_rate = 200.0 }\n'
                 '[axes]\n"irregularity.spectrum" = ["fra-3", "fra-5"]\nspeed = [50.0, 70.0]\n'
                 '[limits]\na_w_limit = 0.315\n')
    done = subprocess.run([sys.executable, "-m", "maglevsim", "study", str(f), "--out",
                           str(tmp_path / "st.nc"), "--plot", str(tmp_path / "a.png"),
                           "--metric", "a_w"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    ds = xr.load_dataset(tmp_path / "st.nc")
    assert ds["a_w_samples"].shape == (2, 2, 2, 2)
    assert (tmp_path / "a.png").stat().st_size > 1000
