"""Speed sweeps and design studies of single passages over a viaduct as built (issue 11).

:func:`sweep_passage` runs :func:`maglevsim.runs.passage.simulate_passage` once per constant speed
and keeps, per speed, the flat metrics of :func:`passage_metrics` in a
:class:`PassageSweep`; :func:`maglevsim.study.run` runs a study whose base case has a
``[passage]`` table through :func:`run_study` (a grid over any case parameter, the
passage's included: ``passage.approach``, ``passage.exit``, ``passage.units.<i>.<key>``).
Both use the sweep's runner, :func:`maglevsim.batch.sweep.run_points`, with the point kind
:func:`point_kind` (serial, processes, Dask, checkpoints, progress, Ctrl-C: one code path;
results bit for bit those of :func:`~maglevsim.runs.passage.simulate_passage`).

Metrics per point (:func:`passage_metrics`, the one function that makes them; every name
flows through to the Dataset, the CSV and the plots without being listed elsewhere):

* ``max_deflection`` (m): the largest |w| of any unit at its observation points, loaded
  phase and free vibration; ``max_deflection_unit``: that unit's index (the governing unit);
  ``max_deflection_ratio``: ``max_deflection`` over the governing unit's
  ``y_m = W L^3 / (48 EI)`` (W the whole vehicle's weight);
* ``unit<k>_max_deflection`` (m), ``unit<k>_max_deflection_ratio``: each unit's peak over
  its observation points, and over its own y_m;
* ``max_car_acceleration``, ``max_magnet_acceleration`` (m/s^2): max |acceleration| over
  the passage (every car, every magnet);
* ride comfort over the passage, the worst car: ``rms_car_acceleration`` (m/s^2, mean
  removed), ``a_w`` (ISO 2631-1 Wk-weighted r.m.s., m/s^2) and ``sperling_wz``.
  :func:`maglevsim.comfort.comfort_summary` on the whole record (from the start on the
  approach to the end of the run), linearly interpolated onto a uniform grid at the
  passage's largest step (the passage's steps are not uniform: a short step ends on every
  support crossing), with a rectangular window over the whole record, so that the PSD
  integrates to the record's mean square (Parseval): the r.m.s. values are those of the
  passage's duration, which the approach and exit lengths set (a transient's r.m.s. depends
  on the record it is taken over). The Sperling index of a single transient is given for
  comparison only: the index is defined for stationary running;
* ``duration`` (s) and ``steps``.

Bounded work: before any point runs, every point is costed by
:func:`maglevsim.runs.passage.passage_plan` (its steps and memory against the case's
``solver.max_steps`` / ``max_memory``, naming the speed); then the points' steps in all
against ``max_steps`` and the memory of the passages that run at a time (one per worker)
against ``max_memory`` (:func:`check_budget`).

Numpy only at import; xarray inside the functions that build Datasets.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import math
import os
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import BudgetExceeded, ParameterError, check_numbers

__all__ = ["passage_metrics", "metric_attrs", "sweep_passage", "PassageSweep", "point_kind",
           "check_budget", "run_study", "save", "load", "viaduct_doc", "viaduct_from_doc",
           "axis_param", "METRICS_FORMAT"]

#: version of the metrics' layout (part of every passage point's checkpoint key)
METRICS_FORMAT = 1

#: units and long names of the metrics of :func:`passage_metrics` (``unit<k>_`` ones below)
_ATTRS: dict[str, tuple[str, str]] = {
    "max_deflection": ("m", "largest |deflection| of any unit at its observation points"),
    "max_deflection_unit": ("1", "index of the unit of max_deflection (the governing unit)"),
    "max_deflection_ratio": ("1", "max_deflection / y_m of the governing unit"),
    "max_car_acceleration": ("m/s^2", "max |car-body acceleration| over the passage"),
    "max_magnet_acceleration": ("m/s^2", "max |magnet acceleration| over the passage"),
    "rms_car_acceleration": ("m/s^2", "r.m.s. car-body acceleration over the passage record "
                             "(mean removed), worst car"),
    "a_w": ("m/s^2", "ISO 2631-1 Wk-weighted r.m.s. car-body acceleration over the passage "
            "record, worst car"),
    "sperling_wz": ("1", "Sperling Wz of the car-body acceleration over the passage record, "
                    "worst car"),
    "duration": ("s", "duration of the passage"),
    "steps": ("1", "RK4 steps of the passage"),
}
_UNIT = re.compile(r"^unit(\d+)_(max_deflection|max_deflection_ratio)$")


def metric_attrs(name: str) -> tuple[str, str]:
    """``(units, long_name)`` of a metric of :func:`passage_metrics` (``("", name)`` for a
    metric added by a caller's ``metrics`` function)."""
    if name in _ATTRS:
        return _ATTRS[name]
    from .passage_bridge import bridge_attrs

    bridged = bridge_attrs(name)
    if bridged is not None:
        return bridged
    m = _UNIT.match(name)
    if m:
        units, long_name = _ATTRS[m.group(2)]
        if m.group(2) == "max_deflection":
            return units, f"peak |deflection| of unit {m.group(1)} at its observation points"
        return units, f"peak |deflection| of unit {m.group(1)} / its y_m"
    return "", name


# ---------------------------------------------------------------------------------- metrics
def _comfort(res) -> dict[str, float]:
    """Ride comfort of the worst car over the whole passage record (module docstring)."""
    from ..comfort import comfort_summary

    acc = res.car_acceleration()
    if acc.size == 0:
        return {"rms_car_acceleration": 0.0, "a_w": 0.0, "sperling_wz": 0.0}
    t_end = float(res.time[-1])
    step = float(np.max(res.dt))
    n = int(math.floor(t_end / step + 1e-9)) + 1
    if n < 8:
        raise ParameterError("speed", float(res.speed.max()), "a passage of at least 8 "
                             f"steps for its ride comfort (it takes {n}): a lower speed or "
                             "a smaller dt")
    t = np.arange(n) * step
    uniform = np.array([np.interp(t, res.time, a) for a in acc])
    cars = comfort_summary(t, uniform, criteria=(), window="boxcar")
    return {"rms_car_acceleration": max(float(c["rms"]) for c in cars),
            "a_w": max(float(c["a_w"]) for c in cars),
            "sperling_wz": max(float(c["sperling_wz"]) for c in cars)}


def passage_metrics(res) -> dict[str, float]:
    """The metrics of one passage (module docstring), a flat dict of floats.

    Parameters
    ----------
    res : maglevsim.runs.passage.PassageResult

    Returns
    -------
    dict of str to float
        SI units (:func:`metric_attrs`); every value finite.
    """
    peaks = [float(u.max_deflection.max()) for u in res.units]
    k = int(np.argmax(peaks))
    out: dict[str, float] = {
        "max_deflection": peaks[k], "max_deflection_unit": float(res.units[k].index),
        "max_deflection_ratio": peaks[k] / res.units[k].static_deflection}
    for u, p in zip(res.units, peaks, strict=True):
        out[f"unit{u.index}_max_deflection"] = p
        out[f"unit{u.index}_max_deflection_ratio"] = p / u.static_deflection
    rows = [i for i, lab in enumerate(res.dof_labels) if lab.startswith("magnet")]
    car = res.car_acceleration()
    out["max_car_acceleration"] = float(np.abs(car).max()) if car.size else 0.0
    mag = res.acceleration[rows]
    out["max_magnet_acceleration"] = float(np.abs(mag).max()) if mag.size else 0.0
    out.update(_comfort(res))
    out["duration"] = float(res.time[-1] + res.dt[-1])
    out["steps"] = float(res.steps)
    return out


# ---------------------------------------------------------------------------------- points
def viaduct_doc(viaduct) -> dict:
    """A viaduct as a plain JSON-able dict (its units' fields, approach, exit, starts)."""
    return {"units": [dataclasses.asdict(g) for g in viaduct.units],
            "approach": viaduct.approach, "exit": viaduct.exit,
            "starts": None if viaduct.starts is None else list(viaduct.starts)}


def viaduct_from_doc(doc: dict):
    """The :class:`~maglevsim.model.viaduct.Viaduct` of :func:`viaduct_doc`."""
    from ..model.guideway import Guideway
    from ..model.viaduct import Viaduct

    def unit(d: dict) -> Guideway:
        fields: dict[str, Any] = {k: tuple(v) if isinstance(v, list) else v
                                  for k, v in d.items()}
        return Guideway(**fields)

    starts = doc.get("starts")
    return Viaduct(tuple(unit(d) for d in doc["units"]), approach=doc["approach"],
                   exit=doc["exit"], starts=None if starts is None else tuple(starts))


def _key(item: tuple, metrics: Callable | None) -> str:
    """Hash naming a passage point's checkpoint: of the whole case, the viaduct, the
    coupling, the speed, the metrics (their layout and any extra function) and the version."""
    from .._version import __version__
    from .points import CHECKPOINT_FORMAT, _callable_name

    case, coupling, speed, viaduct = item
    doc = {"kind": "passage", "format": CHECKPOINT_FORMAT, "metrics_format": METRICS_FORMAT,
           "version": __version__, "case": case.to_dict(), "viaduct": viaduct_doc(viaduct),
           "coupling": coupling, "speed": repr(float(speed)),
           "metrics": _callable_name(metrics)}
    text = json.dumps(doc, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:32]


def _check(metrics: dict) -> str | None:
    """What is wrong with a passage checkpoint's metrics (the checksum already matched)."""
    for name in ("max_deflection", "max_deflection_ratio", "max_car_acceleration", "a_w"):
        if name not in metrics:
            return f"metric {name} is missing"
    for name, value in metrics.items():
        if (not isinstance(value, (int, float)) or isinstance(value, bool)
                or not math.isfinite(value)):
            return f"{name} holds {value!r}, expected a finite number"
    return None


def _run_point(payload: tuple) -> dict:
    """Work function of every scheduler: ``(case, coupling, speed, viaduct, metrics)`` in,
    the point's metrics out (plain data)."""
    from ..runs.passage import simulate_passage

    case, coupling, speed, viaduct, metrics = payload
    res = simulate_passage(case, viaduct, speed, coupling=coupling)
    out = passage_metrics(res)
    if metrics is not None:
        for name, value in metrics(res).items():
            name = str(name)
            if name in out:
                raise ValueError(f"extra metric {name!r} has the name of a passage metric")
            out[name] = float(value)
    return out


@functools.cache
def point_kind():
    """The :class:`maglevsim.batch.sweep.PointKind` of a single passage; items are ``(case,
    coupling, speed, viaduct)``."""
    from .runner import PointKind

    return PointKind("passage", _run_point, _key, _check)


# ---------------------------------------------------------------------------------- budget
def check_budget(items: list[tuple], *, workers: int = 1, where: Callable[[int], str]
                 | None = None) -> list:
    """Cost every point before any runs; refuse a sweep or study beyond its budget.

    Each point by :func:`maglevsim.runs.passage.passage_plan` (its steps against its case's
    ``solver.max_steps``, its memory against ``max_memory``); then all points' steps together
    against the smallest ``max_steps`` of their cases, and the memory of ``workers``
    passages at a time (the largest) against the smallest ``max_memory``.

    Parameters
    ----------
    items : list of (case, coupling, speed, viaduct)
    workers : int
        Passages that run at a time.
    where : callable, optional
        ``where(i)``: words naming point i in an error (default: its speed).

    Returns
    -------
    list of PassagePlan

    Raises
    ------
    BudgetExceeded
        Naming ``max_steps`` or ``max_memory``, and the point.
    """
    from ..runs.passage import passage_plan

    def name(i: int) -> str:
        return where(i) if where is not None else f"speed {items[i][2]:g} m/s"

    plans = []
    for i, (case, coupling, speed, viaduct) in enumerate(items):
        try:
            plans.append(passage_plan(case, viaduct, speed, coupling=coupling))
        except ParameterError as exc:
            raise type(exc)(exc.name, exc.value, f"{exc.allowed} (at {name(i)})",
                            param=exc.param) from None
    if not plans:
        return plans
    steps = sum(p.steps for p in plans)
    max_steps = min(c.solver.max_steps for c, *_ in items)
    if steps > max_steps:
        raise BudgetExceeded("max_steps", max_steps,
                             f"an integer >= {steps} (the {len(plans)} passages take "
                             f"{steps} steps in all), or fewer points")
    at_once = max(1, min(int(workers), len(plans)))
    memory = at_once * max(p.memory for p in plans)
    max_memory = min(c.solver.max_memory for c, *_ in items)
    if memory > max_memory:
        raise BudgetExceeded("max_memory", max_memory,
                             f"a budget >= {memory:.3g} bytes ({at_once} passages at a "
                             f"time, the largest keeping {max(p.memory for p in plans):.3g} "
                             "bytes of histories), or fewer workers")
    return plans


# ---------------------------------------------------------------------------------- sweep
@dataclass(frozen=True, eq=False)
class PassageSweep:
    """A speed sweep of single passages: the metrics of :func:`passage_metrics` per speed.

    Attributes
    ----------
    case : Case
    viaduct : Viaduct
    coupling : str
    speed : ndarray, (n_speed,)
        Constant speeds, m/s, as given.
    values : dict of str to ndarray (n_speed,)
        Each metric over speed (:func:`metric_attrs` for units).
    """

    case: Any
    viaduct: Any
    coupling: str
    speed: np.ndarray
    values: dict

    def __len__(self) -> int:
        return int(self.speed.size)

    @property
    def names(self) -> list[str]:
        """The metrics' names."""
        return list(self.values)

    def metric(self, name: str) -> np.ndarray:
        """One metric over speed (a :class:`ParameterError` names the known ones)."""
        if name not in self.values:
            from ..errors import choice_words

            raise ParameterError("metric", name, choice_words(self.names))
        return self.values[name]

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, PassageSweep):
            return NotImplemented
        return (self.coupling == other.coupling and self.case == other.case
                and viaduct_doc(self.viaduct) == viaduct_doc(other.viaduct)
                and np.array_equal(self.speed, other.speed)
                and self.names == other.names
                and all(np.array_equal(self.values[k], other.values[k], equal_nan=True)
                        for k in self.values))

    __hash__ = None  # type: ignore[assignment]

    def to_xarray(self):
        """The sweep as an :class:`xarray.Dataset` on dimension ``speed`` (units and long
        names in each variable's attributes; the case and viaduct in the attributes)."""
        import xarray as xr

        from .._version import __version__
        from ..config.case import case_to_toml

        data = {}
        for name, arr in self.values.items():
            units, long_name = metric_attrs(name)
            data[name] = ("speed", np.asarray(arr, float), {"units": units,
                                                            "long_name": long_name})
        coords = {"speed": ("speed", np.asarray(self.speed, float),
                            {"units": "m/s", "long_name": "constant speed of the passage"})}
        attrs = {"maglevsim_kind": "PassageSweep", "maglevsim_version": __version__,
                 "coupling": self.coupling, "case": case_to_toml(self.case),
                 "viaduct": json.dumps(viaduct_doc(self.viaduct)),
                 "title": f"maglevsim passage sweep: {len(self)} speeds, "
                          f"{self.viaduct.n_units} units"}
        return xr.Dataset(data, coords=coords, attrs=attrs)

    def to_dataframe(self):
        """A :class:`pandas.DataFrame`, one row per speed (index ``speed`` in m/s)."""
        return self.to_xarray().to_dataframe()

    def to_csv(self) -> str:
        """CSV text: ``speed_m_s`` and every metric, units in the header, full precision."""
        cols = [("speed_m_s", self.speed)]
        for name, arr in self.values.items():
            units = metric_attrs(name)[0]
            suffix = "" if units in ("", "1") else "_" + units.replace("/", "_").replace(
                "^", "")
            cols.append((name + suffix, arr))
        lines = [",".join(n for n, _ in cols)]
        lines += [",".join(repr(float(c[i])) for _, c in cols) for i in range(len(self))]
        return "\n".join(lines) + "\n"

    def plot(self, metric: str = "max_deflection_ratio", ax=None, **line_kwargs):
        """One metric against speed (:func:`maglevsim.plotting.passage_sweep.plot_metric`)."""
        from ..plotting.passage_sweep import plot_metric

        return plot_metric(self.to_xarray(), metric, ax=ax, **line_kwargs)

    def __repr__(self) -> str:
        v = self.speed
        return (f"PassageSweep({len(self)} speeds {v.min():g}-{v.max():g} m/s, "
                f"{self.viaduct.n_units} units, {self.coupling}, {len(self.values)} metrics)")


