"""The Fig. 3 discrepancy investigated: every plausible reading of the paper, at every speed.

The paper gives the coupled single-span peak as 1.5 at v/v_c = 0.4; maglevsim (and an
independent solver from the paper's equations) gives about 1.64 at 0.6. :func:`run_variants`
computes the coupled and uncoupled Y_g = max |w(L/2)| / y_m of the 1-car, 1-magnet vehicle of
Fig. 3 on a single span, at every speed ratio of the study, under each reading of
:func:`variant_cases`, through :func:`maglevsim.batch.sweep.run_points` (one pool for all of them;
equal points run once). :func:`spans_from_rest` counts the units a vehicle starting from
zero initial conditions needs to reach the steady state (the paper: "< 100").

The printed factor 2 in K21 (DESIGN.md section 3, slip 2) is not run:
:func:`k21_factor2_stiffness` shows that it makes the printed vehicle statically unstable.

This module is physics-side: numpy only (no plotting, no files).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ..batch.runner import run_points
from ..model import presets
from ..model.case import Case

__all__ = ["VariantRow", "variant_cases", "run_variants", "spans_from_rest",
           "k21_factor2_stiffness", "REST_UNITS", "REST_MAX_UNITS", "LOW_RATIO"]

#: units crossed by the "start from rest, stop after a fixed number of spans" reading
#: (the paper's "< 100 spans" to the steady state)
REST_UNITS = 100
#: cap of :func:`spans_from_rest` (the count is reported as ">= cap" when not reached)
REST_MAX_UNITS = 200
#: the paper: coupled and uncoupled "in good agreement" below this v / v_c
LOW_RATIO = 0.4
#: a tolerance no run meets: the run stops after max_units whatever the change
_NEVER = 1e-300


@dataclass(frozen=True)
class VariantRow:
    """One reading of Fig. 3 over the study's speed ratios.

    Attributes
    ----------
    name : str
    note : str
        What the reading changes, and why it is plausible.
    speed_ratio : ndarray, (n,)
    coupled, uncoupled : ndarray, (n,)
        Y_g at midspan (-); NaN where not run.
    steady : ndarray of bool, (n,)
        Coupled run at steady state.
    ran : bool
        False for a reading that is not run (its note says why).
    """

    name: str
    note: str
    speed_ratio: np.ndarray
    coupled: np.ndarray
    uncoupled: np.ndarray
    steady: np.ndarray
    ran: bool = True

    @property
    def peak(self) -> tuple[float, float]:
        """(largest coupled Y_g, its v / v_c); NaNs when not run."""
        if not self.ran:
            return float("nan"), float("nan")
        k = int(np.argmax(self.coupled))
        return float(self.coupled[k]), float(self.speed_ratio[k])

    @property
    def high_speed_difference(self) -> float:
        """max |coupled - uncoupled| / uncoupled for v / v_c >= :data:`LOW_RATIO` (-)."""
        if not self.ran:
            return float("nan")
        high = self.speed_ratio >= LOW_RATIO
        if not np.any(high):
            return float("nan")
        return float(np.max(np.abs(self.coupled[high] - self.uncoupled[high])
                            / self.uncoupled[high]))

    @property
    def low_speed_difference(self) -> float:
        """max |coupled - uncoupled| / uncoupled for v / v_c < :data:`LOW_RATIO` (-)."""
        if not self.ran:
            return float("nan")
        low = self.speed_ratio < LOW_RATIO
        return float(np.max(np.abs(self.coupled[low] - self.uncoupled[low])
                            / self.uncoupled[low]))


def _fixed_units(case: Case, units: int, start: str) -> Case:
    return case.with_solver(start=start, accelerate=False, max_units=units, steady_tol=_NEVER)


def variant_cases(n_modes: int = 10) -> dict[str, tuple[Case, str, str]]:
    """name -> (single-span case, coupling scheme of the "coupled" curve, note).

    The base is Table 1 as printed (``cai-chen``), 1 car x 1 magnet, ``n_modes`` modes.
    """
    base = presets.cai_chen(n_modes=n_modes)
    out = {
        "baseline (Table 1 as printed, per car)": (
            base, "coupled", f"{n_modes} modes, modal zeta = 3 %, convective term on, coupled, "
            "steady state by Anderson acceleration"),
        "Table 1 per magnet": (
            presets.cai_chen(n_modes=n_modes, table1="per-magnet"), "coupled",
            "each magnet has Table 1's m_p, k_p, c_p, k_s, c_s: the same vehicle as per car "
            "for the Fig. 3 vehicle of one magnet"),
        "corrected stiffnesses": (
            presets.cai_chen_corrected(n_modes=n_modes), "coupled",
            "k_p = 1.45e6, k_s = k_v = 2.26e5 N/m (the inferred exponent slips)"),
        "viscous damping C (Eq. 26)": (
            base.with_guideway(damping_model="viscous"), "coupled",
            "constant C tuned to 3 % in mode 1: zeta_n falls as 1/n^2"),
        "convective term off": (
            base.with_solver(convective=False), "coupled",
            "the primary damper sees dw/dt only (no v dw/dx)"),
        "1 mode": (presets.cai_chen(n_modes=1), "coupled", "the fundamental mode only"),
        "3 modes": (presets.cai_chen(n_modes=3), "coupled", "three modes"),
        "staggered (the paper's sequence)": (
            base, "staggered", "the guideway lags the vehicle by one step, automatic dt "
            "(the paper does not state its step)"),
        "single passage from equilibrium": (
            _fixed_units(base, 2, "equilibrium"), "coupled",
            "vehicle in static equilibrium on a rigid approach, guideway at rest; the "
            "fewest units the solver allows (2), the second reported; no steady state"),
        f"from rest, {REST_UNITS} spans (printed)": (
            _fixed_units(base, REST_UNITS, "rest"), "coupled",
            f"zero initial conditions, stopped after {REST_UNITS} units instead of at the "
            "steady state; the last unit reported"),
        f"from rest, {REST_UNITS} spans (corrected)": (
            _fixed_units(presets.cai_chen_corrected(n_modes=n_modes), REST_UNITS, "rest"),
            "coupled", "as the row above with the corrected stiffnesses"),
    }
    return out


def k21_factor2_stiffness() -> tuple[np.ndarray, float]:
    """The paper's nondimensional vehicle stiffness (Eq. 12) with its printed factor 2 in K21.

    For N = 1 and the state (y_s, y_p) (car body, magnet): K11 = w_s^2, K12 = -w_s^2,
    K22 = w_p^2 (1 + beta_k) and, as printed, K21 = -2 w_p^2 beta_k (the dimensional equations
    give -w_p^2 beta_k; DESIGN.md section 3, slip 2), with w_s^2 = k_s / m_s,
    w_p^2 = k_p / m_p, beta_k = k_s / k_p. Its determinant is ``w_s^2 w_p^2 (1 - beta_k)``:
    negative, so the vehicle is statically unstable, when ``beta_k > 1`` (Table 1 as printed:
    2.26e4 / 1.45e4 = 1.56).

    Returns
    -------
    K : ndarray, (2, 2)
        rad^2/s^2.
    smallest : float
        Its smallest real eigenvalue, rad^2/s^2 (< 0: statically unstable).
    """
    t = presets.TABLE1
    wp2 = t["primary_stiffness"] / t["magnet_mass"]
    ws2 = t["secondary_stiffness"] / t["car_body_mass"]
    beta = t["secondary_stiffness"] / t["primary_stiffness"]
    k = np.array([[ws2, -ws2], [-2.0 * wp2 * beta, wp2 * (1.0 + beta)]])
    return k, float(np.min(np.linalg.eigvals(k).real))


def run_variants(speed_ratios: Sequence[float], *, n_modes: int = 10, workers: int = 1,
                 progress: Callable[[int, int], None] | None = None) -> list[VariantRow]:
    """Coupled and uncoupled Y_g of each reading of :func:`variant_cases` at every ratio."""
    ratios = np.asarray(speed_ratios, float)
    plan = variant_cases(n_modes)
    items: list[tuple[Case, str, float]] = []
    for case, coupling, _ in plan.values():
        v = ratios * case.guideway.critical_speed
        items += [(case, coupling, float(s)) for s in v]
        items += [(case, "uncoupled", float(s)) for s in v]
    points = run_points(items, workers=workers, progress=progress)
    rows, k, n = [], 0, ratios.size
    for name, (case, _, note) in plan.items():
        y_m = float(case.guideway.static_midspan_deflection(case.vehicle.weight))
        c, u = points[k:k + n], points[k + n:k + 2 * n]
        k += 2 * n
        rows.append(VariantRow(
            name, note, ratios,
            np.array([p["max_deflection"][0] for p in c]) / y_m,
            np.array([p["max_deflection"][0] for p in u]) / y_m,
            np.array([bool(p["steady_state"]) for p in c])))
    _, smallest = k21_factor2_stiffness()
    nan = np.full(n, np.nan)
    rows.append(VariantRow(
        "printed factor 2 in K21", "not run: with K21 = -2 w_p^2 beta_k the printed vehicle's "
        f"stiffness matrix has the eigenvalue {smallest:.3g} rad^2/s^2 < 0 (beta_k = k_s / k_p "
        f"= {presets.TABLE1['secondary_stiffness'] / presets.TABLE1['primary_stiffness']:.2f}"
        " > 1): statically unstable, no steady state exists",
        ratios, nan, nan, np.zeros(n, bool), ran=False))
    return rows


def spans_from_rest(preset: str, speed_ratios: Sequence[float], *, n_modes: int = 10,
                    workers: int = 1, progress: Callable[[int, int], None] | None = None
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Units to the steady state from zero initial conditions, without acceleration.

    The 1-car, 1-magnet single-span case of ``preset`` starts from rest
    (``start="rest"``, ``accelerate=False``, the preset's steady-state tolerance) and runs
    until the steady state or :data:`REST_MAX_UNITS` units.

    Returns
    -------
    units : ndarray of int, (n,)
        Units crossed.
    steady : ndarray of bool, (n,)
        Steady state reached (False: ``units`` is the cap).
    """
    case = presets.get(preset, n_modes=n_modes).with_solver(
        start="rest", accelerate=False, max_units=REST_MAX_UNITS)
    v = np.asarray(speed_ratios, float) * case.guideway.critical_speed
    points = run_points([(case, "coupled", float(s)) for s in v], workers=workers,
                        progress=progress)
    return (np.array([int(p["units_simulated"]) for p in points]),
            np.array([bool(p["steady_state"]) for p in points]))
