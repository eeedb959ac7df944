"""The ``[irregularity]`` of a case: which rough guideway a run crosses, and how far.

A :class:`Irregularity` is plain frozen data, checked like the other model classes against
one table of parameters (:data:`IRREGULARITY`, the :mod:`maglevsim.model.params` pattern). The
profile itself is made from it by :func:`profile_of` (seeded generation from a spectrum of
:mod:`maglevsim.model.roughness`, a user PSD table, or a measured profile). A case without it
(``Case.irregularity = None``) runs exactly as before: the periodic steady state.

Seeds. One run uses ``seed``: ``numpy.random.default_rng(seed)``. A Monte Carlo run of
``samples = n`` uses the children of one master seed,
``numpy.random.SeedSequence(master_seed).spawn(n)``; sample ``i`` is the same child on every
machine and in every process (``SeedSequence(master_seed, spawn_key=(i,))``, which is what
``spawn`` gives its ``i``-th child), so serial and parallel runs give the same bits.

This module is physics-side: numpy only (no pydantic, no plotting).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ParameterError, check_keywords
from .params import Param, check_fields

__all__ = ["Irregularity", "IRREGULARITY", "profile_of", "rng_of", "sample_seeds",
           "settle_length", "run_length", "record_every", "SETTLE_TIME_CONSTANTS",
           "DEFAULT_RECORD_SECONDS", "POINTS_PER_WAVELENGTH"]

#: the default settling length is this many time constants of the vehicle's slowest mode
#: (judgement: a start transient decays to e^-3 = 5 % of its amplitude)
SETTLE_TIME_CONSTANTS = 3.0
#: the default run after the settling length, s of travel (judgement: long enough for
#: 1/3-octave estimates down to 0.5 Hz, 30 periods; EN 12299 asks 5 min for N_MV)
DEFAULT_RECORD_SECONDS = 60.0
#: default profile step: the shortest wavelength of the band over this (assumption: linear
#: interpolation between samples then loses at most 1 - cos(pi / 20) = 1.2 % of the amplitude
#: of the shortest wavelength, less for the longer ones)
POINTS_PER_WAVELENGTH = 20


def _pos(name: str, units: str, doc: str, **kw: Any) -> Param:
    return Param(name, "float", doc, units, lo=0.0, lo_open=True, optional=True, **kw)


#: the numeric fields of :class:`Irregularity`, in case-file order (the three sources
#: ``spectrum`` / ``psd_file`` / ``profile_file`` are strings, checked in the class)
IRREGULARITY: dict[str, Param] = {p.name: p for p in (
    Param("harmonic", "floats", "a single harmonic r = a cos(2 pi x / lambda) instead of a "
          "spectrum: [a, lambda]", "m", optional=True,
          rule="two numbers [amplitude >= 0, wavelength > 0]"),
    Param("seed", "int", "seed of the profile of a single run", lo=0, hi=10**18),
    Param("band", "floats", "wavelength band [lambda_min, lambda_max] of the generated "
          "profile (default: roughness.default_band(vehicle, speed))", "m", optional=True,
          rule="two numbers 0 < lambda_min < lambda_max"),
    _pos("dx", "m", "profile sample step (default: lambda_min / 20)"),
    _pos("length", "m", "length of guideway run, front magnet travel (default: settle + "
         "60 s of travel)"),
    Param("units", "int", "length of the run in guideway units (instead of length)",
          lo=1, hi=10**7, optional=True),
    Param("settle", "float", "length at the start left out of the statistics (default: 3 "
          "time constants of the slowest vehicle mode)", "m", lo=0.0, optional=True),
    Param("samples", "int", "Monte Carlo samples (seeds spawned from master_seed)", lo=1,
          hi=100000),
    Param("master_seed", "int", "master seed of the Monte Carlo samples (default: seed)",
          lo=0, hi=10**18, optional=True),
    Param("sample", "int", "run one Monte Carlo sample: the sample-th child of master_seed "
          "(0-based; default: the single run of seed)", lo=0, hi=99999, optional=True),
    Param("scale", "float", "factor on the profile (0: a smooth guideway through the rough "
          "run's path)", lo=0.0),
    Param("rigid_guideway", "bool", "hold the guideway rigid (only the irregularity moves "
          "the magnets)"),
    _pos("sample_rate", "Hz", "recorded samples per second of the histories (default: "
         "1000 Hz, 12x the 80 Hz top of ISO 2631-1)"),
)}

#: the sources of a profile (exactly one is given)
SOURCES = ("spectrum", "psd_file", "profile_file", "harmonic")
#: profile samples per wavelength of a single harmonic by default (assumption: linear
#: interpolation then changes its amplitude by (pi / 100)^2 / 3 = 3e-4)
HARMONIC_POINTS = 100
#: default recording rate, Hz (judgement: 12x the top of ISO 2631-1's 0.5-80 Hz range)
DEFAULT_SAMPLE_RATE = 1000.0


@dataclass(frozen=True)
class Irregularity:
    """The guideway's vertical irregularity of a run and the run's extent.

    Parameters
    ----------
    spectrum : str, optional
        A spectrum of :func:`maglevsim.model.roughness.list_spectra` (``"fra-4"``, ...).
    psd_file : str, optional
        A user PSD table (CSV, :func:`maglevsim.model.roughness.table_spectrum`).
    profile_file : str, optional
        A measured profile (CSV of x, r in m, :func:`maglevsim.model.roughness.load_profile`).
    harmonic : (float, float), optional
        A single harmonic ``r = a cos(2 pi x / lambda)``: ``(a, lambda)``, m (the
        verification case). Exactly one of ``spectrum``, ``psd_file``, ``profile_file``,
        ``harmonic``.
    seed : int
        Seed of a single run's profile (``numpy.random.default_rng(seed)``). Default 0.
    band : (float, float), optional
        Wavelengths ``(lambda_min, lambda_max)`` of the generated profile, m. Default:
        :func:`maglevsim.model.roughness.default_band` for the vehicle and speed.
    dx : float, optional
        Profile step, m. Default ``lambda_min / 20`` (:data:`POINTS_PER_WAVELENGTH`).
    length : float, optional
        Travel of the front magnet over the run, m; rounded up to whole guideway units.
    units : int, optional
        The run's length in units instead (at most one of ``length``, ``units``). Default:
        ``settle`` + 60 s of travel (:data:`DEFAULT_RECORD_SECONDS`).
    settle : float, optional
        Travel at the start left out of the statistics, m. Default: 3 time constants of the
        vehicle's slowest mode times the speed (:func:`settle_length`).
    samples : int
        Monte Carlo samples. Default 1.
    master_seed : int, optional
        Seed the samples are spawned from (default ``seed``).
    sample : int, optional
        Run only Monte Carlo sample ``sample`` (0-based: the ``sample``-th child of
        ``master_seed``); default None, the single run of ``seed``.
    scale : float
        Factor on the profile (PSD x scale^2). Default 1; 0 runs the rough run's path on a
        smooth guideway.
    rigid_guideway : bool
        Hold the guideway rigid: only the irregularity moves the magnets (the reference case
        of the frequency-domain path). Default False.
    sample_rate : float, optional
        Recorded samples per second, Hz (default 1000 Hz; the histories are every k-th RK4
        step, k the largest with ``k dt <= 1 / sample_rate``).
    """

    spectrum: str | None = None
    psd_file: str | None = None
    profile_file: str | None = None
    harmonic: tuple[float, float] | None = None
    seed: int = 0
    band: tuple[float, float] | None = None
    dx: float | None = None
    length: float | None = None
    units: int | None = None
    settle: float | None = None
    samples: int = 1
    master_seed: int | None = None
    sample: int | None = None
    scale: float = 1.0
    rigid_guideway: bool = False
    sample_rate: float | None = None

    def __post_init__(self) -> None:
        given = [s for s in SOURCES if getattr(self, s) is not None]
        for s in given:
            if s == "harmonic":
                continue
            value = getattr(self, s)
            if not isinstance(value, (str, os.PathLike)) or not str(value):
                raise ParameterError(s, value, "a non-empty string" + (
                    " (a spectrum name)" if s == "spectrum" else " (a file path)"))
            if s != "spectrum" and isinstance(value, os.PathLike):
                object.__setattr__(self, s, os.fspath(value))
        if len(given) != 1:
            raise ParameterError(
                given[1] if len(given) > 1 else "spectrum",
                getattr(self, given[1]) if len(given) > 1 else None,
                "exactly one of spectrum, psd_file, profile_file or harmonic"
                + (f" (also given: {given[0]})" if len(given) > 1 else ""))
        if self.spectrum is not None:
            from .roughness import list_spectra

            names = list(list_spectra())
            if self.spectrum not in names:
                import difflib

                close = difflib.get_close_matches(self.spectrum, names, n=1)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                raise ParameterError("spectrum", self.spectrum,
                                     "one of " + ", ".join(repr(n) for n in names) + hint)
        check_fields(self, IRREGULARITY)
        if self.harmonic is not None and (len(self.harmonic) != 2 or self.harmonic[0] < 0
                                          or self.harmonic[1] <= 0):
            raise ParameterError("harmonic", list(self.harmonic),
                                 IRREGULARITY["harmonic"].allowed)
        if self.band is not None:
            if len(self.band) != 2 or not 0 < self.band[0] < self.band[1]:
                raise ParameterError("band", list(self.band), IRREGULARITY["band"].allowed
                                     + (" (inverted)" if len(self.band) == 2
                                        and self.band[0] >= self.band[1] > 0 else ""))
        if self.length is not None and self.units is not None:
            raise ParameterError("units", self.units, f"not given together with length "
                                 f"(length={self.length:g} m): one of the two")

    def with_changes(self, **changes: Any) -> Irregularity:
        """Copy with fields changed."""
        check_keywords("Irregularity", changes, [*SOURCES, *IRREGULARITY])
        if any(k in changes for k in SOURCES):  # a new source replaces the old one
            changes = {**{s: None for s in SOURCES}, **changes}
        return replace(self, **changes)

    @property
    def source(self) -> str:
        """The source's description (``"spectrum fra-4"``, ``"profile file p.csv"``)."""
        for s in SOURCES:
            v = getattr(self, s)
            if v is not None:
                return f"{s.replace('_', ' ')} {v}"
        return ""  # pragma: no cover - one source is always given


