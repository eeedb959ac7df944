"""Irregularity spectra and seeded profiles (maglevsim.model.roughness).

References: hand calculations from the published constants, closed-form integrals of the
spectra, discrete Parseval on one FFT period, a direct cosine sum, Welch estimates with a
stated statistical band. Tolerances are stated (and why) where they are used.
"""

from __future__ import annotations

import hashlib
import math
import subprocess
import sys

import numpy as np
import pytest
from scipy import signal

import maglevsim as ms
from maglevsim.errors import ParameterError
from maglevsim.model.roughness import (
    Profile,
    Spectrum,
    default_band,
    generate_profile,
    get_spectrum,
    list_spectra,
    load_profile,
    table_spectrum,
)
from maglevsim.model.roughness.spectra import load_table

TWO_PI = 2 * math.pi


# ----------------------------------------------------------------------------- closed forms
def fra_integral(p, w1, w2):
    """integral of k A Oc^2 / (W^2 (W^2 + Oc^2)) = k A [1/W^2 - 1/(W^2 + Oc^2)]."""
    k, a, c = p["k"], p["A_v"], p["Omega_c"]
    return k * a * ((1 / w1 - 1 / w2) - (math.atan(w2 / c) - math.atan(w1 / c)) / c)


def german_integral(p, w1, w2):
    """A Oc^2 / ((W^2 + Or^2)(W^2 + Oc^2))
    = A Oc^2 / (Oc^2 - Or^2) [1/(W^2 + Or^2) - 1/(W^2 + Oc^2)]."""
    a, c, r = p["A_v"], p["Omega_c"], p["Omega_r"]
    pre = a * c * c / (c * c - r * r)
    return pre * ((math.atan(w2 / r) - math.atan(w1 / r)) / r
                  - (math.atan(w2 / c) - math.atan(w1 / c)) / c)


def closed_variance(spec, band):
    w1, w2 = TWO_PI / band[1], TWO_PI / band[0]
    if spec.kind == "fra":
        return fra_integral(spec.params, w1, w2)
    if spec.kind == "german":
        return german_integral(spec.params, w1, w2)
    return spec.params["A"] * (1 / w1 - 1 / w2)


# ----------------------------------------------------------------------------- the library
def test_library_names_and_sources():
    names = list_spectra()
    assert names == ["fra-1", "fra-2", "fra-3", "fra-4", "fra-5", "fra-6", "german-low",
                     "german-high", "snyder-wormley"]
    for name in names[:-1]:
        s = get_spectrum(name)
        assert s.name == name and s.formula and len(s.source) > 40
        assert get_spectrum("fra-3").confirmed == "published-form"
    assert get_spectrum("snyder-wormley", A=1e-7).confirmed == "user"
    assert "Hamid" in get_spectrum("fra-1").source
    assert "Schiehlen" in get_spectrum("german-low").source


def test_fra_class_4_by_hand():
    # Published constants (cm^2 rad/m): A_v = 0.5376, Omega_c = 0.8245 rad/m, k = 0.25.
    # Omega = 1 rad/m: Omega_c^2 = 0.67980025; numerator k A_v Omega_c^2 = 0.25 * 0.5376 *
    # 0.67980025 = 0.0913651536; denominator Omega^2 (Omega^2 + Omega_c^2) = 1.67980025;
    # S = 0.0543905 cm^2/(rad/m) = 5.43905e-6 m^2/(rad/m) (1 cm^2 = 1e-4 m^2).
    # Omega = 0.1 rad/m: denominator 0.01 * 0.68980025 = 0.0068980025; S = 13.24516 cm^2/(rad/m)
    # = 1.324516e-3 m^2/(rad/m). Tolerance 1e-5: the hand values carry 6-7 digits.
    s = get_spectrum("fra-4")
    assert s.psd(1.0) == pytest.approx(5.43905e-6, rel=1e-5)
    assert s.psd(0.1) == pytest.approx(1.324516e-3, rel=1e-5)
    # class 1 / class 6 ratio = A_v ratio 1.2107 / 0.0339 at any wavenumber
    r = get_spectrum("fra-1").psd(2.0) / get_spectrum("fra-6").psd(2.0)
    assert r == pytest.approx(1.2107 / 0.0339, rel=1e-12)


