"""The stability scan of the set-up against the plain reference (issue 7, "cheap set-up").

The reference is the scan as it was: each frozen matrix built by :meth:`System.frozen_matrix`
and solved by itself (threaded BLAS, as it comes), every eigenvalue scanned and bisected. The
fast path (batched matrices, one batched solve on one BLAS thread, eigenvalues pruned by the
half-disk bound) builds the same matrices bit for bit and, from the same eigenvalues, gives
the same limit bit for bit.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import maglevsim as ms
from maglevsim.solver import System, choose_step, rk4_amplification, slots_needed
from maglevsim.solver import timestep as ts


def reference_limit(eigs: np.ndarray) -> float:
    """The plain scan: every eigenvalue, one by one (the code before the pruning)."""
    eigs = np.asarray(eigs)
    eigs = eigs[np.abs(eigs) > 0]
    lim = math.inf
    for lam in eigs:
        a = abs(lam)
        hs = np.linspace(0, 3.2 / a, 321)[1:]
        bad = np.abs(rk4_amplification(lam * hs)) > 1 + 1e-12
        if not bad.any():
            continue
        k = int(np.argmax(bad))
        lo = hs[k - 1] if k > 0 else 0.0
        hi = hs[k]
        for _ in range(50):
            mid = 0.5 * (lo + hi)
            if abs(rk4_amplification(lam * mid)) > 1 + 1e-12:
                hi = mid
            else:
                lo = mid
        lim = min(lim, lo)
    return lim


def reference_eigenvalues(system: System, speed: float, convective: bool,
                          coupled: bool) -> tuple[np.ndarray, list[np.ndarray]]:
    Lu, D = system.guideway.unit_length, system.vehicle.length_loaded
    mats = [system.frozen_matrix(D + f * Lu, speed, convective, coupled)
            for f in np.arange(4) / 4 + 0.5 / 4]
    return np.concatenate([np.linalg.eigvals(A) for A in mats]), mats


def _cases() -> dict[str, ms.Case]:
    pc = ms.presets
    c = pc.cai_chen(n_magnets=3, n_modes=4, corrected=True)
    return {
        "1x1": pc.cai_chen(),
        "2x8": pc.cai_chen(n_cars=2, n_magnets=8),
        "two-span-1x2": pc.cai_chen(n_magnets=2, guideway="two-span", n_modes=6,
                                    corrected=True),
        "pitch-3x2": pc.cai_chen(n_cars=3, n_magnets=2, n_modes=3, pitch=True,
                                 corrected=True),
        "unaligned-1x3": c.with_vehicle(magnet_positions=(2.0 ** 0.5,
                                                          12.5 + 0.3 * 3.0 ** 0.5, 21.1)),
    }


CASES = _cases()


@pytest.mark.parametrize("name", sorted(CASES))
@pytest.mark.parametrize("speed,convective,coupled", [(100.0, True, True),
                                                      (30.0, False, True),
                                                      (250.0, True, False)])
def test_scan_equals_the_plain_reference(name, speed, convective, coupled):
    case = CASES[name]
    system = System(case.vehicle, case.guideway, slots_needed(case.vehicle, case.guideway))
    ref_eigs, ref_mats = reference_eigenvalues(system, speed, convective, coupled)
    mats = ts.frozen_matrices(system, ts.scan_positions(system), speed, convective, coupled)
    assert mats.shape == (4, *ref_mats[0].shape)
    for got, ref in zip(mats, ref_mats, strict=True):
        assert np.array_equal(got, ref)  # bit for bit, not merely close
    eigs = ts.frozen_eigenvalues(system, speed, convective, coupled)
    np.testing.assert_allclose(np.sort_complex(eigs), np.sort_complex(ref_eigs), rtol=1e-12,
                               atol=1e-9)
    limit = ts.rk4_stability_limit(eigs)
    # the pruning changes nothing: the same eigenvalues give the same limit, bit for bit
    assert limit == reference_limit(eigs)
    # one BLAS thread vs threaded solves could differ in the last bits on other machines (on
    # this one the eigenvalues, hence the limits, are identical)
    assert limit == pytest.approx(reference_limit(ref_eigs), rel=1e-12)
    assert choose_step(system, speed, convective=convective,
                       coupled=coupled).stability_limit == limit


def test_pruned_limit_equals_plain_limit_on_random_spectra():
    rng = np.random.default_rng(7)
    for _ in range(100):
        n = int(rng.integers(1, 40))
        scale = 10.0 ** rng.uniform(0, 3, n)
        eigs = (-np.abs(rng.standard_normal(n)) * 10.0 ** rng.uniform(-4, 0, n)
                + 1j * rng.standard_normal(n)) * scale
        if rng.random() < 0.3:  # an unstable eigenvalue: never pruned
            eigs[0] = 1e-3 * abs(eigs[0]) + 1j * eigs[0].imag
        if rng.random() < 0.3:  # real negative ones and repeats
            eigs = np.concatenate([eigs, -scale[:3], eigs[:2]])
        eigs = np.concatenate([eigs, eigs.conj()])
        assert ts.rk4_stability_limit(eigs) == reference_limit(eigs)


def test_half_disk_radius_is_inside_the_stability_region():
    # R is a polynomial: by the maximum modulus principle |R| <= 1 on the closed half-disk
    # |z| <= r, Re z <= 0, if it holds on its boundary. Imaginary segment: exact formula.
    r = ts.RK4_HALF_DISK_RADIUS
    assert r**2 <= 8.0  # |R(iy)|^2 = 1 - y^6/72 + y^8/576 <= 1 for y^2 <= 8
    # the arc |z| = r, Re z <= 0, on a grid; |R'| <= 1 + r + r^2/2 + r^3/6 on it, so between
    # grid points |R| can exceed the grid's maximum by at most |R'| * half the spacing
    theta = np.linspace(np.pi / 2, 3 * np.pi / 2, 200_001)
    peak = np.abs(rk4_amplification(r * np.exp(1j * theta))).max()
    lipschitz = 1 + r + r**2 / 2 + r**3 / 6
    assert peak + lipschitz * r * (theta[1] - theta[0]) / 2 < 1.0
    # and the bound is used with the scan's own threshold: each pruned eigenvalue's limit is
    # at least RK4_HALF_DISK_RADIUS / |lambda|
    for ang in np.linspace(np.pi / 2, np.pi, 50):
        lam = 100.0 * np.exp(1j * ang)
        assert ts._limit_one(lam) >= r / 100.0


def test_the_default_case_is_governed_by_accuracy_not_stability():
    # the automatic step is well inside the stability limit (so last-bit changes of the limit
    # could not change dt); the user-dt check still refuses a step beyond it
    case = ms.presets.cai_chen(n_cars=2, n_magnets=8)
    system = System(case.vehicle, case.guideway, slots_needed(case.vehicle, case.guideway))
    step = choose_step(system, 100.0)
    assert step.criterion == "highest guideway mode"
    assert step.dt < ts.STABILITY_SAFETY * step.stability_limit
    with pytest.raises(ms.ParameterError, match="stability"):
        choose_step(system, 100.0, dt=1.01 * step.stability_limit)
    assert choose_step(system, 100.0, dt=0.99 * step.stability_limit).criterion == "user"
