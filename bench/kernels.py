"""The two compiled cores on the same runs: the scalar core (``solver/rk4.py``, every model) and
the 4-wide vector kernel (``solver/vector.py``, the passive model), in the same process.

Usage::

    python bench/kernels.py [--units N] [--repeat R] [--quick]

Cases of Table 1 at 100 m/s, step from ``choose_step``, driven unit by unit over ``N`` units
(default 10) the way the steady-state driver calls the kernel (``advance_chunk``), best of ``R``
(default 5): (a) 2 cars x 8 magnets, (b) 1 car x 1 magnet, (c) 1 car x 1 magnet with 40 modes.
Both cores give the same bits (checked here on the final state, and by the golden tests); the
ratio column is scalar / vector time. This is the measurement that keeps the vector kernel
(``docs/architecture.md``, "Kernel speed").
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

import maglevsim as ms
from maglevsim.solver import System, advance_chunk, choose_step, slots_needed

SPEED = 100.0
SCHEMES = ("coupled", "uncoupled", "staggered", "iterated")


def run(case: ms.Case, scheme: str, kernel: str, units: int) -> tuple[float, np.ndarray, int]:
    """Seconds for ``units`` unit crossings, the final state and the steps."""
    system = System(case.vehicle, case.guideway, slots_needed(case.vehicle, case.guideway))
    step = choose_step(system, SPEED)
    n = step.steps_per_unit
    Lu = case.guideway.unit_length
    y = case.vehicle.static_equilibrium()
    yd = np.zeros_like(y)
    q = np.zeros((system.n_slots, case.guideway.n_modes))
    qd = np.zeros_like(q)
    advance_chunk(system, scheme, 2, step.dt, 0.0, SPEED, y.copy(), yd.copy(), q.copy(),
                  qd.copy(), kernel=kernel)  # compile / load
    t0 = time.perf_counter()
    for b in range(units):
        advance_chunk(system, scheme, n, step.dt, b * Lu, SPEED, y, yd, q, qd, kernel=kernel)
        if b + 1 >= system.n_slots:  # release the unit the rear magnet has left
            s = (b + 1 - system.n_slots) % system.n_slots
            q[s] = 0.0
            qd[s] = 0.0
    return time.perf_counter() - t0, np.concatenate([y, yd, q.ravel(), qd.ravel()]), units * n


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--units", type=int, default=10)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--quick", action="store_true", help="smoke test: 1 unit, 1 repetition")
    args = ap.parse_args(argv)
    units, repeat = (1, 1) if args.quick else (args.units, args.repeat)
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from _common import machine_info

    cases = {
        "(a) 2 cars x 8 magnets": ms.presets.cai_chen(n_cars=2, n_magnets=8),
        "(b) 1 car x 1 magnet": ms.presets.cai_chen(),
        "(c) 1 car x 1 magnet, 40 modes": ms.presets.cai_chen(n_modes=40),
    }
    for line in machine_info():
        print(line)
    print(f"best of {repeat}, {units} unit(s) per timing, ns per RK4 step")
    head = f"{'case':<32}{'scheme':<11}{'scalar':>9}{'vector':>9}{'ratio':>8}  same bits"
    print(head)
    print("-" * len(head))
    for name, case in cases.items():
        for scheme in SCHEMES:
            best = {}
            state = {}
            for kernel in ("scalar", "vector"):
                times = []
                for _ in range(repeat):
                    sec, state[kernel], steps = run(case, scheme, kernel, units)
                    times.append(sec / steps * 1e9)
                best[kernel] = min(times)
            same = bool(np.array_equal(state["scalar"], state["vector"]))
            print(f"{name:<32}{scheme:<11}{best['scalar']:>9.0f}{best['vector']:>9.0f}"
                  f"{best['scalar'] / best['vector']:>8.2f}  {'yes' if same else 'NO'}")
            if not same:
                return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
