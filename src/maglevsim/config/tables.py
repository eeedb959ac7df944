"""The case file's tables as pydantic models, built from the parameter tables of
:mod:`maglevsim.model.params`, and the TOML writing of a table: the machinery every
``[table]`` of a case file shares (``config/case.py``, ``config/ems.py``, ...).
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, create_model, field_validator

from ..errors import ParameterError
from ..model.params import Param
from .overrides import apply_overrides, default_case_path  # noqa: F401  (re-exported)


class _Table(BaseModel):
    """Base of the case-file tables: strict types, no unknown keys, ``None`` = not given."""

    model_config = ConfigDict(extra="forbid", strict=True)

    def given(self) -> dict[str, Any]:
        """The entries given (not ``None``), as plain Python values."""
        return {k: v for k, v in self.model_dump().items() if v is not None}

    if TYPE_CHECKING:  # the fields are generated from the parameter tables (_table_model)
        def __getattr__(self, name: str) -> Any: ...


def _annotation(p: Param) -> Any:
    """The strict pydantic type of a parameter's case-file entry (``None``: not given)."""
    types = {"float": float, "int": int, "bool": bool, "floats": list[float]}
    base = Literal[p.choices] if p.kind == "choice" else types[p.kind]
    return base | None


def _tuple_to_list(value: Any) -> Any:
    # Case.to_dict() gives tuples; a strict list refuses them
    return list(value) if isinstance(value, tuple) else value


def _table_model(name: str, table: dict[str, Param], doc: str) -> type[_Table]:
    """The pydantic model of a case-file table, generated from its :mod:`~maglevsim.model.params`.

    The model checks keys and types only; the values' ranges are checked by the constructors
    (:func:`maglevsim.model.params.check_fields`), with the same words (``Field.description``).
    """
    fields: dict[str, Any] = {p.name: (_annotation(p), Field(None, title=p.doc,
                                                             description=p.allowed))
                              for p in table.values()}
    lists = [p.name for p in table.values() if p.kind == "floats"]
    validators: dict[str, Any] = (
        {"_tuple_to_list": field_validator(*lists, mode="before")(_tuple_to_list)}
        if lists else {})
    return create_model(name, __base__=_Table, __module__=__name__, __doc__=doc,
                        __validators__=validators, **fields)


def _required(cls) -> list[str]:
    return [f.name for f in dataclasses.fields(cls)
            if f.init and f.default is dataclasses.MISSING
            and f.default_factory is dataclasses.MISSING]


def _make(cls, table: str, base, values: dict[str, Any], written: Any):
    """``cls(**values)`` or ``replace(base, **values)``; errors located in ``table``.

    ``written`` is the table as the file wrote it: an error shows the value written there
    (``0``), not the one the type check made of it (``0.0``).
    """
    if "magnet_positions" in values:
        values["magnet_positions"] = tuple(values["magnet_positions"])
    try:
        return dataclasses.replace(base, **values) if base is not None else cls(**values)
    except ParameterError as exc:
        raise exc.within(table, written if isinstance(written, dict) else None) from None


def _toml_str(s: str) -> str:
    out = []
    for ch in s:
        o = ord(ch)
        if ch == '"':
            out.append('\\"')
        elif ch == "\\":
            out.append("\\\\")
        elif ch == "\n":
            out.append("\\n")
        elif ch == "\t":
            out.append("\\t")
        elif o < 0x20 or o == 0x7F:
            out.append(f"\\u{o:04X}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _toml_value(v: Any) -> str:
    if isinstance(v, (bool, np.bool_)):
        return "true" if v else "false"
    if isinstance(v, numbers.Integral):
        return str(int(v))
    if isinstance(v, numbers.Real):  # numpy scalars too: repr(float) reads back exactly
        x = float(v)
        if not math.isfinite(x):  # pragma: no cover - the models refuse non-finite values
            raise ParameterError("value", v, "a finite number")
        return repr(x)
    if isinstance(v, str):
        return _toml_str(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")  # pragma: no cover


def _table_lines(title: str, obj: Any, table: dict[str, Param]) -> list[str]:
    lines = [f"[{title}]"]
    for key, p in table.items():
        v = getattr(obj, key)
        if v is None:
            continue
        lines.append(f"{key} = {_toml_value(v)}  # {p.allowed}")
    return lines
