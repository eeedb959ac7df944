"""Smoke tests of the benchmark suite in bench/ (``--quick``): each script runs and prints its
table. No assertion on a timing or on whether a target is met: a benchmark reports, it does not
judge (its exit code fails only on a wrong result, e.g. two kernels that disagree).

Each script runs once, in its own subprocess and its own test (so that pytest-xdist spreads
them over the workers); ``bench/run.py --quick``, which runs them all again in turn, is checked
under the ``slow`` marker.
"""

from __future__ import annotations

import functools
import re
import subprocess
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[1] / "bench"
SCRIPTS = ("core.py", "kernels.py", "study.py", "scaling.py", "memory.py", "steady.py",
           "setup.py", "interrupt.py", "cli.py")

#: script -> strings its output must contain (title and the table's header line)
EXPECTED = {
    "study.py": ["maglevsim Fig. 3 study benchmark (--quick smoke test)",
                 "single/coupled", "two-span/uncoupled", "total (s)", "speed-up", "target",
                 "met?", "serial (workers=1)", "parallel (workers=2)",
                 "points at steady state:", "units simulated in all:"],
    "scaling.py": ["maglevsim cost-growth benchmark (--quick smoke test)", "growth",
                   "time per run (s)", "ns/(var step)", "p time", "target", "met?",
                   "(a) units", "(b) cars x 8 magnets", "(c) 1 car x magnets"],
    "memory.py": ["maglevsim peak-memory benchmark (--quick smoke test)", "case", "wall (s)",
                  "peak - baseline (MB)", "target", "met?", "3 cars x 2 magnets"],
    "steady.py": ["maglevsim steady-state acceleration benchmark (--quick smoke test)",
                  "units plain", "units accel", "ratio", "converged?", "max rel diff Y_g",
                  "wall plain (s)", "wall accel (s)"],
    "kernels.py": ["best of 1, 1 unit(s) per timing", "scalar", "vector", "same bits",
                   "(a) 2 cars x 8 magnets", "(c) 1 car x 1 magnet, 40 modes"],
    "interrupt.py": ["maglevsim Ctrl-C benchmark (--quick smoke test)", "process group",
                     "main process", "exit codes", "target", "met?"],
    "cli.py": ["maglevsim command-line start-up benchmark (--quick smoke test)", "command",
               "median (s)", "target", "met?", "maglevsim --help", "maglevsim run --help",
               "maglevsim run (warm cache)", "cold cache: skipped in --quick"],
    "setup.py": ["maglevsim set-up (step choice) benchmark (--quick smoke test)",
                 "plain scan (ms)", "choose_step (ms)", "speed-up", "simulate (ms)",
                 "set-up share", "same limit?"],
}
#: script -> first word of its table's header line
TABLE_FIRST = {"study.py": "run", "scaling.py": "growth", "memory.py": "case",
               "steady.py": "case", "setup.py": "case", "kernels.py": "case",
               "interrupt.py": "signal", "cli.py": "command"}


class SuiteRun:
    """The output of one ``bench/run.py --quick``, split into the scripts' sections."""

    def __init__(self, proc: subprocess.CompletedProcess):
        self.returncode = proc.returncode
        self.stdout = proc.stdout
        self.stderr = proc.stderr
        parts = re.split(r"^==== bench/(\S+) --quick =+$", proc.stdout, flags=re.M)
        # parts: [before, name1, text1, name2, text2, ...]; the summary follows the last one
        self.sections = dict(zip(parts[1::2], parts[2::2], strict=True))
        if self.sections:
            last = parts[-2]
            self.sections[last] = self.sections[last].split("benchmark suite summary")[0]

    def section(self, name: str) -> str:
        assert name in self.sections, f"no section for {name} in:\n{self.stdout}"
        return self.sections[name]

    def status(self, name: str) -> tuple[str, str]:
        """(exit code, status) of ``name`` in the summary table."""
        for ln in self.stdout.splitlines():
            cells = ln.split()
            if cells and cells[0] == f"bench/{name}":
                return cells[1], cells[-1]
        raise AssertionError(f"bench/{name} missing from the summary:\n{self.stdout}")

    def check_ran(self, name: str) -> str:
        """The section of ``name``, after checking that the script exited 0."""
        assert self.status(name) == ("0", "ok"), self.stdout + self.stderr
        return self.section(name)


@functools.cache
def quick(name: str) -> str:
    """The output of ``bench/<name> --quick`` (run once per test process), after checking that
    it exited 0."""
    proc = subprocess.run([sys.executable, str(BENCH / name), "--quick"], capture_output=True,
                          text=True, timeout=900, cwd=BENCH.parent)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return proc.stdout


def _header_line(out: str, first: str) -> str:
    lines = [ln for ln in out.splitlines() if ln.startswith(first + " ")]
    assert lines, f"no table header starting with {first!r} in:\n{out}"
    return lines[0]


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_bench_quick_runs(name):
    out = quick(name)
    for text in EXPECTED[name]:
        assert text in out, f"{text!r} missing from the output of {name}:\n{out}"
    # the table has its header, a rule under it and at least one row
    lines = out.splitlines()
    i = lines.index(_header_line(out, TABLE_FIRST[name]))
    assert set(lines[i + 1].replace(" ", "")) == {"-"}
    assert lines[i + 2].strip() and not set(lines[i + 2].replace(" ", "")) <= {"-"}


def test_core_quick_runs_and_reports_flops():
    out = quick("core.py")
    assert "case" in out and "kernel steps/s" in out and "numpy steps/s" in out
    assert "speed-up" in out and "max rel diff" in out
    assert "(a) 2 cars x 8 magnets" in out and "(b) 1 car x 1 magnet" in out
    assert "flops/step" in out and "GFLOP/s" in out
    assert "attainable on one core" in out


@pytest.mark.slow
def test_run_all_quick():
    proc = subprocess.run([sys.executable, str(BENCH / "run.py"), "--quick"],
                          capture_output=True, text=True, timeout=1800, cwd=BENCH.parent)
    suite = SuiteRun(proc)
    assert suite.returncode == 0, suite.stdout + suite.stderr
    out = suite.stdout
    for name in SCRIPTS:
        assert f"==== bench/{name} --quick" in out
    assert "kernel steps/s" in suite.section("core.py")  # core.py's table
    for name, texts in EXPECTED.items():
        assert texts[0] in suite.section(name), f"{name}'s table missing from run.py's output"
    assert "benchmark suite summary (--quick)" in out
    summary = [ln for ln in out.splitlines() if ln.startswith("benchmark ") and "exit code" in ln]
    assert summary and "status" in summary[0]
    assert "FAILED" not in out
    assert [suite.status(name) for name in SCRIPTS] == [("0", "ok")] * len(SCRIPTS)
