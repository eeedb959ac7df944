"""Bridge figures per point of a passage sweep or study (issue 11: "bending moment, shear,
reactions and deck acceleration on a viaduct as built, passed once, at varying speed").

:class:`BridgeMetrics` is a ``metrics`` function of
:func:`maglevsim.batch.passage_sweep.sweep_passage`: for each passage it evaluates
:func:`maglevsim.bridge.passage_quantities` and returns the numbers of
:meth:`~maglevsim.bridge.PassageBridge.summary` (:data:`maglevsim.bridge.passage.SUMMARY_KEYS`)
named ``bridge_<key>``: the governing DAFs and where and when they occur, the largest moments,
shears, reactions and deck accelerations over the viaduct, the static maxima of the same train,
and, per code check, the least margin, the largest utilisation and whether every unit passes
(1 / 0). Left out: a DAF that has no static value on this viaduct (the hogging moment of
simple spans: NaN in the summary) with its unit / x / time, and the passage's own facts
(speed, length, units), which the sweep has already. It is a frozen dataclass, so it pickles to
worker processes and its repr (the options and every check's values) is part of each point's
checkpoint key: other options or an edited checks file are computed again.

numpy only; :mod:`maglevsim.bridge` is imported when a passage is evaluated.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

__all__ = ["BridgeMetrics", "bridge_metrics", "bridge_attrs", "PREFIX"]

PREFIX = "bridge_"
_SKIP = ("n_units", "n_modes", "static_correction", "speed_min", "speed_max", "viaduct_length")
_DAF = re.compile(r"^(?:governing_(?:unit|x|time)_)?(daf_\w+)$")


@dataclass(frozen=True)
class BridgeMetrics:
    """``metrics(passage_result) -> dict``: the bridge figures of one passage (module
    docstring).

    Parameters
    ----------
    static_correction : bool
        Add the quasi-static response of the truncated modes to moments and shears
        (:func:`maglevsim.bridge.passage_quantities`).
    checks : tuple of Check
        Code checks (:func:`maglevsim.bridge.checks.load_checks`), reported as margins.
    """

    static_correction: bool = False
    checks: tuple = ()

    def __call__(self, res) -> dict[str, float]:
        from ..bridge import passage_quantities

        summary = passage_quantities(res, static_correction=self.static_correction,
                                     checks=list(self.checks) or None).summary()
        out: dict[str, float] = {}
        for key, value in summary.items():
            if key in _SKIP or isinstance(value, str):
                continue
            m = _DAF.match(key)
            if m and not math.isfinite(float(summary[m.group(1)])):
                continue  # no static value of that kind on this viaduct
            out[PREFIX + key] = float(value)
        return out


def bridge_metrics(static_correction: bool = False, checks=None) -> BridgeMetrics:
    """A :class:`BridgeMetrics` with its checks read and checked now (before any run).

    Parameters
    ----------
    static_correction : bool
    checks : list of str or path, optional
        Names of shipped checks files or paths (:func:`maglevsim.bridge.checks.load_checks`).
    """
    from ..bridge.checks import load_checks
    from ..errors import check_bool

    rows = tuple(load_checks(checks)) if checks else ()
    return BridgeMetrics(check_bool("static_correction", static_correction), rows)


_UNITS = (("daf_", "1"), ("governing_unit_", "1"), ("governing_x_", "m"),
          ("governing_time_", "s"), ("deflection_ratio_ym", "1"), ("passes_", "1"),
          ("max_utilisation_", "1"), ("min_margin_unit_", "1"))
_QUANTITY_UNITS = (("deflection", "m"), ("moment", "N m"), ("shear", "N"),
                   ("reaction", "N"), ("deck_acceleration", "m/s^2"))


def bridge_attrs(name: str) -> tuple[str, str] | None:
    """``(units, long_name)`` of a ``bridge_`` metric (None for another name)."""
    if not name.startswith(PREFIX):
        return None
    key = name[len(PREFIX):]
    from ..bridge.passage import SUMMARY_KEYS

    long_name = "bridge: " + key.replace("_", " ")
    for pattern, text in SUMMARY_KEYS.items():
        if re.fullmatch(pattern.replace("<q>", r"\w+").replace("<m>", r"\w+")
                        .replace("<c>", r"\w+"), key):
            long_name = f"bridge {key}: {text}"
            break
    for prefix, units in _UNITS:
        if key.startswith(prefix):
            return units, long_name
    if key.endswith(("_unit",)):
        return "1", long_name
    if key.endswith("_x"):
        return "m", long_name
    if key.endswith("_time"):
        return "s", long_name
    if key.startswith("min_margin_"):
        return "", long_name  # in the check's own SI units
    for word, units in _QUANTITY_UNITS:
        if word in key:
            return units, long_name
    return "", long_name
