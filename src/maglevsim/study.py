"""Design studies: a base case, a grid over any case parameter, one multi-dimensional Dataset.

A study file (TOML) names a base case and the axes of a grid::

    name = "span length x speed"
    grid = "product"                   # or "zip": all axes of one length, one dimension "point"
    coupling = "coupled"               # when coupling is not an axis
    max_points = 1000                  # refused above it unless yes=True (--yes)
    stability = false                  # true: each point's spectral radius of the unit-to-
                                       # unit map, stable (0/1), margin (maglevsim.stability_map)
    # bridge = { static_correction = true, checks = ["maglev-deflection"] }
    #                                  # a [passage] base case: each passage's bridge figures
    #                                  # (maglevsim.batch.passage_bridge), checks relative to
    #                                  # this file

    [case]                             # the base case: a case file's content ...
    preset = "cai-chen"
    guideway = { n_modes = 4 }
    # case = "my_case.toml"            # ... or the path of a case file (relative to this file)

    [axes]                             # one dimension per axis, in this order
    "guideway.span_length" = "20:30:6" # START:STOP:NUM (both ends included) or a list
    speed = [50.0, 100.0, 150.0]       # exactly one of speed (m/s) and speed_ratio (v/v_c)

    [linked]                           # parameters that change along an axis (one value each)
    "guideway.n_modes" = { axis = "guideway.span_length", values = [4, 4, 4, 5, 5, 5] }

    [limits]                           # optional, each with its source
    deflection_limit = "L/800"         # max |w| <= L / 800 (L: the span length of the point)
    acceleration_limit_g = 0.05        # max car-body acceleration <= 0.05 g
    sperling_limit = 2.5               # Sperling Wz of every car <= 2.5

    [optimum]                          # optional: the design that meets every limit
    minimise = "guideway.mass_per_length"   # at least this (a case parameter or an axis)

An axis is ``speed``, ``speed_ratio``, ``coupling``, ``vehicle.<field>``,
``guideway.<field>``, ``solver.<field>`` (the keys of a case file's tables,
:data:`maglevsim.model.params.TABLES`) or ``preset_options.<n_cars|n_magnets|guideway>``. Every
point's case is the base case file with the point's values written into it, built by
:func:`maglevsim.config.case_from_dict`: a value means exactly what it means in a case file
(with a preset, ``vehicle.n_magnets`` rebuilds the preset with that many magnets, so the
per-magnet values scale). Each axis value is checked against the parameter table
(:meth:`maglevsim.model.params.Param.check`), so a bad study file gets the one-line
:class:`~maglevsim.errors.ParameterError` of a bad case file.

:func:`run` runs every point to the steady state with the sweep's runner
(:func:`maglevsim.batch.sweep.run_points`: process pool, Dask, checkpoints; bit for bit the
serial result) and returns one :class:`xarray.Dataset` with a dimension per axis (plus ``xi``
and ``car`` where a metric has them) holding every metric of
:data:`maglevsim.runs.schema.SWEEP_FIELDS`, ``max_deflection_ratio``, the speed ratio, v_c and y_m
of each point; the study file's text and the version are attributes. :func:`save` /
:func:`load` write and read it as netCDF.

A base case with a ``[passage]`` table makes every point a single passage over its viaduct at
a constant speed (:mod:`maglevsim.batch.passage_sweep`): the axes may then also be
``passage.approach``, ``passage.exit`` and ``passage.units.<i>.<key>`` (entry ``i``, 0-based,
of ``[[passage.units]]``; ``count``, ``start`` or a ``[guideway]`` key); ``speed`` is the
operating axis (not ``speed_ratio``), and limits, an optimum and ``stability`` are not yet
offered there.

Limits and the optimum: the operating axes (``speed``, ``speed_ratio``) are the conditions a
design must stand; every other axis is a design choice. A design meets the limits when every
limit holds at every speed of the study (:func:`feasible`); :func:`optimum` is the feasible
design with the least ``minimise`` value (the first in grid order on a tie).
"""

