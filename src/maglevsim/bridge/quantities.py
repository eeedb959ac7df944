"""Bridge quantities of a run: envelopes, maxima and their times, static maxima, DAFs, checks.

:func:`quantities` takes a :class:`maglevsim.Result` and returns a :class:`BridgeResult`:
the histories of :func:`.history.unit_history` at positions ``x`` of the reported unit, their
envelopes (max and min at every x over the passage and the free vibration), the static maxima
of the same quantities under the **same train** (its static magnet loads,
:meth:`Vehicle.static_magnet_forces`, moved along the unit over the closed-form influence lines
of :mod:`.beam`), and the dynamic amplification factors

    DAF_X(x) = max_t |X(x, t)| / max_positions |X_static(x)|,
    DAF_X    = max_x max_t |X| / max_x max_positions |X_static|      (the governing figure)

for X = deflection, moment, shear and each support reaction. For a train longer than a span the
DAF is the primary figure: the paper's ratio ``max |w| / y_m``, with ``y_m`` the midspan
deflection under the **whole** train's weight, falls like 1/M with the number of cars while the
deflection does not (it is kept as ``deflection_ratio_ym``).
"""

from __future__ import annotations

import numpy as np

from ..errors import check_bool
from .beam import QUANTITIES, static_influence, static_reactions, support_positions
from .history import UnitHistory, unit_history

__all__ = ["BridgeResult", "quantities", "static_envelope", "train_static_deflection",
           "HISTORIES"]

#: the histories along the unit and their units
HISTORIES: dict[str, str] = {**{k: u for k, (_o, u) in QUANTITIES.items()},
                             "acceleration": "m/s^2"}

# static envelopes: the train's front moved in steps of the unit length / _STATIC_STEPS, plus
# the positions that put a magnet exactly at an evaluation point or a support (each side)
_STATIC_STEPS = 400


def static_envelope(case, x) -> dict[str, np.ndarray]:
    """Max and min of each static quantity at ``x`` as the train's static loads cross the unit.

    Parameters
    ----------
    case : Case
    x : ndarray
        Positions within the unit, m.

    Returns
    -------
    dict
        ``"<quantity>_max"`` / ``"<quantity>_min"`` (n_x,) for deflection, slope, moment,
        shear; ``"reactions_max"`` / ``"reactions_min"`` (n_supports,). SI units.
    """
    gw, veh = case.guideway, case.vehicle
    lu = gw.unit_length
    d = veh.magnet_offsets
    p = veh.static_magnet_forces()  # N, upward positive (negative)
    sup = support_positions(gw)
    eps = 1e-9 * lu
    marks = np.concatenate([x, sup])
    fronts = np.concatenate([
        np.linspace(0.0, lu + d.max(), int(_STATIC_STEPS * (1 + d.max() / lu)) + 1),
        (marks[:, None] + d[None, :]).ravel(),
        (marks[:, None] + d[None, :]).ravel() + eps,
        (marks[:, None] + d[None, :]).ravel() - eps])
    out: dict[str, np.ndarray] = {}
    for name in QUANTITIES:
        total = np.zeros((x.size, fronts.size))
        for j in range(d.size):
            total += p[j] * static_influence(gw, x, fronts - d[j], name)
        out[f"{name}_max"] = total.max(axis=1)
        out[f"{name}_min"] = total.min(axis=1)
    r = np.zeros((sup.size, fronts.size))
    for j in range(d.size):
        r += p[j] * static_reactions(gw, fronts - d[j])
    out["reactions_max"] = r.max(axis=1)
    out["reactions_min"] = r.min(axis=1)
    return out


def train_static_deflection(case) -> float:
    """Largest static |w| at the guideway's observation points under the same train, m.

    The scale a steady-state tolerance should use for trains longer than a span (proposal,
    docs/architecture.md "Bridge quantities"): unlike ``y_m`` of the whole train's weight it
    does not grow with the number of cars once the train is longer than the span.
    """
    gw = case.guideway
    env = static_envelope(case, gw.observation_points * gw.span_length)
    return float(max(np.abs(env["deflection_max"]).max(), np.abs(env["deflection_min"]).max()))


