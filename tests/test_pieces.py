"""A unit period integrated in pieces (big trains: the history buffer stays bounded) gives the
same result as one kernel call per unit: bit for bit on aligned steps."""

from __future__ import annotations

import numpy as np
import pytest

import maglevsim as ms
from maglevsim.solver import steady


def _fields(res):
    return (res.max_deflection, res.displacement, res.acceleration, res.magnet_force,
            res.guideway_input, res.unit_modal, res.units_simulated, res.rhs_evals)


@pytest.mark.parametrize("coupling", ["coupled", "iterated"])
def test_pieces_are_bit_identical_on_aligned_steps(monkeypatch, coupling):
    case = ms.presets.cai_chen(n_cars=2, n_magnets=4, n_modes=5, corrected=True)
    whole = ms.simulate(case, speed_ratio=0.5, coupling=coupling)
    # a buffer of ~100 steps: 20+ pieces per unit, the last one shorter
    per_step = steady.piece_steps(case.vehicle.n_dof, 3 * 5, 8, 0, 0, 10**9, limit=8)
    assert per_step == 1
    monkeypatch.setattr(steady, "HISTORY_BUFFER_BYTES", 100 * 8 * (3 * 10 + 2 * 15 + 16 + 1))
    pieces = ms.simulate(case, speed_ratio=0.5, coupling=coupling)
    assert whole.solver.dt_aligned
    assert steady.piece_steps(case.vehicle.n_dof, 15, 8, 0, 0, whole.steps_per_unit) < \
        whole.steps_per_unit
    for a, b in zip(_fields(whole), _fields(pieces), strict=True):
        assert np.array_equal(a, b)


def test_pieces_agree_to_round_off_on_unaligned_steps(monkeypatch):
    case = ms.presets.cai_chen(n_magnets=3, n_modes=4, corrected=True)
    case = case.with_vehicle(magnet_positions=(2.0 ** 0.5, 12.5 + 0.3 * 3.0 ** 0.5, 21.1))
    case = case.with_solver(dt=4.7e-3)
    whole = ms.simulate(case, speed_ratio=0.35)
    monkeypatch.setattr(steady, "HISTORY_BUFFER_BYTES", 50 * 8 * 40)
    pieces = ms.simulate(case, speed_ratio=0.35)
    assert not whole.solver.dt_aligned
    assert whole.units_simulated == pieces.units_simulated
    np.testing.assert_allclose(pieces.max_deflection, whole.max_deflection, rtol=1e-11)
    scale = np.abs(whole.acceleration).max()
    assert np.abs(pieces.acceleration - whole.acceleration).max() <= 1e-10 * scale
