"""Helpers shared by the benchmark scripts of ``bench/`` (machine line, timing, tables, fits).

Imported as ``_common`` by the scripts, which are run as ``python bench/X.py`` (so ``bench/``
is first on ``sys.path``).
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import platform
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

import numba
import numpy as np

import maglevsim

HERE = Path(__file__).resolve().parent
SOLVER = Path(maglevsim.__file__).resolve().parent / "solver"


# ---------------------------------------------------------------------------------- machine
def machine_info() -> list[str]:
    """CPU model, cores and versions, one item per line (the style of ``bench/core.py``)."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.lower().startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        usable = os.cpu_count()
    try:
        load = "    load average: " + " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:  # pragma: no cover
        load = ""
    return [
        f"CPU      : {cpu}",
        f"cores    : {os.cpu_count()} logical ({usable} usable by this process){load}",
        f"platform : {platform.platform()}",
        f"python   : {platform.python_version()} ({platform.python_implementation()})",
        f"numpy    : {np.__version__}    numba: {numba.__version__}    "
        f"maglevsim: {getattr(maglevsim, '__version__', '?')}",
        f"numba    : NUMBA_DISABLE_JIT={os.environ.get('NUMBA_DISABLE_JIT', '0')}",
    ]


def print_banner(title: str, quick: bool) -> None:
    """Title line (``--quick`` marked) and the machine lines."""
    print(title + (" (--quick smoke test)" if quick else ""))
    for line in machine_info():
        print("  " + line)
    print()


def kernels_fingerprint() -> str:
    """Hash of the solver's sources: numba recompiles (and timings include it) when they change."""
    h = hashlib.sha256()
    try:
        for p in sorted(SOLVER.glob("*.py")):
            h.update(p.read_bytes())
    except OSError:  # pragma: no cover
        return "?"
    return h.hexdigest()[:12]


def warn_if_kernels_changed(before: str) -> None:
    """Warn on stderr when the solver's sources changed during the benchmark."""
    after = kernels_fingerprint()
    if after != before:
        print(f"WARNING: src/maglevsim/solver/*.py changed during the run ({before} -> "
              f"{after}): some timings may include a numba recompilation", file=sys.stderr)


# ---------------------------------------------------------------------------------- timing
def warm_up(couplings: Sequence[str] = ("coupled",)) -> None:
    """Compile (or load from numba's cache) everything :func:`maglevsim.simulate` runs."""
    case = maglevsim.presets.cai_chen(n_cars=2, n_magnets=2, n_modes=2)
    case = case.with_solver(max_units=3)
    for coupling in couplings:
        maglevsim.simulate(case, speed=100.0, coupling=coupling)
        maglevsim.simulate(case.with_solver(accelerate=False, max_units=3), speed=100.0,
                           coupling=coupling)


def best_of(fn: Callable[[], Any], repeat: int = 3, budget: float = 5.0) -> tuple[float, Any]:
    """Best wall time of ``fn()`` over up to ``repeat`` calls (at least one), stopping early
    once the calls so far took more than ``budget`` seconds; returns (seconds, last value)."""
    best = np.inf
    spent = 0.0
    out = None
    for _ in range(max(1, repeat)):
        t = time.perf_counter()
        out = fn()
        dt = time.perf_counter() - t
        best = min(best, dt)
        spent += dt
        if spent > budget:
            break
    return best, out


class Stopwatch:
    """Accumulates seconds spent in wrapped callables (see :func:`instrument`)."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}

    def wrap(self, name: str, fn: Callable) -> Callable:
        def timed(*args, **kwargs):
            t = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                self.seconds[name] = self.seconds.get(name, 0.0) + time.perf_counter() - t

        return timed


@contextlib.contextmanager
def instrument() -> Iterator[Stopwatch]:
    """Time the parts of :func:`maglevsim.simulate` (patched in this process, restored on exit).

    ``"setup"``: building the :class:`maglevsim.solver.System` and choosing the step
    (:func:`maglevsim.solver.choose_step`, eigenvalues of the frozen system); ``"kernel"``:
    :func:`maglevsim.solver.steady.advance_chunk` (the compiled kernel plus the allocation of
    one unit's history buffers); ``"driver"``: the whole of :func:`maglevsim.solver.run_steady`
    (kernel included). The rest of ``simulate`` is the assembly of the :class:`maglevsim.Result`.
    """
    steady_mod = sys.modules["maglevsim.solver.steady"]
    simulate_mod = sys.modules["maglevsim.runs.steady"]
    watch = Stopwatch()
    saved = (steady_mod.advance_chunk, simulate_mod.run_steady, simulate_mod.choose_step,
             simulate_mod.System)
    steady_mod.advance_chunk = watch.wrap("kernel", saved[0])
    simulate_mod.run_steady = watch.wrap("driver", saved[1])
    simulate_mod.choose_step = watch.wrap("setup", saved[2])
    simulate_mod.System = watch.wrap("setup", saved[3])
    try:
        yield watch
    finally:
        (steady_mod.advance_chunk, simulate_mod.run_steady, simulate_mod.choose_step,
         simulate_mod.System) = saved


# ---------------------------------------------------------------------------------- fits
def fit_exponent(sizes: Sequence[float], values: Sequence[float]) -> float:
    """Least-squares slope p of ``log(value) = p log(size) + c``."""
    x = np.log(np.asarray(sizes, dtype=float))
    y = np.log(np.asarray(values, dtype=float))
    return float(np.polyfit(x, y, 1)[0])


def verdict(ok: bool) -> str:
    return "met" if ok else "NOT met"


# ---------------------------------------------------------------------------------- tables
def print_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> None:
    """Plain-text table: first column left-aligned, the others right-aligned."""
    cells = [list(header)] + [[str(c) for c in r] for r in rows]
    widths = [max(len(c[i]) for c in cells) for i in range(len(header))]
    line = "  ".join("-" * w for w in widths)
    for i, c in enumerate(cells):
        print("  ".join(x.rjust(w) if j else x.ljust(w)
                        for j, (x, w) in enumerate(zip(c, widths, strict=True))).rstrip())
        if i == 0:
            print(line)
    print(line)


def fmt_list(values: Sequence[float], spec: str = ".3g") -> str:
    return " ".join(format(v, spec) for v in values)


def state_vars(result: maglevsim.Result) -> int:
    """State variables of a run: ``2 (n_vehicle_dof + n_slots n_modes)``."""
    nv = len(result.dof_labels)
    return 2 * (nv + int(result.n_slots) * result.case.guideway.n_modes)
