"""Vertical irregularity spectra: the shipped library and user PSD tables.

A spectrum is the one-sided spatial power spectral density ``S(Omega)`` of the vertical
irregularity ``r(x)`` of the guideway, in m^2/(rad/m), of the wavenumber ``Omega`` in rad/m
(wavelength ``lambda = 2 pi / Omega``), normalised so that

    E[r^2] = integral_0^inf S(Omega) dOmega                                   (S.1)

The shipped spectra, their constants and sources are in the data file
``maglevsim/data/spectra/spectra.toml`` (no constant is written in this module):

* ``"fra-1"`` .. ``"fra-6"``: the FRA track classes, ``S = k A_v Omega_c^2 / (Omega^2 (Omega^2
  + Omega_c^2))``                                                              (S.2)
* ``"german-low"``, ``"german-high"``: the German high-speed spectra, ``S = A_v Omega_c^2 /
  ((Omega^2 + Omega_r^2) (Omega^2 + Omega_c^2))``                              (S.3)
* ``"snyder-wormley"``: the ``A / Omega^2`` form of the classical maglev guideway studies (S.4).
  No value of ``A`` could be confirmed, so none is shipped: ``get_spectrum("snyder-wormley",
  A=...)``.

A user's PSD table becomes a spectrum with :func:`table_spectrum` (log-log interpolation, zero
outside the table) or :func:`load_table` (CSV of ``wavenumber, psd``).

The formulas use only IEEE-754 arithmetic (``+ - * /``), so ``psd`` gives the same bits on
every machine; the table's log-log interpolation uses ``math.log`` / ``math.exp`` (the C
library, not numpy's CPU-dispatched SIMD versions).
"""

from __future__ import annotations

import difflib
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ...errors import MISSING, ParameterError, check_path, check_positive, choice_words

__all__ = ["Spectrum", "get_spectrum", "list_spectra", "table_spectrum", "load_table",
           "SPECTRA_FILE"]

#: the data file of the shipped spectra
SPECTRA_FILE = Path(str(resources.files("maglevsim").joinpath("data", "spectra", "spectra.toml")))

_KINDS = ("fra", "german", "power", "table")


@dataclass(frozen=True, eq=False)
class Spectrum:
    """A one-sided spatial PSD of the vertical irregularity, ``S(Omega)`` in m^2/(rad/m).

    Attributes
    ----------
    name : str
        ``"fra-4"``, ``"german-low"``, ``"user"``, ...
    kind : str
        ``"fra"`` (Eq. S.2), ``"german"`` (S.3), ``"power"`` (S.4) or ``"table"``.
    formula : str
        The formula in words.
    source : str
        The literature source (author, year, title, table) or the file of a table.
    params : mapping of str to float
        The constants, SI (``A_v`` m^2 rad/m, ``Omega_c``, ``Omega_r`` rad/m, ``k`` 1, ``A``
        m^2 rad/m).
    window : (float, float)
        The wavenumber window (rad/m) the spectrum was fitted over (informative: the band of a
        profile is chosen by the user; a table is zero outside its window).
    omega, table : ndarray
        A table's wavenumbers (rad/m, increasing) and PSD values (m^2/(rad/m)); empty otherwise.
    confirmed : str
        How far the shipped constants could be checked (the data file's ``confirmed``:
        ``"published-form"``, ``"not confirmed"``; ``"user"`` for a user's table or constant).
    """

    name: str
    kind: str
    formula: str
    source: str
    params: Mapping[str, float] = field(default_factory=dict)
    window: tuple[float, float] = (0.0, math.inf)
    omega: np.ndarray = field(default_factory=lambda: np.zeros(0))
    table: np.ndarray = field(default_factory=lambda: np.zeros(0))
    confirmed: str = "user"

    def psd(self, omega) -> np.ndarray:
        """``S(Omega)``, m^2/(rad/m), at wavenumbers ``omega`` (rad/m, >= 0; any shape).

        The analytic forms diverge at ``Omega = 0`` (``inf`` there, never NaN); a table is
        log-log interpolated between its points and zero outside them.
        """
        w = np.asarray(omega, dtype=float)
        if not np.all(np.isfinite(w)) or np.any(w < 0):
            raise ParameterError("Omega", "an array with negative or non-finite values",
                                 "wavenumbers >= 0 rad/m")
        p = self.params
        w2 = w * w
        with np.errstate(divide="ignore"):
            if self.kind == "fra":
                c2 = p["Omega_c"] ** 2
                return np.asarray(p["k"] * p["A_v"] * c2 / (w2 * (w2 + c2)))
            if self.kind == "german":
                c2, r2 = p["Omega_c"] ** 2, p["Omega_r"] ** 2
                return np.asarray(p["A_v"] * c2 / ((w2 + r2) * (w2 + c2)))
            if self.kind == "power":
                return np.asarray(p["A"] / w2)
        return _loglog(self.omega, self.table, w)

    def band_omega(self, band) -> tuple[float, float]:
        """The wavenumbers ``(2 pi / lambda_max, 2 pi / lambda_min)`` (rad/m) of a wavelength
        ``band = (lambda_min, lambda_max)`` (m)."""
        lo, hi = check_band(band)
        return 2 * math.pi / hi, 2 * math.pi / lo

    def variance(self, band, n: int = 20001) -> float:
        """Mean square ``integral S dOmega`` (m^2) over a wavelength band (m) (Eq. S.1).

        Composite Simpson rule on ``n`` points equally spaced in ``log Omega`` (relative error
        < 1e-9 for the smooth analytic forms with ``n`` = 20001); a table exactly (its log-log
        interpolant is a power law on each segment).
        """
        w1, w2 = self.band_omega(band)
        if self.kind == "table":     # exact: the interpolant is a power law per segment
            return float(_table_integrals(self, np.array([w1]), np.array([w2]))[0])
        if not isinstance(n, int) or n < 3:
            raise ParameterError("n", n, "an integer >= 3 (Simpson points)")
        u = np.linspace(math.log(w1), math.log(w2), n | 1)    # Simpson: an odd count
        w = np.exp(u)
        f = self.psd(w) * w   # dOmega = Omega du
        h = u[1] - u[0]
        return float(h / 3 * (f[0] + f[-1] + 4 * f[1:-1:2].sum() + 2 * f[2:-1:2].sum()))

    def __repr__(self) -> str:
        return f"Spectrum({self.name!r}, {self.formula!r})"