# ---------------------------------------------------------------------------------- seeds
def sample_seeds(master_seed: int, samples: int) -> list[np.random.SeedSequence]:
    """The ``samples`` children of ``SeedSequence(master_seed)`` (``spawn``)."""
    return np.random.SeedSequence(int(master_seed)).spawn(int(samples))


def rng_of(irr: Irregularity) -> np.random.Generator:
    """The generator of a single run (``irr.sample = None``: ``seed``) or of Monte Carlo sample
    ``irr.sample`` (the ``sample``-th child of ``master_seed``, built directly: equal to
    ``SeedSequence(master_seed).spawn(n)[sample]`` for any ``n > sample``)."""
    sample = irr.sample
    if sample is None:
        return np.random.default_rng(int(irr.seed))
    master = irr.seed if irr.master_seed is None else irr.master_seed
    return np.random.default_rng(np.random.SeedSequence(int(master), spawn_key=(int(sample),)))


# ---------------------------------------------------------------------------------- extent
def _slowest_rate(vehicle) -> float:
    """Decay rate (1/s) of the vehicle's slowest mode on a rigid guideway."""
    ev = np.asarray(vehicle.eigenvalues())
    rates = -ev.real
    rates = rates[rates > 0]
    return float(rates.min()) if rates.size else 0.0


