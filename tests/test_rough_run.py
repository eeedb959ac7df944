"""Rough-guideway runs (issue 12, part B): the fixed-length driver against independent
references.

* A single harmonic on a rigid guideway: the steady response of each car equals the closed-form
  frequency response of the vehicle matrices (a direct complex solve here, and
  ``roughness.frequency.carbody_response``).
* Zero amplitude: bit for bit the smooth steady-state driver's histories of the same units.
* Seeds: the same master seed gives identical statistics serially and in a process pool;
  different seeds differ; sample i is SeedSequence(master).spawn(n)[i].
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

import maglevsim as ms
from maglevsim.errors import ParameterError
from maglevsim.model.irregularity import Irregularity, rng_of, sample_seeds
from maglevsim.runs.rough import simulate_rough


def small_case(**irr):
    """2 cars x 4 magnets of Table 1 (per-magnet values scaled: the cars' dynamics are the
    default case's), 3 modes: cheap, and with delays between magnets and an intercar spring."""
    case = ms.presets.cai_chen(n_cars=2, n_magnets=4, n_modes=3)
    return replace(case, irregularity=Irregularity(**irr)) if irr else case


def closed_form(vehicle, f, v):
    """Acceleration per m of irregularity at the front magnet, every DOF: the direct complex
    solve of ``(K - w^2 M + i w C) Y = (k_p + i w c_p) e^{-i w d_m / v}`` on the magnet rows
    (``M y'' + C y' + K y = k_p u + c_p u'``, u_m(t) = r(v t - d_m))."""
    M, C, K = vehicle.matrices()
    w = 2 * math.pi * f
    F = np.zeros(vehicle.n_dof, dtype=complex)
    F[vehicle.magnet_dof] = ((vehicle.primary_stiffness + 1j * w * vehicle.primary_damping)
                             * np.exp(-1j * w * vehicle.magnet_offsets / v))
    return -w * w * np.linalg.solve(K - w * w * M + 1j * w * C, F)


def fitted_amplitude(t, a, f):
    """Complex amplitude A of a(t) ~ Re(A e^{i w t}) + c by least squares over the record."""
    w = 2 * math.pi * f
    X = np.column_stack([np.cos(w * t), -np.sin(w * t), np.ones_like(t)])
    coef, *_ = np.linalg.lstsq(X, a, rcond=None)
    return coef[0] + 1j * coef[1]


@pytest.mark.parametrize("wavelength", [50.0, 10.0])
def test_harmonic_on_rigid_guideway_is_the_frequency_response(wavelength):
    # f = v / lambda = 1 Hz (near the car-body modes) and 5 Hz. The start transient decays
    # with the slowest vehicle mode (rate 0.155 1/s): settling 10 time constants (64.5 s, so
    # e^-10 = 4.5e-5 of it is left). The profile's samples are 100 per wavelength with its
    # exact slope: linear interpolation scales the harmonic by 1 - (pi/100)^2/3 = 1 - 3.3e-4.
    # RK4's error at dt = 2.5 ms is ~1e-8 here. Tolerance 1e-3 of |H| a: 3x those together.
    v, amp = 50.0, 1e-3
    f = v / wavelength
    case = small_case(harmonic=(amp, wavelength), rigid_guideway=True, settle=3300.0,
                      units=150)
    res = simulate_rough(case, speed=v)
    t = res.time[res.settled]
    n_per = int(round(1.0 / (f * (t[1] - t[0]))))
    t = t[: (t.size // n_per) * n_per]  # whole periods
    H = closed_form(case.vehicle, f, v)
    from maglevsim.runs.frequency import carbody_response

    H_lib = carbody_response(case.vehicle, [f], v)[:, 0]
    np.testing.assert_allclose(H_lib, H, rtol=1e-12)  # two implementations of Eq. F.1
    for car, dof in enumerate(case.vehicle.car_dof):
        got = fitted_amplitude(t, res.car_acceleration[car, res.settled][: t.size], f)
        want = amp * H[dof]
        assert abs(got - want) <= 1e-3 * abs(want), (car, got, want)
    # the guideway input each magnet sees is the profile at its own position (delays)
    x = v * res.time[-1] - case.vehicle.magnet_offsets
    np.testing.assert_allclose(res.guideway_input[:, -1],
                               amp * np.cos(2 * np.pi * x / wavelength), atol=4e-4 * amp)


def test_zero_amplitude_is_bit_for_bit_the_smooth_driver():
    # scale = 0: the profile is zero but goes through extension point 3 (scalar core) and
    # the fixed-length driver; the smooth steady-state driver (vector kernel, no extension)
    # with accelerate=False and keep_history over the same units integrates the same steps.
    from maglevsim.solver import System, choose_step, slots_needed
    from maglevsim.solver.steady import run_steady

    K = 20  # 500 m at 80 m/s: one EN 12299 window (5 s) after settling
    case = small_case(harmonic=(1e-3, 25.0), scale=0.0, units=K, settle=10.0,
                      sample_rate=1e9)
    case = case.with_solver(accelerate=False, keep_history=True, max_units=K,
                            steady_tol=1e-300)
    v = 80.0
    res = simulate_rough(case, speed=v)
    assert res.record_every == 1 and not np.any(res.profile_r)
    system = System(case.vehicle, case.guideway, slots_needed(case.vehicle, case.guideway))
    step = choose_step(system, v)
    raw = run_steady(system, v, "coupled", step, case.solver, case.guideway.observation_points)
    assert raw.units_simulated == K and not raw.converged
    for name, mine in (("ydd", res.acceleration), ("y", res.displacement),
                       ("force", res.magnet_force), ("u", res.guideway_input)):
        ref = np.concatenate([getattr(c, name) for c in raw.chunks]).T
        assert np.array_equal(mine, ref), name
    assert res.dt == step.dt


def test_no_irregularity_leaves_the_case_as_before():
    case = small_case()
    assert case.irregularity is None and "irregularity" not in case.to_dict()
    from maglevsim.config.case import case_from_dict

    assert case_from_dict(case.to_dict()) == case


def test_samples_are_spawned_children_of_the_master_seed():
    irr = Irregularity(spectrum="fra-4", master_seed=7, sample=3, samples=5)
    child = sample_seeds(7, 5)[3]
    a = rng_of(irr).standard_normal(4)
    b = np.random.default_rng(child).standard_normal(4)
    assert np.array_equal(a, b)
    assert not np.array_equal(rng_of(replace(irr, sample=2)).standard_normal(4), a)


def _mc_case():
    return small_case(spectrum="fra-4", rigid_guideway=True, settle=200.0, units=24,
                      master_seed=11, samples=3, sample_rate=200.0)


def test_monte_carlo_same_seeds_serial_and_parallel_identical():
    from maglevsim.batch.montecarlo import monte_carlo

    case = _mc_case()
    serial = monte_carlo(case, speed=60.0)
    par = monte_carlo(case, speed=60.0, workers=2)
    for k in serial.values:
        assert np.array_equal(serial.values[k], par.values[k], equal_nan=True), k
    # different seeds differ: the samples among themselves, and another master seed
    assert len(set(serial.profile_rms.tolist())) == 3
    other = monte_carlo(case, speed=60.0, master_seed=12, samples=1)
    assert other.values["rms"][0, 0] != serial.values["rms"][0, 0]
    s = serial.summary()
    assert s["samples"] == 3 and len(s["a_w"]["mean"]) == 2
    np.testing.assert_allclose(s["rms"]["mean"], serial.values["rms"].mean(axis=0))


@pytest.mark.slow  # a Dask cluster's start-up: ~15 s on this machine
def test_monte_carlo_on_dask_identical_to_serial():
    from maglevsim.batch.montecarlo import monte_carlo

    distributed = pytest.importorskip("dask.distributed")
    case = _mc_case()
    serial = monte_carlo(case, speed=60.0)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        dsk = monte_carlo(case, speed=60.0, scheduler="dask", address=cluster.scheduler_address)
    for k in serial.values:
        assert np.array_equal(serial.values[k], dsk.values[k]), k


@pytest.mark.parametrize("irr, name", [
    (dict(spectrum="fra-9"), "spectrum"),
    (dict(spectrum="fra-4", band=(20.0, 5.0)), "band"),
    (dict(spectrum="fra-4", harmonic=(1e-3, 10.0)), "harmonic"),
    (dict(spectrum="fra-4", length=100.0, units=4), "units"),
    (dict(harmonic=(-1.0, 10.0)), "harmonic"),
    (dict(), "spectrum"),
])
def test_bad_irregularity_names_the_parameter(irr, name):
    with pytest.raises(ParameterError) as exc:
        Irregularity(**irr)
    assert exc.value.name == name
    assert "\n" not in str(exc.value)


@pytest.mark.parametrize("irr, name, words", [
    (dict(spectrum="fra-4", band=(1.0, 5000.0), length=1000.0), "band", "lambda_max"),
    (dict(spectrum="fra-4", band=(0.1, 50.0), dx=0.2, length=1000.0), "band", "Nyquist"),
    (dict(spectrum="fra-4", units=4, settle=500.0), "settle", "shorter than the run"),
    (dict(spectrum="fra-4", units=10**7), "units", "max_steps"),
    (dict(spectrum="fra-4", units=10**6), "units", "max_memory"),
])
def test_bad_run_names_the_parameter(irr, name, words):
    case = small_case(**irr)
    with pytest.raises(ParameterError) as exc:
        simulate_rough(case, speed=50.0)
    assert exc.value.name == name and words in str(exc.value)
    assert "\n" not in str(exc.value)


def test_profile_file_shorter_than_the_run(tmp_path):
    p = tmp_path / "short.csv"
    x = np.arange(0.0, 200.0, 0.5)
    p.write_text("x, r\n" + "\n".join(f"{a:.17g}, {1e-3 * math.sin(a):.17g}" for a in x))
    case = small_case(profile_file=str(p), units=20, settle=10.0)
    with pytest.raises(ParameterError) as exc:
        simulate_rough(case, speed=50.0)
    assert exc.value.name == "profile_file" and "at least as long" in str(exc.value)
    bad = tmp_path / "bad.csv"
    bad.write_text("x, r\n0, 0\n1, oops\n")
    with pytest.raises(ParameterError) as exc:
        simulate_rough(small_case(profile_file=str(bad), units=20, settle=10.0), speed=50.0)
    assert exc.value.name == "profile_file"


def test_random_profile_on_rigid_guideway_follows_the_frequency_path():
    # FRA class 4 in the band 1.25-100 m at 50 m/s (0.5-40 Hz), rigid guideway, 1000 s of
    # record after the default settling. Reference: |H|^2 S_t of roughness.frequency (Eqs.
    # F.1-F.2, delays included). Welch, Hann, 50 s segments (0.02 Hz: the 0.5-1 Hz octave is
    # 25 bins, so the window's leakage across band edges of this steep spectrum is a few %;
    # with 10 s segments it was 10-20 %, a bias, not noise). Statistical error of a band's
    # mean square of a Gaussian process: 1/sqrt(B_eff T), B_eff = (int S)^2 / int S^2 over the
    # band (the independent samples in the record; the random-phase profile varies less).
    # Tolerance per octave: 4 sigma + 0.03 (leakage); rms: 2 sigma of the whole mean square
    # (= 4 sigma of the rms). Observed (seeds 4, 5): within 6.5 % per band, 0.3 % rms.
    from scipy import signal

    from maglevsim.model.roughness import get_spectrum
    from maglevsim.runs.frequency import carbody_acceleration_psd

    v, band = 50.0, (1.25, 100.0)
    case = small_case(spectrum="fra-4", band=band, rigid_guideway=True, length=51000.0,
                      seed=4)
    res = simulate_rough(case, speed=v)
    a = res.car_acceleration[:, res.settled]
    fs = res.sample_rate
    T = a.shape[1] / fs
    assert T > 990.0
    f, S = signal.welch(a, fs=fs, nperseg=int(50 * fs), window="hann")
    ff = np.linspace(0.05, 60.0, 120001)
    ref = carbody_acceleration_psd(case.vehicle, get_spectrum("fra-4"), v, ff, band=band)
    edges = [0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0]
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        k = (f >= lo) & (f < hi)
        kk = (ff >= lo) & (ff < hi)
        sim = S[:, k].sum(axis=1) * (f[1] - f[0])
        th = np.trapezoid(ref[:, kk], ff[kk], axis=1)
        b_eff = th**2 / np.trapezoid(ref[:, kk] ** 2, ff[kk], axis=1)
        sigma = 1.0 / np.sqrt(b_eff * T)
        assert np.all(np.abs(sim / th - 1.0) <= 4 * sigma + 0.03), (lo, hi, sim / th, sigma)
    ms_th = np.trapezoid(ref, ff, axis=1)
    b_all = ms_th**2 / np.trapezoid(ref**2, ff, axis=1)
    sigma_rms = 0.5 / np.sqrt(b_all * T)  # relative error of a rms: half that of its square
    rms = res.statistics["rms"]
    assert np.all(np.abs(rms / np.sqrt(ms_th) - 1.0) <= 4 * sigma_rms), (rms, ms_th)


def test_cli_run_with_irregularity_prints_statistics_and_writes_files(tmp_path):
    import json
    import subprocess
    import sys

    case = tmp_path / "rough.toml"
    case.write_text('preset = "cai-chen"\n[preset_options]\nn_cars = 2\nn_magnets = 4\n'
                    '[guideway]\nn_modes = 3\n[irregularity]\nspectrum = "fra-4"\nseed = 2\n'
                    'rigid_guideway = true\nunits = 40\nsettle = 200.0\n')
    out = tmp_path / "res"
    crit = tmp_path / "crit.csv"  # a PSD criterion file drawn on the acceleration PSD
    crit.write_text("# kind: psd\n# units: (m/s^2)^2/Hz\n# source: assumption: a test "
                    "curve, not a criterion\nfreq,limit\n0.5,1e-3\n80,1e-2\n")
    cmd = [sys.executable, "-m", "maglevsim", "run", str(case), "--speed", "60", "--json",
           "--out", str(out), "--criterion", str(crit)]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout.strip().splitlines()[-1])
    assert summary["spectrum"] == "fra-4" and summary["seed"] == 2 and len(summary["a_w"]) == 2
    from maglevsim import io

    res = io.load(out / "result.nc")
    assert res.seed == 2 and res.statistics["a_w"].tolist() == summary["a_w"]
    for name in ("statistics.csv", "histories.csv", "profile.csv", "acceleration_psd.png"):
        assert (out / name).is_file(), name
    bad = tmp_path / "bad.toml"
    bad.write_text(case.read_text().replace('"fra-4"', '"fra-44"'))
    done = subprocess.run([sys.executable, "-m", "maglevsim", "run", str(bad), "--speed", "60"],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 2 and done.stderr.count("\n") == 1
    assert "irregularity.spectrum='fra-44'" in done.stderr


def test_flexible_guideway_tends_to_the_rigid_one_as_it_stiffens():
    # The same harmonic irregularity on a flexible guideway 1e4 times stiffer than Table 1's
    # (first mode 500 Hz; y_m = W L^3 / (48 EI) = 4.2e-6 m with W the whole train's weight,
    # against a = 1e-3 m) and on the rigid guideway, same step: the car-body histories differ
    # by the response to the deflection only, of the order of its ratio to a (4e-3).
    # Tolerance: 1e-2 of the largest car-body acceleration (2.4x; observed 1.3e-3). This
    # checks the flexible path (profile added to the deflection under each magnet, interface
    # force on the guideway) against the rigid limit.
    amp, lam, v, dt = 1e-3, 20.0, 50.0, 1e-4
    flex = small_case(harmonic=(amp, lam), units=20, settle=100.0)
    flex = flex.with_guideway(bending_stiffness=flex.guideway.bending_stiffness * 1e4,
                              n_modes=1)
    y_m = flex.guideway.static_midspan_deflection(flex.vehicle.weight)
    assert y_m < 5e-3 * amp
    rigid = replace(flex, irregularity=replace(flex.irregularity, rigid_guideway=True))
    a = simulate_rough(flex, speed=v, dt=dt)
    b = simulate_rough(rigid, speed=v, dt=dt)
    assert a.dt == b.dt and a.time.size == b.time.size
    scale = np.abs(b.car_acceleration).max()
    diff = np.abs(a.car_acceleration - b.car_acceleration).max()
    assert diff <= 1e-2 * scale
    assert np.abs(a.car_acceleration - b.car_acceleration).max() > 0.0  # not the same path
    assert a.max_deflection.max() > 0.0 and b.max_deflection.max() == 0.0


def test_simulate_and_sweep_refuse_a_rough_case():
    case = small_case(spectrum="fra-4", units=10)
    with pytest.raises(ParameterError) as exc:
        ms.simulate(case, speed=50.0)
    assert exc.value.name == "irregularity" and "simulate_rough" in str(exc.value)
    with pytest.raises(ParameterError) as exc:
        simulate_rough(small_case(), speed=50.0)
    assert exc.value.name == "irregularity"


def test_rough_csv_tables_hold_plain_numbers_that_read_back_exactly():
    # the CSV of `maglevsim run rough.toml --out` (cli/output/rough._csv): every cell a plain
    # number (not "np.float64(...)", which float_format=repr writes under numpy 2), exact
    import io as _io

    import pandas as pd

    from maglevsim.cli.output.rough import _csv

    df = pd.DataFrame({"a_w": np.array([0.1, 1.0 / 3.0, 2.0e-17])})
    back = pd.read_csv(_io.StringIO(_csv(df)), index_col=0)
    assert back["a_w"].dtype == np.float64
    assert np.array_equal(back["a_w"].to_numpy(), df["a_w"].to_numpy())
