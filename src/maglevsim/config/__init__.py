"""Case files: TOML <-> validated :class:`~maglevsim.model.case.Case`; the only layer that reads
them (pydantic models built from the parameter tables of :mod:`maglevsim.model.params`).

* :mod:`.tables`: the pydantic machinery every ``[table]`` shares, and its TOML writing;
* :mod:`.case`: :func:`load_case`, :func:`case_from_dict`, :func:`case_to_toml` (the whole file);
* :mod:`.ems`, :mod:`.irregularity`, :mod:`.modal`, :mod:`.passage`: their tables;
* :mod:`.overrides`: case changes without a schema (the CLI's options; the default case read
  without pydantic, for start-up).

The names of :mod:`.case` are offered here too (``maglevsim.config.load_case``), imported on
first use: importing :mod:`.overrides` does not import pydantic.
"""

from __future__ import annotations

import importlib
from typing import Any

_CASE_NAMES = ("CaseFile", "VehicleTable", "GuidewayTable", "SolverTable", "PresetOptions",
               "load_case", "load_default_case", "default_case_path", "case_from_dict",
               "case_to_toml", "apply_overrides", "MISSING", "PER_MAGNET_FIELDS")

__all__ = list(_CASE_NAMES)


def __getattr__(name: str) -> Any:
    if name in _CASE_NAMES:
        value = getattr(importlib.import_module(f"{__name__}.case"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