def test_german_by_hand():
    # Low interference: A_v = 4.032e-7 m rad, Omega_c = 0.8246, Omega_r = 0.0206 rad/m.
    # Omega = 0.1: Omega_c^2 = 0.67996516, Omega_r^2 = 0.00042436; numerator 4.032e-7 *
    # 0.67996516 = 2.74161952e-7; denominator (0.01042436)(0.68996516) = 7.1924452e-3;
    # S = 3.81180e-5 m^2/(rad/m).
    # High interference, A_v = 1.080e-6, Omega = 1: numerator 7.34362373e-7; denominator
    # (1.00042436)(1.67996516) = 1.68067806; S = 4.36944e-7 m^2/(rad/m). Tolerance 1e-5.
    assert get_spectrum("german-low").psd(0.1) == pytest.approx(3.81180e-5, rel=1e-5)
    assert get_spectrum("german-high").psd(1.0) == pytest.approx(4.36944e-7, rel=1e-5)


def test_snyder_wormley_needs_its_constant():
    with pytest.raises(ParameterError) as exc:
        get_spectrum("snyder-wormley")
    assert str(exc.value).startswith("A=<missing>") and "\n" not in str(exc.value)
    s = get_spectrum("snyder-wormley", A=2e-7)
    assert s.psd(0.5) == pytest.approx(2e-7 / 0.25, rel=1e-15)


@pytest.mark.parametrize("name", ["fra-1", "fra-6", "german-low", "german-high"])
@pytest.mark.parametrize("band", [(1.25, 200.0), (0.5, 80.0), (3.0, 30.0)])
def test_variance_matches_closed_form(name, band):
    # Simpson's rule on 20001 log-spaced points against the closed-form integral: 1e-9
    s = get_spectrum(name)
    assert s.variance(band) == pytest.approx(closed_variance(s, band), rel=1e-9)


def test_table_spectrum_interpolates_power_laws_exactly():
    # log-log interpolation reproduces a power law between the table points (to rounding of
    # log/exp: 1e-12) and is zero outside the table
    w = np.array([0.1, 0.3, 1.0, 3.0])
    t = table_spectrum(w, 1e-6 / w**2)
    x = np.array([0.12, 0.5, 2.9])
    np.testing.assert_allclose(t.psd(x), 1e-6 / x**2, rtol=1e-12)
    assert t.psd(0.05) == 0.0 and t.psd(3.5) == 0.0
    np.testing.assert_array_equal(t.psd(w), 1e-6 / w**2)
    band = (TWO_PI / 3.0, TWO_PI / 0.1)
    assert t.variance(band) == pytest.approx(1e-6 * (1 / 0.1 - 1 / 3.0), rel=1e-12)


def test_load_table_csv(tmp_path):
    f = tmp_path / "psd.csv"
    n = np.array([0.01, 0.1, 1.0])       # cycles/m
    g = 1e-6 / n**2                       # m^2/(cycle/m)
    rows = "".join(f"{a},{b}\n" for a, b in zip(n, g, strict=True))
    f.write_text("# measured\nwavenumber,psd\n" + rows)
    t = load_table(f, wavenumber="1/m")
    # Omega = 2 pi n, S(Omega) = G(n) / (2 pi): identical variance in either unit
    np.testing.assert_allclose(t.omega, TWO_PI * n, rtol=1e-15)
    np.testing.assert_allclose(t.table, g / TWO_PI, rtol=1e-15)


# ----------------------------------------------------------------------------- profiles
def test_default_band_follows_the_speed():
    veh = ms.presets.cai_chen().vehicle
    # (P.3): lambda_max = v / 0.5 Hz, lambda_min = v / 80 Hz
    assert default_band(veh, 100.0) == (1.25, 200.0)
    assert default_band(veh, 40.0) == (0.5, 80.0)


