"""The ``[irregularity]`` table of a case file (pydantic), wired into :mod:`maglevsim.config`.

Keys and types are checked here (strict, unknown key: error with a did-you-mean, through
:mod:`maglevsim.config`'s error path); the values then go to
:class:`maglevsim.model.irregularity.Irregularity`, whose error is moved under the table
(``irregularity.band=...``). Relative ``psd_file`` / ``profile_file`` paths are taken relative
to the case file (:func:`maglevsim.config.case.load_case`).

Example (``maglevsim/data/cases/rough.toml``)::

    [irregularity]
    spectrum = "fra-4"      # or psd_file = "table.csv", profile_file = "measured.csv"
    seed = 1
    length = 3000.0         # m, or units = 120
"""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, ConfigDict, Field, create_model, field_validator

from ..errors import ParameterError
from ..model.irregularity import IRREGULARITY, SOURCES, Irregularity

__all__ = ["IrregularityTable", "irregularity_from_table", "irregularity_lines"]


def _annotation(kind: str) -> Any:
    return {"float": float, "int": int, "bool": bool, "floats": list[float]}[kind] | None


def _tuple_to_list(value: Any) -> Any:
    return list(value) if isinstance(value, tuple) else value


class _Base(BaseModel):
    """As :class:`maglevsim.config.case._Table`: strict types, no unknown keys."""

    model_config = ConfigDict(extra="forbid", strict=True)

    def given(self) -> dict[str, Any]:
        """The entries given (not ``None``)."""
        return {k: v for k, v in self.model_dump().items() if v is not None}


def _model() -> Any:
    fields: dict[str, Any] = {s: (str | None, Field(None, description="a string"))
                              for s in SOURCES if s != "harmonic"}
    fields.update({p.name: (_annotation(p.kind), Field(None, title=p.doc,
                                                       description=p.allowed))
                   for p in IRREGULARITY.values()})
    lists = [p.name for p in IRREGULARITY.values() if p.kind == "floats"]
    return create_model(
        "IrregularityTable", __base__=_Base, __module__=__name__,
        __doc__="The ``[irregularity]`` table: fields of "
                ":class:`maglevsim.model.irregularity.Irregularity`.",
        __validators__={"_tuple_to_list": field_validator(*lists, mode="before")(
            _tuple_to_list)}, **fields)


IrregularityTable = _model()


def irregularity_from_table(table: Any, written: Any) -> Irregularity | None:
    """The :class:`Irregularity` of a validated table (None: no table); errors located in
    ``irregularity`` and showing the value as ``written``."""
    if table is None:
        return None
    values = table.given()
    for key in ("band", "harmonic"):
        if key in values:
            values[key] = tuple(values[key])
    try:
        return Irregularity(**values)
    except ParameterError as exc:
        raise exc.within("irregularity", written if isinstance(written, dict) else None
                         ) from None


def irregularity_lines(irr: Irregularity, toml_value) -> list[str]:
    """The ``[irregularity]`` table of a written case file (values that are set)."""
    lines = ["[irregularity]"]
    for s in SOURCES:
        v = getattr(irr, s)
        if v is not None:
            lines.append(f"{s} = {toml_value(list(v) if isinstance(v, tuple) else v)}")
    for key, p in IRREGULARITY.items():
        if key == "harmonic":
            continue
        v = getattr(irr, key)
        if v is None:
            continue
        lines.append(f"{key} = {toml_value(list(v) if isinstance(v, tuple) else v)}"
                     f"  # {p.allowed}")
    return lines