def _table_integrals(spec: Spectrum, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Exact integrals of a table's log-log interpolant (a power law S_k (W / W_k)^p_k on
    each table segment) over the cells [a_i, b_i], split at the table's points; zero outside
    the table and on a segment next to a zero value. ``math`` functions only (the C library:
    the same bits on every CPU, unlike numpy's SIMD log/exp)."""
    xp = [float(v) for v in spec.omega]
    fp = [float(v) for v in spec.table]
    log, pw, expm1 = math.log, math.pow, math.expm1
    seg = []
    for k in range(len(xp) - 1):
        if fp[k] > 0 and fp[k + 1] > 0:
            seg.append((xp[k], fp[k], log(fp[k + 1] / fp[k]) / log(xp[k + 1] / xp[k])))
        else:
            seg.append((xp[k], 0.0, 0.0))

    def piece(k: int, lo: float, hi: float) -> float:
        # integral_lo^hi f0 (W / x0)^q dW = f0 x0 (lo / x0)^e (e^{e L} - 1) / e, e = q + 1,
        # L = ln(hi / lo), written with expm1 so that e -> 0 (S ~ 1/W) loses no digits
        x0, f0, q = seg[k]
        if f0 == 0.0 or hi <= lo:
            return 0.0
        e, L = q + 1.0, log(hi / lo)
        z = e * L
        factor = L if z == 0.0 else expm1(z) / e
        return f0 * x0 * pw(lo / x0, e) * factor

    out = np.zeros(a.size)
    last = len(xp) - 2
    j = np.clip(np.searchsorted(spec.omega, a, side="right") - 1, 0, last)
    for i in range(a.size):
        lo, hi = max(float(a[i]), xp[0]), min(float(b[i]), xp[-1])
        k = int(j[i])
        total = 0.0
        while lo < hi and k <= last:
            top = min(hi, xp[k + 1])
            total += piece(k, lo, top)
            lo, k = top, k + 1
        out[i] = total
    return out


def _loglog(xp: np.ndarray, fp: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Log-log interpolation of (xp, fp) at x; zero outside [xp[0], xp[-1]] and where a
    neighbouring table value is zero (a zero cannot be interpolated in log)."""
    out = np.zeros(x.shape)
    flat = x.reshape(-1)
    res = out.reshape(-1)
    j = np.searchsorted(xp, flat, side="right") - 1
    j = np.clip(j, 0, xp.size - 2)
    inside = (flat >= xp[0]) & (flat <= xp[-1])
    log = math.log
    for i in np.nonzero(inside)[0]:
        k = int(j[i])
        f0, f1 = float(fp[k]), float(fp[k + 1])
        if flat[i] == xp[k]:
            res[i] = f0
        elif flat[i] == xp[k + 1]:
            res[i] = f1
        elif f0 > 0 and f1 > 0:
            t = (log(flat[i]) - log(xp[k])) / (log(xp[k + 1]) - log(xp[k]))
            res[i] = math.exp(log(f0) + t * (log(f1) - log(f0)))
    return out


def check_band(band) -> tuple[float, float]:
    """A wavelength band ``(lambda_min, lambda_max)`` (m) as floats: 0 < min < max.

    Raises :class:`~maglevsim.errors.ParameterError` naming ``band``.
    """
    allowed = "(lambda_min, lambda_max) in m with 0 < lambda_min < lambda_max"
    try:
        lo, hi = band
    except (TypeError, ValueError):
        raise ParameterError("band", band, allowed) from None
    lo = check_positive("band", lo, allowed=allowed)
    hi = check_positive("band", hi, allowed=allowed)
    if not hi > lo:
        raise ParameterError("band", (lo, hi), allowed + " (this band is inverted)")
    return lo, hi


# --------------------------------------------------------------------------- the library
@lru_cache(maxsize=1)
def _library() -> dict[str, dict[str, Any]]:
    with open(SPECTRA_FILE, "rb") as fh:
        data = tomllib.load(fh)
    out: dict[str, dict[str, Any]] = {}
    for fam, d in data.items():
        classes = d.get("classes", {})
        if not classes:
            out[fam] = {"family": d, "params": None}
        for cls, consts in classes.items():
            out[f"{fam}-{cls}"] = {"family": d, "params": consts}
    return out


def list_spectra() -> list[str]:
    """Names of the shipped spectra (the data file :data:`SPECTRA_FILE`).

    >>> list_spectra()[:3]
    ['fra-1', 'fra-2', 'fra-3']
    """
    return list(_library())


def get_spectrum(name: str, **params: float) -> Spectrum:
    """A shipped spectrum by name (:func:`list_spectra`), optionally with constants replaced.

    Parameters
    ----------
    name : str
        ``"fra-1"`` .. ``"fra-6"``, ``"german-low"``, ``"german-high"``, ``"snyder-wormley"``.
    **params : float
        Constants to set (SI units of the data file: ``A_v``, ``Omega_c``, ``Omega_r``, ``k``,
        ``A``). ``"snyder-wormley"`` needs ``A`` (m^2 rad/m): no published value is shipped.

    Raises
    ------
    ParameterError
        An unknown name (naming ``spectrum`` and listing the known ones), an unknown or
        non-positive constant, a missing ``A``.

    >>> s = get_spectrum("german-low")
    >>> float(s.psd(0.8246)) == 4.032e-7 * 0.8246**2 / ((0.8246**2 + 0.0206**2) * 2 * 0.8246**2)
    True
    """
    lib = _library()
    if not isinstance(name, str) or name not in lib:
        close = difflib.get_close_matches(str(name), list(lib), n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ParameterError("spectrum", name, choice_words(lib) + hint)
    entry = lib[name]
    fam = entry["family"]
    known = tuple(fam["parameters"])
    consts = {k: float(v) for k, v in (entry["params"] or {}).items() if k in known}
    for key, value in params.items():
        if key not in known:
            raise ParameterError(key, value, f"a constant of {name!r}: {', '.join(known)}")
        consts[key] = check_positive(key, value, allowed=f"a finite number > 0 "
                                                          f"({fam['parameters'][key]})")
    for key in known:
        if key not in consts:
            raise ParameterError(key, MISSING, f"the constant {key} ({fam['parameters'][key]})"
                                               f" of {name!r}: {' '.join(fam['missing'].split())}"
                                 if "missing" in fam else f"the constant {key} of {name!r}")
    lo, hi = (float(v) for v in fam["wavelength_window"])
    window = (2 * math.pi / hi if hi > 0 else 0.0, 2 * math.pi / lo if lo > 0 else math.inf)
    source = " ".join(fam["source"].split())
    confirmed = "user" if params else str(fam.get("confirmed", ""))
    return Spectrum(name, fam["kind"], fam["formula"], source, consts, window,
                    confirmed=confirmed)


# --------------------------------------------------------------------------- user tables
def table_spectrum(omega, psd, name: str = "user", source: str = "user table") -> Spectrum:
    """A user's PSD table as a :class:`Spectrum` (log-log interpolation, zero outside).

    Parameters
    ----------
    omega : array_like (n,)
        Wavenumbers, rad/m, strictly increasing, > 0 (n >= 2).
    psd : array_like (n,)
        One-sided S(Omega), m^2/(rad/m), >= 0 and finite.

    Raises
    ------
    ParameterError
        Negative or non-finite PSD values (``psd``), wavenumbers not strictly increasing or not
        positive (``wavenumber``), unequal lengths.
    """
    w = _as_1d("wavenumber", omega)
    s = _as_1d("psd", psd)
    if w.size < 2:
        raise ParameterError("wavenumber", f"{w.size} value(s)", "at least 2 wavenumbers")
    if w.shape != s.shape:
        raise ParameterError("psd", f"{s.size} values",
                             f"one PSD value per wavenumber ({w.size})")
    if np.any(w <= 0):
        raise ParameterError("wavenumber", float(w.min()), "wavenumbers > 0 rad/m")
    if np.any(np.diff(w) <= 0):
        i = int(np.argmax(np.diff(w) <= 0))
        raise ParameterError("wavenumber", f"{w[i]:g} then {w[i + 1]:g}",
                             "strictly increasing wavenumbers (rad/m)")
    if np.any(s < 0):
        i = int(np.argmax(s < 0))
        raise ParameterError("psd", float(s[i]), "PSD values >= 0 (m^2/(rad/m))")
    return Spectrum(name, "table", "log-log interpolation of a PSD table", source, {},
                    (float(w[0]), float(w[-1])), w, s)


def _as_1d(name: str, value) -> np.ndarray:
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(name, type(value).__name__, "an array of numbers") from None
    if a.ndim != 1:
        raise ParameterError(name, f"an array of shape {a.shape}", "a 1-D array of numbers")
    if not np.all(np.isfinite(a)):
        raise ParameterError(name, "an array with non-finite values", "finite values only")
    return a.copy()


def load_table(path, *, wavenumber: str = "rad/m") -> Spectrum:
    """A PSD table from a CSV file: two columns ``wavenumber, psd`` (``#`` comment lines and
    one header line of text are skipped).

    Parameters
    ----------
    path : str or path-like
    wavenumber : {"rad/m", "1/m"}
        Units of the first column: rad/m with the PSD in m^2/(rad/m), or cycles/m with the
        PSD in m^2/(cycle/m) (converted: Omega = 2 pi n, S(Omega) = G(n) / (2 pi)).
    """
    path = check_path("path", path, "the path of a CSV file (wavenumber, psd)")
    if wavenumber not in ("rad/m", "1/m"):
        raise ParameterError("wavenumber", wavenumber, "'rad/m' or '1/m'")
    data = _read_two_columns(Path(path), "wavenumber, psd")
    w, s = data[:, 0], data[:, 1]
    if wavenumber == "1/m":
        w, s = 2 * math.pi * w, s / (2 * math.pi)
    return table_spectrum(w, s, name=Path(path).stem, source=str(path))


def _read_two_columns(path: Path, columns: str) -> np.ndarray:
    if not path.is_file():
        raise ParameterError("path", str(path), f"an existing CSV file ({columns})")
    rows: list[list[float]] = []
    for lineno, line in enumerate(path.read_text().splitlines(), 1):
        text = line.split("#", 1)[0].strip()
        if not text:
            continue
        cells = [c.strip() for c in text.replace(";", ",").split(",")]
        try:
            vals = [float(c) for c in cells]
        except ValueError:
            if not rows:
                continue     # a header line
            raise ParameterError("path", f"{path}:{lineno}", f"numbers in every row ({columns})"
                                 ) from None
        if len(vals) != 2:
            raise ParameterError("path", f"{path}:{lineno}", f"two columns ({columns})")
        rows.append(vals)
    if len(rows) < 2:
        raise ParameterError("path", str(path), f"at least two rows of numbers ({columns})")
    return np.array(rows)