from __future__ import annotations

import copy
import difflib
import math
import numbers
import os
import re
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from .errors import MISSING, ParameterError, Shown, choice_words
from .model import params
from .model.params import Param

__all__ = ["Study", "Axis", "parse", "load_study", "run", "save", "load", "feasible",
           "optimum", "checks", "design_dims", "example_text", "axis_names",
           "DEFAULT_MAX_POINTS", "GRIDS", "OPERATING", "shipped", "SHIPPED"]

#: the grid kinds
GRIDS = ("product", "zip")
#: cap on the number of points unless the study file states another (``max_points``)
DEFAULT_MAX_POINTS = 1000
#: axes that are operating conditions, not design choices
OPERATING = ("speed", "speed_ratio")
#: the top-level keys of a study file
_TOP = ("name", "grid", "coupling", "max_points", "case", "axes", "linked", "limits", "optimum",
        "stability", "bridge")
_LIMITS = ("deflection_limit", "acceleration_limit_g", "sperling_limit", "a_w_limit")
#: the shipped study files (``maglevsim/data/studies``)
SHIPPED = ("fig3", "fig5")

_SPEED = Param("speed", "float", "vehicle speed v", "m/s", lo=0.0, lo_open=True)
_RATIO = Param("speed_ratio", "float", "speed ratio v / v_c", lo=0.0, lo_open=True)
_GRAVITY = 9.81


def _coupling_param() -> Param:
    from .solver import SCHEMES

    return Param("coupling", "choice", "coupling scheme", choices=tuple(SCHEMES))


def axis_names() -> dict[str, Param]:
    """Every name an axis may have -> its :class:`~maglevsim.model.params.Param`."""
    out = {"speed": _SPEED, "speed_ratio": _RATIO, "coupling": _coupling_param()}
    for table, entries in params.TABLES.items():
        out.update({f"{table}.{k}": p for k, p in entries.items()})
    out.update({f"preset_options.{k}": p for k, p in params.PRESET_OPTIONS.items()})
    from .model.ems import CONTROLLER, MAGNET  # EMS cases ([ems]): stability_map.ems_study

    out.update({f"ems.magnet.{k}": p for k, p in MAGNET.items()})
    out.update({f"ems.controller.{k}": p for k, p in CONTROLLER.items()})
    from .study_rough import axis_names as rough_axes  # irregularity.<key> (rough studies)

    out.update(rough_axes())
    return out


@dataclass(frozen=True)
class Axis:
    """One axis of the grid: its name (a dotted case-file path), values and parameter."""

    name: str
    values: tuple
    param: Param

    def __len__(self) -> int:
        return len(self.values)


@dataclass(frozen=True)
class Study:
    """A parsed, checked study file (:func:`parse`)."""

    base: dict
    axes: tuple[Axis, ...]
    linked: dict[str, tuple[str, tuple]] = field(default_factory=dict)
    grid: str = "product"
    coupling: str = "coupled"
    name: str = ""
    max_points: int = DEFAULT_MAX_POINTS
    limits: dict = field(default_factory=dict)
    optimum: dict = field(default_factory=dict)
    text: str = ""
    file: str | None = None
    stability: bool = False  # add each point's spectral radius (maglevsim.stability_map)
    base_dir: str | None = None  # where the base case's relative paths (modal_data) start
    bridge: Any = None  # passage studies: a passage_sweep_bridge.BridgeMetrics, or None

    @property
    def dims(self) -> tuple[str, ...]:
        """The dataset's grid dimensions."""
        return ("point",) if self.grid == "zip" else tuple(a.name for a in self.axes)

    @property
    def shape(self) -> tuple[int, ...]:
        if self.grid == "zip":
            return (len(self.axes[0]),)
        return tuple(len(a) for a in self.axes)

    @property
    def n_points(self) -> int:
        return math.prod(self.shape)

    @property
    def speed_axis(self) -> Axis:
        return next(a for a in self.axes if a.name in OPERATING)

    def with_axis(self, name: str, values: Any) -> Study:
        """A copy with the values of axis ``name`` replaced (checked; linked values must
        keep their length)."""
        axes = tuple(replace(a, values=_values(a.param, values, f"axes.{name}"))
                     if a.name == name else a for a in self.axes)
        if all(a.name != name for a in self.axes):
            raise ParameterError("axis", name, choice_words([a.name for a in self.axes]))
        return replace(self, axes=axes)

    def points(self) -> list[dict[str, Any]]:
        """Every point's values (axis and linked name -> value), in grid (C) order."""
        if self.grid == "zip":
            idx = [(i,) * len(self.axes) for i in range(len(self.axes[0]))]
        else:
            idx = list(np.ndindex(*self.shape))
        out = []
        for ix in idx:
            point = {a.name: a.values[i] for a, i in zip(self.axes, ix, strict=True)}
            for lname, (aname, values) in self.linked.items():
                k = [a.name for a in self.axes].index(aname)
                point[lname] = values[ix[k]]
            out.append(point)
        return out


