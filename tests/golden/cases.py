"""The golden regression: about 6 cases x 4 coupling schemes, pinned bit for bit.

``python tests/golden/cases.py --write`` regenerates ``golden.json`` and prints the diff
against the committed file (``git diff tests/golden/golden.json`` shows it too); run without
``--write`` it only prints the differences. The test ``tests/test_golden.py`` compares a fresh
run with the file: floats as exact hex strings, arrays by SHA-256 of their bytes.
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

import numpy as np

import maglevsim as ms

GOLDEN = Path(__file__).with_name("golden.json")
SCHEMES = ("coupled", "uncoupled", "staggered", "iterated")


def cases() -> dict[str, tuple[ms.Case, float]]:
    """name -> (case, speed ratio v / v_c); small and quick, covering the kernel's paths."""
    pc = ms.presets
    out = {
        # 1 x 1 on single spans, Table 1 as printed (aligned steps, shape table)
        "single-1x1": (pc.cai_chen(n_modes=4), 0.3),
        # 2 cars x 4 magnets, corrected Table 1
        "single-2x4-corrected": (pc.cai_chen(n_cars=2, n_magnets=4, n_modes=5,
                                             corrected=True), 0.5),
        # two-span continuous units
        "two-span-1x2": (pc.cai_chen(n_magnets=2, guideway="two-span", n_modes=6,
                                     corrected=True), 0.4),
        # car-body pitch, 3 cars
        "pitch-3x2": (pc.cai_chen(n_cars=3, n_magnets=2, n_modes=3, pitch=True,
                                  corrected=True), 0.6),
        # no convective term, start at rest, viscous damping model
        "rest-viscous": (pc.cai_chen(n_magnets=3, n_modes=4, damping_model="viscous",
                                     corrected=True).with_solver(convective=False,
                                                                 start="rest"), 0.25),
    }
    # magnets at irrational spacing and an explicit dt: shapes evaluated at float positions
    c = pc.cai_chen(n_magnets=3, n_modes=4, corrected=True)
    c = c.with_vehicle(magnet_positions=(2.0 ** 0.5, 12.5 + 0.3 * 3.0 ** 0.5, 21.1))
    out["unaligned-1x3"] = (c.with_solver(dt=4.7e-3), 0.35)
    return out


def _sha(a: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(a, dtype=np.float64).tobytes()).hexdigest()[:24]


def record(res: ms.Result) -> dict:
    """What is pinned of one run: exact floats (hex) and checksums of the histories."""
    return {
        "dt": float(res.dt).hex(),
        "steps_per_unit": int(res.steps_per_unit),
        "units_simulated": int(res.units_simulated),
        "steady_state": bool(res.steady_state),
        "rhs_evals": int(res.rhs_evals),
        "passes_total": int(res.passes_total),
        "peak_deflection": [float(p).hex() for p in res.max_deflection],
        "car_accel_max": float(np.abs(res.car_acceleration).max()).hex(),
        "magnet_accel_max": float(np.abs(res.magnet_acceleration).max()).hex(),
        "sha_displacement": _sha(res.displacement),
        "sha_velocity": _sha(res.velocity),
        "sha_acceleration": _sha(res.acceleration),
        "sha_magnet_force": _sha(res.magnet_force),
        "sha_guideway_input": _sha(res.guideway_input),
        "sha_unit_modal": _sha(res.unit_modal),
    }


def compute() -> dict:
    out = {}
    for name, (case, ratio) in cases().items():
        for scheme in SCHEMES:
            res = ms.simulate(case, speed_ratio=ratio, coupling=scheme)
            out[f"{name}/{scheme}"] = record(res)
    return out


def diff(old: dict, new: dict) -> list[str]:
    """Lines describing every difference between two golden tables."""
    lines = []
    for key in sorted(set(old) | set(new)):
        if key not in old or key not in new:
            lines.append(f"{key}: only in {'new' if key in new else 'old'}")
            continue
        for f in sorted(set(old[key]) | set(new[key])):
            a, b = old[key].get(f), new[key].get(f)
            if a != b:
                lines.append(f"{key}: {f}: {a} -> {b}")
    return lines


def main(argv: list[str]) -> int:
    new = compute()
    old = json.loads(GOLDEN.read_text()) if GOLDEN.exists() else {}
    lines = diff(old, new)
    print("\n".join(lines) if lines else "golden: no differences")
    if "--write" in argv:
        GOLDEN.write_text(json.dumps(new, indent=1, sort_keys=True) + "\n")
        print(f"wrote {GOLDEN}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
