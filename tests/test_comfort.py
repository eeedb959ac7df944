"""Ride comfort: PSD, bands, ISO 2631-1 Wk, a_w, Sperling Wz, criteria files.

Analytical tests (Parseval, sines, hand computations) and literature tests (the published
|Wk| table of ISO 2631-1). Tolerances are stated where they are used.
"""

from __future__ import annotations

import ast
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy import signal

from maglevsim import comfort as cf
from maglevsim.errors import ParameterError
from maglevsim.model.vehicle import GRAVITY


def sine(freq, amp, fs, duration):
    t = np.arange(int(round(duration * fs))) / fs
    return t, amp * np.sin(2 * np.pi * freq * t)


# ----------------------------------------------------------------------------- PSD and bands
def test_parseval_white_noise():
    # Welch estimate of the total power of 2^16 samples averaged over 127 segments: its
    # statistical scatter is ~0.2 %, so 1 % is a safe tolerance.
    rng = np.random.default_rng(20240611)
    x = rng.normal(0.0, 0.3, 2**16)
    s = cf.psd(x, 200.0, segment_length=1024, units="m/s^2")
    assert s.resolution == pytest.approx(200.0 / 1024) == s.freq[1] - s.freq[0]
    assert np.sum(s.psd) * s.resolution == pytest.approx(np.mean(x**2), rel=0.01)
    g = cf.psd(x, 200.0, segment_length=1024)          # default units g^2/Hz
    assert g.units == "g^2/Hz" and g.segment_length == 1024
    np.testing.assert_allclose(g.psd * GRAVITY**2, s.psd, rtol=1e-12)
    np.testing.assert_allclose(g.to("m/s^2").psd, s.psd, rtol=1e-12)


@pytest.mark.parametrize("segment_length", [None, 2000, 500])
def test_sine_peak_and_band_mean_square(segment_length):
    # A 4 Hz sine, 40 s at 100 Hz: the peak sits on 4 Hz, the 4 Hz third-octave band holds
    # A^2/2 (1 %) whatever the resolution (0.025 to 0.2 Hz); the PSD level does not.
    amp = 0.2
    _, x = sine(4.0, amp, 100.0, 40.0)
    s = cf.psd(x, 100.0, segment_length=segment_length, units="m/s^2")
    assert s.freq[np.argmax(s.psd)] == pytest.approx(4.0, abs=s.resolution / 2)
    centres, ms = cf.band_mean_squares(s, cf.third_octave_bands(0.5, 20.0))
    k = list(centres).index(4.0)
    assert ms[k] == pytest.approx(amp**2 / 2, rel=0.01)
    assert np.sum(ms) == pytest.approx(amp**2 / 2, rel=0.01)      # nothing elsewhere
    # PSD level of a line ~ A^2/2 / (resolution * window noise bandwidth 1.5): record dependent
    assert s.psd.max() == pytest.approx(amp**2 / 2 / (1.5 * s.resolution), rel=0.05)


def test_periodogram_and_edges_array():
    _, x = sine(2.0, 1.0, 50.0, 20.0)
    s = cf.psd(x, 50.0, method="periodogram", window="boxcar", units="m/s^2")
    assert s.segment_length == x.size and s.resolution == pytest.approx(0.05)
    c, ms = cf.band_mean_squares(s, [[1.5, 2.5], [2.5, 5.0]])
    np.testing.assert_allclose(ms, [0.5, 0.0], atol=1e-9)
    assert c[0] == pytest.approx(math.sqrt(1.5 * 2.5))


def test_third_octave_bands_iec61260():
    b = cf.third_octave_bands(0.5, 80.0)
    assert b.nominal.tolist() == [0.5, 0.63, 0.8, 1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0,
                                  6.3, 8.0, 10.0, 12.5, 16.0, 20.0, 25.0, 31.5, 40.0, 50.0,
                                  63.0, 80.0]
    np.testing.assert_allclose(b.upper[:-1], b.lower[1:], rtol=1e-12)    # contiguous
    np.testing.assert_allclose(b.upper / b.lower, 10**0.1, rtol=1e-12)
    np.testing.assert_allclose(np.sqrt(b.lower * b.upper), b.centre, rtol=1e-12)
    np.testing.assert_allclose(b.nominal / b.centre, 1.0, atol=0.02)     # R10 rounding