def _speeds(speed: Any) -> np.ndarray:
    return np.array(check_numbers("speed", speed, 0.0, lo_open=True, scalar=True,
                                  allowed="a list or array of constant speeds: non-empty, "
                                  "one-dimensional, each finite and > 0 (m/s)"), dtype=float)


def sweep_passage(case, viaduct, speed: Sequence[float] | np.ndarray, *,
                  coupling: str = "coupled", workers: int = 1, scheduler: str = "processes",
                  address: Any = None, checkpoint: str | os.PathLike | None = None,
                  progress: Callable[[int, int], None] | None = None,
                  metrics: Callable | None = None) -> PassageSweep:
    """One single passage of ``case``'s vehicle over ``viaduct`` at each constant speed.

    Parameters
    ----------
    case : Case
        The vehicle and the solver settings (``case.guideway`` is not used).
    viaduct : Viaduct
    speed : sequence of float
        Constant speeds, m/s, each > 0 (kept in the given order).
    coupling, workers, scheduler, address, checkpoint, progress
        As :func:`maglevsim.batch.sweep.sweep` (the same runner; passage checkpoints have keys of
        their own).
    metrics : callable, optional
        ``metrics(passage_result) -> dict`` of further float metrics per speed, added to
        :func:`passage_metrics`'s (a module-level function with ``workers > 1``).

    Returns
    -------
    PassageSweep

    Raises
    ------
    ParameterError
        For a bad argument, before anything runs; :class:`BudgetExceeded` for a sweep
        beyond its budget (:func:`check_budget`).

    Examples
    --------
    >>> import maglevsim as ms
    >>> from maglevsim.model.viaduct import Viaduct
    >>> case = ms.presets.cai_chen(n_modes=2, n_cars=1, n_magnets=2)
    >>> ps = sweep_passage(case, Viaduct.series(case.guideway, 2, approach=5.0), [40.0, 60.0])
    >>> ps.metric("max_deflection_ratio").shape
    (2,)
    """
    from ..errors import check_instance
    from ..model.viaduct import Viaduct
    from ..runs.steady import check_case
    from ..solver import get_scheme
    from .points import _checkpoint_dir
    from .runner import _check_main_guard, check_batch, run_points
    from .sweep import _check_metrics

    check_case(case)
    check_instance("viaduct", viaduct, Viaduct, "a maglevsim.model.viaduct.Viaduct")
    speeds = _speeds(speed)
    get_scheme(coupling)
    workers, scheduler = check_batch(workers=workers, scheduler=scheduler, address=address,
                                     checkpoint=checkpoint, progress=progress)
    _check_metrics(metrics, workers, scheduler)
    items = [(case, coupling, float(v), viaduct) for v in speeds]
    check_budget(items, workers=workers if scheduler == "processes" else 1)
    if scheduler == "processes" and workers > 1:
        _check_main_guard(workers)
    directory = _checkpoint_dir(checkpoint) if checkpoint is not None else None
    points = run_points(items, workers=workers, scheduler=scheduler, address=address,
                        directory=directory, progress=progress, metrics=metrics,
                        kind=point_kind())
    return PassageSweep(case=case, viaduct=viaduct, coupling=get_scheme(coupling).name,
                        speed=speeds, values=_columns(points))


