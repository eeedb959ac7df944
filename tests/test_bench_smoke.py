"""In-process checks of the benchmark helpers in bench/ (no assertion on timings).

``bench/core.py --quick`` itself runs once, within ``bench/run.py --quick``, in
``test_bench_suite.py``.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

import maglevsim as ms
from maglevsim.solver import System, advance_chunk, choose_step, slots_needed

BENCH = Path(__file__).resolve().parents[1] / "bench"


def _load(name: str):
    spec = importlib.util.spec_from_file_location(f"bench_{name}", BENCH / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _kernel(system, scheme, n, dt, x0, v, conv_v, y, yd, q, qd):
    name = ("coupled", "uncoupled")[scheme] if isinstance(scheme, int) else scheme
    _, done = advance_chunk(system, name, n, dt, x0, v, y, yd, q, qd, convective=conv_v != 0)
    return done


def _rel(a, b):
    return max(float(np.abs(x - r).max() / np.abs(r).max()) for x, r in zip(a, b, strict=True))


@pytest.fixture(scope="module")
def two_span():
    case = ms.presets.cai_chen(n_cars=2, n_magnets=2, guideway="two-span", n_modes=4)
    system = System(case.vehicle, case.guideway, slots_needed(case.vehicle, case.guideway))
    step = choose_step(system, 100.0)
    return case, system, step


def _state(case, system, seed):
    rng = np.random.default_rng(seed)
    nv, shape = system.n_vehicle, (system.n_slots, system.n_modes)
    return (case.vehicle.static_equilibrium() + 1e-3 * rng.standard_normal(nv),
            1e-2 * rng.standard_normal(nv), 1e-3 * rng.standard_normal(shape),
            1e-2 * rng.standard_normal(shape))


# x0 = 0: the train enters the first unit; x0 = 40 m: the front magnet crosses the support at
# 50 m into the next unit (second slot) while the rear ones pass the middle support (mirror)
@pytest.mark.parametrize("x0", [0.0, 40.0])
@pytest.mark.parametrize("scheme", [0, 1])
def test_numpy_matches_kernel(two_span, scheme, x0):
    numpy_rk4 = _load("numpy_rk4")
    case, system, step = two_span
    assert system.n_modes == 4 and system.n_slots == 2
    assert set(system.guideway_model.kind.tolist()) == {0, 1}  # both shape kinds exercised
    v = 100.0
    start = _state(case, system, seed=int(x0) + scheme)
    ref = tuple(a.copy() for a in start)
    got = tuple(a.copy() for a in start)
    assert _kernel(system, scheme, 200, step.dt, x0, v, v, *ref) == 200
    assert numpy_rk4.advance_numpy(scheme, 200, step.dt, x0, v, v, *got, system) == 200
    assert _rel(got, ref) <= 1e-9
    # the comparison is not vacuous: the state moved, and a different scheme or a dropped
    # convective term gives a visibly different answer
    assert _rel(start, ref) > 1e-3
    other = tuple(a.copy() for a in start)
    numpy_rk4.advance_numpy(1 - scheme, 200, step.dt, x0, v, v, *other, system)
    assert _rel(other, ref) > 1e-6
    noconv = tuple(a.copy() for a in start)
    numpy_rk4.advance_numpy(scheme, 200, step.dt, x0, v, 0.0, *noconv, system)
    assert _rel(noconv, ref) > 1e-6


def test_numpy_rejects_partitioned_schemes(two_span):
    numpy_rk4 = _load("numpy_rk4")
    case, system, step = two_span
    with pytest.raises(ValueError, match="scheme"):
        numpy_rk4.advance_numpy(2, 1, step.dt, 0.0, 100.0, 100.0, *_state(case, system, 0),
                                system)


def _load_core():
    """``bench/core.py`` as a module (registered: its dataclasses look their module up)."""
    name = "bench_core_flops"
    spec = importlib.util.spec_from_file_location(name, BENCH / "core.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    try:
        spec.loader.exec_module(mod)
    except BaseException:
        del sys.modules[name]
        raise
    return mod


def test_flops_per_step_hand_count():
    core = _load_core()
    case = ms.presets.cai_chen(n_cars=1, n_magnets=1)
    system = System(case.vehicle, case.guideway, slots_needed(case.vehicle, case.guideway))
    nv, nm, ns, nmag = system.n_vehicle, system.n_modes, system.n_slots, system.offs.size
    nnz = system.vehicle_model.ay_val.size + system.vehicle_model.av_val.size
    assert (nv, nm, ns, nmag, nnz) == (2, 10, 1, 1, 8)
    # one right-hand side: vehicle 2 nnz, primary terms 4, interface 6 nm + 2, force 5,
    # guideway 3 ng, force terms 2 nm + 1; per step 4 of them, 3 stage formations (2 flops
    # per state entry) and the combination (7 per entry) over 2 (nv + ng) entries
    rhs = 2 * 8 + 4 + (6 * 10 + 2) + 5 + 3 * 10 + (2 * 10 + 1)
    assert core.flops_per_step(system) == 4 * rhs + 3 * 2 * 24 + 7 * 24 == 864
    # a magnet off the guideway: no interface, no force terms
    assert core.flops_per_step(system, n_on=0) == 864 - 4 * (62 + 21)
    assert core.attainable_gflops(0.01) > 0.0