# ---------------------------------------------------------------------------------- parsing
_RANGE = re.compile(r"^\s*([^:]+):([^:]+):([^:]+)\s*$")


def _range(name: str, text: str, p: Param) -> list:
    form = "START:STOP:NUM (NUM values from START to STOP, both included) or a list"
    m = _RANGE.match(text)
    if m is None:
        raise ParameterError(name, text, form)
    try:
        start, stop = float(m.group(1)), float(m.group(2))
    except ValueError:
        raise ParameterError(name, text, f"{form}, with START and STOP numbers") from None
    try:
        num = int(m.group(3))
    except ValueError:
        raise ParameterError(name, text, f"{form}, with NUM an integer >= 1") from None
    if num < 1:
        raise ParameterError(name, text, f"a non-empty range: {form}, with NUM >= 1 "
                             f"(NUM={num})")
    if num == 1 and start != stop:
        raise ParameterError(name, text, "START:START:1 for one value, or NUM >= 2")
    if num > 1 and not (math.isfinite(start) and math.isfinite(stop)) or (
            num > 1 and start == stop):
        raise ParameterError(name, text, f"{form}, with finite START != STOP")
    values = np.linspace(start, stop, num)
    if p.kind == "int":
        if not np.all(values == np.round(values)):
            raise ParameterError(name, text, f"a range of integers for {p.name} "
                                 f"({p.allowed}): START:STOP:NUM with integer steps")
        return [int(v) for v in np.round(values)]
    return [float(v) for v in values]


def _values(p: Param, given: Any, name: str) -> tuple:
    """The checked values of an axis (a list or a range string)."""
    if isinstance(given, str) and p.kind in ("float", "int"):
        items = _range(name, given, p)
    elif isinstance(given, list):
        items = given
    else:
        raise ParameterError(name, _shown(given), f"a list of values ({p.allowed}) or "
                             "START:STOP:NUM" if p.kind in ("float", "int") else
                             f"a list of values ({p.allowed})", param=p.name)
    if not items:
        raise ParameterError(name, Shown("[]"), f"a non-empty list of values ({p.allowed})",
                             param=p.name)
    out = []
    for i, v in enumerate(items):
        if p.kind == "float" and isinstance(v, bool):
            raise ParameterError(f"{name}[{i}]", v, p.allowed, param=p.name)
        checked = p.check(v, f"{name}[{i}]")
        out.append(float(checked) if p.kind == "float" else checked)
    if len(set(map(repr, out))) != len(out):
        dup = next(v for v in out if [repr(x) for x in out].count(repr(v)) > 1)
        raise ParameterError(name, Shown(repr(dup)), "a list of distinct values (a value "
                             "given twice)", param=p.name)
    return tuple(out)


def _shown(value: Any) -> Any:
    return Shown("{...}") if isinstance(value, dict) else value


def _unknown(name: str, key: str, known: list[str], value: Any = MISSING) -> ParameterError:
    close = difflib.get_close_matches(key, known, n=1, cutoff=0.6)
    hint = (f" (did you mean {close[0]!r}?)" if close else f" ({choice_words(known)})")
    return ParameterError(name, _shown(value), "a known key" + hint, param=key)


