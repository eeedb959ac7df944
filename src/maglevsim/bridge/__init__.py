"""What a bridge engineer checks: moments, shears, reactions, deck acceleration, DAFs, codes.

numpy only (scipy through :mod:`maglevsim.model.guideway`); never imports plotting, config or the
CLI.

* :mod:`.beam`: mode-shape derivatives and closed-form static influence lines (sign
  conventions);
* :mod:`.history`: histories along the reported unit from its modal coordinates and the
  recorded interface forces, with the optional static (mode-acceleration) correction;
* :mod:`.quantities`: envelopes, maxima and times, static maxima under the same train, DAFs;
  :func:`quantities` is the entry point;
* :mod:`.checks`: code checks as data files, reported as margins;
* :mod:`.passage`: every unit of a single passage over a viaduct (:func:`passage_quantities`).
"""

from __future__ import annotations

from .beam import shape_derivatives, static_influence, static_reactions, support_positions
from .checks import evaluate as evaluate_checks
from .checks import load_checks
from .history import UnitHistory, unit_history
from .passage import PassageBridge, UnitBridge, passage_quantities
from .quantities import (
    HISTORIES,
    BridgeResult,
    quantities,
    static_envelope,
    train_static_deflection,
)

__all__ = ["quantities", "BridgeResult", "UnitHistory", "unit_history", "static_envelope",
           "train_static_deflection",
           "static_influence", "static_reactions", "shape_derivatives", "support_positions",
           "load_checks", "evaluate_checks", "HISTORIES",
           "passage_quantities", "PassageBridge", "UnitBridge"]
