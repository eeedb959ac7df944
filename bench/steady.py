"""Benchmark of the fixed-point acceleration: units needed to reach the steady state.

Usage::

    python bench/steady.py [--quick] [--repeat R]

Each case is run coupled to the steady state (default ``steady_tol``) with ``max_units=1000``,
once plainly (``accelerate=False``: unit after unit until the entry state repeats) and once with
the Anderson fixed-point acceleration (``accelerate=True``, the default). Cases:

* cai-chen 2 cars x 8 magnets at 100 m/s (the default case);
* cai-chen 1 car x 1 magnet at v/v_c = 0.2 and 0.6;
* cai-chen-corrected 2 x 8 at 100 m/s;
* a lightly damped vehicle: cai-chen 2 x 8 at 100 m/s with the primary and secondary dampings
  c_p, c_s scaled by 0.1.

Columns: units crossed each way, their ratio (plain / accelerated), whether both reached the
steady state, the largest relative difference of Y_g = max|w| / y_m (over the observation
points) between the two, and the wall time of each (best of R, default 3, fewer for runs that
take long; warm-up run first).

``--quick`` (smoke test): 1 car x 1 magnet, 3 modes, ``max_units=200``, one repetition.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
from _common import (
    best_of,
    kernels_fingerprint,
    print_banner,
    print_table,
    warm_up,
    warn_if_kernels_changed,
)

import maglevsim as ms

HEADER = ("case", "speed", "units plain", "units accel", "ratio", "converged?",
          "max rel diff Y_g", "extrapolations", "wall plain (s)", "wall accel (s)")


def lightly_damped(case: ms.Case, factor: float = 0.1) -> ms.Case:
    v = case.vehicle
    return case.with_vehicle(primary_damping=factor * v.primary_damping,
                             secondary_damping=factor * v.secondary_damping)


def cases(quick: bool) -> list[tuple[str, ms.Case, dict]]:
    """(label, case, speed keyword)."""
    if quick:
        size, kw = {"n_cars": 1, "n_magnets": 1}, {"n_modes": 3}
        big = "1x1"
    else:
        size, kw = {"n_cars": 2, "n_magnets": 8}, {}
        big = "2x8"
    one = {"n_cars": 1, "n_magnets": 1}
    return [
        (f"cai-chen {big}", ms.presets.cai_chen(**size, **kw), {"speed": 100.0}),
        ("cai-chen 1x1", ms.presets.cai_chen(**one, **kw), {"speed_ratio": 0.2}),
        ("cai-chen 1x1", ms.presets.cai_chen(**one, **kw), {"speed_ratio": 0.6}),
        (f"cai-chen-corrected {big}", ms.presets.cai_chen_corrected(**size, **kw),
         {"speed": 100.0}),
        (f"cai-chen {big}, c_p c_s x 0.1", lightly_damped(ms.presets.cai_chen(**size, **kw)),
         {"speed": 100.0}),
    ]


def speed_label(kw: dict) -> str:
    if "speed" in kw:
        return f"{kw['speed']:g} m/s"
    return f"v/v_c={kw['speed_ratio']:g}"


def run(case: ms.Case, kw: dict, accelerate: bool, max_units: int,
        repeat: int) -> tuple[float, ms.Result]:
    c = case.with_solver(accelerate=accelerate, max_units=max_units)
    return best_of(lambda: ms.simulate(c, coupling="coupled", **kw), repeat, budget=3.0)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="smoke test: 1x1, 3 modes, 200 units")
    p.add_argument("--repeat", type=int, default=3, help="repetitions, best kept (default 3)")
    args = p.parse_args(argv)
    if args.repeat < 1:
        p.error("--repeat must be >= 1")
    repeat = 1 if args.quick else args.repeat
    max_units = 200 if args.quick else 1000
    fingerprint = kernels_fingerprint()

    print_banner("maglevsim steady-state acceleration benchmark", args.quick)
    warm_up(("coupled",))
    rows = []
    for label, case, kw in cases(args.quick):
        t_plain, plain = run(case, kw, False, max_units, repeat)
        t_acc, acc = run(case, kw, True, max_units, repeat)
        yp, ya = plain.max_deflection, acc.max_deflection
        diff = float(np.max(np.abs(yp - ya) / np.abs(yp)))
        both = plain.steady_state and acc.steady_state
        conv = "yes" if both else (f"plain {'yes' if plain.steady_state else 'NO'}, "
                                   f"accel {'yes' if acc.steady_state else 'NO'}")
        rows.append([label, speed_label(kw), f"{plain.units_simulated}",
                     f"{acc.units_simulated}",
                     f"{plain.units_simulated / acc.units_simulated:.1f}x", conv,
                     f"{diff:.2e}", f"{acc.extrapolations}", f"{t_plain:.3f}", f"{t_acc:.3f}"])
    tol = ms.SolverSettings().steady_tol
    print(f"coupled, steady_tol={tol:g}, max_units={max_units}; plain = accelerate=False, "
          f"accel = accelerate=True (Anderson); wall time best of {repeat} (fewer past 3 s)")
    print_table(HEADER, rows)
    print("ratio = units plain / units accel; max rel diff Y_g = max over the observation "
          "points of |Y_plain - Y_accel| / Y_plain, Y = max|w| / y_m.")
    print("A run that does not reach the steady state within max_units reports its last unit "
          "(converged? says which).")
    warn_if_kernels_changed(fingerprint)
    return 0


if __name__ == "__main__":
    sys.exit(main())