def _axis_param(where: str, key: str, known: dict[str, Param]) -> Param:
    if key in known:
        return known[key]
    if key.split(".", 1)[0] == "passage":  # a [passage] table's entry (passage_sweep.py)
        from .batch.passage_sweep import axis_param

        try:
            return axis_param(key)
        except ParameterError as exc:
            raise ParameterError(f"{where}.{key}", MISSING, exc.allowed, param=key) from None
    table = key.split(".", 1)[0]
    if "." in key and table in ("vehicle", "guideway", "solver", "preset_options"):
        fields = [k for k in known if k.startswith(table + ".")]
        close = difflib.get_close_matches(key, fields, n=1, cutoff=0.6)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ParameterError(f"{where}.{key}", MISSING, f"a parameter of [{table}]: "
                             f"{key.split('.', 1)[1]!r} does not exist{hint}", param=key)
    close = difflib.get_close_matches(key, list(known), n=1, cutoff=0.6)
    hint = (f" (did you mean {close[0]!r}?)" if close else
            " (speed, speed_ratio, coupling, vehicle.<key>, guideway.<key>, solver.<key> or "
            "preset_options.<key>)")
    raise ParameterError(f"{where}.{key}", MISSING, "a known axis" + hint, param=key)


def axis_param_of(name: str) -> Param:
    """The :class:`~maglevsim.model.params.Param` of any axis name (:func:`axis_names`, or a
    ``passage.<...>`` address: :func:`maglevsim.batch.passage_sweep.axis_param`)."""
    return _axis_param("axes", name, axis_names())


def _read_toml(path: Path, what: str) -> tuple[dict, str]:
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise ParameterError(what, str(path),
                             f"a readable TOML file ({exc.strerror or exc})") from None
    try:
        text = data.decode("utf-8")
        return tomllib.loads(text), text
    except UnicodeDecodeError as exc:
        raise ParameterError(what, str(path), f"a UTF-8 text file ({exc.reason})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(what, str(path), f"valid TOML ({' '.join(str(exc).split())})"
                             ) from None
    except RecursionError:
        raise ParameterError(what, str(path), "a TOML file without arrays nested thousands "
                             "of levels deep") from None


def _limit_fraction(value: Any) -> float:
    name = "limits.deflection_limit"
    allowed = "a span fraction 'L/N' with N > 0 (e.g. 'L/800') or a number in (0, 1)"
    if isinstance(value, str):
        m = re.fullmatch(r"\s*L\s*/\s*([0-9.eE+]+)\s*", value)
        try:
            n = float(m.group(1)) if m else -1.0
        except ValueError:
            n = -1.0
        if not (n > 0 and math.isfinite(n)):
            raise ParameterError(name, value, allowed)
        return 1.0 / n
    if isinstance(value, numbers.Real) and not isinstance(value, bool) and 0 < float(value) < 1:
        return float(value)
    raise ParameterError(name, value, allowed)


def _positive(name: str, value: Any) -> float:
    if (not isinstance(value, numbers.Real) or isinstance(value, bool)
            or not math.isfinite(value) or value <= 0):
        raise ParameterError(name, _shown(value), "a finite number > 0")
    return float(value)


