"""Interrupts and the environment (issue 8, section 4), each in its own process.

Ctrl-C during a sweep with workers (at start-up, while points run, from the Python API), the
sweeping process killed, write errors on standard output and on output files, deeply nested
case files. A Ctrl-C at a terminal reaches the whole foreground process group, so the tests
start each command in a session of its own and signal the group (or the main process only).
"""

from __future__ import annotations

import glob
import os
import resource
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

psutil = pytest.importorskip("psutil")

SRC = str(Path(__file__).resolve().parents[1] / "src")
ENV = {**os.environ, "PYTHONPATH": os.pathsep.join([SRC, os.environ.get("PYTHONPATH", "")])}

#: a small case: its points are quick; the tests that need a point still running when the
#: signal arrives hold it (HOLD_SITE below), so that nothing here depends on the machine's speed
SLOW_CASE = 'preset = "cai-chen"\n[guideway]\nn_modes = 2\n'
SPEEDS = "20:35:4"
N_SPEEDS = 4
#: the point that is never held (the first of SPEEDS): it finishes, the others wait
FREE_SPEED = 20.0

#: ``sitecustomize`` for the commands under test (and their spawned workers, which inherit
#: PYTHONPATH and the environment): the sweep's work function waits, before a point at any
#: speed but MAGLEVSIM_TEST_FREE_SPEED, until the file MAGLEVSIM_TEST_HOLD exists. A held
#: point cannot finish before the test signals, however fast or loaded the machine: by
#: construction, not by timing. (The wrapper keeps the function's module and name, so it
#: pickles to the worker by reference as the original does.)
HOLD_SITE = """
import functools, importlib.util, os, sys, time
HOLD = os.environ.get("MAGLEVSIM_TEST_HOLD")
TARGET, FUNC = "maglevsim.batch.points", "_run_point"

class _HoldFinder:
    def find_spec(self, name, path=None, target=None):
        if name != TARGET:
            return None
        sys.meta_path.remove(self)
        spec = importlib.util.find_spec(name)
        run_module = spec.loader.exec_module

        def exec_module(module):
            run_module(module)
            work = getattr(module, FUNC)

            @functools.wraps(work)
            def held(payload):
                free = float(os.environ.get("MAGLEVSIM_TEST_FREE_SPEED", "nan"))
                end = time.monotonic() + 600  # a guard: never outlive a forgotten test
                while payload[2] != free and not os.path.exists(HOLD) and time.monotonic() < end:
                    time.sleep(0.01)
                return work(payload)

            setattr(module, FUNC, held)
        spec.loader.exec_module = exec_module
        return spec

if HOLD:
    sys.meta_path.insert(0, _HoldFinder())
"""


@pytest.fixture
def held(tmp_path) -> Path:
    """Hold every point but the one at FREE_SPEED (HOLD_SITE); create the returned file to
    release them."""
    site = tmp_path / "site"
    site.mkdir()
    (site / "sitecustomize.py").write_text(HOLD_SITE)
    release = tmp_path / "release"
    ENV_HELD.clear()
    ENV_HELD.update(ENV, MAGLEVSIM_TEST_HOLD=str(release),
                    MAGLEVSIM_TEST_FREE_SPEED=repr(FREE_SPEED),
                    PYTHONPATH=os.pathsep.join([str(site), ENV["PYTHONPATH"]]))
    return release


#: the environment of held commands (filled by the ``held`` fixture)
ENV_HELD: dict[str, str] = {}


def maglevsim(*args: str, env: dict | None = None, **kw) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "maglevsim", *args], env=env or ENV,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, **kw)


def descendants(pid: int) -> list:
    try:
        return psutil.Process(pid).children(recursive=True)
    except psutil.NoSuchProcess:
        return []


def workers_of(pid: int) -> list:
    """The pool's workers among the descendants (not multiprocessing's resource tracker)."""
    out = []
    for p in descendants(pid):
        try:
            if "spawn_main" in " ".join(p.cmdline()):
                out.append(p)
        except psutil.Error:
            pass
    return out


