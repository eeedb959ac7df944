"""BLAS threads: the set-up's eigenvalue solves and sweep workers use one thread each."""

from __future__ import annotations

import importlib

import numpy as np
import threadpoolctl

import maglevsim as ms
from maglevsim.solver import System, choose_step, slots_needed


def _blas_threads() -> list[int]:
    return [i["num_threads"] for i in threadpoolctl.threadpool_info() if i["user_api"] == "blas"]


def test_choose_step_solves_on_one_blas_thread(monkeypatch):
    seen = []
    eigvals = np.linalg.eigvals

    def spy(a):
        seen.append(_blas_threads())
        return eigvals(a)

    monkeypatch.setattr(np.linalg, "eigvals", spy)
    case = ms.presets.cai_chen(n_cars=2, n_magnets=2)
    system = System(case.vehicle, case.guideway, slots_needed(case.vehicle, case.guideway))
    before = _blas_threads()
    choose_step(system, 100.0)
    assert len(seen) == 2  # the frozen system (batched) and the vehicle
    # every BLAS library one thread (scipy's may load during the call: compare each, not the
    # count of libraries seen before it)
    assert all(threads and set(threads) == {1} for threads in seen), (seen, before)
    assert _blas_threads() == before  # restored afterwards


def test_sweep_workers_use_one_blas_thread():
    # the pool sweeps share (spawned workers)
    pool = importlib.import_module("maglevsim.batch.runner")._pool(2)
    info = pool.submit(threadpoolctl.threadpool_info).result(timeout=120)
    blas = [i for i in info if i["user_api"] == "blas"]
    assert blas and all(i["num_threads"] == 1 for i in blas)