def _bridge(raw: Any, base: dict, file) -> Any:
    """The study file's ``bridge`` entry: ``true`` or a table ``{static_correction = bool,
    checks = [names or paths relative to the study file]}`` -> a
    :class:`~maglevsim.batch.passage_bridge.BridgeMetrics` (checks read now), for a base case
    with a ``[passage]`` table only; None when absent or false."""
    if raw is MISSING or raw is False:
        return None
    if "passage" not in base:
        raise ParameterError("bridge", _shown(raw), "a base case with a [passage] table (the "
                             "bridge figures of single passages), or no bridge entry")
    if raw is True:
        raw = {}
    if not isinstance(raw, dict):
        raise ParameterError("bridge", _shown(raw), "true, or a table {static_correction = "
                             "true|false, checks = [...]}")
    for key in raw:
        if key not in ("static_correction", "checks"):
            raise ParameterError(f"bridge.{key}", _shown(raw[key]),
                                 "no other keys than static_correction and checks")
    corr = raw.get("static_correction", False)
    if not isinstance(corr, bool):
        raise ParameterError("bridge.static_correction", _shown(corr), "true or false")
    checks = raw.get("checks", [])
    if not (isinstance(checks, list) and all(isinstance(c, str) for c in checks)):
        raise ParameterError("bridge.checks", _shown(checks), "a list of check names or "
                             "paths of checks CSV files")
    where = Path(file).parent if file is not None else None
    resolved = [str(where / c) if where is not None and c.endswith(".csv")
                and not Path(c).is_absolute() else c for c in checks]
    from .batch.passage_bridge import bridge_metrics

    try:
        return bridge_metrics(corr, resolved or None)
    except ParameterError as exc:
        raise exc.at("bridge.checks") from None