def settle_length(irr: Irregularity, vehicle, speed: float) -> float:
    """The travel (m) at the start left out of the statistics: ``irr.settle``, or
    :data:`SETTLE_TIME_CONSTANTS` time constants of the slowest vehicle mode times ``speed``."""
    if irr.settle is not None:
        return float(irr.settle)
    rate = _slowest_rate(vehicle)
    if rate <= 0:
        raise ParameterError("settle", None, "a settling length in m (the vehicle has an "
                             "undamped mode, so no default follows from its decay)")
    return SETTLE_TIME_CONSTANTS / rate * float(speed)


def run_length(irr: Irregularity, vehicle, guideway, speed: float) -> tuple[int, float]:
    """``(K, settle)``: the whole units the run crosses and the settling length (m).

    ``K`` covers ``irr.length`` (rounded up) or is ``irr.units``; by default ``settle`` plus
    :data:`DEFAULT_RECORD_SECONDS` of travel.

    Raises
    ------
    ParameterError
        When the settling length leaves nothing of the run (naming ``settle``), or the run
        is shorter than one unit.
    """
    Lu = float(guideway.unit_length)
    settle = settle_length(irr, vehicle, speed)
    value: float
    if irr.units is not None:
        K, name, value = int(irr.units), "units", float(irr.units)
    else:
        length = (irr.length if irr.length is not None
                  else settle + DEFAULT_RECORD_SECONDS * float(speed))
        K = max(1, math.ceil(length / Lu - 1e-9))
        name, value = "length", float(irr.length if irr.length is not None else length)
    total = K * Lu
    # at least 8 recorded samples and two periods of the slowest band wavelength are checked
    # where the band is known (:func:`maglevsim.runs.rough.check_band`); here: something is left
    if settle >= total:
        raise ParameterError(
            "settle", irr.settle if irr.settle is not None else round(settle, 6),
            f"a settling length shorter than the run ({name}={value:g} gives {total:g} m; "
            f"the default settling length is {SETTLE_TIME_CONSTANTS:g} time constants of the "
            f"slowest vehicle mode at this speed): lengthen the run or shorten settle")
    return K, settle


