"""The ``[ems]`` case-file table (EMS magnets, issue 13): pydantic models wired into
:mod:`maglevsim.config`.

::

    [ems]                 # what `maglevsim run` does with the case (maglevsim.runs.ems.EmsRun)
    hover = true          # at standstill (default false: at speed over n_units units)
    x_front = 14.4        # m, the front magnet's position when hovering
    duration = 2.0        # s
    gap_error = 1e-4      # m, initial gap error of every magnet
    n_units = 3           # units crossed at speed

    [ems.magnet]          # maglevsim.ems.EmsMagnet: every field required
    turns = 270
    ...

    [ems.controller]      # maglevsim.ems.GapController
    law = "pd"
    kp = 5500.0
    ...

The models are generated from the tables of :mod:`maglevsim.model.ems` (``MAGNET``,
``CONTROLLER``) and :mod:`maglevsim.runs.ems` (``RUN``) as the other tables are from
:mod:`maglevsim.model.params`: keys and strict types here, ranges in the constructors, errors named
``ems.magnet.turns``. ``Case.ems`` gets the magnet and the controller; the run keys are read by
:func:`run_options`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from pydantic import Field

from ..errors import MISSING, ParameterError
from ..model.ems import CONTROLLER, MAGNET, EmsMagnet, EmsSuspension, GapController
from ..runs.ems import RUN, EmsRun
from .tables import _make, _Table, _table_lines, _table_model

__all__ = ["EmsTable", "EmsMagnetTable", "GapControllerTable", "ems_from_table",
           "run_options", "ems_lines"]

if TYPE_CHECKING:
    EmsMagnetTable = _Table
    GapControllerTable = _Table
    _RunTable = _Table
else:
    EmsMagnetTable = _table_model("EmsMagnetTable", MAGNET,
                                  "The ``[ems.magnet]`` table: fields of EmsMagnet.")
    GapControllerTable = _table_model("GapControllerTable", CONTROLLER,
                                      "The ``[ems.controller]`` table: fields of GapController.")
    _RunTable = _table_model("_RunTable", RUN, "The ``[ems]`` table's own keys.")


class EmsTable(_RunTable):  # type: ignore[misc, valid-type]
    """The ``[ems]`` table: run keys, ``[ems.magnet]`` and ``[ems.controller]``."""

    magnet: EmsMagnetTable | None = Field(None, description="a table")  # type: ignore[valid-type]
    controller: GapControllerTable | None = Field(  # type: ignore[valid-type]
        None, description="a table")


def ems_from_table(model: EmsTable, written: Any) -> EmsSuspension:
    """The :class:`EmsSuspension` of a validated ``[ems]`` table (``written``: as in the file)."""

    written = written if isinstance(written, dict) else {}
    parts = {}
    for key, cls in (("magnet", EmsMagnet), ("controller", GapController)):
        table = getattr(model, key)
        if table is None:
            raise ParameterError(f"ems.{key}", MISSING, f"an [ems.{key}] table", param=key)
        values = table.given()
        if cls is EmsMagnet:
            for name in MAGNET:
                if name not in values:
                    raise ParameterError(f"ems.magnet.{name}", MISSING,
                                         f"{MAGNET[name].allowed}, required", param=name)
        parts[key] = _make(cls, f"ems.{key}", None, values, written.get(key))
    run_options({"ems": written})  # the run keys' ranges, checked at load as well
    return EmsSuspension(parts["magnet"], parts["controller"])


def run_options(d: dict) -> EmsRun:
    """The :class:`~maglevsim.runs.ems.EmsRun` of a case-file dict's ``[ems]`` table
    (defaults when there is none)."""

    table = d.get("ems") if isinstance(d, dict) else None
    if not isinstance(table, dict):
        return EmsRun()
    values = {k: v for k, v in EmsTable.model_validate(table).given().items() if k in RUN}
    return _make(EmsRun, "ems", None, values, table)


def ems_lines(ems: EmsSuspension) -> list[str]:
    """``[ems.magnet]`` and ``[ems.controller]`` as case-file lines (``config.case_to_toml``)."""

    return (_table_lines("ems.magnet", ems.magnet, MAGNET) + [""]
            + _table_lines("ems.controller", ems.controller, CONTROLLER))