def parse(doc: Mapping[str, Any], *, text: str = "", file: str | os.PathLike | None = None,
          yes: bool = False, check_cases: bool = True) -> Study:
    """Check a study file's content (as read from TOML) and return the :class:`Study`.

    Parameters
    ----------
    doc : mapping
        The study file (module docstring).
    text : str
        Its text (kept in the dataset).
    file : path-like, optional
        Where it was read from: a ``case = "file.toml"`` is relative to it.
    yes : bool
        Allow more points than ``max_points``.
    check_cases : bool
        Build every point's case now (so that a bad combination is refused before any run).

    Raises
    ------
    ParameterError
        For the first entry that is not allowed, named by its dotted path.
    """
    if not isinstance(doc, Mapping):
        raise ParameterError("study", type(doc).__name__, "a table of study-file entries")
    for key, value in doc.items():
        if key not in _TOP:
            if key in axis_names():
                raise ParameterError(str(key), _shown(value), f"a known key ({key} is an "
                                     "axis: put it in the [axes] table)", param=key)
            raise _unknown(str(key), str(key), list(_TOP), value)
    name = doc.get("name", "")
    if not isinstance(name, str):
        raise ParameterError("name", _shown(name), "a string")
    grid = doc.get("grid", "product")
    if grid not in GRIDS:
        close = difflib.get_close_matches(str(grid), GRIDS, n=1)
        raise ParameterError("grid", _shown(grid), choice_words(GRIDS)
                             + (f" (did you mean {close[0]!r}?)" if close else ""))
    max_points = doc.get("max_points", DEFAULT_MAX_POINTS)
    if isinstance(max_points, bool) or not isinstance(max_points, int) or max_points < 1:
        raise ParameterError("max_points", _shown(max_points), "an integer >= 1")
    known = axis_names()
    coupling = doc.get("coupling", "coupled")
    known["coupling"].check(coupling, "coupling")

    # the base case
    base_file = None
    raw = doc.get("case", MISSING)
    if raw is MISSING:
        raise ParameterError("case", MISSING, "a [case] table (a case file's content: "
                             "preset = 'cai-chen', ...) or case = 'path/to/case.toml'")
    if isinstance(raw, str):
        base_file = Path(raw)
        if not base_file.is_absolute() and file is not None:
            base_file = Path(file).parent / base_file
        base, _ = _read_toml(base_file, "case")
    elif isinstance(raw, dict):
        base = copy.deepcopy(raw)
    else:
        raise ParameterError("case", _shown(raw), "a table or the path of a case file")
    from .config.case import case_from_dict

    base_dir = (base_file.parent if base_file is not None
                else Path(file).parent if file is not None else None)
    try:
        case_from_dict(copy.deepcopy(base), base_dir=base_dir)
    except ParameterError as exc:
        raise (exc.in_file(base_file) if base_file is not None else exc.within("case")
               ) from None

    # the axes
    axes_doc = doc.get("axes", MISSING)
    if not isinstance(axes_doc, dict) or not axes_doc:
        raise ParameterError("axes", _shown(axes_doc) if axes_doc is not MISSING else MISSING,
                             "an [axes] table with at least one axis (speed or speed_ratio)")
    axes = []
    for key, given in axes_doc.items():
        p = _axis_param("axes", key, known)
        axes.append(Axis(key, _values(p, given, f"axes.{key}"), p))
    names = [a.name for a in axes]
    speed_axes = [n for n in names if n in OPERATING]
    if len(speed_axes) != 1:
        raise ParameterError("axes", Shown(", ".join(names)), "exactly one axis speed (m/s) "
                             f"or speed_ratio (v/v_c); found {len(speed_axes)}")
    if "coupling" in names and "coupling" in doc:
        raise ParameterError("coupling", coupling, "coupling given once: as an axis or at the "
                             "top level, not both")
    for a, b in (("vehicle.n_cars", "preset_options.n_cars"),
                 ("vehicle.n_magnets", "preset_options.n_magnets"),
                 ("guideway.span_type", "preset_options.guideway")):
        if a in names and b in names:
            raise ParameterError(f"axes.{b}", MISSING, f"one axis for the quantity of {a} "
                                 "(both given)")
    if grid == "zip" and len({len(a) for a in axes}) > 1:
        raise ParameterError("grid", "zip", "axes of one length with grid = 'zip' (lengths "
                             + ", ".join(f"{a.name}: {len(a)}" for a in axes) + ")")

    # linked parameters
    linked: dict[str, tuple[str, tuple]] = {}
    for key, entry in (doc.get("linked") or {}).items():
        where = f"linked.{key}"
        p = _axis_param("linked", key, known)
        if key in OPERATING or key == "coupling" or key in names:
            raise ParameterError(where, MISSING, "a case parameter that is not an axis")
        if not isinstance(entry, dict) or set(entry) != {"axis", "values"}:
            raise ParameterError(where, _shown(entry), "a table { axis = '<an axis>', values "
                                 "= [one value per value of the axis] }")
        if entry["axis"] not in names:
            raise ParameterError(f"{where}.axis", entry["axis"], choice_words(names))
        vals = _values(p, entry["values"], f"{where}.values") if isinstance(
            entry["values"], list) else _values(p, entry["values"], f"{where}.values")
        n = len(axes[names.index(entry["axis"])])
        if len(vals) != n:
            raise ParameterError(f"{where}.values", Shown(f"{len(vals)} values"),
                                 f"{n} values, one per value of axis {entry['axis']}")
        linked[key] = (entry["axis"], vals)

    # limits and the optimum
    limits_doc = doc.get("limits") or {}
    if not isinstance(limits_doc, dict):
        raise ParameterError("limits", _shown(limits_doc), "a table")
    limits: dict[str, float] = {}
    for key, value in limits_doc.items():
        if key not in _LIMITS:
            raise _unknown(f"limits.{key}", key, list(_LIMITS), value)
        limits[key] = (_limit_fraction(value) if key == "deflection_limit"
                       else _positive(f"limits.{key}", value))
    opt_doc = doc.get("optimum") or {}
    if not isinstance(opt_doc, dict):
        raise ParameterError("optimum", _shown(opt_doc), "a table")
    opt: dict[str, str] = {}
    for key, value in opt_doc.items():
        if key not in ("minimise", "maximise"):
            raise _unknown(f"optimum.{key}", key, ["minimise", "maximise"], value)
        if not isinstance(value, str):
            raise ParameterError(f"optimum.{key}", _shown(value), "a parameter path")
        p = _axis_param(f"optimum.{key}", value, known)
        if p.kind not in ("float", "int") or value in OPERATING:
            raise ParameterError(f"optimum.{key}", value, "a numeric design parameter "
                                 "(not the speed)")
        opt[key] = value
    if len(opt) > 1:
        raise ParameterError("optimum", Shown("{...}"), "one of minimise or maximise")
    if opt and not limits:
        raise ParameterError("optimum", Shown("{...}"), "a [limits] table too (the optimum "
                             "is the design that meets every limit)")

    stability = doc.get("stability", False)
    if not isinstance(stability, bool):
        raise ParameterError("stability", _shown(stability), "true or false")
    bridge = _bridge(doc.get("bridge", MISSING), base, file)
    study = Study(base=base, axes=tuple(axes), linked=linked, grid=grid, coupling=coupling,
                  name=name, max_points=max_points, limits=limits, optimum=opt, text=text,
                  file=None if file is None else os.fspath(file), stability=stability,
                  base_dir=None if base_dir is None else os.fspath(base_dir), bridge=bridge)
    if study.n_points > max_points and not yes:
        raise ParameterError("grid", Shown(f"{study.n_points} points"),
                             f"at most max_points = {max_points} points (raise max_points in "
                             "the study file, or confirm with --yes / yes=True)")
    if "passage" in base:  # single passages (maglevsim.batch.passage_sweep)
        from .batch.passage_sweep import check_study

        check_study(study)
    elif any(n.split(".", 1)[0] == "passage" for n in [*names, *linked]):
        name = next(n for n in [*names, *linked] if n.split(".", 1)[0] == "passage")
        raise ParameterError(f"axes.{name}", MISSING, "an axis of the base case: a passage "
                             "axis needs a [passage] table in the base case", param=name)
    if check_cases:
        cases(study)
    return study


