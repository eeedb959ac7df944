"""Golden regression: pinned results of 6 cases x 4 schemes, bit for bit, on both compiled
cores (the scalar core and the 4-wide vector kernel).

Regenerate with ``python tests/golden/cases.py --write`` (prints the diff) only when a change
of the numbers is intended and explained in the commit message.
"""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

_spec = importlib.util.spec_from_file_location(
    "golden_cases", Path(__file__).parent / "golden" / "cases.py")
golden = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(golden)

PINNED = json.loads(golden.GOLDEN.read_text())
CASES = golden.cases()


@pytest.mark.parametrize("kernel", ["scalar", "vector"])
@pytest.mark.parametrize("name", sorted(CASES))
def test_golden_bit_for_bit(name, kernel):
    # both compiled cores reproduce the pinned bits (so they agree with each other bit for bit)
    import maglevsim as ms

    case, ratio = CASES[name]
    case = case.with_solver(kernel=kernel)
    new = {}
    for scheme in golden.SCHEMES:
        new[f"{name}/{scheme}"] = golden.record(ms.simulate(case, speed_ratio=ratio,
                                                            coupling=scheme))
    old = {k: v for k, v in PINNED.items() if k.startswith(name + "/")}
    assert golden.diff(old, new) == []
