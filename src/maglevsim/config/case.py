"""TOML case files <-> validated models; the only module that reads case files.

A case file holds one :class:`maglevsim.Case`: a ``[vehicle]`` table with the fields of
:class:`maglevsim.Vehicle`, a ``[guideway]`` table with those of :class:`maglevsim.Guideway`
and an optional ``[solver]`` table with those of :class:`maglevsim.SolverSettings`. Every value
is a plain number in SI units (m, kg, N/m, N s/m, N m^2, kg/m, s); per-magnet quantities
(``magnet_mass``, ``primary_*``, ``secondary_*``) are those of **one** magnet, exactly as
:class:`~maglevsim.Vehicle` holds them.

Instead of spelling a case out, a file may start from a published one::

    name = "stiffer secondary"
    preset = "cai-chen"            # or "cai-chen-corrected" (maglevsim.presets)

    [preset_options]               # the arguments of the preset function
    n_cars = 2
    n_magnets = 8                  # per-magnet values of the preset are Table 1's / 8
    guideway = "single"            # or "two-span"

    [vehicle]                      # anything given here overrides the preset's value
    secondary_stiffness = 5000.0   # N/m, per magnet

With a preset, ``vehicle.n_cars``, ``vehicle.n_magnets`` and ``guideway.span_type`` may be given
instead of the ``[preset_options]`` entries (the preset is then built with them); giving both
with different values is an error. Without a preset, the fields that have no default in the
model classes (the masses, the suspension constants, the span, EI and m) are required.

Validation is generated from one table, :mod:`maglevsim.model.params`: the pydantic models of the
tables below (:class:`VehicleTable`, ...) are built from it and check keys (an unknown key is an
error with a suggestion) and types (strict: ``1.5`` is not a count, ``"45700"`` not a number);
the values then go to the same constructors as in the Python API, which check the ranges
(numbers finite; masses, stiffnesses, lengths and EI > 0; dampings >= 0; damping ratio in
[0, 1); counts integers >= 1). Every problem is raised as one
:class:`maglevsim.errors.ParameterError` whose one-line message names the parameter by its
dotted path (``vehicle.car_body_mass``), the value and what is allowed, in the words of the
API's message. Physics modules never import this module.

Examples
--------
>>> case = case_from_dict({"preset": "cai-chen", "preset_options": {"n_magnets": 4},
...                        "guideway": {"n_modes": 3}})
>>> case.vehicle.n_magnets, case.vehicle.magnet_mass, case.guideway.n_modes
(4, 254.0, 3)
>>> case_from_dict({"vehicle": {"car_body_mas": 1.0}})
Traceback (most recent call last):
...
maglevsim.errors.ParameterError: vehicle.car_body_mas=1.0 is not allowed: expected a known key \
(did you mean 'car_body_mass'?)
"""

from __future__ import annotations

import dataclasses
import difflib
import json
import os
import re
import tomllib
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, get_args, get_origin

import numpy as np
from pydantic import BaseModel, Field, ValidationError

from ..errors import MISSING, ParameterError, Shown, choice_words
from ..model import params, presets
from ..model.case import Case, SolverSettings
from ..model.guideway import KIND_TABLE, Guideway
from ..model.params import PER_MAGNET_FIELDS
from ..model.vehicle import Vehicle
from .irregularity import IrregularityTable
from .modal import has_modal_keys, modal_from_values, modal_lines, with_modal_keys
from .overrides import apply_overrides, default_case_path  # noqa: F401  (re-exported)
from .tables import _make, _required, _Table, _table_lines, _table_model, _toml_str, _toml_value

__all__ = [
    "CaseFile",
    "VehicleTable",
    "GuidewayTable",
    "SolverTable",
    "PresetOptions",
    "load_case",
    "load_default_case",
    "default_case_path",
    "case_from_dict",
    "case_to_toml",
    "apply_overrides",
    "MISSING",
    "PER_MAGNET_FIELDS",
]