def _ratio(num: np.ndarray, den: np.ndarray) -> np.ndarray:
    """``num / den`` where ``den`` is not negligible against its largest value, else NaN
    (a static maximum that is zero: the DAF has no meaning there, e.g. w at a support)."""
    den = np.asarray(den, dtype=float)
    tiny = 1e-9 * float(np.max(np.abs(den), initial=0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(np.abs(den) > tiny, num / np.where(den == 0, 1.0, den), np.nan)


class BridgeResult:
    """Moments, shears, reactions and deck accelerations of the reported unit, with DAFs.

    Attributes
    ----------
    history : UnitHistory
        The histories (n_x, n_t) and reactions (n_supports, n_t).
    x, time, supports : ndarray
        m, s, m.
    static : dict
        :func:`static_envelope` at ``x``.
    speed : float
        m/s.
    deflection_ratio_ym : float
        The paper's ``max |w| / y_m`` over the unit (y_m of the whole train's weight).
    checks : list of dict
        Code-check margins (:func:`maglevsim.bridge.checks.evaluate`), empty if none asked.
    """

    def __init__(self, case, history: UnitHistory, *, speed: float, y_m: float, checks=None,
                 static: dict | None = None) -> None:
        """``case``: the vehicle (its static loads) and the unit (``case.guideway``);
        ``speed`` (m/s) and ``y_m`` (m) as the attributes; ``static``: the
        :func:`static_envelope` of ``case`` at ``history.x`` if already computed."""
        self.case = case
        self.speed = float(speed)
        self.history = history
        self.x = history.x
        self.time = history.time
        self.supports = history.supports
        self.static = static_envelope(case, history.x) if static is None else static
        self.y_m = float(y_m)
        self.deflection_ratio_ym = float(np.abs(history.deflection).max() / self.y_m)
        self._envelopes: dict[str, dict[str, np.ndarray]] = {}
        self.checks: list[dict] = []
        if checks is not None:
            from .checks import evaluate

            self.checks = evaluate(self, checks)

    # ------------------------------------------------------------------ envelopes
    def envelope(self, quantity: str) -> dict[str, np.ndarray]:
        """``max``, ``min`` (n_x or n_supports) of a history and their times ``t_max``,
        ``t_min`` (s); ``quantity`` one of :data:`HISTORIES` or ``"reactions"``. Computed
        once per quantity (the histories do not change); the arrays are read-only."""
        if quantity not in self._envelopes:
            h = self.history.reactions if quantity == "reactions" else self.history.get(quantity)
            imax, imin = h.argmax(axis=1), h.argmin(axis=1)
            env = {"max": h.max(axis=1), "min": h.min(axis=1), "t_max": self.time[imax],
                   "t_min": self.time[imin]}
            for a in env.values():
                a.flags.writeable = False
            self._envelopes[quantity] = env
        return self._envelopes[quantity]

    def daf(self, quantity: str) -> np.ndarray:
        """``DAF(x) = max_t |X| / max |X_static|`` at every x (or support); NaN where the
        static maximum is zero."""
        env = self.envelope(quantity)
        dyn = np.maximum(np.abs(env["max"]), np.abs(env["min"]))
        key = "reactions" if quantity == "reactions" else quantity
        stat = np.maximum(np.abs(self.static[f"{key}_max"]), np.abs(self.static[f"{key}_min"]))
        return _ratio(dyn, stat)

    def governing_daf(self, quantity: str) -> float:
        """``max_x max_t |X| / max_x max |X_static|``: the peak over the unit against the peak
        static value of the same quantity under the same train."""
        env = self.envelope(quantity)
        key = "reactions" if quantity == "reactions" else quantity
        dyn = max(np.abs(env["max"]).max(), np.abs(env["min"]).max())
        stat = max(np.abs(self.static[f"{key}_max"]).max(),
                   np.abs(self.static[f"{key}_min"]).max())
        return float(dyn / stat) if stat > 0 else float("nan")

    def peak(self, quantity: str) -> dict[str, float]:
        """The largest |X| over the unit: value (signed), x (m; support position for
        reactions) and time (s)."""
        h = self.history.reactions if quantity == "reactions" else self.history.get(quantity)
        i, k = np.unravel_index(int(np.abs(h).argmax()), h.shape)
        where = self.supports if quantity == "reactions" else self.x
        return {"value": float(h[i, k]), "x": float(where[i]), "time": float(self.time[k])}

    # ------------------------------------------------------------------ reports
    def summary(self) -> dict:
        """Scalar figures as a JSON-able dict (SI units).

        Keys: ``speed``, ``n_modes``, ``static_correction``; per quantity (deflection, moment,
        shear, acceleration) ``max_<q>`` / ``min_<q>`` with ``x`` and time of the largest |X|,
        ``daf_<q>`` (not for the acceleration), ``daf_moment_sagging`` / ``daf_moment_hogging``
        (largest positive / negative moment against the static one of that sign; ``None`` if the
        train gives no static moment of that sign, e.g. hogging on a simple span);
        ``reactions``: per support ``x``, ``max``, ``min``, ``static_max``, ``static_min``,
        ``daf``; ``deflection_ratio_ym``; ``checks``.
        """
        h = self.history
        out: dict = {"speed": self.speed, "n_modes": int(h.n_modes),
                     "static_correction": bool(h.static_correction),
                     "span_length": float(self.case.guideway.span_length),
                     "span_type": self.case.guideway.span_type}
        for q in ("deflection", "moment", "shear", "acceleration"):
            env = self.envelope(q)
            pk = self.peak(q)
            out[f"max_{q}"] = float(env["max"].max())
            out[f"min_{q}"] = float(env["min"].min())
            out[f"peak_{q}"] = pk
            if q != "acceleration":
                out[f"static_max_{q}"] = float(self.static[f"{q}_max"].max())
                out[f"static_min_{q}"] = float(self.static[f"{q}_min"].min())
                out[f"daf_{q}"] = self.governing_daf(q)
        # sagging and hogging moments separately (two-span: the hogging over the middle support)
        for sign, key in ((1, "max"), (-1, "min")):
            dyn = sign * float(self.envelope("moment")[key].max() if sign > 0
                               else self.envelope("moment")[key].min())
            stat = sign * float(self.static[f"moment_{key}"].max() if sign > 0
                                else self.static[f"moment_{key}"].min())
            tiny = 1e-9 * max(abs(out["static_max_moment"]), abs(out["static_min_moment"]))
            name = "daf_moment_sagging" if sign > 0 else "daf_moment_hogging"
            out[name] = dyn / stat if stat > tiny else None  # None: no static moment of that sign
        env = self.envelope("reactions")
        daf = self.daf("reactions")
        out["reactions"] = [
            {"x": float(s), "max": float(env["max"][k]), "min": float(env["min"][k]),
             "static_max": float(self.static["reactions_max"][k]),
             "static_min": float(self.static["reactions_min"][k]),
             "daf": float(daf[k])} for k, s in enumerate(self.supports)]
        out["deflection_ratio_ym"] = self.deflection_ratio_ym
        out["checks"] = self.checks
        return out

    def to_dataframe(self, which: str = "envelope"):
        """A :class:`pandas.DataFrame`, units in ``df.attrs["units"]``.

        Parameters
        ----------
        which : {"envelope", "reactions", "history"}
            ``"envelope"``: indexed by ``x`` (m), per quantity ``<q>_max``, ``<q>_min``,
            ``<q>_static_max``, ``<q>_static_min`` and ``<q>_daf``; ``"reactions"``: one row
            per support; ``"history"``: indexed by time, the reactions ``R<k>`` and every
            quantity at every x (``moment_x12.5``).
        """
        import pandas as pd

        from ..errors import check_choice

        which = check_choice("which", which, ("envelope", "reactions", "history"))
        cols: dict[str, np.ndarray] = {}
        units: dict[str, str] = {}
        if which == "envelope":
            for q, u in HISTORIES.items():
                env = self.envelope(q)
                cols[f"{q}_max"], cols[f"{q}_min"] = env["max"], env["min"]
                units[f"{q}_max"] = units[f"{q}_min"] = u
                if q in QUANTITIES:
                    cols[f"{q}_static_max"] = self.static[f"{q}_max"]
                    cols[f"{q}_static_min"] = self.static[f"{q}_min"]
                    cols[f"{q}_daf"] = self.daf(q)
                    units[f"{q}_static_max"] = units[f"{q}_static_min"] = u
                    units[f"{q}_daf"] = "1"
            df = pd.DataFrame(cols, index=pd.Index(self.x, name="x"))
            df.attrs["units"] = {"x": "m", **units}
            return df
        if which == "reactions":
            env = self.envelope("reactions")
            df = pd.DataFrame({"max": env["max"], "min": env["min"], "t_max": env["t_max"],
                               "t_min": env["t_min"],
                               "static_max": self.static["reactions_max"],
                               "static_min": self.static["reactions_min"],
                               "daf": self.daf("reactions")},
                              index=pd.Index(self.supports, name="support_x"))
            df.attrs["units"] = {"support_x": "m", "max": "N", "min": "N", "t_max": "s",
                                 "t_min": "s", "static_max": "N", "static_min": "N",
                                 "daf": "1"}
            return df
        for k, _s in enumerate(self.supports):
            cols[f"R{k}"] = self.history.reactions[k]
            units[f"R{k}"] = "N"
        for q, u in HISTORIES.items():
            for i, xv in enumerate(self.x):
                cols[f"{q}_x{xv:g}"] = self.history.get(q)[i]
                units[f"{q}_x{xv:g}"] = u
        df = pd.DataFrame(cols, index=pd.Index(self.time, name="time"))
        df.attrs["units"] = {"time": "s", **units}
        return df

    def text(self) -> str:
        """A few lines for a terminal: peaks, DAFs, reactions and code margins."""
        s = self.summary()
        corr = "with static correction" if s["static_correction"] else "plain modal sum"
        lines = [f"bridge quantities of the reported unit ({s['n_modes']} modes, {corr})"]
        for q, u in (("deflection", "m"), ("moment", "N m"), ("shear", "N"),
                     ("acceleration", "m/s^2")):
            pk = s[f"peak_{q}"]
            line = (f"  {q:<13} max {s[f'max_{q}']:.4g}, min {s[f'min_{q}']:.4g} {u}; "
                    f"largest |.| at x = {pk['x']:.4g} m, t = {pk['time']:.4g} s")
            if q != "acceleration":
                line += f"; DAF {s[f'daf_{q}']:.4f}"
            lines.append(line)
        for k, r in enumerate(s["reactions"]):
            lines.append(f"  reaction R{k} (x = {r['x']:g} m): max {r['max']:.4g}, min "
                         f"{r['min']:.4g} N; static max {r['static_max']:.4g} N; "
                         f"DAF {r['daf']:.4f}")
        lines.append(f"  max |w| / y_m (paper's ratio, whole-train y_m): "
                     f"{s['deflection_ratio_ym']:.4f}")
        for c in self.checks:
            lines.append(f"  check {c['name']}: {c['quantity']} {c['demand']:.4g} against "
                         f"{c['limit']:.4g} {c['units']} -> utilisation {c['utilisation']:.3f}"
                         f", margin {c['margin']:.4g} {c['units']} "
                         f"({'ok' if c['passes'] else 'EXCEEDED'})"
                         + (f" [modes: {c['modes']}]" if c.get("modes", "all") != "all" else ""))
        return "\n".join(lines)

    def __repr__(self) -> str:
        return "<BridgeResult\n" + self.text() + ">"


def quantities(result, x=None, *, n_modes: int | None = None, static_correction: bool = False,
               checks=None) -> BridgeResult:
    """Bridge quantities of ``result``'s reported unit (module docstring).

    Parameters
    ----------
    result : Result
    x : array_like, optional
        Positions within the unit, m (default: 40 intervals per span, supports included).
    n_modes : int, optional
        Leading modes used (default all the run's).
    static_correction : bool
        Add the quasi-static response of the truncated modes (:mod:`.history`).
    checks : list of str or path, optional
        Code-check files (:mod:`maglevsim.bridge.checks`) to report margins against.

    Returns
    -------
    BridgeResult

    Examples
    --------
    >>> import maglevsim as ms
    >>> res = ms.simulate(ms.presets.cai_chen(n_modes=3), speed_ratio=0.3,
    ...                   coupling="uncoupled")
    >>> b = ms.bridge.quantities(res, static_correction=True)
    >>> round(b.governing_daf("moment"), 2)
    1.3
    """
    from ..errors import check_instance
    from ..runs.result import Result

    check_instance("result", result, Result, "a maglevsim.Result")
    static_correction = check_bool("static_correction", static_correction)
    hist = unit_history(result, x, n_modes=n_modes, static_correction=static_correction)
    return BridgeResult(result.case, hist, speed=result.speed, y_m=result.static_deflection,
                        checks=checks)