def wait_until(predicate, timeout: float, step: float = 0.02) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(step)
    return predicate()


#: seconds the workers get to be gone after the signal: a hang guard, not a speed target
#: (bench/interrupt.py measures how fast; spawned workers still importing numpy and numba on a
#: loaded machine take seconds to reach the point where they can exit)
GONE_GUARD = 20.0


def assert_gone(procs: list, timeout: float) -> None:
    _, alive = psutil.wait_procs(procs, timeout=timeout)
    alive = [p for p in alive if p.status() != psutil.STATUS_ZOMBIE]
    for p in alive:  # do not leave them behind for the other tests
        p.kill()
    assert not alive, f"still running {timeout} s later: {[p.pid for p in alive]}"


def one_error_line(err: str) -> str:
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    assert "Traceback" not in err and "Exception ignored" not in err
    return lines[0]


# ---------------------------------------------------------------------------------- Ctrl-C
@pytest.fixture
def slow_case(tmp_path) -> Path:
    path = tmp_path / "slow.toml"
    path.write_text(SLOW_CASE)
    return path


def sweep_args(case: Path, tmp_path: Path) -> list[str]:
    return [str(case), "--speed", SPEEDS, "--workers", "2", "--checkpoint",
            str(tmp_path / "ckpt"), "--out", str(tmp_path / "s.nc")]


def interrupt(proc: subprocess.Popen, whom: str) -> tuple[float, list]:
    """SIGINT to the process group (Ctrl-C) or the main process; (seconds to exit, workers)."""
    workers = descendants(proc.pid)
    t0 = time.monotonic()
    if whom == "group":
        os.killpg(proc.pid, signal.SIGINT)
    else:
        os.kill(proc.pid, signal.SIGINT)
    try:
        proc.wait(timeout=20)
    finally:
        if proc.poll() is None:  # pragma: no cover - a failure: do not leave it running
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    return time.monotonic() - t0, workers


@pytest.mark.parametrize("whom", ["group", "main"])
def test_ctrl_c_while_points_run(slow_case, tmp_path, whom, held):
    ckpt = tmp_path / "ckpt"
    proc = maglevsim("sweep", *sweep_args(slow_case, tmp_path), env=ENV_HELD)
    assert wait_until(lambda: glob.glob(str(ckpt / "point-*.json")), 60), proc.communicate()
    before = {p: os.stat(p).st_mtime_ns for p in glob.glob(str(ckpt / "point-*.json"))}
    _, workers = interrupt(proc, whom)
    err = proc.stderr.read()
    assert proc.returncode == 130, err
    # (how fast: bench/interrupt.py measures it against the 2 s target; tests assert no
    # wall-clock time, only that it exits at all, within interrupt()'s 20 s hang guard)
    line = one_error_line(err)
    assert line.startswith("error: interrupted") and str(ckpt) in line
    assert workers and len(before) < N_SPEEDS
    assert_gone(workers, GONE_GUARD)
    after = {p: os.stat(p).st_mtime_ns for p in glob.glob(str(ckpt / "point-*.json"))}
    assert before.items() <= after.items()  # every finished point kept, untouched
    if whom == "group":  # the rerun resumes: the kept points are not computed again
        held.touch()  # (nothing is held any more)
        rerun = maglevsim("sweep", *sweep_args(slow_case, tmp_path))
        out, err = rerun.communicate(timeout=120)
        assert rerun.returncode == 0, err
        final = {p: os.stat(p).st_mtime_ns for p in glob.glob(str(ckpt / "point-*.json"))}
        assert len(final) == N_SPEEDS and after.items() <= final.items()


