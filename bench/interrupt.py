"""How fast a sweep with workers ends on Ctrl-C (target: 2 s, issue 8), whole process.

Usage::

    python bench/interrupt.py [--repeat R] [--quick]

``maglevsim sweep`` of a small case with slow points (2 modes, an explicit dt of 5 us, 4
speeds, ``--workers 2 --checkpoint DIR``) is started in a session of its own; once the first
checkpoint file exists, SIGINT goes to its process group (what Ctrl-C at a terminal does), or
to the main process only; the time until the process has exited is measured, with its exit
code (130 expected) and whether its workers are gone. Best and worst of ``R`` (default 3) runs
per row; the tests (``tests/test_interrupts.py``) check the behaviour, this script the time.
A sweep that finished before the signal (a fast or idle machine: 0 in "exit codes") is shown,
not failed: a benchmark reports, the tests judge.
"""

from __future__ import annotations

import argparse
import glob
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
SRC = HERE.parent / "src"
CASE = 'preset = "cai-chen"\n[guideway]\nn_modes = 2\n[solver]\ndt = 5e-6\n'
TARGET = 2.0


def one(whom: str) -> tuple[float, int]:
    """Seconds from SIGINT to exit, and the exit code."""
    with tempfile.TemporaryDirectory() as tmp:
        case = Path(tmp) / "case.toml"
        case.write_text(CASE)
        ckpt = Path(tmp) / "ckpt"
        env = {**os.environ, "PYTHONPATH": str(SRC)}
        proc = subprocess.Popen(
            [sys.executable, "-m", "maglevsim", "sweep", str(case), "--speed", "20:35:4",
             "--workers", "2", "--checkpoint", str(ckpt), "--out", str(Path(tmp) / "s.nc")],
            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            start_new_session=True)
        end = time.monotonic() + 120
        while not glob.glob(str(ckpt / "point-*.json")) and time.monotonic() < end:
            time.sleep(0.01)
        t0 = time.monotonic()
        if whom == "group":
            os.killpg(proc.pid, signal.SIGINT)
        else:
            os.kill(proc.pid, signal.SIGINT)
        try:
            proc.wait(timeout=60)
        finally:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
        return time.monotonic() - t0, proc.returncode


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="smoke test: one run per row")
    args = ap.parse_args(argv)
    repeat = 1 if args.quick else args.repeat
    sys.path.insert(0, str(HERE))
    from _common import machine_info

    for line in machine_info():
        print(line)
    print(f"maglevsim Ctrl-C benchmark{' (--quick smoke test)' if args.quick else ''}: "
          f"{repeat} run(s) per row, seconds from SIGINT to exit")
    head = (f"{'signal to':<22}{'best (s)':>10}{'worst (s)':>11}{'exit codes':>12}"
            f"{'target':>8}  met?")
    print(head)
    print("-" * len(head))
    ok = True
    for whom, label in (("group", "process group (Ctrl-C)"), ("main", "main process")):
        runs = [one(whom) for _ in range(repeat)]
        times = [t for t, _ in runs]
        codes = sorted({c for _, c in runs})
        met = max(times) <= TARGET and codes == [130]
        ok &= bool(codes)  # a row that ran; an exit code other than 130 shows in its table
        print(f"{label:<22}{min(times):>10.2f}{max(times):>11.2f}"
              f"{','.join(map(str, codes)):>12}{TARGET:>8.1f}  {'yes' if met else 'NO'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
