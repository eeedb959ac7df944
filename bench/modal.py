"""Benchmark of user modal data in the per-slot kernel: the spline evaluation's cost.

Usage::

    python bench/modal.py [--quick] [--repeat R]

A single passage (constant speed, and accelerating) over a viaduct of 5 spans of Table 1's
25 m unit, 10 modes, the default vehicle (2 cars x 8 magnets): the baseline is the viaduct of
built-in units (sine modes evaluated in closed form, ``hooks.shape_eval``), measured in the
same run; then every unit given as user modal data (the same sine modes sampled at n_x
points, ``hooks.table_eval``: bisection over the knots, then Horner). The table gives the
best of R calls (default 3) and the ratio to the baseline, and the largest relative
difference of the peak deflections (the spline's interpolation error; its tests:
``tests/test_modal_cli.py``).

``--quick`` (smoke test): 1 car x 2 magnets, 4 modes, 2 units, one call.
"""

from __future__ import annotations

import argparse

import numpy as np
from _common import best_of, print_banner, print_table

import maglevsim as ms
from maglevsim.model.modal_data import modal_guideway
from maglevsim.model.viaduct import SpeedProfile

HEADER = ("units", "motion", "n_x", "passage (ms)", "ratio to built-in", "max peak diff")


def sampled(gw: ms.Guideway, nx: int):
    x = np.linspace(0.0, gw.unit_length, nx)
    return modal_guideway(x, gw.shapes(x)[0], gw.modes.freq, span_length=gw.span_length,
                          mass_per_length=gw.mass_per_length,
                          bending_stiffness=gw.bending_stiffness, damping=gw.damping_ratio)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    print_banner("maglevsim bench: user modal data in single passages", args.quick)
    if args.quick:
        case = ms.presets.cai_chen_corrected(n_cars=1, n_magnets=2, n_modes=4)
        n_units, sizes, repeat = 2, (41,), 1
    else:
        case = ms.presets.cai_chen_corrected(n_cars=2, n_magnets=8)
        n_units, sizes, repeat = 5, (81, 161, 641), args.repeat
    gw = case.guideway
    motions = {"constant 100 m/s": {"speed": 100.0},
               "accelerating 80 m/s, 1 m/s^2": {"profile": SpeedProfile(
                   kind="accelerating", speed=80.0, accel=1.0)}}
    rows = []
    for label, kw in motions.items():
        via = ms.Viaduct((gw,) * n_units, approach=30.0, exit=10.0)
        ms.simulate_passage(case, via, **kw)  # compile / warm up
        t0, ref = best_of(lambda via=via, kw=kw: ms.simulate_passage(case, via, **kw), repeat)
        rows.append(("built-in", label, "-", f"{1e3 * t0:.1f}", "1.00", "-"))
        for nx in sizes:
            mv = ms.Viaduct((sampled(gw, nx),) * n_units, approach=30.0, exit=10.0)
            t, res = best_of(lambda mv=mv, kw=kw: ms.simulate_passage(case, mv, **kw), repeat)
            diff = max(float(np.abs(a.max_deflection / b.max_deflection - 1).max())
                       for a, b in zip(res.units, ref.units, strict=True))
            rows.append(("modal data", label, str(nx), f"{1e3 * t:.1f}", f"{t / t0:.2f}",
                         f"{diff:.2e}"))
    print_table(HEADER, rows)


if __name__ == "__main__":
    main()
