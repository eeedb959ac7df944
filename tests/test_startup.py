"""Start-up: what `import maglevsim` and `maglevsim --help` import, the lazy names, where
numba's cache lives, Ctrl-C while the CLI imports. No wall-clock times (bench/cli.py has them)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

import maglevsim as ms

SRC = Path(ms.__file__).resolve().parents[1]
HEAVY = ("numba", "scipy", "xarray", "matplotlib", "pydantic", "h5netcdf", "rich",
         "maglevsim.solver.rk4", "maglevsim.config.case")


def _python(code: str, **env: str) -> subprocess.CompletedProcess:
    e = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR",
                                                          "MAGLEVSIM_CACHE_DIR")}
    e.update(PYTHONPATH=str(SRC), **env)
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=e,
                          timeout=120)


def _imported(code: str) -> list[str]:
    probe = (f"import sys\n{code}\n"
             f"print('imported:' + ','.join(m for m in {HEAVY!r} if m in sys.modules), "
             "file=sys.stderr)")
    out = _python(probe)
    last = [ln for ln in out.stderr.splitlines() if ln.startswith("imported:")]
    assert last, out.stdout + out.stderr
    return [m for m in last[-1].removeprefix("imported:").split(",") if m]


def test_import_maglevsim_imports_nothing_heavy():
    assert _imported("import maglevsim") == []
    assert _imported("import maglevsim as ms; ms.presets.cai_chen(); ms.Case; ms.__version__"
                     ) == []


@pytest.mark.parametrize("argv", [["--help"], ["run", "--help"], ["sweep", "--help"],
                                  ["plot", "--help"], ["reproduce", "--help"],
                                  ["example", "--help"], ["--version"]])
def test_help_imports_nothing_heavy(argv):
    code = (f"import sys; sys.argv = ['maglevsim'] + {argv!r}\n"
            "from maglevsim.cli import main\n"
            "try:\n    main()\nexcept SystemExit as exc:\n    assert exc.code in (0, None), exc")
    assert _imported(code) == []


def test_every_documented_name_resolves():
    for name in ms.__all__:
        assert getattr(ms, name) is not None, name
    assert callable(ms.simulate) and callable(ms.sweep)
    assert ms.solver.run_steady.__module__ == "maglevsim.solver.steady"
    assert set(ms.__all__) <= set(dir(ms))
    with pytest.raises(AttributeError):
        ms.no_such_name  # noqa: B018


def test_submodule_import_does_not_shadow_the_functions():
    code = ("import maglevsim as ms, maglevsim.simulate, maglevsim.sweep, types\n"
            "from maglevsim import simulate, sweep\n"
            "assert not isinstance(ms.simulate, types.ModuleType)\n"
            "assert not isinstance(ms.sweep, types.ModuleType)\n"
            "assert simulate is sys.modules['maglevsim.runs.steady'].simulate\n"
            "assert sweep is sys.modules['maglevsim.batch.sweep'].sweep")
    out = _python("import sys\n" + code)
    assert out.returncode == 0, out.stderr


# ---------------------------------------------------------------------------------- cache
_WHERE = ("import json, os, numba\n"
          "from maglevsim.solver import _cache\n"
          "print(json.dumps([str(_cache.cache_dir()), os.environ['NUMBA_CACHE_DIR'], "
          "numba.config.CACHE_DIR]))")


def test_cache_directory_default_is_the_user_cache(tmp_path):
    out = _python(_WHERE, XDG_CACHE_HOME=str(tmp_path))
    assert out.returncode == 0, out.stderr
    where = json.loads(out.stdout)
    assert where == [str(tmp_path / "maglevsim" / "numba")] * 3


def test_cache_directory_follows_maglevsim_cache_dir(tmp_path):
    out = _python(_WHERE, MAGLEVSIM_CACHE_DIR=str(tmp_path / "mine"))
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout) == [str(tmp_path / "mine" / "numba")] * 3


def test_explicit_numba_cache_dir_wins(tmp_path):
    out = _python(_WHERE, MAGLEVSIM_CACHE_DIR=str(tmp_path / "mine"),
                  NUMBA_CACHE_DIR=str(tmp_path / "numba"))
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout) == [str(tmp_path / "numba")] * 3


def test_cache_directory_set_even_if_numba_was_imported_first(tmp_path):
    out = _python("import numba\n" + _WHERE, MAGLEVSIM_CACHE_DIR=str(tmp_path))
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout) == [str(tmp_path / "numba")] * 3


def test_cold_cache_is_detected(tmp_path):
    out = _python("from maglevsim.solver import _cache; print(_cache.kernels_cached())",
                  MAGLEVSIM_CACHE_DIR=str(tmp_path))
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "False"


def test_compile_notice_is_one_line_on_a_cold_cache(monkeypatch, capsys):
    from maglevsim.cli import common
    from maglevsim.solver import _cache

    monkeypatch.setattr(_cache, "kernels_cached", lambda: False)
    common.compile_notice()
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("note: compiling the solver kernels")
    assert str(_cache.cache_dir()) in err
    monkeypatch.setattr(_cache, "kernels_cached", lambda: True)
    common.compile_notice()
    assert capsys.readouterr().err == ""


# ---------------------------------------------------------------------------------- Ctrl-C
#: a real SIGINT while the given module is being imported (deterministic: from an import hook,
#: directed at the importing thread itself, so that it is delivered before pthread_kill returns
#: and its KeyboardInterrupt is raised inside the hook, however loaded the machine; a
#: process-directed os.kill may land on another thread and be handled only later)
_INTERRUPT = """
import signal, sys, threading, time
class Hook:
    def find_spec(self, name, path=None, target=None):
        if name == {module!r}:
            signal.pthread_kill(threading.get_ident(), signal.SIGINT)
            end = time.monotonic() + 60
            while time.monotonic() < end:  # not reached: the KeyboardInterrupt is raised above
                time.sleep(0.01)
            sys.exit("the SIGINT was not delivered")
        return None
sys.meta_path.insert(0, Hook())
sys.argv = ["maglevsim"] + {argv!r}
from maglevsim.cli import main
main()
"""


@pytest.mark.parametrize("module,argv", [
    ("click", ["--help"]),                              # the CLI's own imports
    ("maglevsim.cli.common", ["run", "--help"]),
    ("maglevsim.runs.steady", ["run", "--preset", "cai-chen", "--speed", "100"]),  # a command's
])
def test_ctrl_c_while_importing_is_one_line_and_exit_130(module, argv):
    out = _python(_INTERRUPT.format(module=module, argv=argv))
    assert out.returncode == 130, out.stderr
    assert out.stderr == "error: interrupted\n"
    assert signal.SIGINT == 2  # 130 = 128 + SIGINT


def test_cli_figure_names_are_the_library_s():
    from maglevsim.cli import reproduce as cli_reproduce
    from maglevsim.paper import reproduce

    assert cli_reproduce.FIGURES == reproduce.FIGURES