def _columns(points: list[dict]) -> dict[str, np.ndarray]:
    """Each metric over the points (the union of their names, in first-seen order; NaN where
    a point has no such metric: e.g. a unit the viaduct of another point does not have)."""
    names = list(dict.fromkeys(k for p in points for k in p))
    return {k: np.array([p.get(k, np.nan) for p in points], dtype=float) for k in names}


def save(ps: PassageSweep, path: str | os.PathLike) -> Path:
    """Write a :class:`PassageSweep` to the netCDF file ``path`` (atomic, via
    :func:`maglevsim.io.write_netcdf`)."""
    from ..io import write_netcdf

    return write_netcdf(ps.to_xarray(), path)


def load(path: str | os.PathLike) -> PassageSweep:
    """Read a :class:`PassageSweep` written by :func:`save` (bit for bit)."""
    import tomllib

    import xarray as xr

    from ..config.case import case_from_dict
    from ..io import ENGINE

    p = Path(path)
    try:
        with xr.open_dataset(p, engine=ENGINE) as ds:
            ds = ds.load()
    except (OSError, ValueError) as exc:
        raise ParameterError("passage sweep", str(p), "a netCDF file written by maglevsim "
                             f"sweep over a [passage] ({type(exc).__name__})") from None
    if ds.attrs.get("maglevsim_kind") != "PassageSweep":
        raise ParameterError("maglevsim_kind", ds.attrs.get("maglevsim_kind"),
                             "'PassageSweep' (a passage sweep's file)", file=p)
    case = case_from_dict(tomllib.loads(ds.attrs["case"]))
    via = viaduct_from_doc(json.loads(ds.attrs["viaduct"]))
    values = {k: np.asarray(ds[k].values, float) for k in ds.data_vars}
    return PassageSweep(case=case, viaduct=via, coupling=str(ds.attrs["coupling"]),
                        speed=np.asarray(ds["speed"].values, float), values=values)


