"""Rough-guideway passage: 10 km of the default train at 100 m/s, against the smooth case.

Usage::

    python bench/rough.py [--length M] [--repeat R]

Rows (best of R, default 3, in this process after a warm-up that compiles the kernels):

* ``rough``: :func:`maglevsim.runs.rough.simulate_rough` over ``--length`` m (default 10 km) of
  FRA class 4 (default band, flexible guideway), statistics included (target: < 10 s);
* ``smooth, same length``: the same fixed-length driver over the same units with
  ``scale = 0`` (a zero profile through the same extension point: the cost of the
  irregularity itself is the ratio to this row);
* ``smooth, no irregularity``: the same units by the steady-state driver without any
  extension (``run_steady`` with ``accelerate=False``, ``keep_history`` off, steady test
  unreachable): what a smooth run of that length costs today (vector kernel);
* ``simulate()``: the default case to the steady state, as before this feature (the smooth
  case's cost when the irregularity is absent: compare with the README's timings).

The ratio column is each row's time over ``smooth, no irregularity``.

Then the smooth case against the tree before this feature (``--baseline REV``, default the
merge base with ``main``, exported with ``git archive`` to a temporary directory): the same
probe (``simulate()`` of the default case at 100 m/s, best of 5 in one fresh process per tree,
trees alternated 3 times, each with its own numba cache, the first call compiling), so "no
cost when absent" is a ratio measured in the same run.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import maglevsim as ms
from maglevsim.config.case import load_default_case
from maglevsim.model.irregularity import Irregularity
from maglevsim.runs.rough import simulate_rough

SPEED = 100.0


def _best(fn, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--length", type=float, default=10_000.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--baseline", default="merge-base",
                    help="git revision of the tree before (or 'none')")
    args = ap.parse_args()
    base = load_default_case()
    Lu = base.guideway.unit_length
    K = int(round(args.length / Lu))
    rough = replace(base, irregularity=Irregularity(spectrum="fra-4", seed=1, units=K))
    zero = replace(base, irregularity=Irregularity(spectrum="fra-4", seed=1, units=K,
                                                   scale=0.0))

    from maglevsim.solver import System, choose_step, slots_needed
    from maglevsim.solver.steady import run_steady

    smooth = base.with_solver(accelerate=False, max_units=K, steady_tol=1e-300,
                              record_every=11)

    def smooth_run():
        system = System(smooth.vehicle, smooth.guideway,
                        slots_needed(smooth.vehicle, smooth.guideway))
        step = choose_step(system, SPEED)
        run_steady(system, SPEED, "coupled", step, smooth.solver,
                   smooth.guideway.observation_points)

    simulate_rough(replace(rough, irregularity=replace(rough.irregularity, units=40, settle=10.0)),
                   speed=SPEED)  # warm-up: compile / load the kernels
    ms.simulate(base, speed=SPEED)
    rows = [("rough (fra-4)", lambda: simulate_rough(rough, speed=SPEED)),
            ("smooth, same length (scale 0)", lambda: simulate_rough(zero, speed=SPEED)),
            ("smooth, no irregularity", smooth_run),
            ("simulate() to the steady state", lambda: ms.simulate(base, speed=SPEED))]
    times = [(name, _best(fn, args.repeat)) for name, fn in rows]
    ref = times[2][1]
    print(f"default train (2 cars x 8 magnets, 10 modes) at {SPEED:g} m/s, "
          f"{K} units = {K * Lu:g} m; best of {args.repeat}")
    print(f"{'run':<34} {'time (s)':>9} {'ratio':>7}")
    for name, t in times:
        print(f"{name:<34} {t:>9.3f} {t / ref:>7.2f}")
    if args.baseline != "none":
        _baseline(args.baseline)


_PROBE = """
import time, maglevsim as ms
from maglevsim.config import load_default_case
c = load_default_case(); ms.simulate(c, speed=100.0)
best = min((lambda t0: (ms.simulate(c, speed=100.0), time.perf_counter() - t0)[1])(
    time.perf_counter()) for _ in range(5))
print(best)
"""


def _probe(src: Path, cache: str) -> float:
    env = {**os.environ, "PYTHONPATH": str(src), "NUMBA_CACHE_DIR": cache}
    out = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True,
                         text=True, check=True)
    return float(out.stdout.split()[-1])


def _baseline(rev: str) -> None:
    root = Path(__file__).resolve().parents[1]
    if rev == "merge-base":
        rev = subprocess.run(["git", "-C", str(root), "merge-base", "HEAD", "main"],
                             capture_output=True, text=True, check=True).stdout.strip()
    with tempfile.TemporaryDirectory() as tmp:
        arch = subprocess.run(["git", "-C", str(root), "archive", rev, "src"],
                              capture_output=True, check=True).stdout
        subprocess.run(["tar", "-x", "-C", tmp], input=arch, check=True)
        trees = {"before (" + rev[:8] + ")": (Path(tmp) / "src", os.path.join(tmp, "nc")),
                 "this tree": (root / "src", os.path.join(tmp, "nc-here"))}
        best = {k: float("inf") for k in trees}
        for _ in range(3):
            for name, (src, cache) in trees.items():
                best[name] = min(best[name], _probe(src, cache))
    ref = best[next(iter(trees))]
    print("\nsmooth case, simulate() of the default case at 100 m/s (best of 5 x 3 processes)")
    print(f"{'tree':<34} {'time (s)':>9} {'ratio':>7}")
    for name, t in best.items():
        print(f"{name:<34} {t:>9.4f} {t / ref:>7.2f}")


if __name__ == "__main__":
    main()
