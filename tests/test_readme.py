"""The README's Python code blocks run as written (in order, in one interpreter)."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_python_blocks_run(tmp_path):
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    assert len(blocks) >= 2
    script = tmp_path / "readme.py"
    # the sweep example starts worker processes: run under a __main__ guard
    body = "\n".join(blocks)
    script.write_text("def main():\n" + "".join(f"    {ln}\n" for ln in body.splitlines())
                      + "\n\nif __name__ == '__main__':\n    main()\n")
    proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                          cwd=tmp_path, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert (tmp_path / "sweep.nc").exists()
