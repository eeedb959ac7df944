"""Guideway damping models: Rayleigh (two frequencies and ratios) and a per-mode table.

References: the Rayleigh curve zeta(w) = a0 / (2 w) + a1 w / 2 through two points (Chopra,
"Dynamics of structures", section 11.4); the exact free decay of a mode, |q| ~ exp(-zeta w t).
"""

from __future__ import annotations

import numpy as np
import pytest

import maglevsim as ms
from maglevsim.config import case as config


def _gw(**kw):
    return ms.Guideway(25.0, 7.16e9, 1820.0, **kw)


def test_rayleigh_passes_through_its_two_points():
    """With the two frequencies at modes 1 and 3, zeta_1 and zeta_3 are the given ratios
    (1e-12: a 2 x 2 solve); between them zeta is below the chord, beyond them it grows like
    w (a1 w / 2): checked against the closed form at mode 5."""
    f = _gw(n_modes=5).modes.freq
    g = _gw(n_modes=5, damping_model="rayleigh", rayleigh_frequencies=(f[0], f[2]),
            rayleigh_ratios=(0.02, 0.04))
    z = g.modes.damping_ratio
    assert z[0] == pytest.approx(0.02, rel=1e-12) and z[2] == pytest.approx(0.04, rel=1e-12)
    w1, w3, w5 = 2 * np.pi * f[[0, 2, 4]]
    a1 = 2 * (0.04 * w3 - 0.02 * w1) / (w3**2 - w1**2)
    a0 = 2 * w1 * 0.02 - a1 * w1**2
    assert z[4] == pytest.approx(a0 / (2 * w5) + a1 * w5 / 2, rel=1e-12)
    assert z[1] < 0.5 * (z[0] + z[2])


def test_table_equal_to_constant_is_bit_for_bit_and_default_unchanged():
    """A table of 0.03 for every mode is the constant-zeta model: the same Result, bit for bit
    (Result equality is exact); the default model is still constant zeta = 0.03."""
    case = ms.presets.cai_chen(n_modes=4)
    assert case.guideway.damping_model == "modal"
    assert np.all(case.guideway.modes.damping_ratio == 0.03)
    tab = case.with_guideway(damping_model="table", damping_table=(0.03,) * 4)
    a = ms.simulate(case, speed_ratio=0.3, coupling="uncoupled")
    b = ms.simulate(tab, speed_ratio=0.3, coupling="uncoupled")
    assert np.array_equal(a.unit_modal, b.unit_modal)
    assert np.array_equal(a.acceleration, b.acceleration)


def test_table_damping_reaches_the_free_vibration():
    """The unit's free vibration after the train left decays at zeta_n w_n of the table:
    the envelope of the first mode over its last cycles against exp(-zeta_1 w_1 t), 1e-3 (the
    decay is exact; the envelope is sampled at the record step)."""
    case = ms.presets.cai_chen(n_modes=3).with_guideway(damping_model="table",
                                                       damping_table=(0.08, 0.01, 0.01))
    res = ms.simulate(case, speed_ratio=0.3, coupling="uncoupled")
    md = case.guideway.modes
    n_pass = int(np.searchsorted(res.unit_time, res.time[-1], side="right"))
    t, q1 = res.unit_time[n_pass:], res.unit_modal[0, n_pass:]
    wd = md.freq_rad[0] * np.sqrt(1 - 0.08**2)
    # amplitude from q and q' / wd of the exact free vibration: A(t) = A0 exp(-zeta w t)
    qd = np.gradient(q1, t)
    amp = np.hypot(q1, (qd + 0.08 * md.freq_rad[0] * q1) / wd)
    rate = -np.polyfit(t[5:-5] - t[0], np.log(amp[5:-5]), 1)[0]
    assert rate == pytest.approx(0.08 * md.freq_rad[0], rel=1e-3)


@pytest.mark.parametrize("kw, match", [
    (dict(damping_model="rayleigh"), r"rayleigh_frequencies=None .*required by damping_model"),
    (dict(damping_table=(0.1,)), r"damping_table=\[0.1\] .*no value unless damping_model"),
    (dict(damping_model="table", damping_table=(0.1,)), r"at least n_modes = 10 values"),
    (dict(damping_model="rayleigh", rayleigh_frequencies=(5.0, 5.0),
          rayleigh_ratios=(0.02, 0.02)), r"rayleigh_frequencies=\[5.0, 5.0\] .*two distinct"),
    (dict(damping_model="rayleigh", rayleigh_frequencies=(5.0, 6.0),
          rayleigh_ratios=(0.02, 0.9)), r"rayleigh_ratios=.*mode 2 \(19.94 Hz\) gets 9.008"),
    (dict(damping_model="table", damping_table=(0.1, 1.2) + (0.1,) * 8),
     r"damping_table\[1\]=1.2 .*\[0, 1\)"),
])
def test_bad_damping_input(kw, match):
    with pytest.raises(ms.ParameterError, match=match):
        _gw(**kw)


def test_case_file_round_trip_and_error():
    """The new keys are case-file keys: written and read back exactly; a missing companion key
    is reported under its table."""
    import tomllib

    case = ms.presets.cai_chen(n_modes=3).with_guideway(
        damping_model="rayleigh", rayleigh_frequencies=(5.0, 45.0), rayleigh_ratios=(0.02, 0.03))
    assert config.case_from_dict(tomllib.loads(config.case_to_toml(case))) == case
    doc = tomllib.loads(config.case_to_toml(ms.presets.cai_chen(n_modes=3)))
    doc["guideway"]["damping_model"] = "table"
    with pytest.raises(ms.ParameterError, match=r"guideway.damping_table=None"):
        config.case_from_dict(doc)


@pytest.mark.parametrize("changes", [
    {"damping_model": "rayleigh", "rayleigh_frequencies": (4.0, 40.0),
     "rayleigh_ratios": (0.02, 0.03)},
    {"damping_model": "table", "damping_table": (0.03,) * 10},
])
def test_damping_ratio_override_is_refused_for_rayleigh_and_table(changes):
    """--damping-ratio (apply_overrides) would be silently ignored by a Rayleigh or table
    damping model: it is refused, naming the option and the model."""
    from maglevsim.config.overrides import apply_overrides

    case = ms.presets.cai_chen_corrected().with_guideway(**changes)
    with pytest.raises(ms.errors.ParameterError, match="damping_model = "):
        apply_overrides(case, damping_ratio=0.05)
    assert apply_overrides(case, n_modes=10) == case.with_guideway(n_modes=10)
