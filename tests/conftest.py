"""Shared helpers for the tests (small cases, direct kernel runs)."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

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


@pytest.hookimpl(tryfirst=True)
def pytest_sessionstart(session: pytest.Session) -> None:
    """With pytest-xdist (``-n``), compile the kernels once in the controller on a cold cache
    before the workers start (``tests/warm_kernels.py`` says why); a serial run compiles as it
    goes, as a user's first run does."""
    if os.environ.get("PYTEST_XDIST_WORKER") or not getattr(session.config.option,
                                                            "numprocesses", None):
        return
    from maglevsim.solver import _cache

    if _cache.kernels_cached() is not False:
        return
    reporter = session.config.pluginmanager.get_plugin("terminalreporter")
    if reporter is not None:
        reporter.write_line(f"compiling the solver kernels once, before the workers start "
                            f"(cold cache: {_cache.cache_dir()})")
    t = time.perf_counter()
    subprocess.run([sys.executable, str(Path(__file__).with_name("warm_kernels.py"))],
                   check=True, timeout=1800)
    if reporter is not None:
        reporter.write_line(f"compiled in {time.perf_counter() - t:.0f} s")
