"""Benchmark of the compiled RK4 kernel against a plain NumPy version of the same scheme.

Usage::

    python bench/core.py [--quick] [--units N] [--numpy-units K] [--repeat R]

Cases, both at 100 m/s, coupled scheme, step from :func:`maglevsim.solver.choose_step`, start
from the static equilibrium on a rigid approach:

(a) ``cai_chen(n_cars=2, n_magnets=8)`` (the default case of the study);
(b) ``cai_chen(n_cars=1, n_magnets=1)``.

Each is run over ``N`` units (default 30) the way :func:`maglevsim.solver.run_steady` drives the
kernel: one kernel call per unit crossing, then the units the rear magnet has left are released
(their slot reset to zero), with no steady-state test and no Anderson extrapolation. The kernel
is warmed up first (compile / cache load excluded) and the chunk loop repeated ``R`` times
(default 3); the best total kernel time is reported (only the kernel calls are timed).

The NumPy version (``bench/numpy_rk4.py``) is timed over the last ``K`` units only (default 1),
started from the kernel's state at the start of those units (best of ``R`` as well), and its
rate extrapolated; its final state is compared with the kernel's after the same steps (max over
y, yd, q, qd of ``max|numpy - kernel| / max|kernel|``). The script exits with status 1 if that
exceeds 1e-9.

The table also gives ``flops/step``, a hand count of the floating-point operations of one
RK4 step of the scalar algorithm (:func:`flops_per_step`, averaged over the timed steps: magnets
off the guideway do less), and the kernel's achieved GFLOP/s, next to the rate a single core
reaches on independent scalar multiply and add chains (:func:`attainable_gflops`, the
arithmetic the kernel uses: separate scalar multiplies and adds), so the reader sees how
close to the machine's limit it is.

``--quick`` (smoke test): one partial unit of 300 steps per case, one repetition.
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numba
import numpy as np

import maglevsim
from maglevsim.solver import System, choose_step, get_scheme, rk4, slots_needed
from maglevsim.solver.model import MOTION_CONSTANT, Motion, State, build_model, new_history

HERE = Path(__file__).resolve().parent
HEADER = ("case", "vars", "kernel steps", "kernel steps/s", "kernel ns/var/step", "flops/step",
          "GFLOP/s", "numpy steps", "numpy steps/s", "numpy ns/var/step", "speed-up",
          "max rel diff")
TOLERANCE = 1e-9
SPEED = 100.0


def _load_numpy_rk4():
    spec = importlib.util.spec_from_file_location("bench_numpy_rk4", HERE / "numpy_rk4.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


numpy_rk4 = _load_numpy_rk4()


# ---------------------------------------------------------------------------------- machine
sys.path.insert(0, str(HERE))
from _common import machine_info  # noqa: E402  (the shared machine lines of bench/)


# ---------------------------------------------------------------------------------- flops
def flops_per_step(system: System, n_on: float | None = None, coupled: bool = True) -> float:
    """Hand count of the floating-point operations of one RK4 step (scalar algorithm).

    One right-hand side evaluation (``nv`` vehicle DOF, ``nnz`` nonzeros of ``A_y`` and ``A_v``
    together, ``nmag`` magnets of which ``n_on`` on the guideway, ``nm`` modes, ``ng = n_slots
    nm`` modal coordinates):

    * vehicle ``g + A_y y + A_v y'``: one multiply and one add per nonzero, ``2 nnz``;
    * primary terms on the magnet DOF ``+= kpm u + cpm u'``: ``4 nmag``;
    * interface, per magnet on the guideway: ``u``, ``u'`` and the slope sum, 3 multiply-adds
      per mode, then ``u' += v sum``: ``n_on (6 nm + 2)``;
    * forces ``kp (y - u) + cp (y' - u')``: ``5 nmag`` (coupled; the static load: 0);
    * guideway ``-c2 q' - w2 q``: ``3 ng``; force terms ``(F / mL) phi_n``: ``n_on (2 nm + 1)``.

    Per step: 4 evaluations, 3 stage formations ``x + c x'`` over the ``2 (nv + ng)`` state
    entries (``2`` each) and the combination ``x += dt/6 (k1 + 2 k2 + 2 k3 + k4)`` (``7`` each)::

        flops = 4 rhs + 3 * 4 (nv + ng) + 7 * 2 (nv + ng)

    The kernel's padding lanes and zero terms are not counted (they are not useful work).
    """
    nv = system.n_vehicle
    nm = system.n_modes
    ng = system.n_slots * nm
    nmag = system.offs.size
    n_on = nmag if n_on is None else n_on
    nnz = system.vehicle_model.ay_val.size + system.vehicle_model.av_val.size
    rhs = (2 * nnz + 4 * nmag + n_on * (6 * nm + 2) + (5 * nmag if coupled else 0) + 3 * ng
           + n_on * (2 * nm + 1))
    return 4 * rhs + 3 * 4 * (nv + ng) + 7 * 2 * (nv + ng)


def magnets_on(bench: Bench, plan) -> float:
    """Mean number of magnets on the guideway (decided at the step midpoint) over ``plan``."""
    system = bench.system
    Lu = system.guideway.unit_length
    total = 0
    steps = 0
    for b, n in plan:
        x_mid = b * Lu + SPEED * bench.dt * (np.arange(n) + 0.5)
        total += int((x_mid[:, None] - system.offs[None, :] >= 0.0).sum())
        steps += n
    return total / max(steps, 1)


def attainable_gflops(seconds: float = 0.3) -> float:
    """GFLOP/s of one core on 12 independent scalar chains ``a = a * m + c``.

    The operations the kernel issues (separate scalar multiplies and adds, no FMA), without
    its loads, dependencies and bookkeeping: a practical ceiling for scalar code on this
    machine (LLVM may still vectorise some of the kernel's loops).
    """
    n = 100_000
    a = np.ones(12)
    _peak_loop(10, a)
    best = np.inf
    t_end = time.perf_counter() + seconds
    while True:
        t = time.perf_counter()
        _peak_loop(n, a)
        best = min(best, time.perf_counter() - t)
        if time.perf_counter() > t_end:
            break
    return 12 * 2 * n / best / 1e9


@numba.njit  # not cached: this file is also imported under other module names (tests)
def _peak_loop(n, a):  # pragma: no cover - compiled
    m = 0.999999
    c = 1e-6
    v0, v1, v2, v3, v4, v5, v6, v7, v8, v9, va, vb = (a[0], a[1], a[2], a[3], a[4], a[5], a[6],
                                                      a[7], a[8], a[9], a[10], a[11])
    for _ in range(n):
        v0 = v0 * m + c
        v1 = v1 * m + c
        v2 = v2 * m + c
        v3 = v3 * m + c
        v4 = v4 * m + c
        v5 = v5 * m + c
        v6 = v6 * m + c
        v7 = v7 * m + c
        v8 = v8 * m + c
        v9 = v9 * m + c
        va = va * m + c
        vb = vb * m + c
    for j, v in enumerate((v0, v1, v2, v3, v4, v5, v6, v7, v8, v9, va, vb)):
        a[j] = v


# ---------------------------------------------------------------------------------- driving
@dataclass
class Bench:
    name: str
    system: System
    dt: float
    steps_per_unit: int


def make_case(name: str, **kwargs) -> Bench:
    case = maglevsim.presets.cai_chen(**kwargs)
    system = System(case.vehicle, case.guideway, slots_needed(case.vehicle, case.guideway))
    step = choose_step(system, SPEED, convective=True, coupled=True)
    return Bench(name, system, step.dt, step.steps_per_unit)


def initial_state(system: System) -> tuple[np.ndarray, ...]:
    """Static equilibrium on a rigid approach, guideway at rest (run_steady's default)."""
    y = system.vehicle.static_equilibrium()
    return (y, np.zeros_like(y), np.zeros((system.n_slots, system.n_modes)),
            np.zeros((system.n_slots, system.n_modes)))


class KernelRunner:
    """``rk4.advance`` with history buffers allocated once (as large as one unit)."""

    SCHEMES = ("coupled", "uncoupled", "staggered", "iterated")

    def __init__(self, system: System, n_max: int) -> None:
        nv, ns, nm = system.n_vehicle, system.n_slots, system.n_modes
        nmag = system.offs.size
        self.system = system
        self.n_max = n_max
        self.hist = new_history(n_max, nv, ns, nm, nmag)
        self.models = {}

    def __call__(self, scheme, n, dt, x0, v, conv_v, y, yd, q, qd) -> int:
        key = (scheme, dt, conv_v != 0)
        if key not in self.models:
            sys_ = self.system
            self.models[key] = build_model(
                sys_.vehicle, sys_.guideway, sys_.n_slots, get_scheme(self.SCHEMES[scheme]),
                dt, convective=conv_v != 0, vehicle_arrays=sys_.vehicle_model,
                guideway_arrays=sys_.guideway_model)
        model = self.models[key]._replace(shapes=self.system.shape_table(dt, v, x0),
                                          motion=Motion(MOTION_CONSTANT, float(x0), float(v),
                                                        0.0))
        return rk4.advance(model, n, State(y, yd, q, qd, np.zeros(0)), self.hist)


def release(system: System, b: int, released: int, q: np.ndarray, qd: np.ndarray) -> int:
    """Reset the slots of the units the rear magnet has left by boundary ``b`` (run_steady)."""
    Lu = system.guideway.unit_length
    x_rear = b * Lu - system.vehicle.length_loaded
    while (released + 1) * Lu <= x_rear + 1e-9 * Lu:
        s = released % system.n_slots
        q[s] = 0.0
        qd[s] = 0.0
        released += 1
    return released


def chunk_plan(bench: Bench, n_units: int, max_steps: int | None) -> list[tuple[int, int]]:
    """``(unit index b, steps)`` of each kernel call; the last may be partial."""
    plan = []
    left = max_steps if max_steps is not None else n_units * bench.steps_per_unit
    for b in range(n_units):
        n = min(bench.steps_per_unit, left)
        if n <= 0:
            break
        plan.append((b, n))
        left -= n
    return plan


def run_kernel(bench: Bench, plan, numpy_from: int, scheme: int = 0):
    """Chunk loop with the kernel.

    Returns the kernel seconds, ``((y, yd, q, qd), released)`` at the start of chunk
    ``numpy_from`` and the state right after the last kernel call (before its releases).
    """
    system = bench.system
    Lu = system.guideway.unit_length
    run = KernelRunner(system, bench.steps_per_unit)
    y, yd, q, qd = initial_state(system)
    released = 0
    seconds = 0.0
    start_state = None
    end_state = None
    for idx, (b, n) in enumerate(plan):
        if idx == numpy_from:
            start_state = (tuple(a.copy() for a in (y, yd, q, qd)), released)
        t = time.perf_counter()
        done = run(scheme, n, bench.dt, b * Lu, SPEED, SPEED, y, yd, q, qd)
        seconds += time.perf_counter() - t
        if done != n:
            raise RuntimeError(f"{bench.name}: kernel diverged in unit {b}")
        if idx == len(plan) - 1:
            end_state = tuple(a.copy() for a in (y, yd, q, qd))
        released = release(system, b + 1, released, q, qd)
    return seconds, start_state, end_state


def warm_up(bench: Bench) -> None:
    run = KernelRunner(bench.system, 4)
    state = initial_state(bench.system)
    run(0, 4, bench.dt, 0.0, SPEED, SPEED, *state)
    model = numpy_rk4.NumpyModel(bench.system)
    numpy_rk4.advance_numpy(0, 4, bench.dt, 0.0, SPEED, SPEED, *initial_state(bench.system),
                            bench.system, model)


def run_numpy(bench: Bench, plan, numpy_from: int, start_state, scheme: int = 0):
    """NumPy version over chunks ``numpy_from ..`` from ``start_state``, same releases."""
    system = bench.system
    Lu = system.guideway.unit_length
    model = numpy_rk4.NumpyModel(system)
    state, released = start_state
    y, yd, q, qd = (a.copy() for a in state)
    seconds = 0.0
    steps = 0
    for idx in range(numpy_from, len(plan)):
        b, n = plan[idx]
        t = time.perf_counter()
        done = numpy_rk4.advance_numpy(scheme, n, bench.dt, b * Lu, SPEED, SPEED, y, yd, q, qd,
                                       system, model)
        seconds += time.perf_counter() - t
        steps += n
        if done != n:
            raise RuntimeError(f"{bench.name}: NumPy version diverged in unit {b}")
        if idx < len(plan) - 1:
            released = release(system, b + 1, released, q, qd)
    return seconds, steps, (y, yd, q, qd)


def max_rel_diff(a, b) -> float:
    """max over the arrays of ``max|a - b| / max|b|``."""
    out = 0.0
    for x, r in zip(a, b, strict=True):
        scale = float(np.abs(r).max()) if r.size else 0.0
        if scale == 0.0:
            scale = 1.0
        out = max(out, float(np.abs(x - r).max()) / scale)
    return out


def bench_one(bench: Bench, n_units: int, numpy_units: int, repeat: int,
              max_steps: int | None) -> dict:
    plan = chunk_plan(bench, n_units, max_steps)
    numpy_from = max(0, len(plan) - numpy_units)
    warm_up(bench)
    best = np.inf
    for _ in range(repeat):
        seconds, start_state, end_state = run_kernel(bench, plan, numpy_from)
        best = min(best, seconds)
    k_steps = sum(n for _, n in plan)
    np_seconds = np.inf
    for _ in range(repeat):
        seconds, np_steps, np_state = run_numpy(bench, plan, numpy_from, start_state)
        np_seconds = min(np_seconds, seconds)
    s = bench.system
    n_vars = 2 * (s.n_vehicle + s.n_slots * s.n_modes)
    k_rate = k_steps / best
    np_rate = np_steps / np_seconds
    flops = flops_per_step(s, magnets_on(bench, plan))
    return {
        "flops": flops, "gflops": flops * k_rate / 1e9,
        "name": bench.name, "vars": n_vars, "units": len(plan), "k_steps": k_steps,
        "k_rate": k_rate, "k_ns": 1e9 / k_rate / n_vars, "np_steps": np_steps,
        "np_units": len(plan) - numpy_from, "np_rate": np_rate,
        "np_ns": 1e9 / np_rate / n_vars, "speedup": k_rate / np_rate,
        "diff": max_rel_diff(np_state, end_state), "dt": bench.dt,
        "spu": bench.steps_per_unit, "nv": s.n_vehicle, "ns": s.n_slots, "nm": s.n_modes,
        "nmag": s.offs.size, "k_seconds": best, "np_seconds": np_seconds,
    }


def print_table(rows: list[dict]) -> None:
    cells = [list(HEADER)]
    for r in rows:
        cells.append([r["name"], f"{r['vars']}", f"{r['k_steps']}", f"{r['k_rate']:.4g}",
                      f"{r['k_ns']:.3g}", f"{r['flops']:.0f}", f"{r['gflops']:.2f}",
                      f"{r['np_steps']}*", f"{r['np_rate']:.4g}", f"{r['np_ns']:.3g}",
                      f"{r['speedup']:.1f}x", f"{r['diff']:.2e}"])
    widths = [max(len(c[i]) for c in cells) for i in range(len(HEADER))]
    line = "  ".join("-" * w for w in widths)
    for i, c in enumerate(cells):
        print("  ".join(x.rjust(w) if j else x.ljust(w) for j, (x, w) in
                        enumerate(zip(c, widths, strict=True))))
        if i == 0:
            print(line)
    print(line)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="smoke test: 300 steps per case")
    p.add_argument("--units", type=int, default=30, help="units crossed per case (default 30)")
    p.add_argument("--numpy-units", type=int, default=1,
                   help="last units run by the NumPy version (default 1)")
    p.add_argument("--repeat", type=int, default=3, help="repetitions, best kept (default 3)")
    args = p.parse_args(argv)
    if args.quick:
        n_units, numpy_units, repeat, max_steps = 1, 1, 1, 300
    else:
        n_units, numpy_units, repeat, max_steps = args.units, args.numpy_units, args.repeat, None
    if n_units < 1 or numpy_units < 1 or repeat < 1:
        p.error("--units, --numpy-units and --repeat must be >= 1")

    print("maglevsim RK4 kernel benchmark" + (" (--quick smoke test)" if args.quick else ""))
    for line in machine_info():
        print("  " + line)
    print()
    benches = [make_case("(a) 2 cars x 8 magnets", n_cars=2, n_magnets=8),
               make_case("(b) 1 car x 1 magnet", n_cars=1, n_magnets=1)]
    rows = [bench_one(b, n_units, numpy_units, repeat, max_steps) for b in benches]
    for r in rows:
        print(f"{r['name']}: {r['nv']} vehicle DOF, {r['nmag']} magnet(s), {r['ns']} slot(s) x "
              f"{r['nm']} modes; dt = {r['dt']:.6g} s, {r['spu']} steps/unit; kernel over "
              f"{r['units']} unit(s) ({r['k_steps']} steps, best of {repeat}: "
              f"{r['k_seconds']:.3f} s), NumPy over the last {r['np_units']} "
              f"({r['np_steps']} steps, best of {repeat}: {r['np_seconds']:.3f} s)")
    print()
    print(f"coupled scheme, {SPEED:g} m/s, start from static equilibrium, releases at unit "
          f"boundaries as in run_steady")
    print_table(rows)
    print("* NumPy timed over the last unit(s) only (from the kernel's state at their start) and "
          "its rate extrapolated;")
    print("  max rel diff: NumPy vs kernel final state after those same steps, "
          "max over y, yd, q, qd of max|diff| / max|kernel|.")
    print("  vars = 2 (n_vehicle + n_slots n_modes); ns/var/step = 1e9 / (steps/s) / vars.")
    print("  flops/step: hand count of one RK4 step (flops_per_step: 4 (2 nnz + 4 nmag + n_on "
          "(8 nm + 3) + 5 nmag + 3 ng)")
    print("  + 26 (nv + ng), n_on the mean number of magnets on the guideway); GFLOP/s = "
          "flops/step x kernel steps/s.")
    peak = attainable_gflops(0.05 if args.quick else 0.3)
    print(f"  attainable on one core with the kernel's arithmetic (scalar multiplies and adds, "
          f"no FMA, 12 independent chains): {peak:.1f} GFLOP/s;")
    print("  the kernel reaches " + ", ".join(f"{r['gflops'] / peak:.0%} of it in {r['name'][:3]}"
                                              for r in rows) + ".")
    bad = [r for r in rows if not r["diff"] <= TOLERANCE]
    if bad:
        for r in bad:
            print(f"ERROR: {r['name']}: NumPy and kernel differ by {r['diff']:.3e} "
                  f"(> {TOLERANCE:g})", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
