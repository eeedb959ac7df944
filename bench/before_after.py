"""The solver before and after a change, measured on this machine in the same run.

Usage::

    python bench/before_after.py [--baseline REF] [--repeat R] [--quick]

``REF`` (default: the commit before the kernel was rebuilt as a contract, ``0ec4857``) is checked
out into a temporary git worktree; the same probe (:data:`PROBE`) then runs alternately in that
tree and in this one, each time in a fresh interpreter (``PYTHONPATH`` pointing at the tree's
``src``, each tree with its own numba cache, compiled before timing). Reported, best of ``R``
(default 5) runs per tree:

* ``kernel ns/step``: the compiled kernel alone, driven unit by unit over 10 units at 100 m/s
  the way the steady-state driver does it (``advance_chunk``), for (a) 2 cars x 8 magnets and
  (b) 1 car x 1 magnet of Table 1, each coupling scheme;
* ``simulate() ms``: ``maglevsim.simulate`` of the default case (2 x 8, 100 m/s, coupled), set-up
  (step choice, stability check) included, warm;
* ``set-up ms``: the part of it spent choosing the step (``choose_step``).

The ratio column is baseline / current (> 1: the current tree is faster).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_BASELINE = "0ec4857"

PROBE = r"""
import inspect, json, sys, time
import numpy as np
import maglevsim as ms
from maglevsim.solver import System, advance_chunk, choose_step, slots_needed
import maglevsim.solver.timestep as ts
NEW = "convective" in inspect.signature(advance_chunk).parameters
CODES = {"coupled": 0, "uncoupled": 1, "staggered": 2, "iterated": 3}
UNITS = int(sys.argv[1])
out = {}
for label, kw in (("a", dict(n_cars=2, n_magnets=8)), ("b", dict(n_cars=1, n_magnets=1))):
    case = ms.presets.cai_chen(**kw)
    system = System(case.vehicle, case.guideway, slots_needed(case.vehicle, case.guideway))
    v = 100.0
    step = choose_step(system, v)
    n = step.steps_per_unit
    Lu = case.guideway.unit_length
    for scheme, code in CODES.items():
        best = float("inf")
        for rep in range(3):
            y = case.vehicle.static_equilibrium(); yd = np.zeros_like(y)
            q = np.zeros((system.n_slots, case.guideway.n_modes)); qd = np.zeros_like(q)
            t0 = time.perf_counter()
            for b in range(UNITS):
                if NEW:
                    advance_chunk(system, scheme, n, step.dt, b * Lu, v, y, yd, q, qd)
                else:
                    advance_chunk(system, code, n, step.dt, b * Lu, v, v, y, yd, q, qd)
                s = (b + 1 - system.n_slots) % system.n_slots
                if b + 1 >= system.n_slots:
                    q[s] = 0.0; qd[s] = 0.0
            best = min(best, time.perf_counter() - t0)
        out[f"kernel {label} {scheme}"] = best / (UNITS * n) * 1e9
case = ms.presets.cai_chen(n_cars=2, n_magnets=8)
ms.simulate(case, speed=100.0)
spent = [0.0]
orig = ts.choose_step
def timed(*a, **k):
    t = time.perf_counter(); r = orig(*a, **k); spent[0] += time.perf_counter() - t; return r
sm = sys.modules["maglevsim.runs.steady"]  # (the package's `simulate` is the function)
sm.choose_step = timed
best = best_setup = float("inf")
for rep in range(5):
    spent[0] = 0.0
    t0 = time.perf_counter(); ms.simulate(case, speed=100.0); dt = time.perf_counter() - t0
    if dt < best:
        best, best_setup = dt, spent[0]
out["simulate"] = best * 1e3
out["setup"] = best_setup * 1e3
print(json.dumps(out))
"""


def _probe(src: Path, cache: Path, units: int) -> dict:
    env = dict(os.environ, PYTHONPATH=str(src), NUMBA_CACHE_DIR=str(cache))
    proc = subprocess.run([sys.executable, "-c", PROBE, str(units)], capture_output=True,
                          text=True, env=env, timeout=1800, cwd=src.parent)
    if proc.returncode != 0:
        raise RuntimeError(f"probe failed in {src}:\n{proc.stderr}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--baseline", default=DEFAULT_BASELINE, help="git ref of the 'before' tree")
    ap.add_argument("--repeat", type=int, default=5, help="fresh processes per tree")
    ap.add_argument("--quick", action="store_true", help="smoke test: 1 unit, 1 repetition")
    args = ap.parse_args(argv)
    units, repeat = (1, 1) if args.quick else (10, args.repeat)
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from _common import machine_info

    with tempfile.TemporaryDirectory(prefix="maglevsim-baseline-") as tmp:
        tree = Path(tmp) / "tree"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "-q", str(tree),
                        args.baseline], check=True)
        try:
            trees = {"baseline": tree / "src", "current": ROOT / "src"}
            caches = {k: Path(tmp) / f"cache-{k}" for k in trees}
            for k in trees:  # compile once, untimed
                _probe(trees[k], caches[k], 1)
            best: dict[str, dict] = {k: {} for k in trees}
            for _ in range(repeat):
                for k in trees:
                    for key, val in _probe(trees[k], caches[k], units).items():
                        best[k][key] = min(best[k].get(key, float("inf")), val)
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force",
                            str(tree)], check=False)
    for line in machine_info():
        print(line)
    print(f"baseline: {args.baseline}; current: working tree; best of {repeat} processes each, "
          f"{units} unit(s) per kernel timing")
    rows = []
    for key in best["current"]:
        unit = "ns/step" if key.startswith("kernel") else "ms"
        rows.append((f"{key} {unit}", best["baseline"][key], best["current"][key]))
    width = max(len(r[0]) for r in rows) + 2
    print(f"{'quantity':<{width}}{'baseline':>12}{'current':>12}{'ratio':>8}")
    for label, b, c in rows:
        ratio = f"{b / c:>8.2f}" if c > 0 else f"{'-':>8}"
        print(f"{label:<{width}}{b:>12.4g}{c:>12.4g}{ratio}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
