"""Benchmark of peak memory: a long run over many units, and a big train.

Usage::

    python bench/memory.py [--quick]

Cases (one table row each, every run in a fresh subprocess of the same interpreter):

* preset ``cai-chen``, 10 cars x 8 magnets, single span, coupled, 100 m/s, over 500 units
  (``accelerate=False``, ``steady_tol=1e-300`` so that it never stops early,
  ``max_units=500``): memory must not grow with the units (target 500 MB);
* the big train of issue 8: 20 cars x 16 magnets, 40 modes, coupled, 200 m/s, to the steady
  state, with ``record_every=40`` (dt = 6.3 us, 20 steps per period of the 40th mode at
  8 kHz: every 40th step is a 4 kHz record of the vehicle, far above ride comfort's 80 Hz;
  the peak deflection and the steady-state test still use every step; unit periods in pieces
  of a 64 MiB history buffer); target 1 GB.
  Before the recording was reworked this run peaked at 17.1 GB (issue 8); with
  ``record_every=1`` its estimate is 9 GB and the default budget (``max_memory`` = 2 GB)
  refuses it before the run, naming ``n_modes``.

In the subprocess maglevsim is imported and warmed up (numba cache loaded) on a tiny case, the
baseline ``ru_maxrss`` is read, the case is run once and ``ru_maxrss`` read again. The table
gives the increase of the peak resident set over the baseline against the target
(1 MB = 10^6 bytes), the budget's estimate (:func:`maglevsim.solver.budget.estimate`), and the wall
time of the run.

``--quick`` (smoke test): 3 cars x 2 magnets over 20 units, and 2 cars x 4 magnets, 20 modes,
``record_every=40``.
"""

from __future__ import annotations

import argparse
import dataclasses
import gc
import json
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from _common import print_banner, print_table, verdict, warm_up

import maglevsim as ms

MB = 1e6
HEADER = ("case", "units", "steps", "wall (s)", "baseline (MB)", "peak (MB)",
          "peak - baseline (MB)", "estimate (MB)", "Result arrays (MB)", "target", "met?")
#: (name, n_cars, n_magnets, n_modes, speed, solver settings, target MB)
CASES = [
    ("{c} cars x {m} magnets, {u} units", 10, 8, 10, 100.0,
     {"accelerate": False, "steady_tol": 1e-300, "max_units": 500}, 500.0),
    ("{c} cars x {m} magnets x {n} modes, {v:g} m/s, record_every=40", 20, 16, 40, 200.0,
     {"record_every": 40}, 1000.0),
]
QUICK = [
    ("{c} cars x {m} magnets, {u} units", 3, 2, 10, 100.0,
     {"accelerate": False, "steady_tol": 1e-300, "max_units": 20}, 500.0),
    ("{c} cars x {m} magnets x {n} modes, {v:g} m/s, record_every=40", 2, 4, 20, 200.0,
     {"record_every": 40}, 1000.0),
]


def _rss_now() -> int:
    """Current resident set, bytes (Linux /proc/self/statm)."""
    try:
        with open("/proc/self/statm") as fh:
            pages = int(fh.read().split()[1])
        return pages * resource.getpagesize()
    except (OSError, ValueError, IndexError):  # pragma: no cover
        return 0


def _maxrss() -> int:
    """Peak resident set so far, bytes (ru_maxrss is in KiB on Linux)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def child(spec: dict) -> dict:
    """The measured run (in the subprocess)."""
    from maglevsim.solver import System, budget, choose_step, slots_needed

    warm_up(("coupled",))
    case = ms.presets.cai_chen(n_cars=spec["cars"], n_magnets=spec["magnets"],
                               n_modes=spec["modes"])
    case = case.with_solver(**spec["solver"])
    gc.collect()
    base_max, base_now = _maxrss(), _rss_now()
    t = time.perf_counter()
    res = ms.simulate(case, speed=spec["speed"], coupling="coupled")
    wall = time.perf_counter() - t
    peak = _maxrss()
    arrays = sum(v.nbytes for f in dataclasses.fields(res)
                 if isinstance(v := getattr(res, f.name), np.ndarray))
    system = System(case.vehicle, case.guideway, slots_needed(case.vehicle, case.guideway))
    est = budget.estimate(case, choose_step(system, spec["speed"]), spec["speed"])
    veh = case.vehicle
    return {"wall": wall, "base_max": base_max, "base_now": base_now, "peak": peak,
            "arrays": arrays, "estimate": est.peak_bytes, "n_slots": int(res.n_slots),
            "steps": res.steps, "units": res.units_simulated, "steady": bool(res.steady_state),
            "nv": veh.n_dof, "nmag": res.magnet_force.shape[0], "nm": case.guideway.n_modes,
            "spu": res.steps_per_unit, "dt": res.dt}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="smoke test: 3 cars x 2 magnets, 20 units")
    p.add_argument("--child", metavar="JSON", help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.child:
        print(json.dumps(child(json.loads(args.child))))
        return 0

    print_banner("maglevsim peak-memory benchmark", args.quick)
    rows, ok = [], True
    for fmt, cars, mags, modes, speed, solver, target in (QUICK if args.quick else CASES):
        spec = {"cars": cars, "magnets": mags, "modes": modes, "speed": speed,
                "solver": solver}
        cmd = [sys.executable, str(Path(__file__).resolve()), "--child", json.dumps(spec)]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            print(proc.stdout + proc.stderr, file=sys.stderr)
            print("ERROR: the measured subprocess failed", file=sys.stderr)
            return 1
        r = json.loads(proc.stdout.strip().splitlines()[-1])
        grow = (r["peak"] - r["base_max"]) / MB
        name = fmt.format(c=cars, m=mags, n=modes, v=speed, u=solver.get("max_units", ""))
        print(f"{name}: {r['nv']} vehicle DOF, {r['nmag']} magnets, {r['n_slots']} slots x "
              f"{r['nm']} modes; dt = {r['dt']:.6g} s, {r['spu']} steps/unit; "
              f"{'steady' if r['steady'] else 'not steady'} after {r['units']} units; "
              f"baseline ru_maxrss {r['base_max'] / MB:.1f} MB, current RSS "
              f"{r['base_now'] / MB:.1f} MB")
        met = grow <= target
        ok = ok and met
        rows.append([name, f"{r['units']}", f"{r['steps']}", f"{r['wall']:.2f}",
                     f"{r['base_max'] / MB:.1f}", f"{r['peak'] / MB:.1f}", f"{grow:.1f}",
                     f"{r['estimate'] / MB:.1f}", f"{r['arrays'] / MB:.1f}",
                     f"<= {target:g} MB", verdict(met)])
    print()
    print("cai-chen, coupled; one run per row, each in a fresh subprocess")
    print_table(HEADER, rows)
    print("peak = resource.getrusage(RUSAGE_SELF).ru_maxrss after the run; baseline = the same "
          "just before it (after import and warm-up).")
    print("estimate: maglevsim.solver.budget.estimate (the larger of set-up and run), the number "
          "the max_memory budget is checked against before the run; Result arrays: the returned "
          "Result's arrays (the reported passage).")
    print("Recording: one history buffer of a unit period is recycled; of each unit period "
          "the driver keeps the vehicle's histories and the modal history of each unit still "
          "on the guideway, at every record_every-th step (keep_history keeps every unit).")
    return 0


if __name__ == "__main__":
    sys.exit(main())
