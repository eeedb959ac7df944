"""numba's on-disk cache never serves a stale kernel; the interpreted path gives the same bits.

Both run in subprocesses (a fresh interpreter each, as a user's next command would be).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import maglevsim

SRC = Path(maglevsim.__file__).resolve().parent

# a short run straight through the kernel: its final state (exact, as float.hex) and the
# cache counters of rk4.advance
PROBE = r"""
import json, numpy as np, maglevsim as ms
from maglevsim.solver import System, advance_chunk, choose_step, rk4, slots_needed
case = ms.presets.cai_chen_corrected(n_cars=2, n_magnets=2, n_modes=3)
system = System(case.vehicle, case.guideway, slots_needed(case.vehicle, case.guideway))
step = choose_step(system, 100.0)
y = case.vehicle.static_equilibrium(); yd = np.zeros_like(y)
q = np.zeros((system.n_slots, 3)); qd = np.zeros_like(q)
out = {}
for scheme in ("coupled", "iterated"):
    advance_chunk(system, scheme, N_STEPS, step.dt, 0.0, 100.0, y, yd, q, qd, kernel="scalar")
    out[scheme] = [float(v).hex() for v in np.concatenate([y, yd, q.ravel(), qd.ravel()])]
st = getattr(rk4.advance, "stats", None)
out["hits"] = sum(st.cache_hits.values()) if st is not None else -1
out["misses"] = sum(st.cache_misses.values()) if st is not None else -1
print(json.dumps(out))
"""


def _run(pkg_parent: Path, cache: Path, n_steps: int, **env) -> dict:
    e = dict(os.environ, PYTHONPATH=str(pkg_parent), NUMBA_CACHE_DIR=str(cache), **env)
    proc = subprocess.run([sys.executable, "-c", PROBE.replace("N_STEPS", str(n_steps))],
                          capture_output=True, text=True, env=e, timeout=600, cwd=pkg_parent)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1])


def test_edit_to_any_kernel_module_invalidates_the_cache(tmp_path):
    # a copy of the package, its own cache directory
    pkg = tmp_path / "src"
    shutil.copytree(SRC, pkg / "maglevsim", ignore=shutil.ignore_patterns("__pycache__"))
    cache = tmp_path / "cache"
    first = _run(pkg, cache, 40)
    assert first["misses"] > 0 and first["hits"] == 0      # compiled and stored
    again = _run(pkg, cache, 40)
    assert again["hits"] > 0 and again["misses"] == 0      # served from the cache
    assert again["coupled"] == first["coupled"]
    # edit hooks.py only (inlined into rk4.advance; rk4.py itself is untouched): the speed
    # of the constant-speed motion, used by the convective term, doubled
    hooks = pkg / "maglevsim" / "solver" / "hooks.py"
    text = hooks.read_text()
    old = "    if kind == 0:\n        return v0\n"
    assert old in text
    hooks.write_text(text.replace(old, "    if kind == 0:\n        return 2.0 * v0\n"))
    edited = _run(pkg, cache, 40)
    assert edited["hits"] == 0 and edited["misses"] > 0    # recompiled, not served stale
    assert edited["coupled"] != first["coupled"]           # and the edit took effect


def test_disable_jit_gives_the_same_bits(tmp_path):
    # the interpreted kernel (NUMBA_DISABLE_JIT=1) and the compiled one agree bit for bit
    parent = SRC.parent
    jit = _run(parent, tmp_path / "c1", 12)
    nojit = _run(parent, tmp_path / "c2", 12, NUMBA_DISABLE_JIT="1")
    assert nojit["coupled"] == jit["coupled"]
    assert nojit["iterated"] == jit["iterated"]
