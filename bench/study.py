"""Benchmark of the paper's whole Fig. 3 study: serial against parallel sweeps.

Usage::

    python bench/study.py [--quick] [--repeat R] [--workers K]

Fig. 3 of Cai & Chen: preset ``cai-chen``, 1 car x 1 magnet, 10 modes, single span and two-span
guideway, coupled and uncoupled, 96 speed ratios ``np.linspace(0.05, 1.0, 96)``, each point run
to the steady state with the default solver settings (384 points in all).

Rows:

* serial: the four :func:`maglevsim.sweep` calls with ``workers=1``;
* parallel: the same with ``workers=K`` (default 2); each call starts its own pool of K
  ``spawn`` processes, which import maglevsim and load the compiled kernel from numba's cache;
* shared pool: the 384 points on one pool of K processes started once (done here, with
  :func:`maglevsim.simulate` per point): what a pool kept across sweeps would give.

Numba compilation is excluded by a warm-up run in this process first (which also writes the
cache the worker processes load). Best of R repetitions (default 2). The target is the whole
study in at most 10 s. The parallel sweeps must give exactly the serial results (checked).

``--quick`` (smoke test): 2 speed ratios per curve, one repetition.
"""

from __future__ import annotations

import argparse
import multiprocessing
import sys
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np
from _common import (
    best_of,
    kernels_fingerprint,
    print_banner,
    print_table,
    verdict,
    warm_up,
    warn_if_kernels_changed,
)

import maglevsim as ms

TARGET = 10.0  # s, the whole study
CONFIGS = (("single", "coupled"), ("single", "uncoupled"), ("two-span", "coupled"),
           ("two-span", "uncoupled"))
HEADER = ("run", *(f"{g}/{c}" for g, c in CONFIGS), "total (s)", "speed-up", "target",
          "met?")


def make_case(guideway: str) -> ms.Case:
    return ms.presets.cai_chen(n_cars=1, n_magnets=1, guideway=guideway, n_modes=10)


def run_sweeps(ratios: np.ndarray, workers: int) -> tuple[list[float], list[ms.SweepResult]]:
    seconds, results = [], []
    for guideway, coupling in CONFIGS:
        t = time.perf_counter()
        sw = ms.sweep(make_case(guideway), speed_ratio=ratios, coupling=coupling,
                      workers=workers)
        seconds.append(time.perf_counter() - t)
        results.append(sw)
    return seconds, results


def best_sweeps(ratios: np.ndarray, workers: int,
                repeat: int) -> tuple[list[float], list[ms.SweepResult]]:
    """:func:`run_sweeps` ``repeat`` times; the repetition with the least total time."""
    best = None
    for _ in range(repeat):
        secs, res = run_sweeps(ratios, workers)
        if best is None or sum(secs) < sum(best[0]):
            best = (secs, res)
    return best


def _point(task: tuple[str, str, float]) -> tuple[int, bool, list[float]]:
    """One point for the shared pool (module level: sent to the workers by reference)."""
    guideway, coupling, ratio = task
    res = ms.simulate(make_case(guideway), speed_ratio=ratio, coupling=coupling)
    return res.units_simulated, res.steady_state, [float(p) for p in res.max_deflection]


