"""Golden regression: 6 cases x 4 schemes on both compiled cores, at two levels of equality.

* **identical, same machine, same run**: the scalar core and the 4-wide vector kernel agree bit
  for bit on every history and value (both computed here, now).
* **close to the pinned file** (``tests/golden/golden.json``, from any machine): counters
  exactly, values and history fingerprints within ``golden.RTOL`` = 1e-9 relative to the
  history's scale (why 1e-9: the docstring of ``tests/golden/cases.py``, 15x the spread measured
  between an Intel Xeon and an AMD EPYC with AVX-512).
* **identical to the pinned file**: opt in with ``MAGLEVSIM_GOLDEN_EXACT=1``; checked only where
  this machine's fingerprint (``golden.machine()``) is the pinning machine's, skipped with the
  reason elsewhere.

Regenerate with ``python tests/golden/cases.py --write`` (prints the differences) only when a
change of the numbers is intended and explained in the commit message.
"""

from __future__ import annotations

import functools
import importlib.util
import os
from pathlib import Path

import numpy as np
import pytest

_spec = importlib.util.spec_from_file_location(
    "golden_cases", Path(__file__).parent / "golden" / "cases.py")
golden = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(golden)

PINNING_MACHINE, PINNED = golden.load()
CASES = golden.cases()
EXACT = os.environ.get("MAGLEVSIM_GOLDEN_EXACT", "") not in ("", "0")


@functools.cache
def runs(name: str, kernel: str) -> dict:
    """scheme -> Result of the golden case ``name`` on ``kernel`` (computed once per session)."""
    import maglevsim as ms

    case, ratio = CASES[name]
    case = case.with_solver(kernel=kernel)
    return {s: ms.simulate(case, speed_ratio=ratio, coupling=s) for s in golden.SCHEMES}


def records(name: str) -> dict:
    return {f"{name}/{s}": golden.record(r) for s, r in runs(name, "scalar").items()}


@pytest.mark.filterwarnings("ignore::maglevsim.model.plausibility.PlausibilityWarning")
@pytest.mark.parametrize("name", sorted(CASES))
def test_scalar_and_vector_kernels_identical(name):
    # same machine, same run: the two compiled cores agree bit for bit, every scheme
    scalar, vector = runs(name, "scalar"), runs(name, "vector")
    for scheme in golden.SCHEMES:
        a, b = scalar[scheme], vector[scheme]
        for h in (*golden.HISTORIES, "max_deflection", "time"):
            assert np.array_equal(getattr(a, h), getattr(b, h)), (scheme, h)
        assert golden.diff_exact(golden.record(a), golden.record(b)) == [], scheme


@pytest.mark.filterwarnings("ignore::maglevsim.model.plausibility.PlausibilityWarning")
@pytest.mark.parametrize("name", sorted(CASES))
def test_golden_close(name):
    old = {k: v for k, v in PINNED.items() if k.startswith(name + "/")}
    assert len(old) == len(golden.SCHEMES)
    assert golden.diff(old, records(name)) == []


@pytest.mark.filterwarnings("ignore::maglevsim.model.plausibility.PlausibilityWarning")
@pytest.mark.parametrize("name", sorted(CASES))
def test_golden_identical_on_the_pinning_machine(name):
    if not EXACT:
        pytest.skip("exact golden bits are opt-in: MAGLEVSIM_GOLDEN_EXACT=1")
    here = golden.machine()
    if here != PINNING_MACHINE:
        differ = sorted(k for k in here if here[k] != PINNING_MACHINE.get(k))
        pytest.skip(f"not the pinning machine (differs in {', '.join(differ)}): bits may move")
    old = {k: v for k, v in PINNED.items() if k.startswith(name + "/")}
    assert golden.diff(old, records(name), exact=True) == []


def test_the_close_level_catches_a_change_the_size_of_a_physics_edit():
    # counter-experiment: a 1e-8 relative change of one sample and of a peak is caught, a
    # change of 1e-12 (the cross-CPU spread's order) is not
    name = sorted(PINNED)[0]
    rec = PINNED[name]
    for factor, caught in ((1 + 1e-8, True), (1 + 1e-12, False)):
        new = {**rec, "values": {**rec["values"], "car_accel_max":
                                 rec["values"]["car_accel_max"] * factor}}
        assert bool(golden.diff_close(rec, new)) is caught
        h = dict(rec["histories"]["displacement"])
        peak = h["max_abs"]
        h["samples"] = [h["samples"][0] + (factor - 1) * peak, *h["samples"][1:]]
        new = {**rec, "histories": {**rec["histories"], "displacement": h}}
        assert bool(golden.diff_close(rec, new)) is caught
    assert golden.diff_close(rec, {**rec, "rhs_evals": rec["rhs_evals"] + 1})