def test_one_period_has_the_band_variance_for_every_seed():
    # length = (N - 1) dx: the samples are one whole FFT period, where the mean square is
    # sum a_k^2 / 2 exactly (discrete Parseval; rounding 1e-12), and sum a_k^2 / 2 is the band
    # integral (Eq. P.1; Simpson on each cell: 1e-7 here)
    s = get_spectrum("fra-5")
    band = (1.0, 100.0)
    for seed in (0, 1, 2):
        p = generate_profile(s, (4096 - 1) * 0.1, band=band, dx=0.1, rng=seed)
        assert p.r.size == 4096
        assert np.mean(p.r**2) == pytest.approx(closed_variance(s, band), rel=1e-7)
        assert abs(np.mean(p.r)) < 1e-12 * p.rms() * 4096   # no line at Omega = 0


def test_variance_over_a_shorter_length_is_unbiased():
    # Over a length that is not one period the mean square is random (cross terms between
    # lines); its mean over 40 seeds must match the band integral within 4 standard errors
    # (estimated from the 40 values themselves: a 4-sigma band, false alarm ~ 6e-5).
    s = get_spectrum("german-high")
    band = (1.0, 80.0)
    ms_ = np.array([np.mean(generate_profile(s, 2000.0, band=band, dx=0.25, rng=k).r ** 2)
                    for k in range(40)])
    sem = ms_.std(ddof=1) / math.sqrt(ms_.size)
    assert abs(ms_.mean() - closed_variance(s, band)) < 4 * sem
    assert sem < 0.1 * closed_variance(s, band)          # the test has teeth


