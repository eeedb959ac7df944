"""The cost of recording the support instants on the span the magnets are leaving.

Usage::

    python bench/support_record.py [--quick] [--repeat R]

Each run is timed with ``SolverSettings.support_record = "entering"`` (the kernel's stage-1
record: bit for bit the record before the feature, so the baseline of this same run) and
``"leaving"`` (the default: :mod:`maglevsim.solver.leaving` rewrites the support samples after
each kernel call), alternately in this process, best of ``R`` (default 5), warm:

* ``simulate()`` of Table 1 at 100 m/s, coupled: 1 car x 1 magnet (the shortest kernel calls,
  so the largest share of the per-call work), 2 cars x 8 magnets (the default case's shape)
  and 2 x 8 on two-span units;
* the rough-guideway driver (``maglevsim.runs.rough``'s ``run_units``, 20 units of 2 x 8 with an
  irregularity: the scalar core);
* a single passage (``simulate_passage``, 2 x 8 over 5 units; a call per support crossing).

Columns: wall time of each record (ms), their ratio leaving / entering (1.00: no cost) and
how many samples the leaving record rewrote (counted on the results: the samples whose force
differs).
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings

import numpy as np
from _common import print_banner, print_table, warm_up

import maglevsim as ms


def _cases(quick: bool):
    pc = ms.presets
    size = {"n_cars": 1, "n_magnets": 2} if quick else {"n_cars": 2, "n_magnets": 8}
    out = [("simulate 1x1", pc.cai_chen(n_modes=4 if quick else 10), "steady"),
           (f"simulate {'1x2' if quick else '2x8'}", pc.cai_chen(**size), "steady"),
           (f"simulate {'1x2' if quick else '2x8'} two-span",
            pc.cai_chen(guideway="two-span", **size), "steady"),
           (f"rough {'1x2' if quick else '2x8'}", pc.cai_chen_corrected(**size), "rough"),
           (f"passage {'1x2' if quick else '2x8'}", pc.cai_chen_corrected(**size), "passage")]
    return out


def _runner(case, kind: str, quick: bool):
    if kind == "steady":
        return lambda c: ms.simulate(c, speed=100.0)
    if kind == "rough":
        from maglevsim.solver import System, choose_step, slots_needed
        from maglevsim.solver.model import no_extensions, profile_input
        from maglevsim.solver.passage import run_units

        veh, gw = case.vehicle, case.guideway
        system = System(veh, gw, slots_needed(veh, gw))
        step = choose_step(system, 100.0)
        units = 3 if quick else 20
        xs = np.linspace(-80.0, units * gw.unit_length + 80.0, 20001)
        ext = no_extensions(veh.n_magnets_total, gw.n_modes,
                            input=profile_input(xs, 1e-3 * np.sin(xs / 2.7)))
        return lambda c: run_units(system, 100.0, "coupled", step, c.solver, units,
                                   np.array([0.5]), extensions=ext)
    from maglevsim.model.viaduct import Viaduct
    from maglevsim.runs.passage import simulate_passage

    via = Viaduct.series(case.guideway, 2 if quick else 5, approach=5.0, exit=5.0)
    return lambda c: simulate_passage(c, via, speed=100.0)


def _force(res) -> np.ndarray:
    """The recorded interface forces of a Result, PassageResult or rough driver's run."""
    f = getattr(res, "magnet_force", None)
    return res.force if f is None else f


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="smoke test: small cases, 1 repeat")
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    repeat = 1 if args.quick else args.repeat
    print_banner("support_record: 'leaving' (default) against 'entering' (the old record), "
                 f"best of {repeat}, ms", args.quick)
    warnings.simplefilter("ignore")  # Table 1 as printed: the plausibility warning
    warm_up()
    rows = []
    for label, case, kind in _cases(args.quick):
        run = _runner(case, kind, args.quick)
        variants = {rec: case.with_solver(support_record=rec) for rec in ("entering",
                                                                           "leaving")}
        out = {rec: run(c) for rec, c in variants.items()}  # warm (compile, caches)
        best = {rec: float("inf") for rec in variants}
        for _ in range(repeat):
            for rec, c in variants.items():
                t0 = time.perf_counter()
                out[rec] = run(c)
                best[rec] = min(best[rec], time.perf_counter() - t0)
        rewritten = int((_force(out["leaving"]) != _force(out["entering"])).sum())
        rows.append((label, f"{best['entering'] * 1e3:.1f}", f"{best['leaving'] * 1e3:.1f}",
                     f"{best['leaving'] / best['entering']:.3f}", str(rewritten)))
    print_table(("run", "entering (ms)", "leaving (ms)", "ratio", "samples rewritten"), rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
