"""EN 12299 mean comfort index N_MV and its weightings Wb, Wd (maglevsim.comfort.en12299).

References: the ISO 8041-1:2017 Annex B tables of Wb and Wd (factors and phases at the
third-octave centres); an independent evaluation
of the Wb definition (the expanded polynomials, scipy.signal.freqs); the Wb design plateau
K (f5/f6)^2 = 0.4; sines of known amplitude (closed-form r.m.s.); the numpy percentile
definition.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from maglevsim import comfort
from maglevsim.comfort import en12299 as en
from maglevsim.errors import ParameterError

FS = 400.0


def sine(f, amp, seconds, fs=FS):
    t = np.arange(int(round(seconds * fs))) / fs
    return amp * np.sin(2 * np.pi * f * t)


# ----------------------------------------------------------------------------- weightings
# ISO 8041-1:2017 Annex B, Table B.1 (Wb) and Table B.3 (Wd): design-goal weighting factors
# and phases (degrees, the tables' branch: +180 added to the arctan main branch) at the true
# third-octave centres 10^(n/10) Hz, n = -10 .. 26 (0.1 .. 398 Hz); as transcribed (and
# cross-checked against the printed dB column) in the public test data of the phonometry
# project (jmrplens/phonometry, tests/reference_data/vibration.py).
WB_B1 = [0.02494, 0.03941, 0.06198, 0.09645, 0.1464, 0.2113, 0.28, 0.3347, 0.3666, 0.3808,
         0.3853, 0.3864, 0.3916, 0.4168, 0.496, 0.6653, 0.885, 1.026, 1.054, 1.026, 0.9745,
         0.9042, 0.8144, 0.7088, 0.5973, 0.4906, 0.395, 0.3118, 0.2389, 0.1734, 0.1154,
         0.06929, 0.03818, 0.01999, 0.0102, 0.005154, 0.002591]
WB_B1_PHASE = [160.0, 154.5, 147.4, 138.1, 126.0, 110.7, 93.14, 75.73, 60.94, 49.84, 42.42,
               38.51, 38.27, 41.76, 46.57, 45.79, 34.64, 17.75, 1.77, -11.94, -24.56, -37.1,
               -49.93, -62.89, -75.75, -88.55, -101.7, -116.0, -132.2, -150.9, -171.3, -191.3,
               -208.5, -222.2, -232.8, -240.8, -247.1]
WD_B3 = [0.06242, 0.09867, 0.1553, 0.242, 0.3682, 0.533, 0.7097, 0.854, 0.9443, 0.9914, 1.011,
         1.007, 0.9707, 0.8913, 0.7733, 0.6398, 0.5143, 0.4081, 0.3226, 0.255, 0.2017, 0.1597,
         0.1266, 0.1004, 0.07958, 0.06299, 0.04965, 0.03872, 0.02946, 0.0213, 0.01414,
         0.008478, 0.004668, 0.002442, 0.001246, 0.0006293, 0.0003164]
WD_B3_PHASE = [157.6, 151.5, 143.6, 133.2, 119.8, 102.8, 83.11, 62.84, 44.21, 27.86, 13.09,
               -1.131, -15.55, -30.06, -43.71, -55.44, -64.89, -72.34, -78.34, -83.39, -87.9,
               -92.2, -96.59, -101.3, -106.8, -113.3, -121.3, -131.4, -144.4, -160.6, -179.0,
               -197.4, -213.4, -226.1, -235.8, -243.3, -249.0]


@pytest.mark.parametrize("name,factors,phases", [("Wb", WB_B1, WB_B1_PHASE),
                                                 ("Wd", WD_B3, WD_B3_PHASE)])
def test_weightings_against_iso_8041_annex_b(name, factors, phases):
    # Factors printed to 4 significant figures: tolerance half a unit of the 4th figure of
    # each value (0.5e-3 to 0.5e-4 relative); phases printed to 0.1 degree or finer: 0.05 deg.
    f = 10.0 ** (np.arange(-10, 27) / 10.0)
    h = en.weighting_response(name, f)
    table = np.array(factors)
    half_unit = 0.5 * 10.0 ** (np.floor(np.log10(table)) - 3)
    assert np.all(np.abs(np.abs(h) - table) <= half_unit * (1 + 1e-9))
    phase = np.degrees(np.unwrap(np.angle(h)))   # starts near +180 deg: the tables' branch
    np.testing.assert_allclose(phase, phases, rtol=0, atol=0.05)


def test_wb_equals_the_standard_definition_evaluated_independently():
    # ISO 8041 / ISO 2631-4 Wb parameters written out here, the four factors multiplied as
    # polynomials and evaluated with scipy.signal.freqs: 1e-10 (rounding).
    f1, f2, f3, f4, q4, f5, q5, f6, q6, k = 0.4, 100.0, 16.0, 16.0, 0.55, 2.5, 0.9, 4.0, 0.95, \
        1.024
    w = {i: 2 * np.pi * f for i, f in enumerate((f1, f2, f3, f4, f5, f6), 1)}
    num = np.polymul(np.polymul([1, 0, 0], [w[2] ** 2]),
                     np.polymul([1 / w[3], 1], np.array([1 / w[5] ** 2, 1 / (q5 * w[5]), 1])
                                * (w[5] / w[6]) ** 2))
    den = np.polymul(np.polymul([1, math.sqrt(2) * w[1], w[1] ** 2],
                                [1, math.sqrt(2) * w[2], w[2] ** 2]),
                     np.polymul([1 / w[4] ** 2, 1 / (q4 * w[4]), 1],
                                [1 / w[6] ** 2, 1 / (q6 * w[6]), 1]))
    freqs = np.array([0.5, 1, 2, 4, 8, 16, 31.5, 63])
    _, h = signal.freqs(k * num, den, worN=2 * np.pi * freqs)
    np.testing.assert_allclose(en.weighting_response("Wb", freqs), h, rtol=1e-10)


def test_wb_plateaus_and_shape():
    # The gain K = 1.024 makes the low-frequency plateau of the upward step K (f5/f6)^2 = 0.4
    # (BS 6841 / ISO 2631-4: Wb = 0.4 below 2 Hz, asymptotically): the step section alone
    # at 1e-3 Hz is 0.4 to 1e-6. Between the corners the weighting reaches its plateau: the
    # maximum of |Wb| lies between 4 and 16 Hz, the high-pass and low-pass make it vanish at
    # both ends.
    p = en.WB_PARAMETERS
    assert p["K"] * (p["f5"] / p["f6"]) ** 2 == pytest.approx(0.4, rel=1e-12)
    f = np.geomspace(0.1, 400.0, 2000)
    m = en.weighting_magnitude("Wb", f)
    assert 4.0 < f[np.argmax(m)] < 16.0
    assert m[0] < 0.05 and m[-1] < 0.05
    # the Wk of maglevsim.comfort and Wb share the band limits: their ratio at 1 Hz is the
    # ratio of their upward-step plateaus, 0.4 / (2.37/3.35)^2 (within 3 %: the transitions
    # differ slightly there)
    ratio = en.weighting_magnitude("Wb", 1.0) / comfort.wk_magnitude(1.0)
    assert ratio == pytest.approx(0.4 / (2.37 / 3.35) ** 2, rel=0.03)


def test_digital_filters_follow_the_analogue_weighting():
    # bilinear prewarped sections (the wk_filter method): within 1 % for f <= fs / 20
    for name in ("Wb", "Wd"):
        sos = en.weighting_filter(name, FS)
        f = np.array([0.5, 1.0, 2.0, 4.0, 8.0, 16.0])
        _, h = signal.sosfreqz(sos, worN=f, fs=FS)
        np.testing.assert_allclose(np.abs(h), en.weighting_magnitude(name, f), rtol=0.01)


# ----------------------------------------------------------------------------- N_MV
def test_nmv_of_a_vertical_sine():
    # a_z = A sin(2 pi f t), whole periods in each 5-s window: every window's weighted r.m.s. is
    # A |Wb(f)| / sqrt2, so a_ZP95 is that too and N_MV = 6 A |Wb(f)| / sqrt2.
    # fft weighting (exact analogue weighting of a periodic record): 1e-9.
    amp, f0 = 0.3, 4.0
    a = sine(f0, amp, 300.0)                               # 5 min, 60 windows
    res = en.mean_comfort(a, FS, method="fft")
    expected = 6 * amp * en.weighting_magnitude("Wb", f0) / math.sqrt(2)
    assert res.n_mv == pytest.approx(expected, rel=1e-9)
    assert res.n_windows == 60 and res.vertical_only and res.a_xp95 == 0.0
    assert res.band == en.nmv_band(expected)
    # the time-domain filter: 1 % (digital magnitude, above) after dropping the 0.4 Hz
    # high-pass transient (10 s, ~25 time constants of its ~0.4 s envelope)
    resf = en.mean_comfort(a, FS, method="filter", discard=10.0)
    assert resf.n_mv == pytest.approx(expected, rel=0.01)
    assert resf.n_windows == 58


def test_nmv_three_axes():
    # X, Y sines weighted with Wd, Z with Wb: N_MV = 6 sqrt(sum of (A_i |W_i(f_i)| / sqrt2)^2)
    z, x, y = sine(5.0, 0.2, 60.0), sine(1.0, 0.1, 60.0), sine(2.0, 0.15, 60.0)
    res = en.mean_comfort(z, FS, acc_x=x, acc_y=y, method="fft")
    parts = [0.2 * en.weighting_magnitude("Wb", 5.0), 0.1 * en.weighting_magnitude("Wd", 1.0),
             0.15 * en.weighting_magnitude("Wd", 2.0)]
    expected = 6 * math.sqrt(sum((p / math.sqrt(2)) ** 2 for p in parts))
    assert res.n_mv == pytest.approx(expected, rel=1e-9) and not res.vertical_only
    assert res.a_xp95 == pytest.approx(parts[1] / math.sqrt(2), rel=1e-9)


def test_window_rms_and_the_95th_percentile():
    # windows of a signal whose k-th 5-s window is the constant k (k = 1..20): r.m.s. = k;
    # P95 of 1..20 by linear interpolation = value at rank 0.95 * 19 = 18.05 -> 19.05
    fs = 10.0
    x = np.repeat(np.arange(1.0, 21.0), 50)
    r = en.window_rms(x, fs, 5.0)
    np.testing.assert_allclose(r, np.arange(1.0, 21.0), rtol=1e-15)
    assert en.p95(r) == pytest.approx(19.05, rel=1e-12)
    # an incomplete last window is dropped
    assert en.window_rms(np.ones(1049), fs, 5.0).size == 20


@pytest.mark.parametrize("value,label", [
    (0.0, "very comfortable"), (0.99, "very comfortable"), (1.0, "comfortable"),
    (1.99, "comfortable"), (2.0, "medium"), (3.9, "medium"), (4.0, "uncomfortable"),
    (5.0, "very uncomfortable"), (12.0, "very uncomfortable")])
def test_comfort_scale(value, label):
    # EN 12299 scale: < 1, 1-2, 2-4, 4-5, >= 5 (lower limits inclusive)
    assert en.nmv_band(value) == label


@pytest.mark.parametrize("make,name", [
    (lambda: en.weighting_response("Wx", 1.0), "weighting"),
    (lambda: en.mean_comfort(np.zeros(100), 0.0), "fs"),
    (lambda: en.mean_comfort(np.zeros(4000), FS, acc_x=np.zeros(10)), "acc_x"),
    (lambda: en.mean_comfort(np.zeros(4000), FS, discard=20.0), "discard"),
    (lambda: en.mean_comfort(np.zeros(400), FS), "window"),
    (lambda: en.mean_comfort(np.full(4000, np.nan), FS), "acc_z"),
    (lambda: en.mean_comfort(np.zeros(4000), FS, method="spectral"), "method"),
    (lambda: en.nmv(-1.0, 0.0, 0.0), "a_xp95"),
    (lambda: en.nmv_band(float("nan")), "N_MV"),
])
def test_bad_input(make, name):
    with pytest.raises(ParameterError) as exc:
        make()
    assert exc.value.name == name and "\n" not in str(exc.value)


def test_wk_filter_unchanged_by_the_shared_helper():
    # comfort.wk_filter now builds its sections through comfort._sections_sos: the same
    # coefficients as the bilinear transform written out here (bit for bit)
    fs = 250.0
    rows = []
    for b, a, fc in comfort._wk_sections():
        wc = 2 * np.pi * min(fc, fs / 4)
        bz, az = signal.bilinear(b, a, fs=wc / (2 * math.tan(wc / (2 * fs))))
        rows.append(np.concatenate((np.pad(bz, (3 - len(bz), 0)), az)))
    assert np.array_equal(comfort.wk_filter(fs), np.array(rows))