def test_welch_psd_matches_the_target_inside_the_band():
    # Welch (Hann, 4096-sample segments, 50 % overlap) over 8 seeds x 2^16 samples = ~250
    # segments: the relative scatter of one PSD bin is ~ 1/sqrt(250) ~ 6 %; averaging 8
    # adjacent bins brings it to ~2.5 %, so 12 % is a > 4-sigma band. Bins within 6
    # resolution widths of the band edges are left out (window leakage across the edges).
    s = get_spectrum("fra-4")
    band, dx = (1.0, 100.0), 0.1
    acc = None
    for seed in range(8):
        p = generate_profile(s, (2**16 - 1) * dx, band=band, dx=dx, rng=seed)
        n, g = signal.welch(p.r, fs=1 / dx, nperseg=4096)
        acc = g if acc is None else acc + g
    assert acc is not None
    omega, est = TWO_PI * n, acc / 8 / TWO_PI          # G(n) per cycle/m -> S(Omega)
    res = omega[1] - omega[0]
    inside = (omega > TWO_PI / band[1] + 6 * res) & (omega < TWO_PI / band[0] - 6 * res)
    e, w = est[inside], omega[inside]
    m = (e.size // 8) * 8
    ratio = e[:m].reshape(-1, 8).mean(axis=1) / s.psd(w[:m]).reshape(-1, 8).mean(axis=1)
    assert np.all(np.abs(ratio - 1) < 0.12), ratio
    # and outside the band there is (next to) nothing: < 1e-3 of the target, by leakage only
    far = omega > TWO_PI / band[0] * 1.5
    assert np.all(est[far] < 1e-3 * s.psd(omega[far]))


def test_fft_equals_the_direct_cosine_sum_and_its_derivative():
    # The profile is Eq. P.1 evaluated by irfft; here the same sum is written out term by term
    # at 40 points (amplitudes from the band integrals, phases from the same normal pairs).
    # Agreement to 1e-9 of the rms (rounding over ~400 terms).
    from maglevsim.model.roughness.profile import _line_powers

    s = get_spectrum("german-low")
    dx, band = 0.2, (2.0, 50.0)
    p = generate_profile(s, 300.0, band=band, dx=dx, rng=42, x0=10.0)
    nfft = 2048                                # next power of two >= 1501 samples
    kmax = nfft // 2 - 1
    dw = TWO_PI / (nfft * dx)
    z = np.random.default_rng(42).standard_normal((2, kmax + 1))
    phi = np.arctan2(z[1], z[0])
    amp = np.sqrt(2 * _line_powers(s, TWO_PI / band[1], TWO_PI / band[0], dw, kmax))
    k = np.arange(kmax + 1)
    idx = np.linspace(0, p.x.size - 1, 40).astype(int)
    xs = p.x[idx] - 10.0
    r = np.array([np.sum(amp * np.cos(k * dw * x + phi)) for x in xs])
    dr = np.array([-np.sum(amp * k * dw * np.sin(k * dw * x + phi)) for x in xs])
    np.testing.assert_allclose(p.r[idx], r, atol=1e-9 * p.rms())
    np.testing.assert_allclose(p.slope[idx], dr, atol=1e-9 * np.sqrt(np.mean(p.slope**2)))
    assert p.x[0] == 10.0 and p.dx == pytest.approx(dx, rel=1e-12)


def test_same_seed_same_bits_different_seeds_differ():
    s = get_spectrum("fra-3")
    kw = dict(band=(1.25, 200.0), dx=0.05)
    a = generate_profile(s, 2000.0, rng=7, **kw)
    b = generate_profile(s, 2000.0, rng=np.random.default_rng(7), **kw)
    c = generate_profile(s, 2000.0, rng=8, **kw)
    assert a.r.tobytes() == b.r.tobytes() and a.slope.tobytes() == b.slope.tobytes()
    assert not np.array_equal(a.r, c.r)
    assert a.seed == 7 and b.seed == 7 and a.spectrum is s and a.band == (1.25, 200.0)
    assert isinstance(a, Profile)


def test_seedsequence_spawning_is_reproducible():
    s = get_spectrum("german-low")
    kw = dict(band=(1.0, 80.0), dx=0.1)
    kids = np.random.SeedSequence(2024).spawn(3)
    again = np.random.SeedSequence(2024).spawn(3)
    profs = [generate_profile(s, 500.0, rng=k, **kw) for k in kids]
    for p, k in zip(profs, again, strict=True):
        q = generate_profile(s, 500.0, rng=np.random.default_rng(k), **kw)
        assert p.r.tobytes() == q.r.tobytes()
        assert p.seed == 2024 and p.spawn_key == tuple(k.spawn_key)
    assert not np.array_equal(profs[0].r, profs[1].r)


_CHILD = """
import hashlib, numpy as np
from maglevsim.model.roughness import generate_profile, get_spectrum
p = generate_profile(get_spectrum("fra-4"), 3000.0, band=(1.25, 200.0), dx=0.05, rng=99)
print(hashlib.sha256(p.r.tobytes() + p.slope.tobytes()).hexdigest())
"""


@pytest.mark.parametrize("threads", ["1", "2"])
def test_bits_do_not_depend_on_the_process_or_threads(threads):
    # A fresh interpreter with a different thread setting gives the same bytes (no threading,
    # no FFT plan, no CPU-dispatched trig in the generator)
    import os

    p = generate_profile(get_spectrum("fra-4"), 3000.0, band=(1.25, 200.0), dx=0.05, rng=99)
    here = hashlib.sha256(p.r.tobytes() + p.slope.tobytes()).hexdigest()
    env = dict(os.environ, OMP_NUM_THREADS=threads, OPENBLAS_NUM_THREADS=threads,
               MKL_NUM_THREADS=threads, PYTHONHASHSEED=threads)
    out = subprocess.run([sys.executable, "-c", _CHILD], capture_output=True, text=True,
                         env=env, check=True)
    assert out.stdout.strip() == here


def test_load_profile_csv_and_arrays(tmp_path):
    x = np.arange(0, 100.0001, 0.5)
    r = 1e-3 * np.sin(TWO_PI * x / 20.0)
    f = tmp_path / "prof.csv"
    rows = "".join(f"{float(a)!r},{float(b)!r}\n" for a, b in zip(x, r, strict=True))
    f.write_text("x,r\n" + rows)
    p = load_profile(f)
    np.testing.assert_array_equal(p.r, r)
    # central differences of a sine: relative error (Omega dx)^2 / 6 = 0.0041 in the interior
    exact = 1e-3 * TWO_PI / 20.0 * np.cos(TWO_PI * x / 20.0)
    np.testing.assert_allclose(p.slope[1:-1], exact[1:-1], atol=0.005 * exact.max())
    q = load_profile(x, r)
    assert q.r.tobytes() == p.r.tobytes() and q.spectrum is None and q.seed is None


# ----------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("make,name,fragment", [
    (lambda: get_spectrum("fra-7"), "spectrum", "did you mean"),
    (lambda: get_spectrum("fra-1", A_v=-1.0), "A_v", "> 0"),
    (lambda: get_spectrum("fra-1", Omega_x=1.0), "Omega_x", "a constant of"),
    (lambda: generate_profile(get_spectrum("fra-1"), 100.0, band=(50.0, 5.0), dx=0.1, rng=1),
     "band", "inverted"),
    (lambda: generate_profile(get_spectrum("fra-1"), 100.0, band=(0.1, 50.0), dx=0.1, rng=1),
     "band", "Nyquist"),
    (lambda: generate_profile(get_spectrum("fra-1"), 100.0, band=(1.0, 500.0), dx=0.1, rng=1),
     "band", "too short"),
    (lambda: generate_profile(table_spectrum([0.1, 1.0], [1e-4, 1e-6]), 1000.0,
                              band=(1.0, 100.0), dx=0.1, rng=1), "band", "PSD table"),
    (lambda: generate_profile(get_spectrum("fra-1"), 100.0, band=(1.0, 50.0), dx=0.1,
                              rng="seed"), "rng", "Generator"),
    (lambda: generate_profile("fra-1", 100.0, band=(1.0, 50.0), dx=0.1, rng=1),
     "spectrum", "Spectrum"),
    (lambda: generate_profile(get_spectrum("fra-1"), -1.0, band=(1.0, 50.0), dx=0.1, rng=1),
     "length", "> 0"),
    (lambda: table_spectrum([0.1, 1.0, 2.0], [1e-4, -1e-6, 1e-7]), "psd", ">= 0"),
    (lambda: table_spectrum([0.1, 1.0, 1.0], [1e-4, 1e-6, 1e-7]), "wavenumber",
     "increasing"),
    (lambda: table_spectrum([0.1, 1.0], [1e-4]), "psd", "one PSD value"),
    (lambda: load_profile([0.0, 1.0, 0.5], [0.0, 0.0, 0.0]), "x", "increasing"),
    (lambda: load_profile([0.0, 1.0, 3.0], [0.0, 0.0, 0.0]), "x", "equally spaced"),
    (lambda: load_profile("/nonexistent/profile.csv"), "path", "existing"),
    (lambda: default_band("car", 100.0), "vehicle", "Vehicle"),
    (lambda: default_band(ms.presets.cai_chen().vehicle, 0.0), "speed", "> 0"),
])
def test_bad_input_is_one_line_naming_the_parameter(make, name, fragment):
    with pytest.raises(ParameterError) as exc:
        make()
    text = str(exc.value)
    assert exc.value.name == name and text.startswith(name + "=")
    assert fragment in text and "\n" not in text


