"""Run every benchmark of ``bench/`` in turn and print their tables.

Usage::

    python bench/run.py [--quick]

Runs ``core.py``, ``kernels.py``, ``study.py``, ``scaling.py``, ``memory.py``, ``steady.py``
``setup.py``, ``interrupt.py`` and ``cli.py``,
each in its own subprocess with this interpreter (``--quick`` passed through), their output
shown as it comes, then a summary of exit codes and wall times. Exits non-zero if any of them fails.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

from _common import print_table

HERE = Path(__file__).resolve().parent
SCRIPTS = ("core.py", "kernels.py", "study.py", "scaling.py", "memory.py", "steady.py",
           "setup.py", "interrupt.py", "cli.py")
HEADER = ("benchmark", "exit code", "wall (s)", "status")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="pass --quick to every benchmark")
    args = p.parse_args(argv)
    rows = []
    failed = []
    for name in SCRIPTS:
        cmd = [sys.executable, str(HERE / name)] + (["--quick"] if args.quick else [])
        print(f"==== bench/{name}{' --quick' if args.quick else ''} " + "=" * 40, flush=True)
        t = time.perf_counter()
        try:
            code = subprocess.run(cmd, cwd=HERE.parent).returncode
        except OSError as exc:  # pragma: no cover
            print(f"ERROR: could not run {name}: {exc}", file=sys.stderr)
            code = -1
        wall = time.perf_counter() - t
        sys.stdout.flush()
        print(flush=True)
        rows.append([f"bench/{name}", f"{code}", f"{wall:.1f}", "ok" if code == 0 else "FAILED"])
        if code != 0:
            failed.append(name)
    print("benchmark suite summary" + (" (--quick)" if args.quick else ""))
    print_table(HEADER, rows)
    if failed:
        print(f"ERROR: failed: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