def load_study(path: str | os.PathLike, *, yes: bool = False,
               check_cases: bool = True) -> Study:
    """Read and check a study file (:func:`parse`); errors start with the file name."""
    p = Path(path)
    doc, text = _read_toml(p, "study file")
    try:
        return parse(doc, text=text, file=p, yes=yes, check_cases=check_cases)
    except ParameterError as exc:
        raise (exc if exc.file is not None else exc.in_file(p)) from None


def shipped(name: str) -> Path:
    """The path of a shipped study file (:data:`SHIPPED`: ``"fig3"``, ``"fig5"``)."""
    from importlib import resources

    from .errors import check_choice

    check_choice("study", name, SHIPPED)
    return Path(str(resources.files("maglevsim").joinpath("data", "studies", f"{name}.toml")))


def example_text() -> str:
    """A commented study file (``maglevsim study --example``)."""
    return (Path(str(shipped("fig3").parent)) / "example.toml").read_text(encoding="utf-8")


# ---------------------------------------------------------------------------------- cases
_CASE_KEYS = [n for n in axis_names() if "." in n]
_OPTION_OF = {"vehicle.n_cars": "n_cars", "vehicle.n_magnets": "n_magnets",
              "guideway.span_type": "guideway"}


def _point_dict(base: dict, values: Mapping[str, Any]) -> dict:
    d = copy.deepcopy(base)
    for key, value in values.items():
        opts = d.get("preset_options")
        if key in _OPTION_OF and isinstance(opts, dict) and _OPTION_OF[key] in opts:
            opts[_OPTION_OF[key]] = value  # the axis overrides the base's preset option
            continue
        *tables, k = key.split(".")  # ems.controller.kp: nested tables
        node = d
        for t in tables:  # passage.units.0.span_length: an array of tables' entry 0
            node = node[int(t)] if isinstance(node, list) else node.setdefault(t, {})
        node[k] = list(value) if isinstance(value, tuple) else value
    return d


def _case_values(point: Mapping[str, Any]) -> tuple:
    return tuple((k, v) for k, v in point.items() if "." in k)


