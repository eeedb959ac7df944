"""The golden regression: 6 cases x 4 coupling schemes, pinned with the machine that pinned them.

``python tests/golden/cases.py --write`` regenerates ``golden.json`` and prints the differences
against the committed file at the golden tolerance (``git diff tests/golden/golden.json`` shows
them all); run without ``--write`` it only prints them. ``tests/test_golden.py`` compares a
fresh run with the file at two levels (the two of ``xarray.testing``'s ``assert_identical`` and
``assert_allclose``):

* **close** (always): integer counters exactly; ``dt``, the peaks and a fingerprint of every
  history (:data:`N_SAMPLES` samples at fixed indices, the maximum of ``|x|`` and the r.m.s.)
  within :data:`RTOL` relative to the history's own scale (its largest ``|x|``), so that a sample
  near a zero crossing is not held to a relative precision it cannot have.
* **identical** (opt-in, ``MAGLEVSIM_GOLDEN_EXACT=1``): the exact bits (floats as hex strings,
  histories by SHA-256), checked only where this machine's fingerprint (:func:`machine`: the
  CPU numba compiles for, numpy's SIMD targets, the BLAS) is the pinning machine's; skipped with
  the reason elsewhere.

**Why a tolerance.** numba compiles the kernels for the host CPU and numpy picks its SIMD loops
at run time, so the last bits move from one CPU to the next (numpy issues 23523 and 20988:
expected, not a bug). Measured between an Intel Xeon (the first pinning) and an AMD EPYC Zen 5
with AVX-512: every counter and ``dt`` equal; floats at most 6.4e-11 relative apart
(``car_accel_max`` of pitch-3x2, coupled), 7e-14 elsewhere. :data:`RTOL` = 1e-9 is 15x that
spread and still five orders of magnitude below the steady-state tolerance (1e-4 relative), so a
change of the physics or of the numerics cannot hide in it.
"""

from __future__ import annotations

import hashlib
import json
import platform
import sys
from pathlib import Path

import numpy as np

import maglevsim as ms

GOLDEN = Path(__file__).with_name("golden.json")
SCHEMES = ("coupled", "uncoupled", "staggered", "iterated")
#: relative tolerance of the "close" level (module docstring: 15x the spread measured between CPUs)
RTOL = 1e-9
#: samples per history fingerprint, at evenly spaced indices of the flattened array
N_SAMPLES = 24
#: the histories fingerprinted
HISTORIES = ("displacement", "velocity", "acceleration", "magnet_force", "guideway_input",
             "unit_modal")
#: the integer and boolean counters, compared exactly at both levels
COUNTERS = ("steps_per_unit", "units_simulated", "steady_state", "rhs_evals", "passes_total")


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


def machine() -> dict:
    """What decides the last bits of a run here: numba's target CPU and features, numpy's SIMD
    targets in use, the BLAS (name, version, kernel architecture), numpy and numba versions."""
    import llvmlite.binding as ll
    import numba
    from numba.core import config
    from numpy._core import _multiarray_umath as mu
    from threadpoolctl import threadpool_info

    cpu = config.CPU_NAME or ll.get_host_cpu_name()
    features = config.CPU_FEATURES if config.CPU_NAME else ll.get_host_cpu_features().flatten()
    blas = sorted(f"{i.get('internal_api')} {i.get('version')} {i.get('architecture')}"
                  for i in threadpool_info() if i.get("user_api") == "blas")
    dispatch = [t for t in mu.__cpu_dispatch__ if mu.__cpu_features__.get(t)]
    return {"machine": platform.machine(), "numba_cpu": cpu,
            "numba_features": hashlib.sha256(str(features).encode()).hexdigest()[:16],
            "numpy_simd": sorted(mu.__cpu_baseline__) + sorted(dispatch),
            "blas": blas, "numpy": np.__version__, "numba": numba.__version__}


def _sha(a: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(a, dtype=np.float64).tobytes()).hexdigest()[:24]


def fingerprint(a: np.ndarray) -> dict:
    """Samples at fixed indices of the flattened history, ``max |a|`` and the r.m.s."""
    flat = np.ascontiguousarray(a, dtype=np.float64).ravel()
    idx = np.unique(np.linspace(0, flat.size - 1, N_SAMPLES).round().astype(int))
    return {"shape": list(a.shape), "samples": flat[idx].tolist(),
            "max_abs": float(np.abs(flat).max()), "rms": float(np.sqrt(np.mean(flat ** 2)))}


