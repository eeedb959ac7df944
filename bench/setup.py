"""Benchmark of the set-up: choosing the step (RK4 stability scan) vs the whole run.

Usage::

    python bench/setup.py [--quick] [--repeat R]

For each case at v/v_c = 0.5 (coupled) the table gives, median of R calls (default 15):

* ``plain scan``: the scan as it was before issue 7 in this same process: each frozen matrix
  built by ``System.frozen_matrix`` and solved by itself on the BLAS threads as they come, then
  every eigenvalue scanned and bisected;
* ``choose_step``: :func:`maglevsim.solver.choose_step` (batched matrices, one batched solve on
  one BLAS thread, eigenvalues that cannot set the limit skipped);
* ``simulate``: a whole :func:`maglevsim.simulate` run, set-up included, and the set-up's share.

Each case is timed on a quiet machine and with one other CPU-busy process (a spinning Python
interpreter started by this script), the situation of a test run or a sweep worker beside
another job on a 2-core machine. Both scans give the same limit (checked, bit for bit).

``--quick`` (smoke test): 1 car x 1 magnet, 3 modes, 3 calls, quiet only.
"""

from __future__ import annotations

import argparse
import math
import statistics
import subprocess
import sys
import time

import numpy as np
from _common import print_banner, print_table, warm_up

import maglevsim as ms
from maglevsim.solver import System, choose_step, rk4_amplification, slots_needed

HEADER = ("case", "machine", "plain scan (ms)", "choose_step (ms)", "speed-up",
          "simulate (ms)", "set-up share", "same limit?")


def plain_limit(system: System, speed: float) -> float:
    """The scan before issue 7: matrix by matrix, eigenvalue by eigenvalue."""
    Lu, D = system.guideway.unit_length, system.vehicle.length_loaded
    eigs = np.concatenate([np.linalg.eigvals(system.frozen_matrix(D + f * Lu, speed))
                           for f in np.arange(4) / 4 + 0.5 / 4])
    eigs = eigs[np.abs(eigs) > 0]
    lim = math.inf
    for lam in eigs:
        a = abs(lam)
        hs = np.linspace(0, 3.2 / a, 321)[1:]
        bad = np.abs(rk4_amplification(lam * hs)) > 1 + 1e-12
        if not bad.any():
            continue
        k = int(np.argmax(bad))
        lo, hi = (hs[k - 1] if k > 0 else 0.0), hs[k]
        for _ in range(50):
            mid = 0.5 * (lo + hi)
            if abs(rk4_amplification(lam * mid)) > 1 + 1e-12:
                hi = mid
            else:
                lo = mid
        lim = min(lim, lo)
    return lim


def median_ms(fn, repeat: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return 1e3 * statistics.median(times), out


def cases(quick: bool) -> list[tuple[str, ms.Case]]:
    if quick:
        return [("1x1, 3 modes", ms.presets.cai_chen(n_modes=3))]
    return [("1x1 (cai_chen())", ms.presets.cai_chen()),
            ("2x8 (default case)", ms.presets.cai_chen(n_cars=2, n_magnets=8))]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="smoke test: one small case")
    p.add_argument("--repeat", type=int, default=None, help="calls per timing (median)")
    args = p.parse_args(argv)
    repeat = args.repeat or (3 if args.quick else 15)
    print_banner("maglevsim set-up (step choice) benchmark", args.quick)
    warm_up()
    rows, ok_all = [], True
    for busy in ([False] if args.quick else [False, True]):
        spinner = (subprocess.Popen([sys.executable, "-c", "while True: pass"])
                   if busy else None)
        try:
            for label, case in cases(args.quick):
                system = System(case.vehicle, case.guideway,
                                slots_needed(case.vehicle, case.guideway))
                v = ms.simulate(case, speed_ratio=0.5).speed
                t_plain, lim_plain = median_ms(lambda s=system, v=v: plain_limit(s, v), repeat)
                t_new, step = median_ms(lambda s=system, v=v: choose_step(s, v), repeat)
                t_sim, _ = median_ms(lambda c=case: ms.simulate(c, speed_ratio=0.5), repeat)
                same = lim_plain == step.stability_limit
                ok_all &= same
                rows.append([label, "1 busy process" if busy else "quiet", f"{t_plain:.1f}",
                             f"{t_new:.1f}", f"{t_plain / t_new:.1f}x", f"{t_sim:.1f}",
                             f"{t_new / t_sim:.0%}", "yes" if same else "NO"])
        finally:
            if spinner is not None:
                spinner.kill()
                spinner.wait()
    print_table(HEADER, rows)
    if not ok_all:
        print("ERROR: the two scans disagree on the stability limit", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