# ---------------------------------------------------------------------------------- studies
def axis_param(key: str):
    """The :class:`~maglevsim.model.params.Param` of a study axis ``passage.<...>``:
    ``passage.approach``, ``passage.exit`` or ``passage.units.<i>.<key>`` (``i`` the
    0-based index of a ``[[passage.units]]`` entry, ``key`` ``count``, ``start`` or any
    ``[guideway]`` key).

    Raises
    ------
    ParameterError
        Naming the address and the forms allowed (one line).
    """
    from ..model import params
    from ..model.viaduct import UNIT_ENTRY, VIADUCT

    forms = ("passage.approach, passage.exit or passage.units.<i>.<key> (i: the 0-based "
             "index of a [[passage.units]] entry; key: count, start or a [guideway] key)")
    parts = key.split(".")
    if len(parts) == 2 and parts[1] in ("approach", "exit"):
        return VIADUCT[parts[1]]
    if len(parts) == 4 and parts[1] == "units" and parts[2].isdigit():
        entry = {**UNIT_ENTRY, **params.GUIDEWAY}
        if parts[3] in entry:
            return entry[parts[3]]
        import difflib

        close = difflib.get_close_matches(parts[3], list(entry), n=1, cutoff=0.6)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ParameterError(key, "<axis>", f"a key of a [[passage.units]] entry: "
                             f"{parts[3]!r} does not exist{hint}", param=key)
    if len(parts) >= 2 and parts[1] == "speed":
        raise ParameterError(key, "<axis>", "the axis speed for a passage's speed (a study "
                             "runs each passage at a constant speed)", param=key)
    raise ParameterError(key, "<axis>", forms, param=key)


