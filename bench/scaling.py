"""Benchmark of cost growth: time per run against units crossed, cars and magnets.

Usage::

    python bench/scaling.py [--quick] [--repeat R]

All runs: preset ``cai-chen``, coupled, 100 m/s, ``accelerate=False`` and ``steady_tol=1e-300``
(the steady-state test never passes, so a run crosses exactly ``max_units`` units).

(a) units: the default case (2 cars x 8 magnets, single span), ``max_units`` = 10, 20, 40, 80;
(b) cars: 1, 2, 4, 8 cars x 8 magnets over 12 units;
(c) magnets: 1 car x 1, 2, 4, 8, 16 magnets over 12 units.

For each group the exponent p of ``time ~ size^p`` is fitted by least squares on log-log
(``np.polyfit``) and compared with the target p <= 1.1. Also fitted: the state variables
``2 (n_vehicle_dof + n_slots n_modes)`` against size and the cost per (state variable x step),
which a kernel linear in the state keeps flat. The time of each run is split into the kernel
calls (``advance_chunk``: compiled kernel plus the allocation of one unit's history buffers), the
rest of the steady-state driver (peaks, releases, state tests) and the assembly of the Result
(concatenating the reported passage). Best of R (default 3) per run; warm-up run first.

``--quick`` (smoke test): two small sizes per group, one repetition.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable

from _common import (
    fit_exponent,
    fmt_list,
    instrument,
    kernels_fingerprint,
    print_banner,
    print_table,
    state_vars,
    verdict,
    warm_up,
    warn_if_kernels_changed,
)

import maglevsim as ms
from maglevsim.config.case import load_default_case

TARGET = 1.1
SPEED = 100.0
HEADER = ("growth", "sizes", "state vars", "time per run (s)", "ns/(var step)", "p time",
          "p vars", "p ns/(var step)", "target", "met?")


def never_steady(case: ms.Case, units: int) -> ms.Case:
    return case.with_solver(accelerate=False, steady_tol=1e-300, max_units=units)


def groups(quick: bool) -> list[tuple[str, str, list[int], Callable[[int], ms.Case]]]:
    """(label, size name, sizes, size -> case)."""
    default = load_default_case()
    if quick:
        units, cars, mags, fixed = [4, 6], [1, 2], [1, 2], 4
    else:
        units, cars, mags, fixed = [10, 20, 40, 80], [1, 2, 4, 8], [1, 2, 4, 8, 16], 12
    return [
        ("(a) units", "units", units, lambda n: never_steady(default, n)),
        ("(b) cars x 8 magnets", "cars", cars,
         lambda n: never_steady(ms.presets.cai_chen(n_cars=n, n_magnets=8), fixed)),
        ("(c) 1 car x magnets", "magnets", mags,
         lambda n: never_steady(ms.presets.cai_chen(n_cars=1, n_magnets=n), fixed)),
    ]


def measure(case: ms.Case, repeat: int, budget: float = 6.0) -> dict:
    """Best of ``repeat`` runs (fewer once ``budget`` s are spent), with the time split."""
    best = None
    spent = 0.0
    for _ in range(max(1, repeat)):
        with instrument() as watch:
            t = time.perf_counter()
            res = ms.simulate(case, speed=SPEED, coupling="coupled")
            total = time.perf_counter() - t
        spent += total
        if best is None or total < best["total"]:
            kernel = watch.seconds.get("kernel", 0.0)
            driver = watch.seconds.get("driver", 0.0)
            setup = watch.seconds.get("setup", 0.0)
            best = {"total": total, "setup": setup, "kernel": kernel, "driver": driver - kernel,
                    "assembly": total - driver - setup, "res": res}
        if spent > budget:
            break
    res = best["res"]
    if res.steady_state or res.units_simulated != case.solver.max_units:
        raise RuntimeError("the run stopped early")  # pragma: no cover
    nvar = state_vars(res)
    best.update(vars=nvar, steps=res.steps, n_slots=int(res.n_slots),
                n_dof=len(res.dof_labels), n_mag=res.magnet_force.shape[0],
                ns_var_step=1e9 * best["total"] / (nvar * res.steps),
                kernel_ns=1e9 * best["kernel"] / (nvar * res.steps))
    return best


def explain(label: str, sizes: list[int], runs: list[dict]) -> list[str]:
    """Where the time goes when the fitted exponent exceeds the target."""
    parts = {name: fit_exponent(sizes, [max(r[name], 1e-9) for r in runs])
             for name in ("setup", "kernel", "driver", "assembly")}
    share = [r["kernel"] / r["total"] for r in runs]
    lines = [f"{label}: p = {fit_exponent(sizes, [r['total'] for r in runs]):.2f} > {TARGET}."
             f" State vars grow as size^{fit_exponent(sizes, [r['vars'] for r in runs]):.2f}"
             f" (vehicle DOF {fmt_list([r['n_dof'] for r in runs], 'd')}, slots "
             f"{fmt_list([r['n_slots'] for r in runs], 'd')} = 1 + ceil(D/L_u)), cost per "
             f"(var x step) as size^"
             f"{fit_exponent(sizes, [r['ns_var_step'] for r in runs]):.2f}.",
             f"  kernel share of the time {fmt_list([100 * s for s in share], '.0f')} %."]
    if parts["assembly"] > TARGET:
        lines.append("  the reported passage (front magnet entering to rear magnet leaving the "
                     "unit) spans 1 + ceil(D/L_u) unit periods, each as wide as the state, so "
                     "its assembly grows as (train length)^2.")
    if parts["setup"] > TARGET:
        lines.append("  the setup (choose_step: eigenvalues of the frozen coupled system, "
                     "O(vars^3)) is paid once per run, whatever the number of units.")
    if parts["kernel"] > TARGET:
        lines.append("  the kernel itself grows faster than the state: see ns/(var step) of "
                     "the kernel in the lines above (cache / memory-bandwidth effects of the "
                     "per-step history writes grow with the state).")
    return lines


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="smoke test: two small sizes per group")
    p.add_argument("--repeat", type=int, default=3, help="repetitions, best kept (default 3)")
    args = p.parse_args(argv)
    if args.repeat < 1:
        p.error("--repeat must be >= 1")
    repeat = 1 if args.quick else args.repeat
    fingerprint = kernels_fingerprint()

    print_banner("maglevsim cost-growth benchmark", args.quick)
    warm_up(("coupled",))
    rows, notes, parts_lines = [], [], []
    for label, size_name, sizes, make in groups(args.quick):
        runs = []
        for n in sizes:
            case = make(n)
            r = measure(case, repeat)
            runs.append(r)
            print(f"{label} {size_name}={n}: {r['n_dof']} vehicle DOF, {r['n_mag']} magnet(s), "
                  f"{r['n_slots']} slot(s) x {case.guideway.n_modes} modes = {r['vars']} vars, "
                  f"{case.solver.max_units} units, {r['steps']} steps: {r['total']:.3f} s "
                  f"(setup {r['setup']:.3f}, kernel {r['kernel']:.3f}, driver "
                  f"{r['driver']:.3f}, Result {r['assembly']:.3f}); {r['ns_var_step']:.3g} "
                  f"ns/(var step), kernel alone {r['kernel_ns']:.3g}")
        times = [r["total"] for r in runs]
        p_time = fit_exponent(sizes, times)
        p_vars = fit_exponent(sizes, [r["vars"] for r in runs])
        p_cost = fit_exponent(sizes, [r["ns_var_step"] for r in runs])
        rows.append([label, fmt_list(sizes, "d"), fmt_list([r["vars"] for r in runs], "d"),
                     fmt_list(times, ".3f"), fmt_list([r["ns_var_step"] for r in runs], ".3g"),
                     f"{p_time:.2f}", f"{p_vars:.2f}", f"{p_cost:+.2f}", f"p <= {TARGET}",
                     verdict(p_time <= TARGET)])
        parts = {name: fit_exponent(sizes, [max(r[name], 1e-9) for r in runs])
                 for name in ("setup", "kernel", "driver", "assembly")}
        parts_lines.append(f"  {label}: setup {parts['setup']:.2f}, kernel "
                           f"{parts['kernel']:.2f}, driver rest {parts['driver']:.2f}, Result "
                           f"{parts['assembly']:.2f}")
        if p_time > TARGET:
            notes += explain(label, sizes, runs)
    print()
    print(f"coupled, {SPEED:g} m/s, cai-chen, accelerate=False, steady_tol=1e-300 (never "
          f"stops early); best of {repeat} per run; p fitted by np.polyfit on log-log")
    print_table(HEADER, rows)
    print("vars = 2 (n_vehicle_dof + n_slots n_modes); ns/(var step) = 1e9 time / (vars steps);"
          " p vars, p ns/(var step): exponents of those against size (flat cost: ~0).")
    print("exponents of the parts of the time (setup: System + choose_step, once per run; "
          "kernel: advance_chunk; driver rest: peaks, releases, tests; Result: assembly):")
    for line in parts_lines + notes:
        print(line)
    warn_if_kernels_changed(fingerprint)
    return 0


if __name__ == "__main__":
    sys.exit(main())