def cases(study: Study) -> list:
    """Each point's ``(case, coupling, speed)`` in grid order (checked, before any run);
    ``(case, coupling, speed, viaduct)`` when the base case has a ``[passage]`` table."""
    from .config.case import case_from_dict

    built: dict[tuple, Any] = {}
    vias: dict[tuple, Any] = {}
    passage = "passage" in study.base
    out: list[tuple] = []
    for point in study.points():
        key = _case_values(point)
        if key not in built:
            try:
                d = _point_dict(study.base, dict(key))
                built[key] = case_from_dict(d, base_dir=study.base_dir)
                if passage:
                    from .batch.passage_sweep import study_viaduct

                    vias[key] = study_viaduct(d, built[key], study.base_dir)
            except ParameterError as exc:
                where = ", ".join(f"{k}={v!r}" for k, v in key)
                raise ParameterError(exc.name, exc.value, f"{exc.allowed} (at the point "
                                     f"{where})", param=exc.param) from None
        case = built[key]
        if passage:
            out.append((case, point.get("coupling", study.coupling), float(point["speed"]),
                        vias[key]))
            continue
        coupling = point.get("coupling", study.coupling)
        if "speed" in point:
            speed = float(point["speed"])
        else:  # as sweep(speed_ratio=) and simulate(speed_ratio=) compute it
            speed = float(point["speed_ratio"]) * case.guideway.critical_speed
            params.check_plausible("speed", speed, "speed_ratio")
        out.append((case, coupling, speed))
    return out


# ---------------------------------------------------------------------------------- run
def run(study: Study | str | os.PathLike, *, workers: int = 1, scheduler: str = "processes",
        address: Any = None, checkpoint: str | os.PathLike | None = None,
        progress: Callable[[int, int], None] | None = None, yes: bool = False):
    """Run every point of ``study`` (a :class:`Study` or a study file) to the steady state.

    Parameters
    ----------
    study : Study or path-like
    workers, scheduler, address, checkpoint, progress
        As for :func:`maglevsim.batch.sweep.sweep` (the same runner and checkpoint files: a point
        checkpointed by a sweep is reused by a study and vice versa).
    yes : bool
        Allow more points than the study's ``max_points`` (a path only).

    Returns
    -------
    xarray.Dataset
        Dimensions: the study's axes (``point`` for a zipped grid), ``xi``, ``car``.
    """
    from .batch.points import SCHEDULERS, _checkpoint_dir
    from .batch.runner import run_points
    from .errors import check_choice, check_int, check_path

    if not isinstance(study, Study):
        study = load_study(study, yes=yes)
    scheduler = check_choice("scheduler", scheduler, SCHEDULERS)
    workers = check_int("workers", workers, 1, 4096)
    if scheduler == "dask" and workers != 1:
        raise ParameterError("workers", workers, "1 with scheduler='dask' (the Dask cluster "
                             "sets the parallelism)")
    if checkpoint is not None:
        check_path("checkpoint", checkpoint, "a directory path (str or path-like), or None")
    items = cases(study)
    if "passage" in study.base:  # single passages over the viaduct (passage_sweep.py)
        from .batch.passage_sweep import run_study

        return run_study(study, items, workers=workers, scheduler=scheduler, address=address,
                         directory=_checkpoint_dir(checkpoint) if checkpoint is not None
                         else None, progress=progress, metrics=study.bridge)
    if any(getattr(c, "ems", None) is not None for c, _, _ in items):
        from .stability_map import ems_study  # EMS magnets: the stability of each point

        return ems_study(study, items, progress=progress)
    if items and items[0][0].irregularity is not None:  # a rough study (study_rough.py)
        if checkpoint is not None:
            raise ParameterError("checkpoint", str(checkpoint), "None for a study over a "
                                 "rough guideway (its Monte Carlo samples are not "
                                 "checkpointed)")
        from . import study_rough

        return study_rough.run(study, items, workers=workers, scheduler=scheduler,
                               address=address, progress=progress)
    directory = _checkpoint_dir(checkpoint) if checkpoint is not None else None
    points = run_points(items, workers=workers, scheduler=scheduler, address=address,
                        directory=directory, progress=progress)
    return _dataset(study, items, points)


# the study's Dataset, its file and its limits: maglevsim.study_data (re-exported here)
from .study_data import (  # noqa: E402, F401  (study_data reads this module's Axis, ...)
    _coord,  # study_rough
    _dataset,
    _param_value,
    checks,
    design_dims,
    feasible,
    load,
    optimum,
    save,
)
