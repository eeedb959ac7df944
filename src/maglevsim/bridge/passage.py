"""Bridge quantities of a single passage over a viaduct as built (issue 11).

:func:`passage_quantities` takes a :class:`~maglevsim.runs.passage.PassageResult` and returns a
:class:`PassageBridge`: for every unit (or the ones asked for) a :class:`UnitBridge`, the
:class:`~.quantities.BridgeResult` of that unit computed by the one code path of
:func:`.history.unit_history` from the unit's own modal history (passage and free vibration,
``UnitResponse.unit_modal`` and its recorded ``unit_modal_velocity``) and the loads on it
(magnet j at the **recorded** front position ``PassageResult.position(t) - d_j - start``, the
recorded ``magnet_force``; no load during the free vibration), so any speed profile is
handled. Each unit has its own static envelopes (the same train's static magnet loads over the
closed-form influence lines of **its** span type, length and EI), DAFs, maxima and their
times, and code-check margins (:mod:`.checks`, with its span); the viaduct's figures are the
governing ones over the units (which unit, where along the viaduct, when).

Positions: ``x`` along a unit from its first support; ``x_global = start + x`` along the
viaduct (``x = 0`` at the first unit's first support). Times: the passage's (``t = 0`` at the
start, front magnet at ``-approach``). Signs: :mod:`.beam` (w up, M sagging positive,
reactions up). numpy only.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

import numpy as np

from ..errors import BudgetExceeded, ParameterError, Shown, check_bool, check_instance, check_int
from .history import UnitHistory, _check_x, unit_history
from .quantities import _STATIC_STEPS, BridgeResult, static_envelope

__all__ = ["PassageBridge", "UnitBridge", "UnitCase", "passage_quantities", "estimate_bytes",
           "check_built_in", "SUMMARY_KEYS", "PEAK_COLUMNS"]

#: histories kept per evaluation point and sample (w, w', M, V, a)
_N_HISTORIES = 5

#: the columns of ``PassageBridge.to_dataframe("peaks")`` (one row per unit) and their units
PEAK_COLUMNS: dict[str, str] = {
    "unit": "", "start": "m", "span_type": "", "span_length": "m", "n_modes": "",
    "speed": "m/s", "daf_deflection": "1", "daf_moment": "1", "daf_moment_sagging": "1",
    "daf_moment_hogging": "1", "daf_shear": "1", "daf_reaction": "1",
    "max_deflection": "m", "static_max_deflection": "m", "max_moment_sagging": "N m",
    "max_moment_hogging": "N m", "static_max_moment_sagging": "N m",
    "static_max_moment_hogging": "N m", "max_shear": "N", "static_max_shear": "N",
    "max_reaction": "N", "min_reaction": "N", "static_max_reaction": "N",
    "max_deck_acceleration": "m/s^2", "deflection_ratio_ym": "1",
}

#: the documented keys of :meth:`PassageBridge.summary` (``<c>``: a check's name)
SUMMARY_KEYS: dict[str, str] = {
    "n_units": "units evaluated", "n_modes": "fewest modes used on a unit",
    "static_correction": "1 with the static correction, else 0",
    "speed_min": "m/s, lowest front-magnet speed of the passage",
    "speed_max": "m/s, highest", "viaduct_length": "m",
    "daf_<q>": "governing DAF over the units, q in deflection, moment, moment_sagging, "
               "moment_hogging, shear, reaction (NaN: no static value of that kind)",
    "governing_unit_daf_<q>": "the unit of the governing DAF (-1 when it is NaN; x, time NaN)",
    "governing_x_daf_<q>": "m along the viaduct, where that unit's dynamic peak occurs",
    "governing_time_daf_<q>": "s, when",
    "max_<m>": "largest value over the viaduct, m in deflection (|w|, m), moment_sagging (N m), "
               "moment_hogging (magnitude of the most negative M, N m), shear (|V|, N), "
               "reaction (largest upward, N), deck_acceleration (|a|, m/s^2); min_reaction "
               "(most negative, N)",
    "max_<m>_unit, _x, _time": "where (unit, m along the viaduct) and when (s)",
    "static_max_<m>": "largest static value under the same train over the units",
    "deflection_ratio_ym": "largest max |w| / y_m of a unit (the paper's ratio)",
    "min_margin_<c>": "smallest margin over the units (limit - demand, SI units of the check)",
    "min_margin_unit_<c>": "its unit", "max_utilisation_<c>": "demand / limit, largest",
    "passes_<c>": "1 if every unit passes",
}


class UnitBridge(BridgeResult):
    """The bridge quantities of one unit of a passage (a :class:`BridgeResult` of its own).

    Attributes (besides :class:`BridgeResult`'s)
    ----------
    index : int
        The unit's place in the viaduct.
    start : float
        Its first support along the viaduct, m.
    speed : float
        The mean speed of the train over the unit, m/s: the distance the front magnet went
        while the unit was loaded over that time.
    """

    def __init__(self, case, history: UnitHistory, *, index: int, start: float, speed: float,
                 y_m: float, checks=None, static: dict | None = None) -> None:
        self.index = int(index)
        self.start = float(start)
        super().__init__(case, history, speed=speed, y_m=y_m, checks=checks, static=static)

    def figures(self) -> dict:
        """One flat row of :data:`PEAK_COLUMNS` (plus ``margin_<c>``, ``utilisation_<c>`` per
        check) with ``<m>_x`` (m, along the unit) and ``<m>_time`` (s) of each maximum."""
        s = self.summary()
        g = self.case.guideway
        mom = self.envelope("moment")
        ih_s, ih_h = int(mom["max"].argmax()), int(mom["min"].argmin())
        row: dict = {"unit": self.index, "start": self.start, "span_type": g.span_type,
                     "span_length": float(g.span_length), "n_modes": int(self.history.n_modes),
                     "speed": self.speed}
        for q in ("deflection", "moment", "shear"):
            row[f"daf_{q}"] = float(s[f"daf_{q}"])
        for k in ("sagging", "hogging"):
            v = s[f"daf_moment_{k}"]
            row[f"daf_moment_{k}"] = math.nan if v is None else float(v)
        row["daf_reaction"] = self.governing_daf("reactions")
        pk = {q: self.peak(q) for q in ("deflection", "shear", "acceleration")}
        react = self.envelope("reactions")
        ir_max, ir_min = int(react["max"].argmax()), int(react["min"].argmin())
        maxima = {
            "deflection": (abs(pk["deflection"]["value"]), pk["deflection"]["x"],
                           pk["deflection"]["time"]),
            "moment_sagging": (float(mom["max"][ih_s]), float(self.x[ih_s]),
                               float(mom["t_max"][ih_s])),
            "moment_hogging": (float(-mom["min"][ih_h]), float(self.x[ih_h]),
                               float(mom["t_min"][ih_h])),
            "shear": (abs(pk["shear"]["value"]), pk["shear"]["x"], pk["shear"]["time"]),
            "reaction": (float(react["max"][ir_max]), float(self.supports[ir_max]),
                         float(react["t_max"][ir_max])),
            "deck_acceleration": (abs(pk["acceleration"]["value"]), pk["acceleration"]["x"],
                                  pk["acceleration"]["time"]),
        }
        for m, (v, x, t) in maxima.items():
            row[f"max_{m}"], row[f"max_{m}_x"], row[f"max_{m}_time"] = float(v), x, t
        row["min_reaction"] = float(react["min"][ir_min])
        row["min_reaction_x"] = float(self.supports[ir_min])
        row["min_reaction_time"] = float(react["t_min"][ir_min])
        st = self.static
        row["static_max_deflection"] = float(max(np.abs(st["deflection_max"]).max(),
                                                 np.abs(st["deflection_min"]).max()))
        row["static_max_moment_sagging"] = float(max(st["moment_max"].max(), 0.0))
        row["static_max_moment_hogging"] = float(max(-st["moment_min"].min(), 0.0))
        row["static_max_shear"] = float(max(np.abs(st["shear_max"]).max(),
                                            np.abs(st["shear_min"]).max()))
        row["static_max_reaction"] = float(st["reactions_max"].max())
        row["deflection_ratio_ym"] = self.deflection_ratio_ym
        for c in self.checks:
            row[f"margin_{c['name']}"] = float(c["margin"])
            row[f"utilisation_{c['name']}"] = float(c["utilisation"])
        return row


@dataclasses.dataclass(frozen=True)
class UnitCase:
    """The case of one unit of a passage whose case has no guideway (a rigid-contact
    vehicle's :class:`~maglevsim.runs.contact.RigidCase`): what a :class:`BridgeResult`
    reads (the vehicle's static loads and offsets, the unit)."""

    vehicle: object
    guideway: object
    solver: object
    name: str = ""


def _unit_case(case, guideway):
    """``case`` with ``guideway`` as its guideway (a :class:`~maglevsim.Case`), or a
    :class:`UnitCase` of its vehicle and solver settings."""
    if any(f.name == "guideway" for f in dataclasses.fields(case)):
        return dataclasses.replace(case, guideway=guideway)
    return UnitCase(case.vehicle, guideway, case.solver, getattr(case, "name", ""))


def _where(row: dict, key: str) -> tuple[float, float]:
    """(x along the unit, time) of a DAF's dynamic peak: the peak of its quantity."""
    m = {"daf_deflection": "deflection", "daf_moment_sagging": "moment_sagging",
         "daf_moment_hogging": "moment_hogging", "daf_shear": "shear",
         "daf_reaction": "reaction"}.get(key)
    if m is None:  # daf_moment: the larger of the sagging and hogging peaks
        m = ("moment_sagging" if row["max_moment_sagging"] >= row["max_moment_hogging"]
             else "moment_hogging")
    return row[f"max_{m}_x"], row[f"max_{m}_time"]


class PassageBridge:
    """Moments, shears, reactions, deck accelerations, DAFs and margins of every unit.

    Attributes
    ----------
    passage : PassageResult
    units : tuple of UnitBridge
        In viaduct order (the ones asked for).
    static_correction : bool
    checks : list
        The :class:`~.checks.Check` rows evaluated on every unit (empty if none).
    """

    def __init__(self, passage, units: tuple, static_correction: bool, checks: list) -> None:
        self.passage = passage
        self.units = units
        self.static_correction = bool(static_correction)
        self.checks = checks
        self._rows = [u.figures() for u in units]

    def unit(self, index: int) -> UnitBridge:
        """The :class:`UnitBridge` of the unit with viaduct index ``index``."""
        for u in self.units:
            if u.index == index:
                return u
        raise ParameterError("unit", index, "one of the evaluated units: "
                             + ", ".join(str(u.index) for u in self.units))

    # ------------------------------------------------------------------ figures
    def summary(self) -> dict:
        """The passage's governing figures as a FLAT dict of floats, ints and strings.

        Keys (:data:`SUMMARY_KEYS`): ``n_units``, ``n_modes``, ``static_correction``,
        ``speed_min``, ``speed_max``, ``viaduct_length``; per q in ``deflection, moment,
        moment_sagging, moment_hogging, shear, reaction``: ``daf_<q>`` (the largest unit DAF;
        NaN when no unit has a static value of that kind, e.g. hogging on simple spans, and
        then unit -1, x and time NaN) and
        ``governing_unit_daf_<q>``, ``governing_x_daf_<q>`` (m along the viaduct),
        ``governing_time_daf_<q>`` (s); per maximum ``max_deflection``,
        ``max_moment_sagging``, ``max_moment_hogging`` (a magnitude), ``max_shear``,
        ``max_reaction``, ``min_reaction``, ``max_deck_acceleration``: the value and
        ``_unit``, ``_x``, ``_time``; ``static_max_*`` (over the units);
        ``deflection_ratio_ym``; per check ``<c>``: ``min_margin_<c>``,
        ``min_margin_unit_<c>``, ``max_utilisation_<c>``, ``passes_<c>``. SI units.
        """
        rows = self._rows
        res = self.passage
        out: dict = {"n_units": len(rows), "n_modes": min(int(r["n_modes"]) for r in rows),
                     "static_correction": int(self.static_correction),
                     "speed_min": float(res.speed.min()), "speed_max": float(res.speed.max()),
                     "viaduct_length": float(res.viaduct.length)}
        for q in ("deflection", "moment", "moment_sagging", "moment_hogging", "shear",
                  "reaction"):
            key = f"daf_{q}"
            vals = np.array([r[key] for r in rows], float)
            if np.all(np.isnan(vals)):
                out[key] = math.nan
                out[f"governing_unit_{key}"] = -1
                out[f"governing_x_{key}"] = math.nan
                out[f"governing_time_{key}"] = math.nan
                continue
            i = int(np.nanargmax(vals))
            x, t = _where(rows[i], key)
            out[key] = float(vals[i])
            out[f"governing_unit_{key}"] = int(rows[i]["unit"])
            out[f"governing_x_{key}"] = float(rows[i]["start"] + x)
            out[f"governing_time_{key}"] = float(t)
        for m in ("deflection", "moment_sagging", "moment_hogging", "shear", "reaction",
                  "deck_acceleration"):
            r = rows[int(np.argmax([row[f"max_{m}"] for row in rows]))]
            out[f"max_{m}"] = r[f"max_{m}"]
            out[f"max_{m}_unit"] = int(r["unit"])
            out[f"max_{m}_x"] = float(r["start"] + r[f"max_{m}_x"])
            out[f"max_{m}_time"] = float(r[f"max_{m}_time"])
        r = rows[int(np.argmin([row["min_reaction"] for row in rows]))]
        out["min_reaction"] = r["min_reaction"]
        out["min_reaction_unit"] = int(r["unit"])
        out["min_reaction_x"] = float(r["start"] + r["min_reaction_x"])
        out["min_reaction_time"] = float(r["min_reaction_time"])
        for m in ("deflection", "moment_sagging", "moment_hogging", "shear", "reaction"):
            out[f"static_max_{m}"] = max(float(r[f"static_max_{m}"]) for r in rows)
        out["deflection_ratio_ym"] = max(r["deflection_ratio_ym"] for r in rows)
        for c in dict.fromkeys(c.name for c in self.checks):
            r = rows[int(np.argmin([row[f"margin_{c}"] for row in rows]))]
            out[f"min_margin_{c}"] = r[f"margin_{c}"]
            out[f"min_margin_unit_{c}"] = int(r["unit"])
            out[f"max_utilisation_{c}"] = max(row[f"utilisation_{c}"] for row in rows)
            out[f"passes_{c}"] = int(all(row[f"margin_{c}"] >= 0 for row in rows))
        return out

    def to_dataframe(self, which: str = "peaks"):
        """A :class:`pandas.DataFrame`, units in ``df.attrs["units"]``.

        Parameters
        ----------
        which : {"peaks", "envelope", "reactions"}
            ``"peaks"``: one row per unit (:data:`PEAK_COLUMNS`, the x and time of each
            maximum, ``margin_<c>`` / ``utilisation_<c>`` per check); ``"envelope"``: every
            evaluation point of every unit (``unit``, ``x`` along it, ``x_global`` along the
            viaduct) with the dynamic and static max / min and the DAF of each quantity
            (:meth:`BridgeResult.to_dataframe`); ``"reactions"``: one row per support of each
            unit (``unit``, ``support``, ``x``, ``x_global``, max, min, their times, static
            max, min, DAF).
        """
        import pandas as pd

        from ..errors import check_choice

        which = check_choice("which", which, ("peaks", "envelope", "reactions"))
        if which == "peaks":
            df = pd.DataFrame(self._rows)
            units = {k: PEAK_COLUMNS.get(k, "") for k in df.columns}
            for k in df.columns:
                if k.endswith("_x"):
                    units[k] = "m"
                elif k.endswith("_time"):
                    units[k] = "s"
            df.attrs["units"] = units
            return df
        frames = []
        for u in self.units:
            f = u.to_dataframe(which).reset_index()
            pos = "x" if which == "envelope" else "support_x"
            f.insert(0, "unit", u.index)
            if which == "reactions":
                f.insert(1, "support", np.arange(len(f)))
                f = f.rename(columns={"support_x": "x"})
            f.insert(3 if which == "reactions" else 2, "x_global", u.start + f["x"].to_numpy())
            frames.append(f)
            units = dict(u.to_dataframe(which).attrs["units"])
            units.pop(pos, None)
        df = pd.concat(frames, ignore_index=True)
        df.attrs["units"] = {"unit": "", "support": "", "x": "m", "x_global": "m", **units}
        return df

    def text(self) -> str:
        """A few lines for a terminal: per-unit DAFs, peaks and margins, governing values."""
        s = self.summary()
        corr = "with static correction" if self.static_correction else "plain modal sum"
        lines = [f"bridge quantities of the passage: {s['n_units']} units ({corr})",
                 f"{'unit':>4} {'span':>16} {'DAF w':>7} {'DAF M+':>7} {'DAF M-':>7} "
                 f"{'DAF V':>7} {'DAF R':>7} {'max M+ N m':>11} {'max |V| N':>10} "
                 f"{'max R N':>10} {'max |a|':>8}"]
        for r in self._rows:
            span = f"{r['span_type']} {r['span_length']:g} m"
            lines.append(f"{r['unit']:>4} {span:>16} {r['daf_deflection']:7.4f} "
                         f"{r['daf_moment_sagging']:7.4f} {r['daf_moment_hogging']:7.4f} "
                         f"{r['daf_shear']:7.4f} {r['daf_reaction']:7.4f} "
                         f"{r['max_moment_sagging']:11.4g} {r['max_shear']:10.4g} "
                         f"{r['max_reaction']:10.4g} {r['max_deck_acceleration']:8.4g}")
        for q in ("deflection", "moment_sagging", "moment_hogging", "shear", "reaction"):
            k = f"daf_{q}"
            if not math.isnan(s[k]):
                lines.append(f"  governing DAF of {q}: {s[k]:.4f} (unit "
                             f"{s['governing_unit_' + k]}, x = {s['governing_x_' + k]:.4g} m, "
                             f"t = {s['governing_time_' + k]:.4g} s)")
        for c in dict.fromkeys(c.name for c in self.checks):
            ok = "ok" if s[f"passes_{c}"] else "EXCEEDED"
            lines.append(f"  check {c}: smallest margin {s[f'min_margin_{c}']:.4g} (unit "
                         f"{s[f'min_margin_unit_{c}']}), largest utilisation "
                         f"{s[f'max_utilisation_{c}']:.3f} ({ok})")
        return "\n".join(lines)

    def __repr__(self) -> str:
        return "<PassageBridge\n" + self.text() + ">"


def check_built_in(units, picked=None) -> None:
    """Refuse units given by user modal data (:mod:`maglevsim.model.modal_data`): their shapes have
    no closed-form derivatives here (not yet); one :class:`ParameterError` naming the unit.

    Parameters
    ----------
    units : sequence of Guideway
        The viaduct's units.
    picked : list of int, optional
        The ones to check (default all).
    """
    from ..model.guideway import KIND_TABLE

    for k in range(len(units)) if picked is None else picked:
        if int(np.max(units[k].modes.kind)) >= KIND_TABLE:
            raise ParameterError("units", Shown(f"[..., {k}, ...]"),
                                 f"units with built-in modes (not yet: bridge quantities of "
                                 f"user modal data; unit {k} is a ModalGuideway)")


def _selected(res, units) -> list[int]:
    n = len(res.units)
    allowed = f"None (every unit) or a list of unit indices, 0 to {n - 1}"
    if units is None:
        return list(range(n))
    if isinstance(units, (str, bytes)) or not hasattr(units, "__iter__"):
        raise ParameterError("units", units, allowed)
    out = [check_int(f"units[{i}]", k, 0, n - 1, allowed=allowed) for i, k in enumerate(units)]
    if not out or len(set(out)) != len(out):
        raise ParameterError("units", list(units), allowed + ", each once")
    return sorted(out)


def _positions(res, picked: list[int], x) -> dict[int, np.ndarray]:
    """The evaluation points of each unit: default, the same ones for every unit, or a
    mapping unit -> positions; one error naming ``x`` and the unit for a point off it."""
    out = {}
    for k in picked:
        g = res.units[k].guideway
        xk = x.get(k) if isinstance(x, Mapping) else x
        if xk is None:
            out[k] = np.linspace(0.0, g.unit_length, 40 * g.n_spans + 1)
            continue
        try:
            out[k] = _check_x(g, xk)
        except ParameterError as exc:
            raise ParameterError("x" if not isinstance(x, Mapping) else f"x[{k}]", exc.value,
                                 f"{exc.allowed} of unit {k} ({g.span_type}, "
                                 f"{g.unit_length:g} m)") from None
    if isinstance(x, Mapping):
        extra = [k for k in x if k not in picked]
        if extra:
            raise ParameterError("x", Shown(f"{{{extra[0]!r}: ...}}"),
                                 "a mapping from evaluated units to positions")
    return out


def estimate_bytes(res, xs: Mapping[int, np.ndarray], static_correction: bool) -> float:
    """Memory of :func:`passage_quantities`, bytes: the histories kept (w, w', M, V, a on
    points x samples, the reactions) of every unit, plus the largest unit's temporaries (the
    static correction's, the static envelope's train positions). A bound, not a measurement."""
    kept = 0.0
    temp = 0.0
    veh = res.case.vehicle
    for k, x in xs.items():
        u = res.units[k]
        n_t = u.unit_time.size
        n_sup = u.guideway.n_spans + 1
        kept += 8.0 * n_t * (_N_HISTORIES * x.size + n_sup + 4 * veh.n_magnets_total)
        fronts = (_STATIC_STEPS * (1 + veh.length_loaded / u.guideway.unit_length)
                  + 3 * (x.size + n_sup) * veh.n_magnets_total)
        temp = max(temp, 8.0 * x.size * (3 * n_t * bool(static_correction) + 2 * fronts))
    return kept + temp


def passage_quantities(passage_result, x=None, *, units=None, n_modes: int | None = None,
                       static_correction: bool = False, checks=None) -> PassageBridge:
    """Bridge quantities of every unit of a single passage (module docstring).

    Parameters
    ----------
    passage_result : PassageResult
        :func:`maglevsim.simulate_passage`'s result (any speed profile).
    x : array_like or mapping, optional
        Positions along each unit from its first support, m: one list for every unit (each
        within every evaluated unit), or ``{unit: positions}``; default 40 intervals per span.
    units : list of int, optional
        The units to evaluate (indices in the viaduct; default all).
    n_modes : int, optional
        Leading modes used on every unit (default each unit's all; at most the fewest).
    static_correction : bool
        Add the quasi-static response of the truncated modes (:mod:`.history`).
    checks : list of str or path, optional
        Code-check files (:mod:`.checks`; or their rows, :func:`.checks.load_checks`):
        margins of every unit against its own span.

    Returns
    -------
    PassageBridge

    Raises
    ------
    ParameterError
        Bad input, named; :class:`~maglevsim.errors.BudgetExceeded` naming ``x`` when the
        histories would need more than ``case.solver.max_memory`` (:func:`estimate_bytes`).

    Examples
    --------
    >>> import maglevsim as ms
    >>> from maglevsim.model.viaduct import Viaduct
    >>> case = ms.presets.cai_chen_corrected(1, 1, n_modes=3)
    >>> res = ms.simulate_passage(case, Viaduct.series(case.guideway, 2), speed=60.0,
    ...                           coupling="uncoupled")
    >>> b = ms.bridge.passage_quantities(res, static_correction=True)
    >>> s = b.summary()
    >>> s["n_units"], round(s["daf_moment"], 2), s["governing_unit_daf_moment"]
    (2, 1.15, 0)
    """
    from ..runs.passage import PassageResult
    from .checks import Check, load_checks

    check_instance("passage_result", passage_result, PassageResult,
                   "a maglevsim.runs.passage.PassageResult (maglevsim.simulate_passage)")
    res = passage_result
    static_correction = check_bool("static_correction", static_correction)
    picked = _selected(res, units)
    check_built_in([u.guideway for u in res.units], picked)
    if n_modes is not None:
        fewest = min(res.units[k].guideway.n_modes for k in picked)
        n_modes = check_int("n_modes", n_modes, 1, fewest,
                            allowed=f"an integer from 1 to {fewest} (the fewest modes of an "
                                    "evaluated unit)")
    xs = _positions(res, picked, x)
    if checks is None:
        items: list = []
    elif isinstance(checks, list) and checks and all(isinstance(c, Check) for c in checks):
        items = checks  # already read (the CLI reads them before the run)
    else:
        items = load_checks(checks)
    need = estimate_bytes(res, xs, static_correction)
    budget = float(res.case.solver.max_memory)
    if need > budget:
        n_pts = sum(v.size for v in xs.values())
        n_t = sum(res.units[k].unit_time.size for k in picked)
        raise BudgetExceeded("x", Shown(f"{n_pts} points on {len(picked)} units"),
                             f"fewer points (or fewer units=): the histories of {n_pts} "
                             f"points over {n_t} unit samples need {need:.3g} bytes, above "
                             f"solver.max_memory = {budget:.3g} bytes")
    out = []
    statics: dict = {}  # the same train's static envelope: once per distinct unit and x
    for k in picked:
        u = res.units[k]
        hist = unit_history(res, xs[k], unit=k, n_modes=n_modes,
                            static_correction=static_correction)
        pos = hist.load_positions
        n_pass = int(np.count_nonzero(u.unit_time < u.released_at))
        d = pos[0, min(n_pass, pos.shape[1] - 1)] - pos[0, 0]
        dt = u.unit_time[min(n_pass, pos.shape[1] - 1)] - u.unit_time[0]
        speed = float(d / dt) if dt > 0 else float(res.speed[0])
        case_u = _unit_case(res.case, u.guideway)
        key = (u.guideway, xs[k].tobytes())
        if key not in statics:
            statics[key] = static_envelope(case_u, xs[k])
        out.append(UnitBridge(case_u, hist, index=k, start=u.start, speed=speed,
                              y_m=u.static_deflection, checks=items if items else None,
                              static=statics[key]))
    return PassageBridge(res, tuple(out), static_correction, items)
