"""Shared helpers for the tests (small cases, direct kernel runs)."""

from __future__ import annotations

import numpy as np
import pytest

import maglevsim as ms
from maglevsim.solver import System, advance_chunk, slots_needed


def make_system(case: ms.Case) -> System:
    return System(case.vehicle, case.guideway, slots_needed(case.vehicle, case.guideway))


def run_window(case: ms.Case, speed: float, scheme: str, dt: float, t_end: float, *,
               convective: bool = True, start_equilibrium: bool = True, x_front0: float = 0.0,
               iter_tol: float = 1e-12, max_iter: int = 200):
    """Integrate ``case`` from ``x_front0`` for ``t_end`` s (within the first unit crossings).

    Returns the system, the final state and the histories (no slot release: keep ``t_end``
    shorter than the time the rear magnet needs to leave the first unit).
    """
    system = make_system(case)
    veh, gw = case.vehicle, case.guideway
    y = veh.static_equilibrium() if start_equilibrium else np.zeros(veh.n_dof)
    yd = np.zeros(veh.n_dof)
    q = np.zeros((system.n_slots, gw.n_modes))
    qd = np.zeros_like(q)
    n = int(round(t_end / dt))
    ch, done = advance_chunk(system, scheme, n, dt, x_front0, speed, y, yd, q, qd,
                             convective=convective, iter_tol=iter_tol, max_iter=max_iter)
    assert done == n
    return system, (y, yd, q, qd), ch


@pytest.fixture(scope="session")
def table1_single() -> ms.Case:
    return ms.presets.cai_chen()
