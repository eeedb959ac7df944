"""User-supplied modal data as a guideway type (``maglevsim.model.modal_data``).

Reference: the built-in simply supported span (exact sine modes, ``guideway.py``). Its modes
sampled at n_x points and given back as user data must reproduce its runs, with an error that
is the natural cubic spline's interpolation error: O(h^4) for the shapes, O(h^3) for the slopes
(de Boor 1978, Ch. IV-V). For 6 modes of a 25 m span, 41 samples (h = 0.625 m, k h <= 0.47 for
the 6th mode) the spline's relative shape error is about 5/384 (k h)^4 = 6e-4; the peak
deflection is dominated by the first mode (k h = 0.08: 5e-7) and measured at 7e-8. Checks:
the peak deflection within 1e-6, the error falling by at least 8x per halving of h (the
order-4 estimate is 16x, the slopes' order 3 gives 8x, so 8 is what the slopes guarantee), and
the car acceleration history within 1e-4 of its peak (the slopes enter it through u').
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import maglevsim as ms
from maglevsim.errors import ParameterError
from maglevsim.model.modal_data import load_modal_data, modal_guideway

CASE = ms.presets.cai_chen(n_modes=6, corrected=True)
GW = CASE.guideway


def _sampled(nx: int, span_type: str = "single", **kw):
    gw = GW if span_type == "single" else ms.Guideway(
        span_type="two-span", span_length=25.0, bending_stiffness=7.16e9,
        mass_per_length=1820.0, n_modes=6)
    x = np.linspace(0.0, gw.unit_length, nx)
    phi, _ = gw.shapes(x)
    args = dict(span_length=25.0, mass_per_length=1820.0, bending_stiffness=7.16e9,
                damping=0.03, span_type=span_type)
    args.update(kw)
    return gw, x, phi, modal_guideway(x, phi, gw.modes.freq, **args)


def test_sampled_sine_modes_reproduce_the_built_in_span_and_converge():
    ref = ms.simulate(CASE, speed=100.0)
    errs, acc = [], []
    for nx in (41, 81, 161):
        _, _, _, mg = _sampled(nx)
        res = ms.simulate(ms.Case(vehicle=CASE.vehicle, guideway=mg), speed=100.0)
        assert res.dt == ref.dt and res.units_simulated == ref.units_simulated
        errs.append(abs(res.max_deflection[0] / ref.max_deflection[0] - 1))
        acc.append(np.abs(res.acceleration - ref.acceleration).max()
                   / np.abs(ref.acceleration).max())
    assert errs[0] <= 1e-6  # interpolation error (module docstring)
    assert acc[0] <= 1e-4
    # observed orders log2(err(h) / err(h/2)): the peak deflection is set by the shapes
    # (O(h^4), measured 3.6-4.0), the accelerations also by the slopes (O(h^3): 8x per halving
    # asymptotically, measured 2.9-4.4); asked: at least 3 and 2.5
    assert np.all(np.log2(np.array(errs[:-1]) / errs[1:]) >= 3.0), errs
    assert np.all(np.log2(np.array(acc[:-1]) / acc[1:]) >= 2.5), acc


def test_shapes_and_slopes_are_consistent_and_converge():
    gw, _, _, mg = _sampled(81, "two-span")
    x = np.linspace(0.0, 50.0, 1001)
    phi, dphi = mg.shapes(x)
    ex, dex = gw.shapes(x)
    h = 50.0 / 80
    k = gw.modes.lam.max() / 25.0
    assert np.abs(phi - ex).max() <= k**4 * h**4  # spline bound (5/384 k^4 h^4, x77 margin)
    assert np.abs(dphi - dex).max() <= k**4 * h**3  # O(h^3) (de Boor 1978), same margin
    # the slope is the derivative of the shape the kernel uses (not a separate fit)
    xm = 0.5 * (x[1:] + x[:-1])
    fd = np.diff(phi, axis=1) / np.diff(x)
    assert np.abs(fd - mg.shapes(xm)[1]).max() <= 1e-3 * np.abs(dphi).max()


def test_mass_normalised_data_are_scaled_and_checked():
    gw, x, phi, mg = _sampled(81)
    m, L = 1820.0, 25.0
    mass = modal_guideway(x, phi / np.sqrt(m * L), gw.modes.freq, span_length=L,
                          mass_per_length=m, bending_stiffness=7.16e9, normalisation="mass")
    np.testing.assert_allclose(np.array(mass.sample_shapes), np.array(mg.sample_shapes),
                               rtol=0, atol=2e-3)
    anyscale = modal_guideway(x, 3.0 * phi, gw.modes.freq, span_length=L, mass_per_length=m,
                              normalisation="any")
    np.testing.assert_allclose(np.array(anyscale.sample_shapes), np.array(mg.sample_shapes),
                               rtol=0, atol=2e-3)
    with pytest.raises(ParameterError, match=r"^shapes=.*normalised as stated"):
        modal_guideway(x, 3.0 * phi, gw.modes.freq, span_length=L, mass_per_length=m)
    # default EI: the uniform span with the same first frequency (Eq. 26, lambda = pi)
    assert anyscale.bending_stiffness == pytest.approx(7.16e9, rel=1e-12)


def test_files_round_trip(tmp_path):
    gw, x, phi, mg = _sampled(41)
    np.savez(tmp_path / "m.npz", x=x, shapes=phi, frequencies=gw.modes.freq,
             damping=np.full(6, 0.03))
    rows = ["x_m," + ",".join(f"mode{i + 1}" for i in range(6)),
            "frequency_hz," + ",".join(repr(float(f)) for f in gw.modes.freq),
            "damping_ratio," + ",".join(["0.03"] * 6)]
    rows += [",".join(repr(float(v)) for v in [xi, *col])
             for xi, col in zip(x, phi.T, strict=True)]
    (tmp_path / "m.csv").write_text("\n".join(rows) + "\n")
    kw = dict(span_length=25.0, mass_per_length=1820.0, bending_stiffness=7.16e9)
    assert load_modal_data(tmp_path / "m.npz", **kw) == mg
    assert load_modal_data(tmp_path / "m.csv", **kw) == mg


BAD = [
    ("x", lambda x, p, f: (x[::-1], p, f), "strictly increasing"),
    ("x", lambda x, p, f: (np.r_[x[:5], x[4], x[6:]], p, f), "strictly increasing"),
    ("shapes", lambda x, p, f: (x, p[:5], f), r"one row per frequency.*\(6, 41\)"),
    ("shapes", lambda x, p, f: (x, p[:, :-1], f), r"\(6, 41\)"),
    ("frequencies", lambda x, p, f: (x, p, -f), "> 0"),
    ("frequencies", lambda x, p, f: (x, p, f[::-1]), "increasing"),
    ("shapes", lambda x, p, f: (x, p + 0.1, f), "normalised|orthogonal|vanish"),
]


@pytest.mark.parametrize(("param", "mutate", "words"), BAD)
def test_bad_modal_data_is_one_line_naming_the_parameter(param, mutate, words):
    gw, x, phi, _ = _sampled(41)
    xs, ps, fs = mutate(x, phi, gw.modes.freq)
    with pytest.raises(ParameterError) as exc:
        modal_guideway(xs, ps, fs, span_length=25.0, mass_per_length=1820.0)
    msg = str(exc.value)
    assert msg.startswith(f"{param}=") and "\n" not in msg
    assert exc.value.param == param or exc.value.name == param
    import re

    assert re.search(words, msg), msg


def test_unaligned_step_is_refused_not_evaluated_wrongly():
    _, _, _, mg = _sampled(41)
    veh = ms.presets.cai_chen(n_cars=1, n_magnets=2).vehicle
    # magnets sqrt(2) x 10 m apart: no whole number of half steps fits both the unit and the
    # spacing, so the kernel would evaluate the shapes in place (which tabulated data cannot)
    veh = dataclasses.replace(veh, magnet_positions=(1.0, 1.0 + 10.0 * np.sqrt(2.0)))
    case = ms.Case(vehicle=veh, guideway=mg)
    with pytest.raises(ParameterError, match=r"^dt=.*not yet"):
        ms.simulate(case, speed=97.0)


def test_modal_data_from_arrays_are_not_written_to_files_silently_wrong(tmp_path):
    # a case file (and a result file's case_toml) names user modal data by their file
    # (tests/test_modal_cli.py: the round trips); data built from arrays have none, so
    # writing them is refused rather than reloaded as a different guideway
    from maglevsim.config.case import case_to_toml

    _, _, _, mg = _sampled(41)
    case = ms.Case(vehicle=CASE.vehicle, guideway=mg)
    with pytest.raises(ParameterError, match=r"^guideway=<ModalGuideway>.*read from a file"):
        case_to_toml(case)
    res = ms.simulate(case, speed=100.0)
    with pytest.raises(ParameterError, match=r"^guideway="):
        ms.io.save(res, tmp_path / "r.nc")
    assert not (tmp_path / "r.nc").exists()


def test_sampled_two_span_modes_reproduce_the_built_in_two_span_unit():
    # the two-span unit's symmetric modes (sin - sinh, Eqs. 23-24) and antisymmetric sines,
    # sampled at 161 points of the 50 m unit (h = 0.3125 m): the same bound as the single span
    # at a quarter of its h (k h <= 0.28 for the 6th mode: 5/384 (k h)^4 = 8e-5 on the shapes;
    # the first modes, which set the peak, far less): peak deflections within 1e-6 (measured
    # 8e-9; 1.2e-7 at 81 points: order 4)
    case = ms.presets.cai_chen(n_modes=6, corrected=True, guideway="two-span")
    ref = ms.simulate(case, speed=100.0)
    _, _, _, mg = _sampled(161, "two-span")
    res = ms.simulate(ms.Case(vehicle=case.vehicle, guideway=mg), speed=100.0)
    assert res.dt == ref.dt
    np.testing.assert_allclose(res.max_deflection, ref.max_deflection, rtol=1e-6, atol=0)


def test_bridge_quantities_of_modal_data_are_refused_not_computed_wrongly():
    # moments and shears need derivatives of the shapes in closed form (maglevsim.bridge):
    # not for tabulated data yet, so a one-line refusal instead of a symmetric-mode formula
    from maglevsim.bridge.beam import shape_derivatives

    _, _, _, mg = _sampled(41)
    with pytest.raises(ParameterError, match=r"^guideway=<ModalGuideway>.*not yet"):
        shape_derivatives(mg, [12.5], 2)