def check_study(study) -> None:
    """What a study over a ``[passage]`` base case may not have (one-line errors)."""
    from ..errors import MISSING, Shown

    base = study.base
    names = [a.name for a in study.axes] + list(study.linked)
    entries = base["passage"].get("units") or []
    for name in names:
        parts = name.split(".")
        if parts[0] == "passage" and len(parts) == 4 and int(parts[2]) >= len(entries):
            raise ParameterError(f"axes.{name}", MISSING, f"an entry index 0..{len(entries) - 1}"
                                 f" (the base case's [passage] has {len(entries)} "
                                 "[[passage.units]] entries)", param=name)
    if any(a.name == "speed_ratio" for a in study.axes):
        raise ParameterError("axes.speed_ratio", Shown("[...]"), "the axis speed (m/s) for a "
                             "[passage] study: a viaduct's units have different critical "
                             "speeds")
    prof = base["passage"].get("speed")
    if prof is not None and (prof.get("kind", "constant") != "constant"):
        raise ParameterError("passage.speed.kind", prof.get("kind"), "no [passage.speed] "
                             "profile in a study's base case, or kind = 'constant' (the "
                             "speed axis sets each passage's constant speed)")
    for what, given in (("limits", study.limits), ("optimum", study.optimum)):
        if given:
            raise ParameterError(what, Shown("{...}"), f"no [{what}] in a [passage] study "
                                 "(not yet)")
    if study.stability:
        raise ParameterError("stability", True, "false in a [passage] study (the stability "
                             "of the unit-to-unit map is a steady-state notion)")


