"""The result of a sweep over speed: :class:`SweepResult` (its arrays declared once by
:data:`maglevsim.runs.schema.SWEEP_FIELDS`), and the metric names it knows.

Split from :mod:`maglevsim.sweep` (which runs the points and builds the result); both names
are re-exported there.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import ParameterError, check_choice, check_int, check_range
from ..model.case import Case
from ..model.vehicle import GRAVITY
from ..runs import schema

__all__ = ["SweepResult", "METRICS"]

#: the metrics over speed that :meth:`SweepResult.metric` knows: name -> (units, long name);
#: ``deflection_ratio`` and the ``metric`` names of :data:`maglevsim.runs.schema.SWEEP_FIELDS`
METRICS = {
    "deflection_ratio": ("1", "max |w| / y_m"),
    **{f.metric: (f.units, f.long_name) for f in schema.SWEEP_FIELDS if f.metric},
}

_FIELDS = schema.by_name(schema.SWEEP_FIELDS)


_BY_METRIC = {f.metric: f for f in schema.SWEEP_FIELDS if f.metric}


@dataclass(frozen=True, eq=False)
class SweepResult:
    """Summary metrics of the steady-state passage at each speed of a sweep.

    Arrays have speed as their first axis, in the order the speeds were given. Every field of
    :data:`maglevsim.runs.schema.SWEEP_FIELDS` is an attribute (kept in :attr:`data`). Equality
    (``==``) compares the case, the coupling and every array exactly.

    Attributes
    ----------
    case : Case
    coupling : str
    obs_xi : ndarray, (n_obs,)
        Observation points x / L (midspan of each span of the unit).
    static_deflection : float
        y_m = W L^3 / (48 EI) with W the whole vehicle's weight, m.
    data : dict of str -> ndarray
        One array per field of :data:`~maglevsim.runs.schema.SWEEP_FIELDS`, readable as attributes:
    speed : ndarray, (n_speed,)
        m/s.
    max_deflection : ndarray, (n_speed, n_obs)
        max |w| at the observation points over the passage and the free vibration, m.
    max_car_acceleration : ndarray, (n_speed,)
        max |car-body heave acceleration| over all cars, m/s^2.
    max_car_acceleration_car_idx : ndarray of int, (n_speed,)
        The car (0-based) where that maximum occurs.
    car_acceleration_peak_to_peak : ndarray, (n_speed, n_cars)
        Peak-to-peak car-body acceleration of each car, m/s^2.
    max_magnet_acceleration : ndarray, (n_speed,)
        max |magnet acceleration| over all magnets, m/s^2.
    max_magnet_acceleration_magnet_idx : ndarray of int, (n_speed,)
        The magnet (0-based, car-major) where that maximum occurs.
    a_w : ndarray, (n_speed, n_cars)
        ISO 2631-1 Wk-weighted r.m.s. car-body acceleration, m/s^2
        (:meth:`maglevsim.Result.comfort` of the steady-state period).
    sperling_wz : ndarray, (n_speed, n_cars)
        Sperling ride index Wz (vertical) of each car body.
    units_simulated : ndarray of int, (n_speed,)
    steady_state : ndarray of bool, (n_speed,)
        Whether the steady-state tolerance was met within ``case.solver.max_units``.
    dt : ndarray, (n_speed,)
        Step used, s.
    dt_criterion : tuple of str, (n_speed,)
        Which criterion chose each step.
    extra : dict of str -> ndarray
        Further metrics (:func:`sweep`'s ``metrics``), each with speed as its first axis.
    """

    case: Case
    coupling: str
    obs_xi: np.ndarray
    static_deflection: float
    data: dict
    extra: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        names = set(self.data)
        if names != set(_FIELDS):
            raise ValueError("SweepResult.data needs exactly the fields of "
                             f"schema.SWEEP_FIELDS; missing {sorted(set(_FIELDS) - names)}, "
                             f"unknown {sorted(names - set(_FIELDS))}")
        object.__setattr__(self, "data", {f.name: f.coerce(self.data[f.name])
                                          for f in schema.SWEEP_FIELDS})

    def __getattr__(self, name: str) -> Any:
        data = self.__dict__.get("data")  # not self.data: no recursion while unpickling
        if data is not None and name in data:
            return data[name]
        raise AttributeError(f"'SweepResult' object has no attribute {name!r}")

    def __dir__(self) -> list[str]:
        return sorted({*super().__dir__(), *_FIELDS})

    # ------------------------------------------------------------------ derived
    def __len__(self) -> int:
        return int(self.speed.shape[0])

    @property
    def n_speed(self) -> int:
        """Number of speeds."""
        return len(self)

    @property
    def critical_speed(self) -> float:
        """v_c = (pi / L) sqrt(EI / m), m/s."""
        return self.case.guideway.critical_speed

    @property
    def speed_ratio(self) -> np.ndarray:
        """v / v_c, (n_speed,)."""
        return self.speed / self.critical_speed

    @property
    def max_deflection_ratio(self) -> np.ndarray:
        """Y_g = max |w| / y_m, (n_speed, n_obs)."""
        return self.max_deflection / self.static_deflection

    @property
    def max_car_acceleration_g(self) -> np.ndarray:
        """max |car-body acceleration| in g, (n_speed,)."""
        return self.max_car_acceleration / GRAVITY

    @property
    def max_magnet_acceleration_g(self) -> np.ndarray:
        """max |magnet acceleration| in g, (n_speed,)."""
        return self.max_magnet_acceleration / GRAVITY

    # ------------------------------------------------------------------ metrics
    def _xi_column(self, xi: float) -> int:
        hits = np.flatnonzero(np.isclose(self.obs_xi, xi, rtol=0.0, atol=1e-9))
        if hits.size == 0:
            raise ParameterError("xi", xi, "one of the observation points "
                                 + ", ".join(f"{x:g}" for x in self.obs_xi))
        return int(hits[0])

    def metric(self, name: str, *, xi: float | None = None) -> np.ndarray:
        """One metric over speed, (n_speed,).

        Parameters
        ----------
        name : str
            One of :data:`METRICS` or a key of :attr:`extra` whose array is 1-D.
        xi : float, optional
            Observation point x / L for ``deflection_ratio`` and ``deflection``; default the
            largest value over all observation points.

        Raises
        ------
        ParameterError
            For an unknown ``name`` (naming the allowed ones), an ``xi`` that is not an
            observation point, or an extra metric that is not 1-D.
        """
        if not isinstance(name, str):
            check_choice("metric", name, [*METRICS, *self.extra])
        if xi is not None:
            check_range("xi", xi)
        if name in self.extra and name not in METRICS:
            arr = np.asarray(self.extra[name])
            if arr.ndim != 1:
                raise ParameterError("metric", name, "a metric with one value per speed "
                                     f"(extra[{name!r}] has shape {arr.shape})")
            return arr
        check_choice("metric", name, [*METRICS, *self.extra])
        if name == "deflection_ratio":
            table = self.max_deflection_ratio
        else:
            table = self.data[_BY_METRIC[name].name]
        if table.ndim == 1:
            return table
        if "xi" in _BY_METRIC.get(name, _FIELDS["max_deflection"]).dims and xi is not None:
            return table[:, self._xi_column(xi)]
        return table.max(axis=1)

    def argmax(self, name: str, *, xi: float | None = None) -> int:
        """Index of the speed at which ``metric(name, xi=xi)`` peaks (the first, on ties)."""
        return int(np.argmax(self.metric(name, xi=xi)))

    def at(self, index: int) -> dict:
        """Every metric at speed number ``index``, as a JSON-able dict (the concurrent values).

        Fields over (speed, xi) are dicts keyed by xi as a float (``{0.5: ..., 1.5: ...}``),
        fields over (speed, car) lists; car and magnet indices are 0-based. Also
        ``speed_ratio``, ``max_deflection_ratio`` and the accelerations in g.
        """
        i = check_int("index", index, -len(self), len(self) - 1)
        xis = [float(x) for x in self.obs_xi]

        def value(f: schema.Field, arr: Any) -> Any:
            v = np.asarray(arr)[i].tolist() if f.dtype != "str" else arr[i]
            return dict(zip(xis, v, strict=True)) if f.dims[1:] == ("xi",) else v

        row: dict[str, Any] = {"index": i % len(self)}
        for f in schema.SWEEP_FIELDS:
            row[f.name] = value(f, self.data[f.name])
        row["speed_ratio"] = float(self.speed_ratio[i])
        row["max_deflection_ratio"] = value(_FIELDS["max_deflection"],
                                            self.max_deflection_ratio)
        row["max_car_acceleration_g"] = float(self.max_car_acceleration_g[i])
        row["max_magnet_acceleration_g"] = float(self.max_magnet_acceleration_g[i])
        for key, arr in self.extra.items():
            v = np.asarray(arr)[i]
            row[key] = v.tolist() if isinstance(v, np.ndarray) else v.item()
        return row

    def peak(self, name: str, *, xi: float | None = None) -> dict:
        """Where ``name`` peaks: ``{"metric", "value", "xi"}`` and :meth:`at` that speed.

        Examples
        --------
        >>> import maglevsim as ms
        >>> sw = ms.sweep(ms.presets.cai_chen(n_modes=3), speed_ratio=[0.3, 0.6],
        ...            coupling="uncoupled")
        >>> p = sw.peak("deflection_ratio", xi=0.5)
        >>> p["index"], p["value"] == p["max_deflection_ratio"][0.5]
        (1, True)
        """
        values = self.metric(name, xi=xi)
        i = int(np.argmax(values))
        out = {"metric": name, "value": float(values[i]),
               "xi": None if xi is None else float(xi)}
        out.update(self.at(i))
        return out

    def peaks(self) -> dict[str, dict]:
        """:meth:`peak` of every metric of :data:`METRICS` (and of the 1-D extras)."""
        names = [*METRICS, *(k for k, v in self.extra.items()
                             if k not in METRICS and np.ndim(v) == 1)]
        return {name: self.peak(name) for name in names}

    # ------------------------------------------------------------------ equality, plots
    def __eq__(self, other: object) -> bool:
        if not isinstance(other, SweepResult):
            return NotImplemented
        if self.case != other.case or set(self.extra) != set(other.extra):
            return False
        if not all(schema.values_equal(getattr(self, f.name), getattr(other, f.name))
                   for f in schema.SWEEP_HEADER):
            return False
        pairs = [(self.data[n], other.data[n]) for n in _FIELDS]
        pairs += [(np.asarray(self.extra[k]), np.asarray(other.extra[k])) for k in self.extra]
        return all(schema.values_equal(a, b) for a, b in pairs)

    __hash__ = None  # type: ignore[assignment]

    def plot(self, metric: str = "deflection_ratio", ax=None, *, label: str | None = None,
             **line_kwargs):
        """Draw ``metric`` against v / v_c (:func:`maglevsim.plotting.plot_sweep`).

        Pass the ``ax`` of an earlier plot and a ``label`` per sweep to overlay sweeps: one
        legend, one top speed axis; ``line_kwargs`` go to :meth:`matplotlib.axes.Axes.plot`.
        """
        from ..plotting import sweeps

        return sweeps.plot_sweep(self, metric, ax=ax, label=label, **line_kwargs)

    # ------------------------------------------------------------------ display, pandas
    def _summary_rows(self) -> list[tuple[str, str]]:
        from ..runs.result import _g, case_line

        n = len(self)
        rows = [("case", case_line(self.case, self.coupling))]
        if n == 0:
            return [*rows, ("speeds", "none")]
        ratio = self.speed_ratio
        rows.append(("speeds", f"{n}: {_g(self.speed.min())} .. {_g(self.speed.max())} m/s "
                               f"(v/v_c {_g(ratio.min())} .. {_g(ratio.max())}; "
                               f"v_c = {_g(self.critical_speed)} m/s)"))
        for name, what, unit in (("deflection_ratio", "max deflection / y_m", ""),
                                 ("car_acceleration", "max |car acceleration|", " m/s^2"),
                                 ("magnet_acceleration", "max |magnet acceleration|",
                                  " m/s^2")):
            values = self.metric(name)
            i = int(np.argmax(values))
            rows.append((what, f"peak {_g(values[i])}{unit} at v/v_c = {_g(ratio[i])}"))
        steady = int(np.sum(self.steady_state))
        rows.append(("steady state", f"{steady} of {n} speeds"))
        if self.extra:
            rows.append(("extra", ", ".join(self.extra)))
        return rows

    def __repr__(self) -> str:
        rows = self._summary_rows()
        return ("<SweepResult " + rows[0][1] + "\n"
                + "\n".join(f"  {k}: {v}" for k, v in rows[1:]) + ">")

    def _repr_html_(self) -> str:
        from ..runs.result import html_table

        return html_table("maglevsim SweepResult", self._summary_rows())

    def to_dataframe(self):
        """One row per speed as a :class:`pandas.DataFrame`, units in ``df.attrs["units"]``.

        Indexed by ``speed`` (m/s) in the order of the sweep, with ``speed_ratio`` first.
        Fields over one value per speed keep their name (``max_car_acceleration``,
        ``steady_state``, ``dt_criterion``, ...); fields over observation points get one
        column per point, ``<field>_xi<xi>`` (``max_deflection_xi0.5`` in m and
        ``max_deflection_ratio_xi0.5``), fields over cars one per car, ``<field>_car<k>``
        (1-based: ``a_w_car1``, ``sperling_wz_car2``, ``car_acceleration_peak_to_peak_car1``).
        Extra metrics follow, 1-D ones by their name, others flattened to
        ``<name>_<i>``. Car and magnet indices (``*_idx``) stay 0-based.
        """
        import pandas as pd

        cols: dict[str, Any] = {"speed_ratio": self.speed_ratio}
        units: dict[str, str] = {"speed": "m/s", "speed_ratio": "1"}

        def add(name: str, arr: Any, dims: tuple[str, ...], unit: str) -> None:
            if len(dims) == 1:
                cols[name] = list(arr) if isinstance(arr, tuple) else np.asarray(arr)
                units[name] = unit
                return
            arr = np.asarray(arr)
            for k in range(arr.shape[1]):
                key = (f"{name}_xi{self.obs_xi[k]:g}" if dims[1] == "xi"
                       else f"{name}_car{k + 1}")
                cols[key] = arr[:, k]
                units[key] = unit

        for f in schema.SWEEP_FIELDS:
            if f.name == "speed":
                continue
            add(f.name, self.data[f.name], f.dims, f.units)
            if f.name == "max_deflection":
                add("max_deflection_ratio", self.max_deflection_ratio, f.dims, "1")
        for key, value in self.extra.items():
            arr = np.asarray(value)
            if arr.ndim == 1:
                cols[key], units[key] = arr, ""
            else:
                flat = arr.reshape(arr.shape[0], -1)
                for k in range(flat.shape[1]):
                    cols[f"{key}_{k}"], units[f"{key}_{k}"] = flat[:, k], ""
        df = pd.DataFrame(cols, index=pd.Index(self.speed, name="speed"))
        df.attrs["units"] = units
        return df