def test_ctrl_c_while_workers_start(slow_case, tmp_path, held):
    proc = maglevsim("sweep", *sweep_args(slow_case, tmp_path), env=ENV_HELD)
    assert wait_until(lambda: workers_of(proc.pid), 60, step=0.005)
    time.sleep(0.1)  # the workers are importing maglevsim
    workers = descendants(proc.pid)
    interrupt(proc, "group")
    err = proc.stderr.read()
    assert proc.returncode == 130, err
    # (how fast: bench/interrupt.py measures it against the 2 s target; tests assert no
    # wall-clock time, only that it exits at all, within interrupt()'s 20 s hang guard)
    assert one_error_line(err).startswith("error: interrupted")
    assert_gone(workers, GONE_GUARD)


API_SCRIPT = """
import os, signal, sys, time
import psutil
from maglevsim.config import load_case
from maglevsim.sweep import sweep

if __name__ == "__main__":
    case = load_case(sys.argv[1])
    t = {}
    def progress(done, total):
        if done >= 1 and "sigint" not in t:
            t["workers"] = [p for p in psutil.Process().children()  # not the resource tracker
                            if "spawn_main" in " ".join(p.cmdline())]
            t["sigint"] = time.monotonic()
            os.kill(os.getpid(), signal.SIGINT)
    try:
        sweep(case, speed=[20, 25, 30, 35], workers=2, progress=progress)
    except KeyboardInterrupt:
        dt = time.monotonic() - t["sigint"]
        left = [p.pid for p in t["workers"]
                if p.is_running() and p.status() != psutil.STATUS_ZOMBIE]
        print(f"interrupted {dt:.3f} {len(t['workers'])} {left}")
"""