def study_viaduct(d: dict, case, base_dir=None):
    """The viaduct of a passage study's point from its case-file dict ``d`` (the base with
    the point's values written in) and its case (its ``[passage.speed]``, constant, is
    replaced by the speed axis); ``base_dir``: where the units' relative ``modal_data``
    paths start (:attr:`maglevsim.study.Study.base_dir`)."""
    from ..config.passage import passage_from_dict

    via, _ = passage_from_dict(d["passage"], case.guideway, base_dir)
    return via


def run_study(study, items: list[tuple], *, workers: int = 1, scheduler: str = "processes",
              address: Any = None, directory: Path | None = None,
              progress: Callable[[int, int], None] | None = None,
              metrics: Callable | None = None):
    """Run a study's passage points (:func:`maglevsim.study.run` calls it) and return its
    Dataset: every metric of :func:`passage_metrics` (and of ``metrics``, e.g. the study's
    ``bridge`` entry, :class:`maglevsim.batch.passage_bridge.BridgeMetrics`) on the study's
    grid dimensions."""
    from .runner import run_points

    points_of = study.points()

    def where(i: int) -> str:
        return "the point " + ", ".join(f"{k}={v!r}" for k, v in points_of[i].items())

    check_budget(items, workers=workers if scheduler == "processes" else 1, where=where)
    points = run_points(items, workers=workers, scheduler=scheduler, address=address,
                        directory=directory, progress=progress, kind=point_kind(),
                        metrics=metrics)
    return study_dataset(study, points)


def study_dataset(study, points: list[dict]):
    """The Dataset of a passage study (dims: the axes, or ``point`` for a zipped grid)."""
    import xarray as xr

    from ..study_data import axis_coords, study_attrs

    dims, shape = study.dims, study.shape
    coords = axis_coords(study)
    data = {}
    for name, arr in _columns(points).items():
        units, long_name = metric_attrs(name)
        data[name] = (dims, arr.reshape(shape), {"units": units, "long_name": long_name})
    attrs = study_attrs(study, f"maglevsim passage study: {study.name or 'study'}, "
                               f"{study.n_points} points", study_kind="passage",
                        limits="{}", optimum="{}")
    return xr.Dataset(data_vars=data, coords=coords, attrs=attrs)
