"""What an installed maglevsim carries besides its modules: LICENSE, py.typed, data files."""

from __future__ import annotations

import importlib.resources
import re
import shutil
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

import maglevsim
from maglevsim import comfort

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
#: files of the package that are not modules, relative to the package
DATA = ["py.typed", "data/criteria/README.md", "data/criteria/iso2631-comfort.csv",
        "data/cases/default.toml"]


def test_license_matches_pyproject():
    assert PYPROJECT["project"]["license"] == "MIT"
    text = (ROOT / "LICENSE").read_text(encoding="utf-8")
    assert text.startswith("MIT License") and "2026 maglevsim contributors" in text


def test_package_data_is_installed_and_declared():
    pkg = importlib.resources.files("maglevsim")
    patterns = PYPROJECT["tool"]["setuptools"]["package-data"]["maglevsim"]
    src = ROOT / "src" / "maglevsim"
    for name in DATA:
        assert pkg.joinpath(name).is_file(), name
        assert any(src / name in set(src.glob(p)) for p in patterns), f"{name}: not in {patterns}"


def test_criteria_messages_point_to_an_existing_file():
    assert comfort.CRITERIA_README.is_file()
    assert comfort.CRITERIA_README.parent == Path(maglevsim.__file__).parent / "data" / "criteria"
    for name in ("utacv", "no-such-criterion"):
        with pytest.raises(maglevsim.ParameterError) as info:
            comfort.load_criterion(name)
        assert str(comfort.CRITERIA_README) in str(info.value)


def test_wheel_contents(tmp_path):
    """Build the wheel from a copy of the tree (pip, isolated build: needs the build backend
    from the package index or pip's cache) and look inside."""
    tree = tmp_path / "tree"
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        tree.mkdir(exist_ok=True)
        shutil.copy(ROOT / name, tree / name)
    shutil.copytree(ROOT / "src", tree / "src",
                    ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc", "*.egg-info"))
    proc = subprocess.run([sys.executable, "-m", "pip", "wheel", str(tree), "--no-deps", "-q",
                           "-w", str(tmp_path / "dist")], capture_output=True, text=True,
                          timeout=600)
    if proc.returncode != 0 and re.search(r"(?i)no matching distribution|could not find a "
                                          r"version|network|connection", proc.stderr):
        pytest.skip("the build backend (setuptools) cannot be fetched: offline")
    assert proc.returncode == 0, proc.stderr[-3000:]
    (wheel,) = (tmp_path / "dist").glob("maglevsim-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    for name in DATA:
        assert f"maglevsim/{name}" in names, name
    assert any(re.fullmatch(r"maglevsim-[^/]+\.dist-info/licenses/LICENSE", n) for n in names)


def test_result_declares_solver_fields_for_type_checkers():
    """Result reads SolverInfo's fields through properties set after the class; its
    ``if TYPE_CHECKING:`` block must name the same fields (mypy sees only that)."""
    import ast

    from maglevsim.runs import result as results
    from maglevsim.runs import schema

    tree = ast.parse(Path(results.__file__).read_text(encoding="utf-8"))
    (cls,) = [n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == "Result"]
    (block,) = [n for n in cls.body if isinstance(n, ast.If)
                and ast.unparse(n.test) == "TYPE_CHECKING"]
    declared = [n.target.id for n in block.body
                if isinstance(n, ast.AnnAssign) and isinstance(n.target, ast.Name)]
    assert declared == [f.name for f in schema.SOLVER_FIELDS]