def run_shared_pool(ratios: np.ndarray, workers: int) -> list[tuple[int, bool, list[float]]]:
    tasks = [(g, c, float(r)) for g, c in CONFIGS for r in ratios]
    ctx = multiprocessing.get_context("spawn")
    chunk = max(1, len(tasks) // (8 * workers))
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as ex:
        return list(ex.map(_point, tasks, chunksize=chunk))


def pool_startup(workers: int) -> float:
    """Wall time of a sweep of ``workers`` trivial points on a fresh pool (start-up cost)."""
    case = ms.presets.cai_chen(n_modes=1).with_solver(max_units=2)
    ratios = 0.5 + 0.01 * np.arange(workers)
    t = time.perf_counter()
    ms.sweep(case, speed_ratio=ratios, coupling="uncoupled", workers=workers)
    return time.perf_counter() - t


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="smoke test: 2 speed ratios per curve")
    p.add_argument("--repeat", type=int, default=2, help="repetitions, best kept (default 2)")
    p.add_argument("--workers", type=int, default=2, help="parallel processes (default 2)")
    args = p.parse_args(argv)
    if args.repeat < 1 or args.workers < 2:
        p.error("--repeat must be >= 1 and --workers >= 2")
    n_ratio = 2 if args.quick else 96
    repeat = 1 if args.quick else args.repeat
    ratios = np.linspace(0.05, 1.0, n_ratio)
    k = args.workers
    fingerprint = kernels_fingerprint()

    print_banner("maglevsim Fig. 3 study benchmark", args.quick)
    warm_up(("coupled", "uncoupled"))

    serial_secs, serial_res = best_sweeps(ratios, 1, repeat)
    par_secs, par_res = best_sweeps(ratios, k, repeat)
    shared_s, shared = best_of(lambda: run_shared_pool(ratios, k), repeat, budget=np.inf)
    startup = min(pool_startup(k) for _ in range(1 if args.quick else 2))

    n_points = len(CONFIGS) * n_ratio
    identical = all(a == b for a, b in zip(serial_res, par_res, strict=True))
    serial_peaks = [[float(x) for x in row] for sw in serial_res for row in sw.max_deflection]
    shared_same = serial_peaks == [pt[2] for pt in shared]
    steady = sum(int(sw.steady_state.sum()) for sw in serial_res)
    units = sum(int(sw.units_simulated.sum()) for sw in serial_res)
    unit_counts = np.concatenate([sw.units_simulated for sw in serial_res])

    t_serial = sum(serial_secs)
    t_par = sum(par_secs)
    rows = [
        ["serial (workers=1)", *(f"{s:.2f}" for s in serial_secs), f"{t_serial:.2f}", "1.00x",
         f"<= {TARGET:g} s", verdict(t_serial <= TARGET)],
        [f"parallel (workers={k})", *(f"{s:.2f}" for s in par_secs), f"{t_par:.2f}",
         f"{t_serial / t_par:.2f}x", f"<= {TARGET:g} s", verdict(t_par <= TARGET)],
        [f"shared pool of {k}*", *("-" for _ in CONFIGS), f"{shared_s:.2f}",
         f"{t_serial / shared_s:.2f}x", f"<= {TARGET:g} s", verdict(shared_s <= TARGET)],
    ]
    print(f"cai-chen, 1 car x 1 magnet, 10 modes; {n_ratio} speed ratios "
          f"{ratios[0]:g}..{ratios[-1]:g} per curve, each to steady state (steady_tol="
          f"{make_case('single').solver.steady_tol:g}, accelerate="
          f"{make_case('single').solver.accelerate}); wall time, s, best of {repeat}")
    print_table(HEADER, rows)
    print(f"points at steady state: {steady}/{n_points}; units simulated in all: {units} "
          f"(per point: min {unit_counts.min()}, mean {unit_counts.mean():.1f}, "
          f"max {unit_counts.max()})")
    print(f"parallel sweeps identical to the serial ones: {'yes' if identical else 'NO'}; "
          f"shared-pool peaks identical: {'yes' if shared_same else 'NO'}")
    print(f"pool start-up (spawn {k} processes, import maglevsim, load the cached kernel), "
          f"per sweep() call: {startup:.2f} s; the parallel row pays it {len(CONFIGS)} times")
    print(f"* one pool of {k} processes for all {n_points} points, started once (bench-side, "
          "maglevsim.simulate per point): what sweep() would give with a persistent pool")
    warn_if_kernels_changed(fingerprint)
    if not (identical and shared_same):
        print("ERROR: parallel and serial results differ", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
