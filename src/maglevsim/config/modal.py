"""User modal data in case files: the ``modal_data`` keys of ``[guideway]`` and
``[[passage.units]]`` (pydantic keys and types here, values by :mod:`maglevsim.model.modal_data`).

A unit whose modes come from a finite-element model (its frequencies and mode shapes sampled
along the unit, :func:`maglevsim.model.modal_data.load_modal_data`)::

    [guideway]
    modal_data = "deck_modes.csv"   # .csv or .npz, relative to the case file
    normalisation = "unit"          # "unit" (default), "mass" or "any": what the shapes are
    span_length = 25.0              # m: the unit is span_length (single) or 2 x (two-span)
    mass_per_length = 1820.0        # kg/m, uniform m of Eq. 25
    bending_stiffness = 7.16e9      # N m^2, optional: y_m and v_c only
    damping_ratio = 0.03            # one for all modes; or damping_table = [...] per mode

The other keys of ``[guideway]`` (``span_length``, ``mass_per_length``, ``bending_stiffness``,
``span_type``, ``damping_ratio``) come from the preset when the file names one and are the
arguments of :func:`~maglevsim.model.modal_data.load_modal_data`. The damping is, in this order:
``damping_table`` (one ratio per mode) or ``damping_ratio`` given in the table, the file's
``damping_ratio`` row (CSV) or ``damping`` array (NPZ), the preset's ``damping_ratio``, 0.03.
``n_modes``, ``damping_model`` and the Rayleigh keys do not apply (the file gives the modes:
refused). ``modal_data_sha256`` (written by :func:`maglevsim.config.case_to_toml`) is checked
against the file's bytes when given: a file changed since the case was written is refused.

A ``[[passage.units]]`` entry takes the same keys, so a viaduct can mix built-in units and
FE-derived ones; an entry without ``modal_data`` on a case whose ``[guideway]`` has modal data
inherits them (its other keys re-read the same file with those options).

Errors: one :class:`~maglevsim.errors.ParameterError` naming the key (``guideway.modal_data``,
``passage.units[1].damping_table``) and, for the data, the file: a missing or unreadable
file, bad columns or arrays, shapes failing the stated normalisation.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import Field, create_model

from ..errors import ParameterError, Shown, choice_words
from ..model.modal_data import (
    NORMALISATIONS,
    ModalGuideway,
    load_modal_data,
    rebuild_modal_guideway,
)

__all__ = ["MODAL_KEYS", "with_modal_keys", "has_modal_keys", "modal_from_values",
           "modal_lines", "NOT_WITH_MODAL_DATA"]

#: the keys of a guideway table that only user modal data have
MODAL_KEYS = ("modal_data", "normalisation", "modal_data_sha256")
#: guideway keys that do not apply to user modal data (the file gives the modes)
NOT_WITH_MODAL_DATA = ("n_modes", "damping_model", "rayleigh_frequencies", "rayleigh_ratios")
#: the data errors of modal_guideway / load_modal_data, reported as guideway.modal_data=<file>
_DATA_NAMES = ("modal_data", "x", "shapes", "frequencies")


_NORM_TYPE: Any = Literal[NORMALISATIONS] | None  # type: ignore[valid-type]


def with_modal_keys(model: Any, name: str) -> Any:
    """The pydantic table model ``model`` with the keys of :data:`MODAL_KEYS` added."""
    return create_model(
        name, __base__=model, __module__=model.__module__, __doc__=model.__doc__,
        modal_data=(str | None, Field(None, description="a path to a .csv or .npz file of "
                                                        "modal data (relative to the case file)")),
        normalisation=(_NORM_TYPE, Field(None, description=choice_words(NORMALISATIONS))),
        modal_data_sha256=(str | None, Field(None, description="the SHA-256 (hex) of the "
                                                               "modal_data file")))


def has_modal_keys(values: dict[str, Any], where: str) -> bool:
    """Whether a table's given entries name modal data; refuses ``normalisation`` or
    ``modal_data_sha256`` without ``modal_data``."""
    if values.get("modal_data") is not None:
        return True
    for key in MODAL_KEYS[1:]:
        if values.get(key) is not None:
            err = ParameterError(key, values[key], "no value without modal_data (a file of "
                                 "modal data)")
            raise err.within(where) if where else err
    return False


def _resolve(path: str, base_dir: str | os.PathLike | None) -> Path:
    p = Path(path)
    return p if p.is_absolute() or base_dir is None else Path(base_dir) / p


def _options(values: dict[str, Any], base: Any, where: str, inherit: bool) -> dict[str, Any]:
    """The keyword arguments of :func:`load_modal_data` from the table's entries and the base
    guideway (a preset's, the case's or None); ``inherit``: the entry re-reads the base's own
    modal data (its damping and normalisation are the defaults)."""
    for key in NOT_WITH_MODAL_DATA:
        if values.get(key) is not None:
            raise ParameterError(f"{where}.{key}", values[key], "no value with modal_data (the "
                                 "file gives the modes; damping: damping_ratio for all modes "
                                 "or damping_table, one per mode)", param=key)
    if values.get("damping_ratio") is not None and values.get("damping_table") is not None:
        raise ParameterError(f"{where}.damping_table", values["damping_table"], "no value "
                             f"together with {where}.damping_ratio (one of the two)",
                             param="damping_table")
    kw: dict[str, Any] = {}
    for key in ("span_length", "mass_per_length", "bending_stiffness", "span_type"):
        v = values.get(key, getattr(base, key, None) if base is not None else None)
        if v is not None:
            kw[key] = v
    for key in ("span_length", "mass_per_length"):
        if key not in kw:
            raise ParameterError(f"{where}.{key}", Shown("<missing>"), "a finite number > 0 "
                                 f"({'m' if key == 'span_length' else 'kg/m'}), required with "
                                 "modal_data unless a preset is given", param=key)
    if values.get("damping_table") is not None:
        kw["damping"] = tuple(values["damping_table"])
    elif values.get("damping_ratio") is not None:
        kw["damping"] = values["damping_ratio"]
    elif inherit:
        kw["fallback_damping"] = base.modal_damping
    elif base is not None and base.damping_model == "modal":
        kw["fallback_damping"] = base.damping_ratio
    norm = values.get("normalisation")
    if norm is None and inherit:
        norm = base.normalisation
    kw["normalisation"] = norm or "unit"
    return kw


def _data_error(exc: ParameterError, where: str, path: Path) -> ParameterError:
    """A data error of the file as one error naming the key and the file."""
    detail = "" if exc.name == "modal_data" else f" (the file's {exc.name}: {exc.value})"
    return ParameterError(f"{where}.modal_data", str(path), exc.allowed + detail,
                          param="modal_data")


def modal_from_values(values: dict[str, Any], base: Any, *, where: str = "guideway",
                      base_dir: str | os.PathLike | None = None, written: Any = None,
                      arrays: dict[str, np.ndarray] | None = None) -> ModalGuideway:
    """The :class:`~maglevsim.model.modal_data.ModalGuideway` of a table's entries (keys and types
    checked), starting from ``base`` (a preset's guideway, the case's, or None).

    Parameters
    ----------
    values : dict
        The table's given entries (``modal_data``, ``normalisation``, ``span_length``, ...).
        Without ``modal_data``, ``base`` must be a ModalGuideway: its file is re-read with the
        entries' options (a ``[[passage.units]]`` entry of a modal case).
    base : Guideway or None
    where : str
        The table's dotted path, for the errors.
    base_dir : path, optional
        Relative ``modal_data`` paths are taken from it (the case file's directory).
    written : dict, optional
        The table as written (an error shows the value written there).
    arrays : dict, optional
        The data as stored in a result file (:mod:`maglevsim.io.modal`: ``x``, ``shapes``
        normalised, ``frequencies``, ``damping``): the guideway is rebuilt from them, bit for
        bit, and the file is not read.

    Raises
    ------
    ParameterError
        Naming the key; a problem with the data names ``<where>.modal_data`` and the file.
    """
    values = dict(values)
    inherit = values.get("modal_data") is None
    if inherit:
        if not isinstance(base, ModalGuideway) or not base.source:
            raise ParameterError(f"{where}.modal_data", Shown("<missing>"), "a path to a .csv "
                                 "or .npz file of modal data", param="modal_data")
        if not any(v is not None for k, v in values.items()):
            return base
        values["modal_data"] = base.source
    path = _resolve(values["modal_data"], base_dir)
    kw = _options(values, base, where, inherit)
    try:
        if arrays is not None:
            kw.pop("fallback_damping", None)
            norm = kw.pop("normalisation")
            damping = kw.pop("damping", arrays["damping"])
            return rebuild_modal_guideway(arrays["x"], arrays["shapes"], arrays["frequencies"],
                                          damping=damping, source=str(path),
                                          source_sha256=values.get("modal_data_sha256") or "",
                                          normalisation=norm, **kw)
        gw = load_modal_data(path, **kw)
    except ParameterError as exc:
        if exc.name in _DATA_NAMES:
            raise _data_error(exc, where, path) from None
        name = {"damping": "damping_table" if "damping_table" in values
                else "damping_ratio"}.get(exc.name, exc.name)
        shown = (written or {}).get(name, exc.value) if isinstance(written, dict) else exc.value
        raise ParameterError(f"{where}.{name}", shown, exc.allowed, param=name) from None
    want = values.get("modal_data_sha256")
    if want is not None and want.lower() != gw.source_sha256:
        raise ParameterError(f"{where}.modal_data", str(path), f"the file whose SHA-256 is "
                             f"{want} ({where}.modal_data_sha256; the case was written with "
                             f"it): this file's is {gw.source_sha256[:16]}..., it has changed",
                             param="modal_data")
    return gw


def modal_lines(gw: ModalGuideway, toml_value) -> list[str]:
    """The ``[guideway]`` table of a written case file for user modal data: the file's path
    (absolute), its SHA-256, the options it is read with and the damping of every mode."""
    if not gw.source:
        raise ParameterError("guideway", Shown("<ModalGuideway>"), "user modal data read from "
                             "a file (load_modal_data or a case file's modal_data) to write "
                             "them to a case file: this one was built from arrays (write them "
                             "with maglevsim.model.modal_data.write_modal_csv and load that file)")
    src = str(Path(gw.source).resolve())
    return [
        "[guideway]",
        f"modal_data = {toml_value(src)}  # the file of modal data (.csv or .npz)",
        f"modal_data_sha256 = {toml_value(gw.source_sha256)}  # of that file, checked",
        f"normalisation = {toml_value(gw.normalisation)}  # what the file's shapes are",
        f"span_type = {toml_value(gw.span_type)}",
        f"span_length = {toml_value(gw.span_length)}  # m",
        f"bending_stiffness = {toml_value(gw.bending_stiffness)}  # N m^2 (y_m, v_c only)",
        f"mass_per_length = {toml_value(gw.mass_per_length)}  # kg/m",
        f"damping_table = {toml_value(list(gw.modal_damping))}  # one ratio per mode",
    ]