# ---------------------------------------------------------------------------------- models
if TYPE_CHECKING:  # generated at run time; to a type checker each is a _Table
    VehicleTable = _Table
    GuidewayTable = _Table
    SolverTable = _Table
    PresetOptions = _Table
else:
    VehicleTable = _table_model(
        "VehicleTable", params.VEHICLE,
        "The ``[vehicle]`` table: fields of :class:`maglevsim.Vehicle` (per-magnet values).")
    GuidewayTable = _table_model(
        "GuidewayTable", params.GUIDEWAY,
        "The ``[guideway]`` table: fields of :class:`maglevsim.Guideway`.")
    GuidewayTable = with_modal_keys(GuidewayTable, "GuidewayTable")  # user modal data
    SolverTable = _table_model(
        "SolverTable", params.SOLVER,
        "The ``[solver]`` table: fields of :class:`maglevsim.SolverSettings`.")
    PresetOptions = _table_model(
        "PresetOptions", params.PRESET_OPTIONS,
        "The ``[preset_options]`` table: the shape arguments of the preset function.")

#: case-file table -> (its model, its parameters)
_TABLES = {"vehicle": (VehicleTable, params.VEHICLE), "guideway": (GuidewayTable, params.GUIDEWAY),
           "solver": (SolverTable, params.SOLVER)}


# ------------------------------------------------------- the [passage] table (issue 11)
# a viaduct as built and a speed profile: keys and types here, values by the constructors of
# maglevsim.model.viaduct (built by maglevsim.config.passage, not part of the Case)
from ..model.viaduct import PROFILE, UNIT_ENTRY, VIADUCT  # noqa: E402

if TYPE_CHECKING:
    PassageUnitTable = _Table
    PassageSpeedTable = _Table
else:
    PassageUnitTable = _table_model(
        "PassageUnitTable", {**UNIT_ENTRY, **params.GUIDEWAY},
        "A ``[[passage.units]]`` entry: ``count``, ``start`` and any ``[guideway]`` key.")
    PassageUnitTable = with_modal_keys(PassageUnitTable, "PassageUnitTable")  # modal data
    PassageSpeedTable = _table_model(
        "PassageSpeedTable", PROFILE,
        "The ``[passage.speed]`` table: the fields of "
        ":class:`maglevsim.model.viaduct.SpeedProfile`.")


class PassageTable(_Table):
    """The ``[passage]`` table (:mod:`maglevsim.config.passage`)."""

    approach: float | None = Field(None, description=VIADUCT["approach"].allowed)
    exit: float | None = Field(None, description=VIADUCT["exit"].allowed)
    units: list[PassageUnitTable] | None = Field(  # type: ignore[valid-type]
        None, description="a non-empty array of tables [[passage.units]]")
    speed: PassageSpeedTable | None = Field(  # type: ignore[valid-type]
        None, description="a table")


from .ems import EmsTable, ems_from_table, ems_lines  # noqa: E402  (needs _table_model)


class CaseFile(_Table):
    """A whole case file (top level)."""

    name: str | None = Field(None, description="a string")
    preset: Literal[tuple(presets.PRESETS)] | None = Field(  # type: ignore[valid-type]
        None, description=choice_words(presets.PRESETS))
    preset_options: PresetOptions | None = Field(None, description="a table")
    vehicle: VehicleTable | None = Field(None, description="a table")
    guideway: GuidewayTable | None = Field(None, description="a table")
    solver: SolverTable | None = Field(None, description="a table")
    # a single passage (maglevsim.runs.passage; read by passage_config.load_passage, not the Case)
    passage: PassageTable | None = Field(None, description="a table")
    ems: EmsTable | None = Field(None, description="a table")  # EMS magnets: config_ems.py
    # a rough guideway (maglevsim.model.irregularity; the table's model: config_irregularity)
    irregularity: IrregularityTable | None = Field(None, description="a table")


