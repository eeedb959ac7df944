"""Compile the solver kernels once, before pytest-xdist starts its workers (``conftest.py``).

numba writes a cache entry as an index plus a data file, each replaced atomically, but two
processes that compile *different* signatures of one function at the same moment can both pick
the data file number 1, and the index of one can then name the other's code
(``numba.core.caching.IndexDataCacheFile.save``). On a cold cache the controller therefore
compiles the kernels the suite uses (every run kind of the shipped cases, both cores, the four
coupling schemes) in this one process; the workers then only read the cache. A warm cache is
left alone. ``python tests/warm_kernels.py`` does it by hand.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import warnings
from pathlib import Path

DATA = Path(__file__).resolve().parents[1] / "src" / "maglevsim" / "data" / "cases"
#: the shipped cases, each run once through the command line (its run kind's kernels)
CLI_RUNS = (("default.toml", "--speed", "100"), ("viaduct.toml",), ("rough.toml", "--speed",
                                                                     "100"),
            ("ems-two-point.toml",), ("modal-data.toml", "--speed", "100"))


def main() -> int:
    import maglevsim as ms

    warnings.simplefilter("ignore")
    for kernel in ("scalar", "vector"):
        case = ms.presets.cai_chen_corrected(n_cars=2, n_magnets=2, n_modes=3)
        case = case.with_solver(kernel=kernel)
        for scheme in ("coupled", "uncoupled", "staggered", "iterated"):
            ms.simulate(case, speed_ratio=0.4, coupling=scheme)
    with tempfile.TemporaryDirectory() as tmp:
        for args in CLI_RUNS:
            cmd = [sys.executable, "-m", "maglevsim", "run", str(DATA / args[0]), *args[1:],
                   "--json"]
            # a run kind that refuses these arguments still compiled nothing wrong: the suite
            # compiles what is left itself
            subprocess.run(cmd, cwd=tmp, capture_output=True, timeout=900)
    return 0


if __name__ == "__main__":
    sys.exit(main())
