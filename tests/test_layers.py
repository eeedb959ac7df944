"""The layers: a module imports only from layers below it (``docs/architecture.md``, "Layers").

Every ``import`` statement in ``src/maglevsim`` is read (module level, function level and
``if TYPE_CHECKING`` alike) and resolved to the module it names. A module's layer is its
folder (``maglevsim.model.vehicle`` -> ``model``); the modules still flat in the package's
top folder are given the layer they are moving to in :data:`FLAT`. An import may point to the
same layer or a lower one; one that points up is a circle in disguise. The imports that still
point up while the layout is being moved are listed, each by name, in :data:`KNOWN_UP`: the
test fails on a new one **and** on a listed one that is gone (so the list only shrinks).
"""

from __future__ import annotations

import ast
import warnings
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
PKG = SRC / "maglevsim"

#: the layers, bottom up; a module may import from its own layer and any layer before it
LAYERS = ("base", "model", "comfort", "solver", "stability", "plotting", "runs", "bridge",
          "config", "batch", "io", "study", "paper", "cli", "facade")
#: folders that are not their own layer name
FOLDER_LAYER = {"ems": "model"}  # the deprecated package maglevsim.ems: model.ems re-exported
#: modules at the package's top: the base (imported by every layer) and the facade
TOP = {"maglevsim.errors": "base", "maglevsim.files": "base", "maglevsim._compat": "base",
       "maglevsim._version": "base",
       "maglevsim": "facade", "maglevsim.__main__": "facade"}
#: flat modules not yet in their folder -> the layer they belong to (LAYOUT.md)
FLAT = {
    "study": "study", "study_data": "study", "study_rough": "study", "stability_map": "study",
}
#: imports that still point up, as "importer -> imported" (each one is a known debt; remove
#: its line when it is fixed: the test checks that every listed one still exists)
KNOWN_UP: set[str] = {
    # batch -> io / study: a passage sweep writes its own Dataset (moves with the io layer)
    "maglevsim.batch.passage_sweep -> maglevsim.io",
    "maglevsim.batch.passage_sweep -> maglevsim.study_data",
    # plotting computes or reads the paper and the study (a cut: the caller passes arrays)
    "maglevsim.plotting.paper -> maglevsim.paper.numbers",
    "maglevsim.plotting.paper -> maglevsim.paper.reproduce",
    "maglevsim.plotting.rough -> maglevsim.runs.frequency",
    "maglevsim.plotting.study -> maglevsim.study",
}


def modules() -> dict[str, Path]:
    out = {}
    for p in PKG.rglob("*.py"):
        parts = list(p.relative_to(SRC).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = p
    return out


MODULES = modules()


def layer_of(module: str) -> str:
    if module in TOP:
        return TOP[module]
    parts = module.split(".")
    if len(parts) == 2 and parts[1] in FLAT:
        return FLAT[parts[1]]
    folder = parts[1]
    layer = FOLDER_LAYER.get(folder, folder)
    assert layer in LAYERS, f"{module}: folder {folder!r} is in no layer"
    return layer


def imports(module: str, path: Path) -> list[tuple[int, str]]:
    """(line, imported module) of every import of a maglevsim module in ``path``."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    is_pkg = path.name == "__init__.py"
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = module.split(".") if is_pkg else module.split(".")[:-1]
                base = base[:len(base) - (node.level - 1)]
                target = ".".join(base) + (f".{node.module}" if node.module else "")
            else:
                target = node.module or ""
            for a in node.names:
                sub = f"{target}.{a.name}"
                out.append((node.lineno, sub if sub in MODULES else target))
    return [(n, t) for n, t in out if t == "maglevsim" or t.startswith("maglevsim.")]


def upward() -> set[str]:
    found = set()
    for module, path in MODULES.items():
        here = LAYERS.index(layer_of(module))
        for _, target in imports(module, path):
            if target not in MODULES:
                continue
            if LAYERS.index(layer_of(target)) > here:
                found.add(f"{module} -> {target}")
    return found


def test_every_module_is_in_a_layer():
    for module in MODULES:
        assert layer_of(module) in LAYERS, module


def test_no_import_points_up_but_the_known_ones():
    found = upward()
    new = sorted(found - KNOWN_UP)
    gone = sorted(KNOWN_UP - found)
    assert not new, "imports pointing to a higher layer:\n" + "\n".join(new)
    assert not gone, "fixed: remove from KNOWN_UP:\n" + "\n".join(gone)


def test_flat_modules_are_the_ones_listed():
    flat = {p.stem for p in PKG.glob("*.py")} - {"__init__", "__main__", "errors", "files",
                                                  "_compat", "_version"}
    assert flat == set(FLAT)


@pytest.mark.parametrize("old", ["maglevsim.vehicle", "maglevsim.model_data_missing"])
def test_old_import_paths_warn_and_are_the_new_modules(old):
    import importlib

    from maglevsim import _compat

    if old not in _compat.MOVED:
        assert old not in _compat.MOVED  # an unknown name is no alias
        with pytest.raises(ModuleNotFoundError):
            importlib.import_module(old)
        return
    for name, targets in _compat.MOVED.items():
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            import sys

            sys.modules.pop(name, None)
            mod = importlib.import_module(name)
        assert any(issubclass(w.category, DeprecationWarning) and name in str(w.message)
                   for w in caught), name
        new = [importlib.import_module(t) for t in targets]
        if len(new) == 1:
            assert mod is new[0], name
        else:
            for t in new:
                assert all(getattr(mod, k) is v for k, v in vars(t).items()
                           if not k.startswith("__")), name
