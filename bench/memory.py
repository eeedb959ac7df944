"""Benchmark of peak memory: a long train over many units.

Usage::

    python bench/memory.py [--quick]

Case: preset ``cai-chen``, 10 cars x 8 magnets, single span, coupled, 100 m/s, over 500 units
(``accelerate=False``, ``steady_tol=1e-300`` so that it never stops early, ``max_units=500``).
The run is made in a fresh subprocess (same interpreter) so that nothing else has touched its
memory: there maglevsim is imported and warmed up (numba cache loaded) on a tiny case, the
baseline ``ru_maxrss`` is read, the case is run once and ``ru_maxrss`` read again. The table
gives the increase of the peak resident set over the baseline against the 500 MB target
(1 MB = 10^6 bytes), and the wall time of the run.

``--quick`` (smoke test): 3 cars x 2 magnets over 20 units.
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

TARGET_MB = 500.0
SPEED = 100.0
MB = 1e6
HEADER = ("case", "units", "steps", "wall (s)", "baseline (MB)", "peak (MB)",
          "peak - baseline (MB)", "Result arrays (MB)", "chunk window (MB)", "target", "met?")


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


def has_keep_history() -> bool:
    """Whether the library has a ``keep_history`` option (solver settings or simulate)."""
    import inspect

    names = {f.name for f in dataclasses.fields(ms.SolverSettings)}
    return "keep_history" in names or "keep_history" in inspect.signature(ms.simulate).parameters


def child(n_cars: int, n_magnets: int, units: int) -> dict:
    """The measured run (in the subprocess)."""
    warm_up(("coupled",))
    case = ms.presets.cai_chen(n_cars=n_cars, n_magnets=n_magnets)
    case = case.with_solver(accelerate=False, steady_tol=1e-300, max_units=units)
    gc.collect()
    base_max, base_now = _maxrss(), _rss_now()
    t = time.perf_counter()
    res = ms.simulate(case, speed=SPEED, coupling="coupled")
    wall = time.perf_counter() - t
    peak = _maxrss()
    arrays = sum(v.nbytes for f in dataclasses.fields(res)
                 if isinstance(v := getattr(res, f.name), np.ndarray))
    veh = case.vehicle
    ns = int(res.n_slots)
    nv, nm, nmag = veh.n_dof, case.guideway.n_modes, res.magnet_force.shape[0]
    # run_steady keeps 1 + ceil(D / L_u) = n_slots chunks; one chunk per unit period holds
    # y, yd, ydd (nv), q, qd (n_slots x n_modes), force, u (n_magnets) and passes per step
    chunk = res.steps_per_unit * 8 * (3 * nv + 2 * ns * nm + 2 * nmag + 1)
    return {"wall": wall, "base_max": base_max, "base_now": base_now, "peak": peak,
            "arrays": arrays, "window": ns * chunk, "n_slots": ns, "steps": res.steps,
            "units": res.units_simulated, "steady": bool(res.steady_state), "nv": nv,
            "nmag": nmag, "nm": nm, "spu": res.steps_per_unit, "dt": res.dt}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="smoke test: 3 cars x 2 magnets, 20 units")
    p.add_argument("--child", nargs=3, type=int, metavar=("CARS", "MAGNETS", "UNITS"),
                   help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.child:
        print(json.dumps(child(*args.child)))
        return 0
    n_cars, n_magnets, units = (3, 2, 20) if args.quick else (10, 8, 500)

    print_banner("maglevsim peak-memory benchmark", args.quick)
    cmd = [sys.executable, str(Path(__file__).resolve()), "--child", str(n_cars),
           str(n_magnets), str(units)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        print(proc.stdout + proc.stderr, file=sys.stderr)
        print("ERROR: the measured subprocess failed", file=sys.stderr)
        return 1
    r = json.loads(proc.stdout.strip().splitlines()[-1])
    grow = (r["peak"] - r["base_max"]) / MB
    name = f"{n_cars} cars x {n_magnets} magnets"
    print(f"{name}: {r['nv']} vehicle DOF, {r['nmag']} magnets, {r['n_slots']} slots x "
          f"{r['nm']} modes; dt = {r['dt']:.6g} s, {r['spu']} steps/unit; run in a fresh "
          f"subprocess after a warm-up (baseline: ru_maxrss {r['base_max'] / MB:.1f} MB, "
          f"current RSS {r['base_now'] / MB:.1f} MB)")
    print()
    print(f"cai-chen, coupled, {SPEED:g} m/s, accelerate=False, steady_tol=1e-300, "
          f"max_units={units}; one run")
    print_table(HEADER, [[name, f"{r['units']}", f"{r['steps']}", f"{r['wall']:.2f}",
                          f"{r['base_max'] / MB:.1f}", f"{r['peak'] / MB:.1f}", f"{grow:.1f}",
                          f"{r['arrays'] / MB:.1f}", f"{r['window'] / MB:.1f}",
                          f"<= {TARGET_MB:g} MB", verdict(grow <= TARGET_MB)]])
    print("peak = resource.getrusage(RUSAGE_SELF).ru_maxrss after the run; baseline = the same "
          "just before it (after import and warm-up).")
    print("Result arrays: the returned Result's arrays (the reported passage only); chunk "
          "window: the n_slots unit-period chunks of histories run_steady keeps (estimate).")
    if has_keep_history():
        print("Histories: a `keep_history` option exists; this run used the default "
              "(the last passage only).")
    else:
        print("Histories: only the last passage is kept (run_steady holds a window of 1 + "
              "ceil(D/L_u) chunks, older chunks are dropped); a `keep_history` option to keep "
              "the full histories on request does not exist yet.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