# ---------------------------------------------------------------------------------- errors
_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def _dotted(loc: tuple) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            key = part if _BARE_KEY.match(part) else json.dumps(part)
            out += ("." if out else "") + key
    return out


def _shown(value: Any) -> Any:
    if isinstance(value, dict):
        return Shown("{...}")
    return value


def _model_at(loc: tuple) -> type[BaseModel] | None:
    """The table model that holds the key at the end of ``loc``."""
    model: type[BaseModel] = CaseFile
    for part in loc[:-1]:
        if isinstance(part, int):
            continue
        field = model.model_fields.get(part)
        if field is None:
            return None
        sub = _table_type(field.annotation)
        if sub is None:
            return model
        model = sub
    return model


def _table_type(annotation: Any) -> type[BaseModel] | None:
    for arg in (annotation, *getattr(annotation, "__args__", ())):
        if get_origin(arg) is list:  # an array of tables ([[passage.units]])
            sub = _table_type(get_args(arg)[0])
            if sub is not None:
                return sub
            continue
        if isinstance(arg, type) and issubclass(arg, BaseModel):
            return arg
    return None


def _literal_values(annotation: Any) -> list[str]:
    """The string values of the ``Literal`` inside ``annotation`` (``Literal[...] | None``)."""
    for arg in (annotation, *getattr(annotation, "__args__", ())):
        if get_origin(arg) is Literal:
            return [str(a) for a in get_args(arg)]
    return []