@pytest.mark.parametrize("kwargs, match", [
    (dict(signal=[1.0, np.nan] * 8, fs=10.0), "finite"),
    (dict(signal=np.ones(16), fs=0.0), "fs"),
    (dict(signal=np.ones(16), fs=10.0, segment_length=17), "segment_length"),
    (dict(signal=np.ones(16), fs=10.0, segment_length=4), "segment_length"),
    (dict(signal=np.ones(5), fs=10.0), "at least 8"),
    (dict(signal=np.ones(16), fs=10.0, units="furlongs"), "units"),
    (dict(signal=np.ones(16), fs=10.0, window="nonsense"), "window"),
])
def test_psd_input_errors(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        cf.psd(**kwargs)


# ----------------------------------------------------------------------------- ISO 2631-1
def test_wk_published_table():
    # Literature: ISO 2631-1:1997 |Wk| values as given in DESIGN.md; 0.5 % (the table
    # itself is rounded to 3 digits).
    table = {0.5: 0.418, 1.0: 0.482, 2.0: 0.531, 4.0: 0.967, 8.0: 1.036, 16.0: 0.769}
    for f, w in table.items():
        assert cf.wk_magnitude(f) == pytest.approx(w, rel=0.005), f
    assert cf.wk_magnitude(0.0) == 0.0


@pytest.mark.parametrize("fs", [20.0, 50.0, 200.0, 1000.0, 5000.0])
def test_wk_filter_matches_analogue(fs):
    # Bilinear transform with prewarping: frequency compression grows towards fs/2. Stated
    # tolerance (wk_filter docstring): 1 % up to fs/20, 4 % up to fs/8 (both <= 80 Hz).
    sos = cf.wk_filter(fs)
    assert sos.shape == (4, 6)
    for top, tol in ((fs / 20, 0.01), (fs / 8, 0.04)):
        f = np.geomspace(0.1, min(top, 80.0), 600)
        _, h = signal.sosfreqz(sos, worN=f, fs=fs)
        np.testing.assert_allclose(np.abs(h), cf.wk_magnitude(f), rtol=tol)


@pytest.mark.parametrize("freq", [1.0, 4.0, 8.0, 16.0])
def test_weighted_rms_of_sine_both_methods(freq):
    # a_w of a sine = |Wk(f)| A / sqrt 2, 1 %. Filter at fs = 200 Hz: its magnitude error is
    # 0.07 % at 8 Hz and 0.6 % at 16 Hz; the first 20 s (high-pass transient) are dropped.
    amp, fs = 0.3, 200.0
    _, x = sine(freq, amp, fs, 120.0)
    exact = cf.wk_magnitude(freq) * amp / math.sqrt(2)
    assert cf.weighted_rms(x, fs, method="spectral") == pytest.approx(exact, rel=0.01)
    assert cf.weighted_rms(x, fs, method="filter", discard=20.0) == pytest.approx(exact, rel=0.01)


def test_weighted_rms_methods_agree_on_noise_and_shapes():
    # Random signal, fs = 400 Hz low-passed to 40 Hz: both methods within 2 % (Welch scatter).
    rng = np.random.default_rng(7)
    b, a = signal.butter(4, 40.0, fs=400.0)
    x = signal.lfilter(b, a, rng.normal(size=(2, 400 * 200)), axis=-1)
    spec = cf.weighted_rms(x, 400.0, method="spectral", segment_length=4096)
    filt = cf.weighted_rms(x, 400.0, method="filter", discard=10.0)
    assert spec.shape == (2,)
    np.testing.assert_allclose(filt, spec, rtol=0.02)
    with pytest.raises(ParameterError, match="discard"):
        cf.weighted_rms(x[0, :100], 400.0, discard=10.0)


@pytest.mark.parametrize("a_w, band, labels", [
    (0.0, "not uncomfortable", ["not uncomfortable"]),
    (0.3, "not uncomfortable", ["not uncomfortable"]),
    (0.315, "a little uncomfortable", ["a little uncomfortable"]),
    (0.55, "fairly uncomfortable", ["a little uncomfortable", "fairly uncomfortable"]),
    (0.7, "fairly uncomfortable", ["fairly uncomfortable"]),
    (0.9, "uncomfortable", ["fairly uncomfortable", "uncomfortable"]),
    (1.3, "very uncomfortable", ["uncomfortable", "very uncomfortable"]),
    (2.2, "extremely uncomfortable", ["very uncomfortable", "extremely uncomfortable"]),
    (9.0, "extremely uncomfortable", ["extremely uncomfortable"]),
])
def test_iso_comfort_bands(a_w, band, labels):
    assert cf.iso_comfort_band(a_w) == band
    assert cf.iso_comfort_labels(a_w) == labels


def test_iso_comfort_band_rejects_negative():
    with pytest.raises(ParameterError, match="a_w"):
        cf.iso_comfort_band(-0.1)


# ----------------------------------------------------------------------------- Sperling
def test_sperling_weighting_hand_values():
    # B_s(f) = 0.588 sqrt((1.911 f^2 + (0.25 f^2)^2) / ((1 - 0.277 f^2)^2 + (1.563 f -
    # 0.0368 f^3)^2)), evaluated by hand:
    b1 = 0.588 * math.sqrt((1.911 + 0.0625) / (0.723**2 + 1.5262**2))
    b5 = 0.588 * math.sqrt((47.775 + 39.0625) / ((1 - 6.925) ** 2 + (7.815 - 4.6) ** 2))
    assert cf.sperling_weighting(1.0) == pytest.approx(b1, rel=1e-9)
    assert cf.sperling_weighting(5.0) == pytest.approx(b5, rel=1e-9)
    assert b1 == pytest.approx(0.48913, rel=1e-4) and b5 == pytest.approx(0.81284, rel=1e-4)


def test_sperling_wz_pure_sines_hand_computation():
    # One sine of peak A = 0.1 m/s^2 = 10 cm/s^2: Wz = (a^3 B_s^3)^(1/10) = (10 B_s)^0.3.
    #   1 Hz: (10 * 0.48913)^0.3 = 1.6100;  5 Hz: (10 * 0.81284)^0.3 = 1.8750.
    # Spectral evaluation (Hann, 0.0167 Hz bins): 1 %.
    fs = 100.0
    _, x1 = sine(1.0, 0.1, fs, 60.0)
    _, x5 = sine(5.0, 0.1, fs, 60.0)
    w1, w5 = (10 * 0.48913) ** 0.3, (10 * 0.81284) ** 0.3
    assert w1 == pytest.approx(1.6100, abs=1e-4) and w5 == pytest.approx(1.8750, abs=1e-4)
    assert cf.sperling_wz(x1, fs) == pytest.approx(w1, rel=0.01)
    assert cf.sperling_wz(x5, fs) == pytest.approx(w5, rel=0.01)
    # Both together: the energy form adds Wz^(20/3) (not Wz^10, the line-sum variant).
    both = (w1 ** (20 / 3) + w5 ** (20 / 3)) ** 0.15
    assert cf.sperling_wz(x1 + x5, fs) == pytest.approx(both, rel=0.01)
    assert both != pytest.approx((w1**10 + w5**10) ** 0.1, rel=0.01)
    # 4.42 a_B^0.3 with a_B the B_s-weighted r.m.s. (Forstberg's form)
    assert cf.sperling_wz(x5, fs) == pytest.approx(4.42 * (0.81284 * 0.1 / 2**0.5) ** 0.3,
                                                   rel=0.01)


def test_sperling_band_limits():
    _, x = sine(0.3, 0.1, 100.0, 100.0)                 # below the 0.5 Hz band edge
    assert cf.sperling_wz(x, 100.0) < 0.2
    with pytest.raises(ParameterError, match="band"):
        cf.sperling_wz(x, 100.0, band=(10.0, 5.0))


# ----------------------------------------------------------------------------- criteria
def test_shipped_criteria():
    assert cf.list_criteria() == ["iso2631-comfort"]
    c = cf.load_criterion("iso2631")                   # alias
    assert c.name == "iso2631-comfort" and c.kind == "rms" and c.units == "m/s^2"
    assert "ISO 2631-1:1997" in c.source and "C.2.3" in c.source
    assert c.labels[-1] == "extremely uncomfortable" and math.isinf(c.limit[-1, 1])
    np.testing.assert_allclose(c.freq, [0.5, 80.0])


def test_utacv_not_shipped_says_why():
    # No public source for the UTACV breakpoints was found: not shipped, clear error.
    assert not (cf.CRITERIA_DIR / "utacv.csv").exists()
    with pytest.raises(ParameterError) as info:
        cf.load_criterion("utacv")
    msg = str(info.value)
    assert "UTACV" in msg and "not shipped" in msg and "no public source" in msg


def test_unknown_criterion_suggests():
    with pytest.raises(ParameterError, match="did you mean 'iso2631-comfort'"):
        cf.load_criterion("iso2631-comfrot")


PSD_OK = "# units: g^2/Hz\n# source: synthetic test curve\nfreq,limit\n"


@pytest.mark.parametrize("text, problem", [
    (PSD_OK + "1,1e-3\n5,2e-3\n2,3e-3\n", "strictly increasing (line 6: 2 Hz after 5 Hz)"),
    (PSD_OK + "1,1e-3\n5,-2e-3\n", "limit -0.002 must be positive and finite"),
    (PSD_OK + "1,1e-3\n5,inf\n", "must be positive and finite"),
    ("# units: g^2/Hz\nfreq,limit\n1,1e-3\n5,2e-3\n", "non-empty '# source:'"),
    ("# units: g^2/Hz\n# source:\nfreq,limit\n1,1e-3\n5,2e-3\n", "non-empty '# source:'"),
    ("# units: furlongs\n# source: x\nfreq,limit\n1,1e-3\n5,2e-3\n",
     "unknown units 'furlongs'"),
    ("# unitz: g^2/Hz\n# source: x\nfreq,limit\n1,1\n2,1\n", "did you mean 'units'"),
    (PSD_OK + "0,1e-3\n5,2e-3\n", "must be > 0"),
    (PSD_OK + "1,abc\n5,2e-3\n", "'abc' is not a number"),
    ("# units: g^2/Hz\n# source: x\nf,L\n1,1\n2,1\n", "header row freq,limit"),
    ("# kind: rms\n# units: m/s^2\n# source: x\nlabel,lower,upper\na,0,1\nb,0.5,2\n",
     "freq_range"),
    ("# kind: rms\n# units: m/s^2\n# source: x\n# freq_range: 1, 80\nlabel,lower,upper\n"
     "a,0,1\nb,0.5,0.8\n", "increase"),
])
def test_criterion_file_errors(tmp_path, text, problem):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(ParameterError) as info:
        cf.load_criterion(path)
    assert isinstance(info.value, cf.CriterionFileError)
    assert str(path) in str(info.value) and problem in str(info.value)


def write_curve(tmp_path, units="g^2/Hz"):
    path = tmp_path / "curve.csv"
    path.write_text(f"# name: demo\n# kind: psd\n# units: {units}\n"
                    "# source: synthetic, test only\nfreq,limit\n1,1e-4\n10,1e-2\n")
    return cf.load_criterion(path)


def test_criterion_margin_synthetic(tmp_path):
    c = write_curve(tmp_path)
    assert c.name == "demo" and c.freq.tolist() == [1.0, 10.0]
    # limit(f) = 1e-4 f^2 (log-log line through the two points); psd = 1e-3 f (g^2/Hz)
    f = np.arange(0.0, 20.01, 0.5)
    s = cf.Spectrum(f, 1e-3 * f, 0.5, "g^2/Hz", 80)
    m = cf.criterion_margin(c, s)
    inside = (f >= 1) & (f <= 10)
    np.testing.assert_allclose(m["ratio"], 10.0 / f[inside], rtol=1e-12)
    assert m["worst_ratio"] == pytest.approx(10.0) and m["worst_freq"] == 1.0
    assert m["pass"] is False and m["n_compared"] == inside.sum()
    assert m["ignored_below"] == (0.0, 0.5) and m["ignored_above"] == (10.5, 20.0)
    # the same spectrum in (m/s^2)^2/Hz is converted to the criterion's units
    m2 = cf.criterion_margin(c, s.to("m/s^2"))
    assert m2["worst_ratio"] == pytest.approx(10.0)
    low = cf.Spectrum(f, 1e-6 * np.ones_like(f), 0.5, "g^2/Hz", 80)
    ok = cf.criterion_margin(c, low)
    assert ok["pass"] is True and ok["worst_freq"] == 1.0
    none = cf.criterion_margin(c, cf.Spectrum(f[:2], f[:2], 0.5, "g^2/Hz", 4))
    assert none["pass"] is None and none["n_compared"] == 0


def test_criterion_margin_needs_psd_kind():
    with pytest.raises(ParameterError, match="psd"):
        cf.criterion_margin(cf.load_criterion("iso2631-comfort"),
                            cf.Spectrum(np.arange(4.0), np.ones(4), 1.0, "g^2/Hz", 8))


# ----------------------------------------------------------------------------- summary
def test_comfort_summary_two_cars(tmp_path):
    fs = 100.0
    t, x1 = sine(4.0, 0.3, fs, 40.0)
    _, x2 = sine(1.0, 0.1, fs, 40.0)
    curve = write_curve(tmp_path)
    out = cf.comfort_summary(t, np.vstack([x1, x2]), criteria=("iso2631", curve.path))
    assert [o["car_idx"] for o in out] == [0, 1]
    o = out[0]
    assert o["spectrum"].units == "g^2/Hz"
    k = list(o["band_centres"]).index(4.0)
    assert o["band_mean_square"][k] == pytest.approx(0.3**2 / 2 / GRAVITY**2, rel=0.01)
    assert o["a_w"] == pytest.approx(cf.wk_magnitude(4.0) * 0.3 / 2**0.5, rel=0.01)
    assert o["a_w_g"] == pytest.approx(o["a_w"] / GRAVITY)
    assert o["rms"] == pytest.approx(0.3 / 2**0.5, rel=1e-3)
    assert o["iso_band"] == "not uncomfortable"
    assert o["sperling_wz"] == pytest.approx(cf.sperling_wz(x1, fs))
    iso = o["criteria"]["iso2631-comfort"]
    assert iso["kind"] == "rms" and iso["band"] == o["iso_band"]
    assert o["criteria"]["demo"]["n_compared"] > 0
    assert out[1]["sperling_wz"] == pytest.approx((10 * 0.48913) ** 0.3, rel=0.01)
    assert max(o["band_centres"]) <= 40.0                  # bands above fs/2 dropped


def test_comfort_summary_errors():
    t = np.arange(100) / 10.0
    with pytest.raises(ParameterError, match="utacv"):
        cf.comfort_summary(t, np.zeros(100), criteria=("utacv",))
    with pytest.raises(ParameterError, match="car_acceleration"):
        cf.comfort_summary(t, np.zeros((2, 99)))
    bad = t.copy()
    bad[50] += 0.05
    with pytest.raises(ParameterError, match="uniform"):
        cf.comfort_summary(bad, np.zeros(100))


def test_comfort_module_stands_alone():
    # comfort.py imports numpy, scipy and maglevsim.errors / maglevsim.model.vehicle only.
    tree = ast.parse(Path(cf.__file__).read_text())
    mods = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    mods |= {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    assert not {m for m in mods if m and m.split(".")[0] in {"matplotlib", "click", "pydantic"}}
    assert "config" not in mods and "maglevsim.config.case" not in mods
    code = ("import sys, maglevsim.comfort; "
            "print(any(m in sys.modules for m in ('matplotlib', 'click', 'pydantic')))")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert res.stdout.strip() == "False"


def test_result_comfort_does_not_depend_on_record_every():
    """Result.comfort() repeats the last recorded period at the recorded spacing: keeping every
    2nd or 5th step gives the same a_w as every step, to the change of the Wk-weighted
    periodogram by the coarser sampling (1e-4 relative; measured 2e-6 and 3e-5). Before,
    the period was taken as steps_per_unit samples at dt whatever the stride (a_w 0.055
    against 0.042 at record_every = 2)."""
    import maglevsim as ms

    case = ms.presets.cai_chen_corrected(n_modes=3, n_cars=1, n_magnets=1)
    ref = ms.simulate(case, speed_ratio=0.3).comfort(duration=0)[0]["a_w"]
    for k in (2, 5):
        got = ms.simulate(case.with_solver(record_every=k), speed_ratio=0.3)
        assert abs(got.comfort(duration=0)[0]["a_w"] - ref) <= 1e-4 * ref, k
