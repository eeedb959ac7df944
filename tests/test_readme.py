"""The README is a tested document: every code block runs as written, in order.

* ```python blocks: joined in order into one script, run as ``python readme.py`` (so the
  sweep block's own ``if __name__ == "__main__":`` guard is what lets its workers start);
* ```bash blocks: each run with bash (``set -e``) in the same temporary directory, with the
  ``maglevsim`` of this interpreter's environment first on PATH;
* a block preceded by ``<!-- not run by tests: REASON -->`` is skipped (the reason is
  required and checked here); every other block must run.

Also: ``sweep(workers > 1)`` from an unguarded script ends in one clear error.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"
_BLOCK = re.compile(r"(?:<!--\s*not run by tests:(?P<why>.*?)-->\s*\n)?```(?P<lang>\w*)\n"
                    r"(?P<body>.*?)```", re.S)


def blocks() -> list[tuple[str, str, str | None]]:
    """(language, body, reason it is not run or None) of every fenced block, in order."""
    return [(m["lang"], m["body"], None if m["why"] is None else m["why"].strip())
            for m in _BLOCK.finditer(README.read_text(encoding="utf-8"))]


def _env(tmp_path: Path) -> dict[str, str]:
    env = dict(os.environ, MPLBACKEND="Agg")
    src = str(Path(__file__).resolve().parents[1] / "src")
    env["PYTHONPATH"] = os.pathsep.join(p for p in (src, env.get("PYTHONPATH")) if p)
    bindir = Path(sys.executable).parent
    if not (bindir / "maglevsim").exists():  # no console script beside python: a shim
        shim = tmp_path / "_bin"
        shim.mkdir()
        (shim / "maglevsim").write_text(f'#!/bin/sh\nexec "{sys.executable}" -m maglevsim "$@"\n')
        (shim / "maglevsim").chmod(0o755)
        bindir = shim
    env["PATH"] = os.pathsep.join([str(bindir), env.get("PATH", "")])
    return env


def test_every_block_is_known():
    found = blocks()
    assert [lang for lang, _, _ in found if lang not in ("python", "bash")] == []
    assert sum(lang == "python" and why is None for lang, _, why in found) >= 2
    assert sum(lang == "bash" and why is None for lang, _, why in found) >= 1
    for lang, body, why in found:
        assert why is None or why, f"empty 'not run by tests' reason before:\n{body}"
        if lang == "bash" and why is None:
            assert not re.search(r"^\s*(make|maglevsim reproduce)\b", body, re.M), body


@pytest.mark.slow  # 60-85 s: `make test-slow` (and CI) runs it
def test_readme_blocks_run_in_order(tmp_path):
    """Python blocks as one script first (the API, then the sweep), then the shell blocks."""
    env = _env(tmp_path)
    assert shutil.which("maglevsim", path=env["PATH"])
    python = [body for lang, body, why in blocks() if lang == "python" and why is None]
    (tmp_path / "readme.py").write_text("\n".join(python))
    proc = subprocess.run([sys.executable, "readme.py"], capture_output=True, text=True,
                          cwd=tmp_path, env=env, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert (tmp_path / "sweep.nc").exists()

    for lang, body, why in blocks():
        if lang != "bash" or why is not None:
            continue
        proc = subprocess.run(["bash", "-e", "-o", "pipefail", "-c", body], capture_output=True,
                              text=True, cwd=tmp_path, env=env, timeout=600)
        assert proc.returncode == 0, f"{body}\n{proc.stdout[-2000:]}\n{proc.stderr[-3000:]}"
    for made in ("case.toml", "sweep.nc", "y.png", "car.png", "out"):
        assert (tmp_path / made).exists(), made


def test_unguarded_sweep_script_is_one_clear_error(tmp_path):
    script = tmp_path / "unguarded.py"
    script.write_text(textwrap.dedent("""\
        import maglevsim as ms

        case = ms.presets.cai_chen(n_modes=3)
        ms.sweep(case, speed_ratio=[0.3, 0.5], coupling="uncoupled", workers=2)
        print("finished")
    """))
    proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                          cwd=tmp_path, env=_env(tmp_path), timeout=300)
    out = proc.stdout + proc.stderr
    assert proc.returncode != 0 and "finished" not in out
    assert "BrokenProcessPool" not in out and out.count("Traceback") <= 1
    errors = [ln for ln in out.splitlines() if ln.startswith("maglevsim.errors.ParameterError")]
    assert len(errors) == 1, out
    assert "workers=2" in errors[0] and 'if __name__ == "__main__":' in errors[0]


@pytest.mark.parametrize("where", ["function", "guard"])
def test_guarded_sweep_script_runs(tmp_path, where):
    call = 'ms.sweep(ms.presets.cai_chen(n_modes=3), speed_ratio=[0.3, 0.5], workers=2, ' \
           'coupling="uncoupled")'
    body = {"function": f"def main():\n    {call}\n\nif __name__ == '__main__':\n    main()\n",
            "guard": f"if __name__ == '__main__':\n    {call}\n"}[where]
    (tmp_path / "guarded.py").write_text("import maglevsim as ms\n\n" + body)
    proc = subprocess.run([sys.executable, "guarded.py"], capture_output=True, text=True,
                          cwd=tmp_path, env=_env(tmp_path), timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
