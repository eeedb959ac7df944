"""Comfort criteria as data: CSV files with ``# key: value`` headers, each citing its source.

Shipped in ``maglevsim/data/criteria/``: ``iso2631-comfort`` (kind ``"rms"``, the a_w bands of
ISO 2631-1:1997 Annex C.2.3). **Not shipped: the UTACV (Urban Tracked Air Cushion Vehicle) PSD
ride-comfort curve** that the founding paper plots in its Figs. 8-9: no public source giving its
breakpoints could be found, and its values are not invented here. ``load_criterion("utacv")``
raises a :class:`~maglevsim.errors.ParameterError` saying so. Any PSD criterion with a citable
source can be loaded from a file with ``load_criterion(path)``.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ParameterError
from .spectra import _PSD_UNITS, _RMS_UNITS, Spectrum

CRITERIA_DIR = Path(str(resources.files("maglevsim").joinpath("data", "criteria")))
#: the criterion file format, shipped in the package beside the criteria
CRITERIA_README = CRITERIA_DIR / "README.md"
_ALIASES = {"iso2631": "iso2631-comfort"}


# --------------------------------------------------------------------------- criteria
@dataclass(frozen=True, eq=False)
class Criterion:
    """A comfort criterion read from a data file (``path``), citing its ``source``.

    ``kind`` ``"psd"``: a limit curve, ``freq`` (n,) Hz, ``limit`` (n,) in ``units`` (g^2/Hz
    or (m/s^2)^2/Hz). ``kind`` ``"rms"``: bands of a weighted r.m.s., ``freq`` the (2,)
    frequency range (Hz), ``limit`` (n, 2) [lower, upper] in ``units`` (m/s^2 or g),
    ``labels`` their names.
    """

    name: str
    freq: np.ndarray
    limit: np.ndarray
    units: str
    source: str
    kind: str
    labels: tuple = ()
    description: str = ""
    path: str = ""


class CriterionFileError(ParameterError):
    """A criterion file is malformed; the message names the file and the problem."""

    def __init__(self, path, problem: str):
        super().__init__("criterion_file", str(path), problem)
        self.args = (f"criterion file {str(path)!r}: {problem}",)


_HEADER_KEYS = ("name", "kind", "units", "source", "description", "freq_range", "weighting")
_UTACV_MISSING = (
    "a shipped criterion or the path of a criterion CSV file. The UTACV (Urban Tracked Air "
    "Cushion Vehicle) PSD ride-comfort curve is not shipped: no public source for its "
    "breakpoints was found, and maglevsim does not invent them. If you have a citable source, "
    f"write the curve as a CSV file (format: {CRITERIA_README}) and load it by path")


def list_criteria() -> list[str]:
    """Names of the shipped criteria (``maglevsim/data/criteria/*.csv``).

    >>> list_criteria()
    ['iso2631-comfort']
    """
    return sorted(p.stem for p in CRITERIA_DIR.glob("*.csv"))


def load_criterion(name_or_path) -> Criterion:
    """Read and validate a criterion: a shipped name (see :func:`list_criteria`) or a path.

    File format: ``# key: value`` header lines (``name``, ``kind`` = psd|rms, ``units``,
    ``source`` (required, non-empty), ``description``, ``freq_range`` (rms: "lo, hi" Hz),
    ``weighting``), then a CSV table with a header row: ``freq,limit`` (psd; frequencies
    > 0 and strictly increasing, limits positive and finite) or ``label,lower,upper`` (rms;
    0 <= lower < upper, both increasing, only the last upper may be ``inf``).

    Raises :class:`ParameterError` for an unknown name (``"utacv"``: not shipped, see the
    module docstring) and :class:`CriterionFileError` (one) naming the file and the problem.

    >>> c = load_criterion("iso2631-comfort")
    >>> c.kind, c.units, c.labels[0], float(c.limit[0, 1])
    ('rms', 'm/s^2', 'not uncomfortable', 0.315)
    """
    text = str(name_or_path)
    name = _ALIASES.get(text, text)
    path = Path(text)
    if not (isinstance(name_or_path, Path) or text.endswith(".csv") or "/" in text):
        path = CRITERIA_DIR / f"{name}.csv"
        if not path.is_file():
            if name.lower().startswith("utacv"):
                raise ParameterError("criterion", text, _UTACV_MISSING)
            known = list_criteria()
            close = difflib.get_close_matches(name, known, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ParameterError("criterion", text, "one of " + ", ".join(map(repr, known))
                                 + " or the path of a criterion CSV file" + hint
                                 + f" (format: {CRITERIA_README})")
    if not path.is_file():
        raise CriterionFileError(path, "no such file")
    return _parse_criterion(path)


def _parse_criterion(path: Path) -> Criterion:
    def bad(problem):
        return CriterionFileError(path, f"{problem} (format: {CRITERIA_README})")

    def num(n, cell):
        try:
            return float(cell)
        except ValueError:
            raise bad(f"line {n}: {cell!r} is not a number") from None

    head, rows = {}, []
    for n, raw in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        line = raw.strip()
        key, sep, value = line[1:].partition(":")
        key = key.strip().lower()
        if line.startswith("#") and sep and key not in _HEADER_KEYS:
            close = difflib.get_close_matches(key, _HEADER_KEYS, n=1)
            raise bad(f"unknown header key {key!r} on line {n}"
                      + (f" (did you mean {close[0]!r}?)" if close else ""))
        if line.startswith("#") and sep:
            head[key] = value.strip()
        elif line and not line.startswith("#"):
            rows.append((n, [c.strip() for c in line.split(",")]))
    kind, units = head.get("kind", "psd"), head.get("units", "")
    if kind not in ("psd", "rms"):
        raise bad(f"kind must be 'psd' or 'rms', not {kind!r}")
    if not head.get("source"):
        raise bad("a non-empty '# source:' header line is required (document, page/figure)")
    known = _PSD_UNITS if kind == "psd" else _RMS_UNITS
    if units not in known:
        raise bad(f"unknown units {units!r} for kind {kind!r}: expected "
                  + " or ".join(map(repr, known)))
    cols = ["freq", "limit"] if kind == "psd" else ["label", "lower", "upper"]
    if not rows or [c.lower() for c in rows[0][1]] != cols:
        raise bad("the table must start with the header row " + ",".join(cols))
    data = rows[1:]
    if len(data) < (2 if kind == "psd" else 1):
        raise bad("too few data rows")
    for n, cells in data:
        if len(cells) != len(cols):
            raise bad(f"line {n}: expected {len(cols)} values")
    common: dict[str, Any] = dict(
        name=head.get("name") or path.stem, units=units, source=head["source"], kind=kind,
        description=head.get("description", ""), path=str(path))
    if kind == "psd":
        freq, limit = (np.array([num(n, c[j]) for n, c in data]) for j in (0, 1))
        for (n, _), f, lim in zip(data, freq, limit, strict=True):
            if not (math.isfinite(f) and f > 0):
                raise bad(f"line {n}: frequency {f:g} Hz must be > 0")
            if not (math.isfinite(lim) and lim > 0):
                raise bad(f"line {n}: limit {lim:g} must be positive and finite")
        for i in np.nonzero(np.diff(freq) <= 0)[0][:1] + 1:
            raise bad(f"frequencies must be strictly increasing (line {data[i][0]}: "
                      f"{freq[i]:g} Hz after {freq[i - 1]:g} Hz)")
        return Criterion(freq=freq, limit=limit, **common)
    limit = np.array([[num(n, c[1]), num(n, c[2])] for n, c in data])
    for i, ((n, _), (lo, hi)) in enumerate(zip(data, limit, strict=True)):
        hi_ok = math.isfinite(hi) or (i == len(data) - 1 and hi == math.inf)
        if not (math.isfinite(lo) and lo >= 0 and hi_ok and hi > lo):
            raise bad(f"line {n}: need 0 <= lower < upper (finite except the last upper), "
                      f"got {lo:g}, {hi:g}")
    if np.any(np.diff(limit, axis=0) <= 0):
        raise bad("band limits must increase from row to row")
    try:
        fr = np.array([float(v) for v in head.get("freq_range", "").split(",")])
    except ValueError:
        fr = np.array([])
    if fr.shape != (2,) or not (0 < fr[0] < fr[1] < math.inf):
        raise bad("kind 'rms' needs '# freq_range: low, high' in Hz")
    return Criterion(freq=fr, limit=limit, labels=tuple(c[0] for _, c in data), **common)


def criterion_margin(criterion: Criterion, spectrum: Spectrum) -> dict:
    """Compare a 1-D PSD with a PSD criterion.

    The limit is interpolated log-log at the spectrum's frequencies inside the criterion's
    range [freq[0], freq[-1]]; frequencies outside it are ignored (and reported).

    window : str
        Window of the spectral estimate (:func:`psd`), default ``"hann"``.

    window : str
        Window of the spectral estimate (:func:`psd`), default ``"hann"``.

    Returns
    -------
    dict
        ``criterion``, ``units`` (the criterion's; the spectrum is converted), ``worst_ratio``
        (max psd/limit), ``worst_freq`` (Hz), ``pass`` (worst_ratio <= 1; None if no
        frequency was compared), ``n_compared``, ``freq`` and ``ratio`` (arrays over the
        compared frequencies), ``ignored_below`` / ``ignored_above`` ((fmin, fmax) of the
        ignored frequencies, Hz, or None), ``resolution`` (Hz).

    >>> c = Criterion("demo", np.array([1.0, 10.0]), np.array([1e-4, 1e-2]), "g^2/Hz",
    ...               "synthetic", "psd")
    >>> s = Spectrum(np.array([0.0, 1.0, 10.0, 20.0]), np.full(4, 1e-3), 1.0, "g^2/Hz", 4)
    >>> m = criterion_margin(c, s)
    >>> round(m["worst_ratio"], 6), m["worst_freq"], m["pass"], m["ignored_above"]
    (10.0, 1.0, False, (20.0, 20.0))
    """
    if criterion.kind != "psd":
        raise ParameterError("criterion.kind", criterion.kind, "'psd' for criterion_margin")
    if np.ndim(spectrum.psd) != 1:
        raise ParameterError("spectrum.psd.shape", np.shape(spectrum.psd),
                             "a 1-D PSD (one signal)")
    s = spectrum.to(criterion.units)
    f0, f1 = criterion.freq[0], criterion.freq[-1]
    inside = (s.freq >= f0) & (s.freq <= f1)
    f = s.freq[inside]
    lim = np.exp(np.interp(np.log(f), np.log(criterion.freq), np.log(criterion.limit)))
    ratio = s.psd[inside] / lim

    def span(mask):
        return (float(s.freq[mask].min()), float(s.freq[mask].max())) if mask.any() else None

    out = {"criterion": criterion.name, "units": criterion.units, "resolution": s.resolution,
           "n_compared": int(f.size), "freq": f, "ratio": ratio,
           "ignored_below": span(s.freq < f0), "ignored_above": span(s.freq > f1)}
    if f.size == 0:
        return out | {"worst_ratio": math.nan, "worst_freq": math.nan, "pass": None}
    k = int(np.argmax(ratio))
    return out | {"worst_ratio": float(ratio[k]), "worst_freq": float(f[k]),
                  "pass": bool(ratio[k] <= 1.0)}