def record_every(irr: Irregularity, dt: float, settings_every: int = 1) -> int:
    """Steps between recorded samples: ``solver.record_every`` when set (> 1), else the
    largest ``k`` with ``k dt <= 1 / sample_rate``."""
    if settings_every > 1:
        return int(settings_every)
    rate = DEFAULT_SAMPLE_RATE if irr.sample_rate is None else float(irr.sample_rate)
    return max(1, int(math.floor(1.0 / (rate * dt) + 1e-9)))


# ---------------------------------------------------------------------------------- profile
def default_dx(band: tuple[float, float]) -> float:
    """The default profile step for a band: ``lambda_min /`` :data:`POINTS_PER_WAVELENGTH`."""
    return float(band[0]) / POINTS_PER_WAVELENGTH


def profile_of(irr: Irregularity, vehicle, speed: float, x_start: float, x_end: float):
    """The profile a run sees over ``[x_start, x_end]`` (m), one step beyond each end (so that
    every RK4 stage position lies inside the samples): generated from the spectrum or PSD
    table (:func:`maglevsim.model.roughness.generate_profile`) with the run's generator
    (:func:`rng_of`), a single harmonic, or the measured one; times ``irr.scale``.

    Returns ``(x, r, slope, info)``: samples (m), elevations (m), slopes dr/dx (1: exact for
    generated profiles and the harmonic, central differences for a measured one) and a dict
    of what made them (``spectrum``, ``band``, ``dx``, ``seed``, ``master_seed``, ``sample``,
    ``metadata``: :meth:`maglevsim.model.roughness.Profile.metadata` and the scale).

    Raises
    ------
    ParameterError
        A measured profile shorter than the run (naming ``profile_file``), a band the run's
        length and step cannot resolve (naming ``band`` or ``dx``).
    """
    sample = irr.sample
    pad = _step_of(irr, vehicle, speed)
    x_start, x_end = x_start - pad, x_end + pad
    length = float(x_end - x_start)
    master = irr.seed if irr.master_seed is None else irr.master_seed
    info: dict[str, Any] = {"source": irr.source, "seed": int(irr.seed),
                            "master_seed": int(master) if sample is not None else -1,
                            "sample": int(sample) if sample is not None else -1}
    scale = float(irr.scale)
    if irr.harmonic is not None:
        amp, lam = (float(a) for a in irr.harmonic)
        dx = pad
        n = int(math.ceil(length / dx - 1e-9)) + 1
        x = x_start + np.arange(n) * dx
        k = 2.0 * np.pi / lam
        r = scale * amp * np.cos(k * x)
        slope = -scale * amp * k * np.sin(k * x)
        info.update(spectrum="harmonic", band=(lam, lam), dx=dx, seed=-1,
                    metadata={"source": "harmonic", "amplitude_m": amp, "wavelength_m": lam,
                              "dx": dx, "x0": float(x[0]), "n_samples": int(x.size),
                              "scale": scale})
        return x, r, slope, info
    from . import roughness as rg

    if irr.profile_file is not None:
        try:
            prof = rg.load_profile(irr.profile_file)
        except ParameterError as exc:  # the file's problem, named by the case-file key
            raise (exc.at("profile_file") if exc.name == "path" else exc) from None
        px = np.asarray(prof.x, dtype=float)
        span = float(px[-1] - px[0])
        need = float(x_end - x_start - 2 * pad)
        if span < need * (1 - 1e-12):
            raise ParameterError("profile_file", irr.profile_file,
                                 f"a profile at least as long as the run: it covers {span:g} m,"
                                 f" the run needs {need:g} m (the train's length plus its "
                                 "travel); shorten length/units")
        x = px - px[0] + x_start  # the measured samples, from the rear magnet's start
        info.update(spectrum="", band=(math.nan, math.nan), dx=float(span / (px.size - 1)),
                    seed=-1, metadata={**prof.metadata(), "scale": scale})
        return (x, scale * np.asarray(prof.r, dtype=float),
                scale * np.asarray(prof.slope, dtype=float), info)
    try:
        spec = (rg.get_spectrum(irr.spectrum) if irr.spectrum is not None
                else rg.load_table(irr.psd_file))
    except ParameterError as exc:
        raise (exc.at("psd_file") if exc.name == "path" else exc) from None
    lo, hi = irr.band if irr.band is not None else rg.default_band(vehicle, speed)
    band = (float(lo), float(hi))
    dx = pad
    check_band(band, dx, length, given_band=irr.band is not None, given_dx=irr.dx is not None)
    prof = rg.generate_profile(spec, length, band=band, dx=dx, rng=rng_of(irr), x0=x_start)
    info.update(spectrum=irr.spectrum if irr.spectrum is not None else str(irr.psd_file),
                band=(float(band[0]), float(band[1])), dx=dx,
                metadata={**prof.metadata(), "scale": scale})
    return (np.asarray(prof.x, dtype=float), scale * np.asarray(prof.r, dtype=float),
            scale * np.asarray(prof.slope, dtype=float), info)


