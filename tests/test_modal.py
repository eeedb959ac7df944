"""Analytical tests of the guideway's modal model (closed forms)."""

import numpy as np
import pytest
from scipy.integrate import simpson

import maglevsim as ms
from maglevsim.model.guideway import tan_tanh_roots


def test_tan_tanh_roots_match_published_values():
    # DESIGN.md section 3 (the paper prints 3.39 for the first root: a slip); tolerance 1e-6
    np.testing.assert_allclose(tan_tanh_roots(4), [3.926602, 7.068583, 10.210176, 13.351769],
                               atol=1e-6)
    lam = tan_tanh_roots(30)
    np.testing.assert_allclose(np.tan(lam), np.tanh(lam), atol=1e-9)
    # asymptotically (k + 1/4) pi
    assert abs(lam[-1] - (30.25 * np.pi)) < 1e-9


def test_single_span_frequencies():
    gw = ms.presets.cai_chen().guideway
    n = np.arange(1, 11)
    expected = (n * np.pi / 25.0) ** 2 * np.sqrt(7.16e9 / 1820.0)
    np.testing.assert_allclose(gw.modes.freq_rad, expected, rtol=1e-14)
    # v_c = 2 f_1 L
    assert gw.critical_speed == pytest.approx(2 * gw.modes.freq[0] * 25.0, rel=1e-14)


def test_two_span_frequencies_ordered_and_interleaved():
    gw = ms.presets.cai_chen(guideway="two-span", n_modes=8).guideway
    md = gw.modes
    lam_expected = np.sort(np.concatenate([np.pi * np.arange(1, 5), tan_tanh_roots(4)]))
    np.testing.assert_allclose(md.lam, lam_expected, rtol=1e-13)
    assert np.all(np.diff(md.freq_rad) > 0)
    assert list(md.kind) == [0, 1, 0, 1, 0, 1, 0, 1]


@pytest.mark.parametrize("span_type", ["single", "two-span"])
def test_mass_orthogonality(span_type):
    # integral over the unit of phi_m phi_n = L delta_mn; Simpson on 20001 points, tol 1e-8
    gw = ms.presets.cai_chen(guideway=span_type, n_modes=10).guideway
    x = np.linspace(0, gw.unit_length, 20001)
    phi, _ = gw.shapes(x)
    gram = simpson(phi[:, None, :] * phi[None, :, :], x=x, axis=-1) / gw.span_length
    np.testing.assert_allclose(gram, np.eye(10), atol=1e-8)


def test_first_symmetric_mode_norm():
    # DESIGN.md: the unit-amplitude first symmetric mode integrates to 0.999223 L
    gw = ms.presets.cai_chen(guideway="two-span", n_modes=2).guideway
    assert 1 / gw.modes.amp[1] ** 2 == pytest.approx(0.999223, abs=1e-6)


def test_slopes_are_derivatives_of_shapes():
    gw = ms.presets.cai_chen(guideway="two-span", n_modes=6).guideway
    x = np.linspace(0.3, gw.unit_length - 0.3, 97)
    h = 1e-5
    phi_p, _ = gw.shapes(x + h)
    phi_m, _ = gw.shapes(x - h)
    _, dphi = gw.shapes(x)
    np.testing.assert_allclose(dphi, (phi_p - phi_m) / (2 * h), atol=1e-7)


def test_two_span_boundary_conditions():
    gw = ms.presets.cai_chen(guideway="two-span", n_modes=10).guideway
    L = gw.span_length
    phi, dphi = gw.shapes(np.array([0.0, L, 2 * L]))
    np.testing.assert_allclose(phi, 0.0, atol=1e-12)
    # slope continuous over the interior support
    _, dl = gw.shapes(L - 1e-9)
    _, dr = gw.shapes(L + 1e-9)
    np.testing.assert_allclose(dl, dr, atol=1e-6)


def test_two_span_static_value():
    # a load at midspan of the first span of a two-span beam deflects it by 23/32 y_m
    # (exact beam theory). The modal series converges as n^-3 (terms ~ lambda^-4): with 160
    # modes it is within 1e-6 relative, and doubling the modes cuts the error about 8-fold.
    errs = []
    for n in (40, 80, 160):
        gw = ms.presets.cai_chen(guideway="two-span", n_modes=n).guideway
        w = gw.static_deflection(12.5, load_at=12.5, force=-1.0e5)[0]
        errs.append(abs(w / -gw.static_midspan_deflection(1.0e5) - 23 / 32))
    assert errs[-1] < 1e-6 * 23 / 32
    assert 6 < errs[0] / errs[1] < 10 and 6 < errs[1] / errs[2] < 10


def test_single_span_static_value():
    gw = ms.presets.cai_chen(n_modes=40).guideway
    w = gw.static_deflection(12.5, load_at=12.5, force=-1.0)[0]
    assert -w == pytest.approx(gw.static_midspan_deflection(1.0), rel=1e-6)
