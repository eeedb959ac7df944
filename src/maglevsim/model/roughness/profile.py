"""Seeded irregularity profiles r(x) from a spectrum, measured profiles, the default band.

Spectral representation (sum of cosines with random phases, Shinozuka's form)::

    r(x) = sum_k a_k cos(Omega_k (x - x0) + phi_k),   Omega_k = k dOmega,   dOmega = 2 pi / P
    a_k^2 / 2 = integral over the cell [Omega_k -+ dOmega / 2] inside the band of S dOmega  (P.1)
    r'(x) = - sum_k a_k Omega_k sin(Omega_k (x - x0) + phi_k)                              (P.2)

with ``P = N dx`` the period of an FFT grid of ``N >= length / dx + 1`` points (the next power
of two), the phases ``phi_k`` independent and uniform on ``[0, 2 pi)``. By (P.1) the ensemble
mean square of r is exactly the integral of S over the band (Eq. S.1), and the mean square
over one period P is that value for every seed. The sum is evaluated at ``x0 + j dx`` by one
inverse real FFT (``numpy.fft.irfft``, the same cosine sum to rounding), and the slope (P.2)
by a second one: r' is the exact derivative of the same sum, not a finite difference.

Reproducibility: the random numbers are the ``N / 2`` pairs of standard normals drawn first
from the generator (PCG64, numpy's stream-compatibility guarantee), turned into phases
``exp(i phi) = (z1 + i z2) / |z1 + i z2|`` with arithmetic and ``sqrt`` only (no ``sin`` /
``cos``, whose numpy SIMD versions differ between CPUs); the amplitudes use arithmetic and
``sqrt`` only for the analytic spectra; pocketfft (numpy's FFT) has no threads and no plans.
The same seed therefore gives the same bits on every machine with the same numpy (test).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ...errors import ParameterError, check_positive, check_range
from .spectra import Spectrum, _read_two_columns, _table_integrals, check_band

__all__ = ["Profile", "generate_profile", "load_profile", "default_band",
           "COMFORT_F_MIN", "COMFORT_F_MAX"]

#: lowest car-body frequency of ride comfort the default band covers, Hz (the issue: "car-body
#: frequencies down to about 0.5 Hz"; ISO 2631-1:1997 covers 0.5-80 Hz for comfort)
COMFORT_F_MIN = 0.5
#: highest frequency of the ISO 2631-1:1997 comfort range, Hz (its scope: 0.5 to 80 Hz)
COMFORT_F_MAX = 80.0


@dataclass(frozen=True, eq=False)
class Profile:
    """A vertical irregularity profile sampled at equally spaced points.

    Attributes
    ----------
    x : ndarray (n,)
        Positions, m (increasing, equally spaced by ``dx``).
    r : ndarray (n,)
        Irregularity, m (positive upward, added to the guideway deflection a magnet sees).
    slope : ndarray (n,)
        dr/dx (1): the exact derivative of the cosine sum for a generated profile (Eq. P.2);
        second-order central differences (one-sided at the ends) for a loaded one.
    spectrum : Spectrum or None
        What it was generated from (None: measured / loaded).
    band : (float, float) or None
        The wavelength band (lambda_min, lambda_max), m.
    seed : int or None
        The int seed, or the entropy of the SeedSequence (None for a loaded profile).
    spawn_key : tuple of int
        The SeedSequence's spawn key (``()`` for a root seed).
    source : str
        ``"generated"`` or the file it was read from.
    """

    x: np.ndarray
    r: np.ndarray
    slope: np.ndarray
    spectrum: Spectrum | None = None
    band: tuple[float, float] | None = None
    seed: int | None = None
    spawn_key: tuple[int, ...] = ()
    source: str = "generated"
    n_lines: int = field(default=0)

    @property
    def dx(self) -> float:
        """Sample spacing, m."""
        return float((self.x[-1] - self.x[0]) / (self.x.size - 1))

    @property
    def length(self) -> float:
        """``x[-1] - x[0]``, m."""
        return float(self.x[-1] - self.x[0])

    def rms(self) -> float:
        """Root mean square of r over the samples, m."""
        return float(np.sqrt(np.mean(self.r**2)))

    def covers(self, x_min, x_max, *, name: str = "profile") -> None:
        """Refuse (:class:`~maglevsim.errors.ParameterError` naming ``name``) unless the
        samples cover ``[x_min, x_max]`` (m): a profile shorter than the run."""
        lo = check_range("x_min", x_min, allowed="a finite number (m)")
        hi = check_range("x_max", x_max, allowed="a finite number (m)")
        if self.x[0] > lo or self.x[-1] < hi:
            raise ParameterError(name, f"x from {self.x[0]:g} to {self.x[-1]:g} m",
                                 f"a profile covering the run, x from {lo:g} to {hi:g} m "
                                 "(the profile is shorter than the run)")

    def metadata(self) -> dict:
        """What made the profile, as plain values for result files (attributes): the
        spectrum's name, kind, formula, source and constants, the band (m), the seed and
        spawn key, dx (m), the number of cosine lines, the source ("generated" or a file)."""
        spec = self.spectrum
        out: dict = {"source": self.source, "dx": self.dx, "x0": float(self.x[0]),
                     "n_samples": int(self.x.size)}
        if spec is not None:
            out.update(spectrum=spec.name, spectrum_kind=spec.kind, formula=spec.formula,
                       spectrum_source=spec.source, spectrum_confirmed=spec.confirmed,
                       **{f"param_{k}": float(v) for k, v in spec.params.items()})
        if self.band is not None:
            out["band_m"] = [float(self.band[0]), float(self.band[1])]
        if self.seed is not None:
            out["seed"] = int(self.seed)
            out["spawn_key"] = [int(k) for k in self.spawn_key]
        if self.n_lines:
            out["n_lines"] = self.n_lines
        return out


# --------------------------------------------------------------------------- default band
def default_band(vehicle, speed) -> tuple[float, float]:
    """Default wavelength band ``(lambda_min, lambda_max)`` (m) for ride comfort at ``speed``.

    A wavelength lambda passed at speed v excites the vehicle at ``f = v / lambda``. The band
    covers the ride-comfort frequencies ``COMFORT_F_MIN = 0.5 Hz`` (the car-body modes, the
    issue's "down to about 0.5 Hz") to ``COMFORT_F_MAX = 80 Hz`` (top of the ISO 2631-1:1997
    comfort range), so::

        lambda_max = v / 0.5 Hz,   lambda_min = v / 80 Hz                     (P.3)

    (at 100 m/s: 1.25 m to 200 m). The magnets are points in this model (no geometric
    filtering over a magnet's length), so the magnet spacing does not bound lambda_min; the
    vehicle is checked but does not enter (P.3).

    Parameters
    ----------
    vehicle : Vehicle
    speed : float
        m/s, > 0.
    """
    from ..vehicle import Vehicle

    if not isinstance(vehicle, Vehicle):
        raise ParameterError("vehicle", type(vehicle).__name__, "a maglevsim.Vehicle")
    v = check_positive("speed", speed, allowed="a finite number > 0 (m/s)")
    return v / COMFORT_F_MAX, v / COMFORT_F_MIN


# --------------------------------------------------------------------------- generation
def _seed_of(rng) -> tuple[np.random.Generator, int | None, tuple[int, ...]]:
    if isinstance(rng, np.random.Generator):
        ss = getattr(rng.bit_generator, "seed_seq", None)
        if isinstance(ss, np.random.SeedSequence):
            ent = ss.entropy if isinstance(ss.entropy, int) else None
            return rng, ent, tuple(ss.spawn_key)
        return rng, None, ()
    if isinstance(rng, np.random.SeedSequence):
        ent = rng.entropy if isinstance(rng.entropy, int) else None
        return np.random.default_rng(rng), ent, tuple(rng.spawn_key)
    if isinstance(rng, (int, np.integer)) and not isinstance(rng, bool) and rng >= 0:
        return np.random.default_rng(int(rng)), int(rng), ()
    raise ParameterError("rng", rng if isinstance(rng, (int, float, str)) else
                         type(rng).__name__,
                         "a numpy.random.Generator, a SeedSequence or an int seed >= 0")


def _line_powers(spec: Spectrum, w1: float, w2: float, dw: float, kmax: int) -> np.ndarray:
    """``a_k^2 / 2`` of Eq. P.1 for k = 0 .. kmax: the integral of S over each cell cut to the
    band, by composite Simpson on ``_SUB`` sub-cells (relative error < 1e-8 for the shipped
    spectra at the lowest cell of a band, where S varies fastest across a cell)."""
    k = np.arange(kmax + 1, dtype=float)
    lo = np.maximum((k - 0.5) * dw, w1)
    hi = np.minimum((k + 0.5) * dw, w2)
    ok = hi > lo
    p = np.zeros(kmax + 1)
    a, b = lo[ok], hi[ok]
    if spec.kind == "table":
        p[ok] = _table_integrals(spec, a, b)
        return p
    h = (b - a) / _SUB
    acc = np.zeros(a.size)
    for j in range(_SUB):
        s0 = a + j * h
        s1 = b if j == _SUB - 1 else a + (j + 1) * h
        acc += spec.psd(s0) + 4.0 * spec.psd(0.5 * (s0 + s1)) + spec.psd(s1)
    p[ok] = h / 6.0 * acc
    return p


#: Simpson sub-cells per line of Eq. P.1
_SUB = 8




def generate_profile(spec: Spectrum, length, *, band, dx, rng, x0=0.0) -> Profile:
    """A random profile of the spectrum ``spec`` over ``length`` m (Eqs. P.1-P.2).

    Parameters
    ----------
    spec : Spectrum
        :func:`~maglevsim.model.roughness.get_spectrum` or :func:`table_spectrum`.
    length : float
        Profile length, m (samples at ``x0 + j dx``, j = 0 .. ceil(length / dx)).
    band : (float, float)
        Wavelength band (lambda_min, lambda_max), m: only wavenumbers 2 pi / lambda_max ..
        2 pi / lambda_min are in the profile. Must satisfy ``lambda_min >= 2 dx`` (Nyquist:
        the step resolves it) and ``lambda_max <= length`` (the length holds a whole
        wavelength), and lie inside a table spectrum's wavenumbers.
    dx : float
        Sample spacing, m.
    rng : numpy.random.Generator, numpy.random.SeedSequence or int
        The randomness; an int or a SeedSequence gives the same profile every time.
    x0 : float
        Position of the first sample, m.

    Returns
    -------
    Profile

    Raises
    ------
    ParameterError
        ``band`` inverted, not resolved by ``dx`` or longer than ``length`` (the message says
        which), outside a table's range; a bad ``length``, ``dx``, ``rng``, ``spec``.
    """
    if not isinstance(spec, Spectrum):
        raise ParameterError("spectrum", type(spec).__name__,
                             "a Spectrum (get_spectrum, table_spectrum)")
    length = check_positive("length", length, allowed="a finite number > 0 (m)")
    dx = check_positive("dx", dx, allowed="a finite number > 0 (m)")
    x0 = check_range("x0", x0, allowed="a finite number (m)")
    lmin, lmax = check_band(band)
    if lmin < 2 * dx:
        raise ParameterError("band", (lmin, lmax),
                             f"lambda_min >= 2 dx = {2 * dx:g} m: the step dx = {dx:g} m "
                             "does not resolve shorter wavelengths (Nyquist)")
    if lmax > length:
        raise ParameterError("band", (lmin, lmax),
                             f"lambda_max <= length = {length:g} m: the profile is too short "
                             "to hold the longest wavelength")
    w1, w2 = 2 * math.pi / lmax, 2 * math.pi / lmin
    if spec.kind == "table" and (w1 < spec.window[0] or w2 > spec.window[1]):
        lo, hi = 2 * math.pi / spec.window[1], 2 * math.pi / spec.window[0]
        raise ParameterError("band", (lmin, lmax),
                             f"a band inside the PSD table's wavelengths {lo:g} to {hi:g} m")
    gen, seed, key = _seed_of(rng)
    n = int(math.ceil(length / dx * (1 - 1e-12))) + 1
    nfft = 1 << max(3, (n - 1).bit_length())
    kmax = nfft // 2 - 1                       # the Nyquist line itself is left out
    dw = 2 * math.pi / (nfft * dx)
    power = _line_powers(spec, w1, w2, dw, kmax)
    z = gen.standard_normal((2, kmax + 1))     # drawn whatever the band: same phases per line
    mod = np.sqrt(z[0] * z[0] + z[1] * z[1])
    amp = np.sqrt(2.0 * power)
    X = np.zeros(nfft // 2 + 1, dtype=complex)
    X[: kmax + 1] = (0.5 * nfft) * amp * (z[0] + 1j * z[1]) / mod
    X[0] = 0.0
    r = np.fft.irfft(X, n=nfft)[:n]
    wk = dw * np.arange(nfft // 2 + 1)
    slope = np.fft.irfft(1j * wk * X, n=nfft)[:n]
    x = x0 + dx * np.arange(n)
    return Profile(x, r, slope, spec, (lmin, lmax), seed, key, "generated",
                   int(np.count_nonzero(power)))


# --------------------------------------------------------------------------- measured
def load_profile(path_or_x, r=None) -> Profile:
    """A measured profile: a CSV file of two columns ``x, r`` (m, m), or the arrays ``x, r``.

    ``x`` must be strictly increasing and equally spaced (relative 1e-6: the kernel samples the
    profile on a uniform grid); the slope is ``numpy.gradient`` (second-order central
    differences, one-sided at the ends).

    Raises
    ------
    ParameterError
        Missing file, not two numeric columns, x not increasing or not equally spaced,
        non-finite values.
    """
    from .spectra import _as_1d

    if r is None:
        if isinstance(path_or_x, (str, Path)):
            data = _read_two_columns(Path(path_or_x), "x, r")
            x, rr, source = data[:, 0], data[:, 1], str(path_or_x)
        else:
            raise ParameterError("r", "None", "the profile r (m) with the array x, or a path")
    else:
        x, rr, source = _as_1d("x", path_or_x), _as_1d("r", r), "arrays"
    if x.size < 2 or x.shape != rr.shape:
        raise ParameterError("r", f"{rr.size} values", f"one value per x ({x.size}), >= 2")
    d = np.diff(x)
    if np.any(d <= 0):
        i = int(np.argmax(d <= 0))
        raise ParameterError("x", f"{x[i]:g} then {x[i + 1]:g}", "strictly increasing x (m)")
    h = (x[-1] - x[0]) / (x.size - 1)
    if np.max(np.abs(d - h)) > 1e-6 * h:
        raise ParameterError("x", f"spacing from {d.min():g} to {d.max():g} m",
                             "equally spaced x (relative 1e-6)")
    return Profile(x, rr, np.gradient(rr, h), None, None, None, (), source)