def test_psd_refuses_negative_wavenumbers_and_is_never_nan():
    s = get_spectrum("fra-2")
    with pytest.raises(ParameterError, match="Omega"):
        s.psd([-1.0])
    assert s.psd(0.0) == math.inf and not np.isnan(s.psd(0.0))
    assert isinstance(s, Spectrum)


def test_import_stays_light():
    # maglevsim.model.roughness uses numpy only: no scipy, no numba at import
    code = ("import sys, maglevsim.model.roughness, maglevsim.runs.frequency; "
            "print(any(m.split('.')[0] in ('scipy', 'numba') for m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"


def test_spectra_file_is_package_data():
    # the data file ships in the wheel: it matches a package-data pattern of pyproject.toml
    import tomllib
    from pathlib import Path

    from maglevsim.model.roughness.spectra import SPECTRA_FILE

    root = Path(__file__).resolve().parents[1]
    patterns = tomllib.loads((root / "pyproject.toml").read_text())["tool"]["setuptools"][
        "package-data"]["maglevsim"]
    src = root / "src" / "maglevsim"
    assert SPECTRA_FILE.is_file()
    assert any(SPECTRA_FILE in {q.resolve() for q in src.glob(p)} for p in patterns)


def test_profile_as_kernel_input_and_metadata():
    # Extension point 3 built from the profile: the same grid and samples as the kernel's own
    # builder model.profile_input, with the exact slope instead of central differences (which
    # differ from it by (Omega dx)^2 / 6 < 0.7 % at the shortest wavelength here, 1.25 m)
    from maglevsim.solver.model import INPUT_PROFILE, profile_input

    p = generate_profile(get_spectrum("fra-4"), 500.0, band=(1.25, 100.0), dx=0.05, rng=3,
                         x0=-40.0)
    gi, ref = profile_input(p.x, p.r, slope=p.slope), profile_input(p.x, p.r)
    assert gi.kind == INPUT_PROFILE == ref.kind
    assert gi.x0 == ref.x0 == -40.0 and gi.dx == ref.dx
    assert np.array_equal(gi.r, ref.r) and np.array_equal(gi.dr, p.slope)
    inner = slice(1, -1)
    assert np.max(np.abs(ref.dr[inner] - p.slope[inner])) < 0.01 * np.max(np.abs(p.slope))
    meta = p.metadata()
    assert meta["spectrum"] == "fra-4" and meta["seed"] == 3 and meta["band_m"] == [1.25, 100.0]
    assert meta["param_A_v"] == 0.5376e-4 and meta["n_samples"] == p.x.size


def test_profile_shorter_than_the_run_is_refused():
    p = load_profile(np.arange(0.0, 100.5, 0.5), np.zeros(201))
    p.covers(0.0, 100.0)
    with pytest.raises(ParameterError) as exc:
        p.covers(-10.0, 100.0, name="irregularity.profile")
    assert exc.value.name == "irregularity.profile" and "shorter than the run" in str(exc.value)


def test_table_integral_by_hand_with_a_zero_and_a_1_over_omega_segment():
    # Table (0.1, 1e-5), (0.5, 2e-6), (1, 0), (2, 1e-7), (5, 1e-9): the interpolant is
    # S = S_k (W / W_k)^q_k per segment, and zero on the two segments next to the zero.
    # [0.1, 0.5]: q = ln(0.2) / ln(5) = -1, integral = 1e-5 * 0.1 * ln 5;
    # [2, 5]: q = ln(0.01) / ln(2.5), e = q + 1, integral = 1e-7 * 2 * (2.5^e - 1) / e.
    # Rounding only: 1e-12. A profile of one FFT period carries exactly that mean square.
    t = table_spectrum([0.1, 0.5, 1.0, 2.0, 5.0], [1e-5, 2e-6, 0.0, 1e-7, 1e-9])
    e = math.log(0.01) / math.log(2.5) + 1
    exact = 1e-5 * 0.1 * math.log(5.0) + 1e-7 * 2 * (2.5**e - 1) / e
    band = (TWO_PI / 5.0, TWO_PI / 0.1)
    assert t.variance(band) == pytest.approx(exact, rel=1e-12)
    p = generate_profile(t, (8192 - 1) * 0.2, band=(1.3, 60.0), dx=0.2, rng=5)
    assert np.mean(p.r**2) == pytest.approx(t.variance((1.3, 60.0)), rel=1e-10)