def _step_of(irr: Irregularity, vehicle, speed: float) -> float:
    """The profile step (m) the run will use (a measured profile: 0, no padding needed
    beyond its own length check)."""
    if irr.dx is not None:
        return float(irr.dx)
    if irr.harmonic is not None:
        return float(irr.harmonic[1]) / HARMONIC_POINTS
    if irr.profile_file is not None:
        return 0.0
    if irr.band is not None:
        return default_dx((float(irr.band[0]), float(irr.band[1])))
    from .roughness import default_band

    return default_dx(default_band(vehicle, speed))


def check_band(band: tuple[float, float], dx: float, length: float, *, given_band: bool = True,
               given_dx: bool = True) -> None:
    """Refuse a band the run cannot resolve: ``lambda_max`` longer than the run's length
    (naming ``band``), or ``lambda_min`` shorter than 2 profile steps (Nyquist; naming ``dx``
    if the band is the default, else ``band``)."""
    lo, hi = float(band[0]), float(band[1])
    if hi > length:
        raise ParameterError("band", [lo, hi], f"lambda_max <= the profile's length "
                             f"{length:g} m (a longer wavelength is not resolved by the run: "
                             f"lengthen length/units or lower lambda_max)"
                             + ("" if given_band else "; this is the default band"))
    if lo < 2.0 * dx:
        name, value = ("dx", dx) if given_dx and not given_band else ("band", [lo, hi])
        raise ParameterError(name, value, f"lambda_min >= 2 dx (Nyquist): lambda_min = {lo:g} m"
                             f" and dx = {dx:g} m; lower dx or raise lambda_min")


def resolve_paths(irr: Irregularity | None, base: str | os.PathLike) -> Irregularity | None:
    """``irr`` with relative ``psd_file`` / ``profile_file`` taken relative to ``base``."""
    if irr is None:
        return None
    changes: dict[str, Any] = {}
    for s in ("psd_file", "profile_file"):
        v = getattr(irr, s)
        if v is not None and not Path(v).is_absolute():
            changes[s] = str(Path(base) / v)
    return replace(irr, **changes) if changes else irr
