"""Is the vehicle one that could exist? Static suspension deflections and heave frequencies.

:func:`check_vehicle` returns one finding per suspension quantity outside the range of
:data:`RANGES`, naming the parameter that sets it; :func:`warn_implausible` issues them as one
:class:`PlausibilityWarning` (``simulate`` does, and ``maglevsim run``, as one ``warning:``
line; a sweep or study does not repeat it at each point: its runs are silent). A warning,
not an error: the paper's Table 1 as printed (``cai-chen``) is such a vehicle, on purpose,
for the reproduction.

The quantities, per car (N magnets; per-magnet values as stored in :class:`Vehicle`):

* secondary static deflection ``m_s g / (N k_s)`` (car body on its suspension), m;
* primary static deflection ``(m_s + N m_p) g / (N k_p)`` (magnets on the magnetic
  suspension), m;
* secondary heave frequency ``sqrt(N k_s / m_s) / 2 pi``, Hz (Eq. 5), at least 0.2 Hz;
* primary heave frequency ``sqrt(k_p / m_p) / 2 pi``, Hz (Eq. 5), at least 1 Hz.

The ranges are **judgements** (assumption, not from a standard): wide enough for any vehicle
built (rail secondary suspensions sit near 1 Hz and sag centimetres to decimetres), narrow
enough to catch an exponent slip (a static deflection is ``g / w^2``: 2.5 m is a 0.32 Hz
heave). Table 1 as printed: secondary deflection 19.8 m, primary 31.6 m (the car body 51 m
below its unloaded position), secondary heave 0.11 Hz, primary 0.60 Hz: flagged. The corrected
preset read per car: 1.98 m at 0.35 Hz (soft, inside the ranges); read per magnet on 8
magnets: 0.25 m at 1.0 Hz.

This module is physics-side: numpy only.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

__all__ = ["PlausibilityWarning", "Range", "RANGES", "quantities", "check_vehicle", "message",
           "warn_implausible", "GRAVITY"]

#: standard gravity, m/s^2 (ISO 80000-3)
GRAVITY = 9.80665


class PlausibilityWarning(UserWarning):
    """A vehicle whose suspension no real vehicle has (:func:`check_vehicle`)."""


@dataclass(frozen=True)
class Range:
    """A plausible range of one suspension quantity, the parameter that sets it, and why."""

    lo: float
    hi: float
    units: str
    param: str
    what: str
    reason: str


#: quantity -> its plausible range (judgements; module docstring)
RANGES: dict[str, Range] = {
    "secondary_deflection": Range(
        0.0, 2.5, "m", "secondary_stiffness", "car-body sag",
        "judgement: no car body sags more than a few metres"),
    "primary_deflection": Range(
        0.0, 2.5, "m", "primary_stiffness", "magnet sag", "judgement: the same bound"),
    "secondary_frequency": Range(
        0.2, math.inf, "Hz", "secondary_stiffness", "car-body heave frequency",
        "judgement: ride suspensions are tuned near 1 Hz; below 0.2 Hz a heave period "
        "exceeds 5 s (no upper bound: a stiff secondary stands for a rigid link in models)"),
    "primary_frequency": Range(
        1.0, math.inf, "Hz", "primary_stiffness", "magnet heave frequency",
        "judgement: the magnetic suspension is the stiff one; below 1 Hz it is softer than a "
        "ride suspension"),
}


def quantities(vehicle) -> dict[str, float]:
    """The four suspension quantities of :data:`RANGES` for ``vehicle`` (module docstring)."""
    n = vehicle.n_magnets
    m_s, m_p = vehicle.car_body_mass, vehicle.magnet_mass
    k_s, k_p = vehicle.secondary_stiffness, vehicle.primary_stiffness
    return {
        "secondary_deflection": m_s * GRAVITY / (n * k_s),
        "primary_deflection": (m_s + n * m_p) * GRAVITY / (n * k_p),
        "secondary_frequency": math.sqrt(n * k_s / m_s) / (2 * math.pi),
        "primary_frequency": math.sqrt(k_p / m_p) / (2 * math.pi),
    }


def check_vehicle(vehicle) -> list[str]:
    """One finding per quantity outside its range, naming the parameter (empty: plausible)."""
    out = []
    for key, value in quantities(vehicle).items():
        r = RANGES[key]
        if not r.lo <= value <= r.hi:
            out.append(f"vehicle.{r.param}={getattr(vehicle, r.param):g} N/m per magnet gives "
                       f"a {r.what} of {value:.3g} {r.units} (plausible "
                       + (f"{r.lo:g} .. {r.hi:g}" if math.isfinite(r.hi) else f">= {r.lo:g}")
                       + f" {r.units})")
    return out


def message(vehicle) -> str | None:
    """The one-line warning for ``vehicle``, or None when it is plausible."""
    found = check_vehicle(vehicle)
    if not found:
        return None
    return ("implausible vehicle: " + "; ".join(found) + " (ranges: judgements, "
            "maglevsim.model.plausibility; Table 1 as printed is outside them, the preset "
            "cai-chen-corrected has its inferred values)")


def warn_implausible(vehicle, stacklevel: int = 3) -> None:
    """Issue :func:`message` as one :class:`PlausibilityWarning` (nothing when plausible)."""
    text = message(vehicle)
    if text is not None:
        warnings.warn(text, PlausibilityWarning, stacklevel=stacklevel)