def _from_validation_error(exc: ValidationError) -> ParameterError:
    """One :class:`ParameterError` for the first problem pydantic found (a key or a type)."""
    err = exc.errors(include_url=False)[0]
    loc = tuple(err["loc"])
    name = _dotted(loc) or "case"
    value = err.get("input", MISSING)
    model = _model_at(loc)
    key = next((p for p in reversed(loc) if isinstance(p, str)), None)
    field = model.model_fields.get(key) if (model is not None and key is not None) else None
    kind = err["type"]
    if kind == "extra_forbidden":
        known = list(model.model_fields) if model is not None else []
        close = difflib.get_close_matches(str(loc[-1]), known, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else f" ({choice_words(known)})"
        return ParameterError(name, _shown(value), "a known key" + hint, param=key)
    if kind in ("model_type", "model_attributes_type", "dict_type") or not loc:
        return ParameterError(name, _shown(value), "a table", param=key)
    allowed = field.description if (field is not None and field.description) else err["msg"]
    if kind == "literal_error" and isinstance(value, str) and field is not None:
        close = difflib.get_close_matches(value, _literal_values(field.annotation), n=1)
        if close:
            allowed += f" (did you mean {close[0]!r}?)"
    return ParameterError(name, _shown(value), allowed, param=key)


def _validate(d: Any) -> CaseFile:
    if not isinstance(d, dict):
        raise ParameterError("case", type(d).__name__, "a table (dict) of case-file entries")
    try:
        return CaseFile.model_validate(d)
    except ValidationError as exc:
        raise _from_validation_error(exc) from None


# ---------------------------------------------------------------------------------- build
def _agree(name: str, option: Any, table_name: str, table: dict[str, Any], key: str) -> Any:
    """Merge a ``[preset_options]`` entry with the same quantity given in a table, checked.

    The value goes to the preset function, not to a constructor, so it is checked here, named
    where it was written (``preset_options.n_cars`` or ``vehicle.n_cars``).
    """
    other = table.pop(key, None)
    if option is not None and other is not None and option != other:
        raise ParameterError(f"{table_name}.{key}", other,
                             f"the same value as preset_options.{name}={option!r} (or only one "
                             "of the two)", param=key)
    where, label, value = (("preset_options", name, option) if option is not None
                           else (table_name, key, other))
    if value is None:
        return None
    try:
        return params.PRESET_OPTIONS[name].check(value, label)
    except ParameterError as exc:
        raise exc.within(where) from None


def _any_preset() -> str:
    return " or ".join(repr(p) for p in presets.PRESETS)


def _build(model: CaseFile, d: dict[str, Any], base_dir: str | os.PathLike | None = None,
           modal_arrays: dict[str, Any] | None = None) -> Case:
    given: dict[str, dict[str, Any]] = {
        t: (getattr(model, t).given() if getattr(model, t) is not None else {}) for t in _TABLES}
    veh, gw, sol = given["vehicle"], given["guideway"], given["solver"]
    modal = has_modal_keys(gw, "guideway")  # user modal data (config_modal.py)
    bases: dict[str, Any] = {t: None for t in _TABLES}
    name = model.name or ""
    if model.preset is not None:
        opts = model.preset_options or PresetOptions()
        n_cars = _agree("n_cars", opts.n_cars, "vehicle", veh, "n_cars")
        n_magnets = _agree("n_magnets", opts.n_magnets, "vehicle", veh, "n_magnets")
        span_type = _agree("guideway", opts.guideway, "guideway", gw, "span_type")
        try:
            base = presets.get(model.preset, n_cars=n_cars or 1, n_magnets=n_magnets or 1,
                               guideway=span_type or "single",
                               **({"table1": opts.table1} if opts.table1 is not None else {}))
        except ParameterError as exc:  # pragma: no cover - the options are validated above
            raise exc.within("preset_options") from None
        bases = {"vehicle": base.vehicle, "guideway": base.guideway, "solver": base.solver}
        name = model.name if model.name is not None else base.name
    elif model.preset_options is not None:
        raise ParameterError("preset_options", Shown("{...}"),
                             "a [preset_options] table only together with preset = "
                             + _any_preset())
    else:
        for table, cls in (("vehicle", Vehicle), ("guideway", Guideway)):
            if getattr(model, table) is None:
                raise ParameterError(table, MISSING,
                                     f"a [{table}] table (or preset = {_any_preset()})")
            for key in _required(cls):
                if key not in given[table] and not (modal and key == "bending_stiffness"):
                    raise ParameterError(f"{table}.{key}", MISSING,
                                         f"{_TABLES[table][1][key].allowed}, required unless "
                                         "a preset is given", param=key)
    vehicle = _make(Vehicle, "vehicle", bases["vehicle"], veh, d.get("vehicle"))
    if modal:
        guideway = modal_from_values(gw, bases["guideway"], base_dir=base_dir,
                                     written=d.get("guideway"), arrays=modal_arrays)
    else:
        guideway = _make(Guideway, "guideway", bases["guideway"], gw, d.get("guideway"))
    solver = _make(SolverSettings, "solver", bases["solver"], sol, d.get("solver"))
    ems = None if model.ems is None else ems_from_table(model.ems, d.get("ems"))
    from .irregularity import irregularity_from_table

    irr = irregularity_from_table(model.irregularity, d.get("irregularity"))
    return Case(vehicle=vehicle, guideway=guideway, solver=solver, name=name, ems=ems,
                irregularity=irr)


def case_from_dict(d: dict, *, base_dir: str | os.PathLike | None = None,
                   modal_arrays: dict[str, Any] | None = None) -> Case:
    """Validate a case-file dict (as read from TOML) and build the :class:`~maglevsim.Case`.

    Parameters
    ----------
    d : dict
        Top-level keys ``name``, ``preset``, ``preset_options``, ``vehicle``, ``guideway``,
        ``solver`` (module docstring). ``None`` values count as not given, so
        ``case_from_dict(case.to_dict())`` rebuilds ``case``.
    base_dir : path, optional
        Where relative file paths of the case (``guideway.modal_data``) are taken from (the
        case file's directory; default: the working directory).
    modal_arrays : dict, optional
        The user modal data of ``guideway.modal_data`` as a result file stores them
        (:mod:`maglevsim.io.modal`): used instead of reading the file.

    Returns
    -------
    Case

    Raises
    ------
    ParameterError
        On the first value, key or table that is not allowed, naming it by dotted path.

    Examples
    --------
    >>> case = case_from_dict({"preset": "cai-chen-corrected", "vehicle": {"n_cars": 2}})
    >>> case.name, case.vehicle.n_cars, case.vehicle.primary_stiffness
    ('cai-chen-corrected', 2, 1450000.0)
    """
    return _build(_validate(d), d, base_dir, modal_arrays)


def load_case(path: str | os.PathLike) -> Case:
    """Read a TOML case file.

    Parameters
    ----------
    path : str or path-like
        The file (UTF-8 TOML, module docstring).

    Returns
    -------
    Case

    Raises
    ------
    ParameterError
        If the file cannot be read or is not valid TOML (naming the file), or if a value is not
        allowed (the message starts with the file name, then names the parameter).
    """
    p = Path(path)
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise ParameterError("case file", str(p),
                             f"a readable TOML file ({exc.strerror or exc})") from None
    try:
        doc = tomllib.loads(data.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise ParameterError("case file", str(p), f"a UTF-8 text file ({exc.reason})") from None
    except tomllib.TOMLDecodeError as exc:
        msg = " ".join(str(exc).split())
        raise ParameterError("case file", str(p), f"valid TOML ({msg})") from None
    except RecursionError:  # tomllib parses nested arrays and inline tables recursively
        raise ParameterError("case file", str(p), "a case file without arrays or inline "
                             "tables nested thousands of levels deep (a case file nests at "
                             "most 3)") from None
    try:
        case = case_from_dict(doc, base_dir=p.parent)
    except ParameterError as exc:
        raise exc.in_file(p) from None
    if case.irregularity is not None:  # its files relative to the case file
        from ..model.irregularity import resolve_paths

        case = dataclasses.replace(case, irregularity=resolve_paths(case.irregularity,
                                                                    p.parent))
    return case


def load_default_case() -> Case:
    """The shipped default case: preset ``cai-chen-corrected``, 2 cars x 8 magnets, single span.

    Table 1 corrected (as printed it is no vehicle: ``maglevsim.model.plausibility``), read per car.

    >>> load_default_case() == presets.cai_chen_corrected(n_cars=2, n_magnets=8)
    True
    """
    return load_case(default_case_path())


# ---------------------------------------------------------------------------------- write
def case_to_toml(case: Case) -> str:
    """Write ``case`` as a self-contained TOML case file (every value explicit, no preset).

    ``case_from_dict(tomllib.loads(case_to_toml(case))) == case``: floats are written with
    ``repr`` so they read back exactly; optional values that are ``None`` are left out. A
    guideway of user modal data is written as its file's absolute path, the file's SHA-256
    (checked when read), its normalisation and every mode's damping ratio
    (:func:`maglevsim.config.modal.modal_lines`); one built from arrays (no file) is refused.

    Examples
    --------
    >>> case = presets.cai_chen(n_cars=2, n_magnets=8)
    >>> case_from_dict(tomllib.loads(case_to_toml(case))) == case
    True
    """
    lines = ["# maglevsim case file: SI units (m, kg, s, N); per-magnet values are of one magnet",
             ""]
    if case.name:
        lines += [f"name = {_toml_str(case.name)}", ""]
    lines += _table_lines("vehicle", case.vehicle, params.VEHICLE) + [""]
    if int(np.max(case.guideway.modes.kind)) >= KIND_TABLE:  # user modal data: their file
        lines += modal_lines(case.guideway, _toml_value) + [""]  # type: ignore[arg-type]
    else:
        lines += _table_lines("guideway", case.guideway, params.GUIDEWAY) + [""]
    lines += _table_lines("solver", case.solver, params.SOLVER)
    if case.ems is not None:
        lines += [""] + ems_lines(case.ems)
    if case.irregularity is not None:
        from .irregularity import irregularity_lines

        lines += [""] + irregularity_lines(case.irregularity, _toml_value)
    return "\n".join(lines) + "\n"