def record(res: ms.Result) -> dict:
    """What is pinned of one run: counters, values with their exact bits, history fingerprints
    and checksums."""
    values = {"dt": float(res.dt),
              "peak_deflection": [float(p) for p in res.max_deflection],
              "car_accel_max": float(np.abs(res.car_acceleration).max()),
              "magnet_accel_max": float(np.abs(res.magnet_acceleration).max())}
    return {
        **{c: (bool if c == "steady_state" else int)(getattr(res, c)) for c in COUNTERS},
        "values": values,
        "histories": {h: fingerprint(getattr(res, h)) for h in HISTORIES},
        "exact": {"values": {k: ([x.hex() for x in v] if isinstance(v, list) else v.hex())
                             for k, v in values.items()},
                  "sha": {h: _sha(getattr(res, h)) for h in HISTORIES}},
    }


def compute() -> dict:
    out = {}
    for name, (case, ratio) in cases().items():
        for scheme in SCHEMES:
            res = ms.simulate(case, speed_ratio=ratio, coupling=scheme)
            out[f"{name}/{scheme}"] = record(res)
    return out


def _close(a: float, b: float, scale: float) -> bool:
    return abs(a - b) <= RTOL * max(abs(scale), abs(a), abs(b))


def diff_close(old: dict, new: dict) -> list[str]:
    """Differences of two records beyond the "close" level (module docstring)."""
    lines = [f"{c}: {old[c]} -> {new[c]}" for c in COUNTERS if old[c] != new[c]]
    for k, a in old["values"].items():
        b = new["values"][k]
        a_l, b_l = (a, b) if isinstance(a, list) else ([a], [b])
        if len(a_l) != len(b_l) or not all(
                _close(x, y, x) for x, y in zip(a_l, b_l, strict=True)):
            lines.append(f"{k}: {a} -> {b}")
    for h, fa in old["histories"].items():
        fb = new["histories"][h]
        if fa["shape"] != fb["shape"]:
            lines.append(f"{h}: shape {fa['shape']} -> {fb['shape']}")
            continue
        scale = fa["max_abs"]
        for key in ("max_abs", "rms"):
            if not _close(fa[key], fb[key], scale):
                lines.append(f"{h}: {key} {fa[key]!r} -> {fb[key]!r}")
        bad = [i for i, (x, y) in enumerate(zip(fa["samples"], fb["samples"], strict=True))
               if not _close(x, y, scale)]
        if bad:
            i = bad[0]
            lines.append(f"{h}: {len(bad)} of {len(fa['samples'])} samples beyond rtol "
                         f"{RTOL:g} (first: #{i} {fa['samples'][i]!r} -> {fb['samples'][i]!r})")
    return lines


def diff_exact(old: dict, new: dict) -> list[str]:
    """Differences of two records at the "identical" level: counters and every bit."""
    lines = [f"{c}: {old[c]} -> {new[c]}" for c in COUNTERS if old[c] != new[c]]
    for part in ("values", "sha"):
        for k, a in old["exact"][part].items():
            if a != new["exact"][part][k]:
                lines.append(f"{k}: {a} -> {new['exact'][part][k]}")
    return lines


def diff(old: dict, new: dict, exact: bool = False) -> list[str]:
    """Lines describing every difference between two golden tables (of runs keyed by name)."""
    one = diff_exact if exact else diff_close
    lines = []
    for key in sorted(set(old) | set(new)):
        if key not in old or key not in new:
            lines.append(f"{key}: only in {'new' if key in new else 'old'}")
            continue
        lines += [f"{key}: {ln}" for ln in one(old[key], new[key])]
    return lines


def load() -> tuple[dict, dict]:
    """(the pinning machine's fingerprint, the pinned runs) of ``golden.json``."""
    doc = json.loads(GOLDEN.read_text())
    return doc["machine"], doc["runs"]


def main(argv: list[str]) -> int:
    new = compute()
    old = load()[1] if GOLDEN.exists() else {}
    lines = diff(old, new)
    print("\n".join(lines) if lines else f"golden: no differences beyond rtol {RTOL:g}")
    if "--write" in argv:
        doc = {"machine": machine(), "runs": new}
        GOLDEN.write_text(json.dumps(doc, indent=1, sort_keys=True) + "\n")
        print(f"wrote {GOLDEN}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
