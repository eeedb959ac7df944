"""Old import paths keep working for one release, with a :class:`DeprecationWarning`.

The package moved from flat modules to one folder per layer (``docs/architecture.md``,
"Layers"). :data:`MOVED` maps each old module path to its new one (or to several, for a module
that was split: the old name then offers the names of all of them). A finder on
``sys.meta_path`` serves the old path as the new module itself (``maglevsim.model.vehicle is
maglevsim.model.vehicle``), so objects, pickles and ``isinstance`` checks are the same.
Nothing in the package imports an old path; this module and :data:`MOVED` go in the next
release.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
import types
import warnings

#: old -> new, dotted below ``maglevsim`` (a tuple: the module was split)
_PATHS: dict[str, str | tuple[str, ...]] = {
    # model/: what is simulated
    "params": "model.params", "vehicle": "model.vehicle", "guideway": "model.guideway",
    "modal_data": "model.modal_data", "viaduct": "model.viaduct",
    "irregularity": "model.irregularity", "case": "model.case", "presets": "model.presets",
    "vehicles": "model.vehicles", "plausibility": "model.plausibility",
    "roughness": "model.roughness", "roughness.spectra": "model.roughness.spectra",
    "roughness.profile": "model.roughness.profile", "roughness.frequency": "runs.frequency",
    "ems.magnet": "model.ems", "ems.presets": "model.ems_presets",
    # comfort/: ride comfort of signals
    "comfort_en12299": "comfort.en12299",
    # solver/: how it is stepped
    "budget": "solver.budget", "ems.control": "solver.ems",
    # stability/: of periodic states and of EMS levitation
    "solver.monodromy": "stability.monodromy", "solver.floquet": "stability.floquet",
    "steady_stability": "stability.periodic", "ems.linear": "stability.ems",
    "ems.growth": "stability.growth", "ems.response": "stability.ems_response",
    # runs/: one case, one run, per run kind
    "schema": "runs.schema", "results": "runs.result", "simulate": "runs.steady",
    "passage": "runs.passage", "rough": "runs.rough", "ems.run": "runs.ems",
    "ems.rough": "runs.ems_rough", "ems.result": "runs.ems_result",
    "contact": ("model.contact", "runs.contact"), "contact_passage": "runs.contact",
    # config/: case files (maglevsim.config itself is the package, offering config.case's names)
    "config_ems": "config.ems", "config_irregularity": "config.irregularity",
    "config_modal": "config.modal", "passage_config": "config.passage",
    "overrides": "config.overrides",
    # batch/: many runs
    "sweep": ("batch.sweep", "batch.runner", "batch.points"),
    "sweep_result": "batch.sweep_result", "montecarlo": "batch.montecarlo",
    "passage_sweep": "batch.passage_sweep", "passage_sweep_bridge": "batch.passage_bridge",
    # io/: result files (maglevsim.io itself is the package, offering io.steady's names)
    "io_rough": "io.rough", "passage_io": "io.passage", "modal_io": "io.modal",
    # paper/: Cai & Chen reproduced
    "reproduce": "paper.reproduce", "claims": "paper.claims", "verdicts": "paper.verdicts",
    "variants": "paper.variants", "paper_numbers": "paper.numbers", "report": "paper.report",
    "report_data": "paper.tables",
    # cli/output/: the per-kind writers of the command line
    "rough_output": "cli.output.rough", "ems_rough_output": "cli.output.ems_rough",
    "passage_bridge_output": "cli.output.passage_bridge",
    "passage_sweep_output": "cli.output.passage_sweep",
}

#: old module path -> new module path(s)
MOVED: dict[str, tuple[str, ...]] = {
    f"maglevsim.{old}": tuple(f"maglevsim.{t}" for t in ((new,) if isinstance(new, str)
                                                          else new))
    for old, new in _PATHS.items()}


class _MovedFinder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Finds an old module path and loads it as its new module (with a warning)."""

    def find_spec(self, name, path=None, target=None):
        if name not in MOVED:
            return None
        return importlib.util.spec_from_loader(name, self)

    def create_module(self, spec):
        targets = MOVED[spec.name]
        warnings.warn(f"{spec.name} moved to {' and '.join(targets)}; the old path is removed "
                      "in the next release", DeprecationWarning, stacklevel=2)
        modules = [importlib.import_module(t) for t in targets]
        if len(modules) == 1:
            return modules[0]
        merged = types.ModuleType(spec.name, modules[0].__doc__)
        for mod in reversed(modules):
            merged.__dict__.update({k: v for k, v in vars(mod).items()
                                    if not k.startswith("__")})
        return merged

    def exec_module(self, module):
        pass


def install() -> None:
    """Put the finder on ``sys.meta_path`` (idempotent)."""
    if not any(isinstance(f, _MovedFinder) for f in sys.meta_path):
        sys.meta_path.insert(0, _MovedFinder())