def test_api_keyboard_interrupt(slow_case, tmp_path, held):
    script = tmp_path / "api.py"
    script.write_text(textwrap.dedent(API_SCRIPT))
    out = subprocess.run([sys.executable, str(script), str(slow_case)], env=ENV_HELD,
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    word, dt, n, left = out.stdout.split(maxsplit=3)
    assert word == "interrupted" and float(dt) >= 0.0 and int(n) >= 2, out.stdout
    assert left.strip() == "[]", out.stdout  # the pool's workers are ended before it raises
    assert "Traceback" not in out.stderr, out.stderr


def test_workers_exit_with_a_killed_parent(slow_case, tmp_path, held):
    proc = maglevsim("sweep", *sweep_args(slow_case, tmp_path), env=ENV_HELD)
    assert wait_until(lambda: len(workers_of(proc.pid)) >= 2, 60)
    time.sleep(1.0)  # the workers have started their points
    workers = descendants(proc.pid)  # and the resource tracker
    proc.kill()  # SIGKILL, as the OOM killer would
    proc.wait()
    assert_gone(workers, GONE_GUARD)


# ---------------------------------------------------------------------------------- writes
def _limit_file_size() -> None:
    resource.setrlimit(resource.RLIMIT_FSIZE, (200, 200))


WRITE_CASES = [
    # (id, arguments, stdout to /dev/full, file size limit, exit code, fragment of the line);
    # a run of Table 1 as printed would add its plausibility warning: the corrected preset
    ("run --json > /dev/full", ["run", "--preset", "cai-chen-corrected", "--modes", "2",
                                "--speed", "50", "--json"], True, False, 1,
     "cannot write standard output"),
    ("run table > /dev/full", ["run", "--preset", "cai-chen-corrected", "--modes", "2",
                               "--speed", "50"],
     True, False, 1, "cannot write standard output (No space left on device)"),
    ("presets > /dev/full", ["presets"], True, False, 1, "cannot write standard output"),
    ("example > /dev/full", ["example", "default"], True, False, 1,
     "cannot write standard output"),
    ("run --out, file too large", ["run", "--preset", "cai-chen-corrected", "--modes", "2",
                                   "--speed", "50", "--no-plot", "--out", "{tmp}/out"], False,
     True, 1,
     "cannot write {tmp}/out/summary.json (File too large)"),
    ("sweep --out on a read-only file system", ["sweep", "--preset", "cai-chen", "--modes",
                                                "2", "--speed", "50:50:1", "--out",
                                                "/proc/maglevsim-test.nc"], False, False, 2,
     "--out='/proc/maglevsim-test.nc' is not allowed: expected a file in a writable"),
    # a netCDF file on a failing disk: one line, exit 1 (HDF5 never sees the failing write)
    ("sweep --out netCDF, file too large", ["sweep", "--preset", "cai-chen", "--modes", "2",
                                            "--speed", "50:60:2", "--coupling", "uncoupled",
                                            "--out", "{tmp}/s.nc"], False, True, 1,
     "cannot write {tmp}/s.nc"),
]


@pytest.mark.parametrize(("args", "full", "limit", "code", "fragment"),
                         [c[1:] for c in WRITE_CASES], ids=[c[0] for c in WRITE_CASES])
def test_write_errors(tmp_path, args, full, limit, code, fragment):
    args = [a.format(tmp=tmp_path) for a in args]
    with open("/dev/full" if full else os.devnull, "w") as stdout:
        out = subprocess.run([sys.executable, "-m", "maglevsim", *args], env=ENV,
                             stdout=stdout, stderr=subprocess.PIPE, text=True, timeout=120,
                             preexec_fn=_limit_file_size if limit else None)
    assert out.returncode == code, out.stderr
    assert fragment.format(tmp=tmp_path) in one_error_line(out.stderr)
    assert not list(tmp_path.rglob(".*.tmp"))  # no temporary file left behind


def test_closed_pipe_is_quiet():
    r, w = os.pipe()
    os.close(r)
    try:
        out = subprocess.run([sys.executable, "-m", "maglevsim", "example", "default"], env=ENV,
                             stdout=w, stderr=subprocess.PIPE, text=True, timeout=60)
    finally:
        os.close(w)
    assert out.returncode == 1 and out.stderr == "", out.stderr


def test_atomic_write_names_the_file(tmp_path):
    from maglevsim.files import atomic_write

    target = tmp_path / "missing" / "x.json"
    with pytest.raises(FileNotFoundError) as info:
        atomic_write(target, "{}")
    assert info.value.filename == str(target)

    def fail(fh):
        raise OSError(28, "No space left on device")

    with pytest.raises(OSError) as info:
        atomic_write(tmp_path / "y.json", fail)
    assert info.value.errno == 28 and info.value.filename == str(tmp_path / "y.json")
    assert not list(tmp_path.glob(".*.tmp"))  # the temporary file is removed


# ---------------------------------------------------------------------------------- TOML
DEEP_TOML = [
    ("nested arrays", "a = " + "[" * 5000 + "]" * 5000, "nested thousands of levels deep"),
    ("nested inline tables", "a = " + "{b = " * 3000 + "1" + "}" * 3000,
     "nested thousands of levels deep"),
    ("deep array under a known key", "[vehicle]\nmagnet_positions = " + "[" * 4000
     + "]" * 4000, "nested thousands of levels deep"),
    ("deep table header", "[" + ".".join(["a"] * 5000) + "]\nx = 1", "expected a known key"),
    ("deep dotted key", "a" + ".a" * 5000 + " = 1", "expected a known key"),
]


@pytest.mark.parametrize(("text", "fragment"), [c[1:] for c in DEEP_TOML],
                         ids=[c[0] for c in DEEP_TOML])
def test_deeply_nested_case_file(tmp_path, text, fragment):
    from maglevsim.config.case import load_case
    from maglevsim.errors import ParameterError

    path = tmp_path / "deep.toml"
    path.write_text(text + "\n")
    with pytest.raises(ParameterError, match=fragment) as info:
        load_case(path)
    assert str(path) in str(info.value) and "\n" not in str(info.value)


def test_deeply_nested_case_file_cli(tmp_path):
    path = tmp_path / "deep.toml"
    path.write_text("a = " + "[" * 5000 + "]" * 5000 + "\n")
    out = subprocess.run([sys.executable, "-m", "maglevsim", "run", str(path), "--speed", "50"],
                         env=ENV, capture_output=True, text=True, timeout=60)
    assert out.returncode == 2
    assert "nested thousands of levels deep" in one_error_line(out.stderr)
