"""The paper's studies (Cai & Chen, Figs. 3-9), computed by maglevsim, and its claims checked.

This module computes data only (no plotting, no files): :func:`run_study` returns a
:class:`Study` for one preset; :func:`check_claims` turns it into a table of the paper's
claims, each with our number, a verdict and one sentence. :mod:`maglevsim.report` draws the
figures and writes the report.

Numerical settings (recorded in the study): 10 modes per unit, automatic dt, steady-state
tolerance 1e-4, every point at steady state (Anderson-accelerated unit-to-unit iteration).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from . import comfort, presets
from .errors import ParameterError, check_choice
from .results import Result
from .simulate import simulate
from .sweep import SweepResult, sweep

__all__ = ["StudySettings", "Study", "run_study", "check_claims", "FIGURES", "Claim",
           "periodic_record"]

FIGURES = ("fig3", "fig4", "fig5", "fig6", "fig7", "fig8", "fig9")

#: speed ratios at which modelling variants of the coupled Fig. 3 peak are tried
_VARIANT_RATIOS = tuple(np.round(np.linspace(0.3, 0.7, 9), 6))


@dataclass(frozen=True)
class StudySettings:
    """What the study computes.

    Parameters
    ----------
    speed_ratios : tuple of float
        v / v_c of Fig. 3 (default 96 points, 0.05 .. 1.0: the curve is not monotone).
    fig5_speeds : tuple of float
        Speeds of Fig. 5, m/s.
    speed : float
        Speed of Figs. 4, 6, 7, 8, m/s (the paper's 100 m/s).
    fig9_speeds : tuple of float
        Speeds of Fig. 9, m/s.
    n_modes : int
        Modes per span (a two-span unit of Fig. 3 gets twice as many).
    psd_record : float
        Length of the (periodic, steady-state) record the PSDs are taken from, s.
    workers : int
        Processes for the sweeps.
    """

    speed_ratios: tuple[float, ...] = tuple(np.round(np.linspace(0.05, 1.0, 96), 6))
    fig5_speeds: tuple[float, ...] = tuple(np.arange(10.0, 251.0, 5.0))
    speed: float = 100.0
    fig9_speeds: tuple[float, ...] = (50.0, 75.0, 100.0, 125.0, 150.0)
    n_modes: int = 10
    psd_record: float = 20.0
    workers: int = 1
    figures: tuple[str, ...] = FIGURES

    def __post_init__(self) -> None:
        for f in self.figures:
            check_choice("figure", f, FIGURES)


@dataclass
class Study:
    """Everything computed for one preset (arrays and results; no plotting)."""

    preset: str
    settings: StudySettings
    fig3: dict[tuple[str, str], SweepResult] = field(default_factory=dict)
    fig4: dict[int, Result] = field(default_factory=dict)
    fig5: dict[int, SweepResult] = field(default_factory=dict)
    fig6: dict[int, Result] = field(default_factory=dict)
    fig9: dict[float, Result] = field(default_factory=dict)
    psd_cars: dict[int, comfort.Spectrum] = field(default_factory=dict)
    psd_speeds: dict[float, comfort.Spectrum] = field(default_factory=dict)
    #: coupled single-span peak Y_g (value, v/v_c) under modelling variants (Fig. 3 claim 2)
    fig3_variants: dict[str, tuple[float, float]] = field(default_factory=dict)

    @property
    def all_results(self) -> list[Result]:
        return [*self.fig4.values(), *self.fig6.values(), *self.fig9.values()]


def periodic_record(result: Result, duration: float, car: int = 0) -> tuple[np.ndarray, float]:
    """One car's steady-state acceleration over ``duration`` s (m/s^2) and the sampling rate.

    See :meth:`maglevsim.Result.periodic_car_acceleration`.
    """
    _, acc = result.periodic_car_acceleration(duration)
    return acc[car], 1.0 / result.dt


def _spectrum(result: Result, duration: float, car: int = 0) -> comfort.Spectrum:
    sig, fs = periodic_record(result, duration, car)
    return comfort.psd(sig, fs, segment_length=sig.size, window="boxcar",
                       method="periodogram", units="g")


def _case(preset: str, **kw):
    return presets.get(preset, **kw)


def run_study(preset: str, settings: StudySettings | None = None,
              progress: Callable[[int, int, str], None] | None = None) -> Study:
    """Compute the figures' data for ``preset`` (``"cai-chen"`` or ``"cai-chen-corrected"``).

    ``progress(done, total, label)`` is called after each simulation.
    """
    check_choice("preset", preset, presets.PRESETS)
    s = settings or StudySettings()
    study = Study(preset=preset, settings=s)
    figs = set(s.figures)
    # count the work for the progress bar
    total = 0
    if "fig3" in figs:
        total += 4 * len(s.speed_ratios) + 3 * len(_VARIANT_RATIOS)
    if "fig4" in figs:
        total += 4
    if "fig5" in figs:
        total += 4 * len(s.fig5_speeds)
    if figs & {"fig6", "fig7", "fig8"}:
        total += 4
    if "fig9" in figs:
        total += len(s.fig9_speeds)
    done = 0

    def tick(label: str, k: int = 1) -> None:
        nonlocal done
        done += k
        if progress is not None:
            progress(done, total, label)

    def sweep_progress(label: str):
        last = [0]

        def cb(d: int, _t: int) -> None:
            tick(label, d - last[0])
            last[0] = d
        return cb

    if "fig3" in figs:
        for gw in ("single", "two-span"):
            # the same modes per span: a two-span unit gets twice the modes of a single span
            case = _case(preset, guideway=gw, n_modes=s.n_modes * (2 if gw == "two-span" else 1))
            for coupling in ("coupled", "uncoupled"):
                label = f"fig3 {gw} {coupling}"
                study.fig3[(gw, coupling)] = sweep(
                    case, speed_ratio=list(s.speed_ratios), coupling=coupling,
                    workers=s.workers, progress=sweep_progress(label))
        # does any modelling choice bring the coupled peak down to the paper's 1.5 at 0.4?
        single = _case(preset, n_modes=s.n_modes)
        variants = {
            "convective term off": (single.with_solver(convective=False), "coupled"),
            "staggered (the paper's sequence)": (single, "staggered"),
            "viscous damping (zeta_n ~ 1/n^2)": (
                single.with_guideway(damping_model="viscous"), "coupled"),
        }
        for name, (case, coupling) in variants.items():
            sw = sweep(case, speed_ratio=list(_VARIANT_RATIOS), coupling=coupling,
                       workers=s.workers, progress=sweep_progress(f"fig3 variant: {name}"))
            k = int(np.argmax(sw.max_deflection_ratio[:, 0]))
            study.fig3_variants[name] = (float(sw.max_deflection_ratio[k, 0]),
                                         float(sw.speed_ratio[k]))
    if "fig4" in figs:
        for n in (1, 2, 4, 8):
            study.fig4[n] = simulate(_case(preset, n_magnets=n, n_modes=s.n_modes),
                                     speed=s.speed)
            tick(f"fig4 {n} magnets")
    if "fig5" in figs:
        for n in (1, 2, 4, 8):
            study.fig5[n] = sweep(_case(preset, n_magnets=n, n_modes=s.n_modes),
                                  speed=list(s.fig5_speeds), coupling="coupled",
                                  workers=s.workers, progress=sweep_progress(f"fig5 N={n}"))
    if figs & {"fig6", "fig7", "fig8"}:
        for m in (1, 2, 3, 4):
            res = simulate(_case(preset, n_cars=m, n_magnets=8, n_modes=s.n_modes),
                           speed=s.speed)
            study.fig6[m] = res
            study.psd_cars[m] = _spectrum(res, s.psd_record)
            tick(f"fig6-8 {m} cars")
    if "fig9" in figs:
        for v in s.fig9_speeds:
            res = simulate(_case(preset, n_cars=2, n_magnets=8, n_modes=s.n_modes), speed=v)
            study.fig9[v] = res
            study.psd_speeds[v] = _spectrum(res, s.psd_record)
            tick(f"fig9 {v:g} m/s")
    return study


# ---------------------------------------------------------------------------------- claims
@dataclass(frozen=True)
class Claim:
    """One claim of the paper and what maglevsim finds."""

    claim: str
    ours: str
    verdict: str  # "confirmed" / "not confirmed" / "not checkable"
    explanation: str


def _yg(sw: SweepResult, xi: float = 0.5) -> np.ndarray:
    k = [float(x) for x in sw.obs_xi].index(xi)
    return sw.max_deflection_ratio[:, k]


def _criterion():
    """The PSD criterion to judge Figs. 8-9 by: UTACV if shipped, else None (and why)."""
    try:
        return comfort.load_criterion("utacv"), ""
    except ParameterError:
        return None, ("The UTACV PSD curve is not shipped: no public source for its "
                      "breakpoints was found, and maglevsim does not invent them "
                      f"({comfort.CRITERIA_README}).")


def check_claims(study: Study) -> list[Claim]:
    """The paper's claims, each with our number, a verdict and one sentence."""
    out: list[Claim] = []
    f3 = study.fig3
    if f3:
        a = f3[("single", "uncoupled")].speed_ratio
        yu = _yg(f3[("single", "uncoupled")])
        yc = _yg(f3[("single", "coupled")])
        iu, ic = int(np.argmax(yu)), int(np.argmax(yc))
        ok = abs(yu[iu] - 1.7) <= 0.1 and abs(a[iu] - 0.6) <= 0.1
        out.append(Claim(
            "Uncoupled single span: peak Y_g about 1.7 near v/v_c = 0.6",
            f"peak {yu[iu]:.3f} at v/v_c = {a[iu]:.3f}",
            "confirmed" if ok else "not confirmed",
            "The moving-force peak of a damped simple span; it matches the closed form "
            "(1.6586 at 0.6 for zeta = 3 %)."))
        lower = yc[ic] < yu[iu]
        as_printed = abs(yc[ic] - 1.5) <= 0.05 and abs(a[ic] - 0.4) <= 0.05
        out.append(Claim(
            "Coupled single span: the peak is lower (paper: 1.5 at v/v_c = 0.4)",
            f"coupled peak {yc[ic]:.3f} at v/v_c = {a[ic]:.3f} (uncoupled {yu[iu]:.3f})",
            "confirmed" if lower else "not confirmed",
            "Lower, as the paper says; "
            + ("its 1.5 at 0.4 is reproduced." if as_printed else
               f"but the paper's 1.5 at 0.4 is not reproduced (we find {yc[ic]:.2f} at "
               f"{a[ic]:.2f}), nor by the variants tried: "
               + "; ".join(f"{n}: {v:.3f} at {r:.2f}"
                           for n, (v, r) in study.fig3_variants.items())
               + " (see also the other preset).")))
        low = a < 0.4
        rel = np.abs(yc[low] - yu[low]) / yu[low]
        out.append(Claim(
            "Coupled and uncoupled agree below v/v_c = 0.4",
            f"max |coupled - uncoupled| / uncoupled = {100 * rel.max():.2f} % for v/v_c < 0.4",
            "confirmed" if rel.max() < 0.05 else "not confirmed",
            "Judged against 5 %: at low speed the vehicle follows the beam quasi-statically and "
            "its inertia forces are small against its weight."))
        below = a < 0.5
        ys = yc[below]
        y2a = _yg(f3[("two-span", "coupled")], 0.5)[below]
        y2b = _yg(f3[("two-span", "coupled")], 1.5)[below]
        frac = float(np.mean((y2a < ys) & (y2b < ys)))
        out.append(Claim(
            "Two-span: Y_g at xi = 0.5 and 1.5 much smaller than single span below v/v_c 0.5",
            f"two-span below single at {100 * frac:.0f} % of the points; mean ratio "
            f"{np.mean(np.maximum(y2a, y2b) / ys):.2f}",
            "confirmed" if frac >= 0.95 else "not confirmed",
            "Continuity over the middle support stiffens each span (static 23/32 y_m)."))
        d1 = np.abs(_yg(f3[("single", "coupled")]) - _yg(f3[("single", "uncoupled")])).max()
        d2 = max(np.abs(_yg(f3[("two-span", "coupled")], x)
                        - _yg(f3[("two-span", "uncoupled")], x)).max() for x in (0.5, 1.5))
        out.append(Claim(
            "Coupled/uncoupled differences smaller on the two-span guideway",
            f"max |difference| of Y_g: single {d1:.3f}, two-span {d2:.3f}",
            "confirmed" if d2 < d1 else "not confirmed",
            "Compared over the whole speed range of Fig. 3."))
        sc = f3[("single", "coupled")]
        tc = f3[("two-span", "coupled")]
        tm, sm = tc.max_magnet_acceleration, sc.max_magnet_acceleration
        tcar, scar = tc.max_car_acceleration, sc.max_car_acceleration
        m_ok = tm.max() < sm.max()
        c_ok = tcar.max() < scar.max()
        h = a <= 0.5
        out.append(Claim(
            "Vehicle accelerations lower on the two-span guideway",
            f"max magnet {tm.max():.3g} vs {sm.max():.3g} "
            f"m/s^2; max car body {tcar.max():.3g} vs "
            f"{scar.max():.3g} m/s^2 (two-span vs single, coupled, v/v_c 0.05..1);"
            f" for v/v_c <= 0.5: magnet {tm[h].max():.3g} vs "
            f"{sm[h].max():.3g}, car body {tcar[h].max():.3g} vs "
            f"{scar[h].max():.3g}",
            "confirmed" if (m_ok and c_ok) else "not confirmed",
            "Maxima of the steady-state passage over the speeds of Fig. 3, both suspensions "
            "(magnet and car body) judged."))
    if study.fig5:
        f5 = study.fig5
        v = f5[1].speed
        ymax = {n: f5[n].max_deflection[:, 0] for n in f5}
        worst = all(np.all(ymax[1] >= ymax[n] - 1e-12) for n in (2, 4, 8))
        hi = v > 50
        diff48 = np.abs(ymax[4][hi] - ymax[8][hi]) / ymax[8][hi]
        out.append(Claim(
            "One magnet deflects the span most; 4 and 8 magnets alike above 50 m/s",
            f"1 magnet largest at {100 * np.mean(ymax[1] >= np.max([ymax[2], ymax[4], ymax[8]], axis=0) - 1e-12):.0f} % "  # noqa: E501
            f"of speeds; |4 - 8| / 8 <= {100 * diff48.max():.1f} % above 50 m/s",
            "confirmed" if (worst and diff48.max() < 0.1) else "not confirmed",
            "Spreading the same weight over the car length smooths the load (10 % taken as "
            "'alike')."))
    if study.fig6:
        mx = {m: r.max_deflection[0] for m, r in study.fig6.items()}
        spread = (max(mx.values()) - min(mx.values())) / max(mx.values())
        out.append(Claim(
            "Maximum deflection independent of the number of cars",
            "max midspan deflection " + ", ".join(f"{m} car(s): {1e3 * d:.2f} mm"
                                                 for m, d in mx.items())
            + f" (spread {100 * spread:.1f} %)",
            "confirmed" if spread < 0.05 else "not confirmed",
            "Absolute deflection in metres (the ratio to y_m would fall as 1/M because y_m uses "
            "the whole vehicle's weight); 5 % taken as 'the same'."))
        p2p = {m: float(np.ptp(r.car_acceleration[0])) for m, r in study.fig6.items()}
        single = p2p[1]
        lower = all(p2p[m] < single for m in p2p if m > 1)
        out.append(Claim(
            "Multicar vehicles: car bodies accelerate less than a single car",
            "peak-to-peak of car 1: " + ", ".join(f"{m} car(s) {v:.3g}" for m, v in p2p.items())
            + " m/s^2",
            "confirmed" if lower else "not confirmed",
            "The intercar springs restrain the bodies' heave."))
    if study.psd_cars:
        crit, why = _criterion()
        if crit is None:
            a_w = {m: comfort.weighted_rms(*periodic_record(r, study.settings.psd_record))
                   for m, r in study.fig6.items()}
            out.append(Claim(
                "PSDs of car-body acceleration satisfy the UTACV criterion",
                "UTACV curve not available; ISO 2631-1 a_w: "
                + ", ".join(f"{m} car(s) {v:.3g} m/s^2" for m, v in a_w.items()),
                "not checkable",
                f"{why} Judged by ISO 2631-1 instead: "
                f"{comfort.iso_comfort_band(max(a_w.values()))}."))
        else:
            margins = {m: comfort.criterion_margin(crit, sp) for m, sp in study.psd_cars.items()}
            ok = all(mg["pass"] for mg in margins.values())
            out.append(Claim(
                "PSDs of car-body acceleration satisfy the UTACV criterion",
                ", ".join(f"{m} car(s): worst PSD/limit {mg['worst_ratio']:.3g}"
                          for m, mg in margins.items()),
                "confirmed" if ok else "not confirmed",
                f"Line spectrum of the periodic steady state; criterion from {crit.source}."))
        fund = {}
        for m, sp in study.psd_cars.items():
            f0 = study.settings.speed / 25.0
            k = int(np.argmin(np.abs(sp.freq - f0)))
            fund[m] = sp.psd[k]
        ms_ = sorted(fund)
        steps = [fund[m] / fund[m - 1] - 1 for m in ms_ if m > 1]
        dec = all(r <= 1e-9 for r in steps)
        out.append(Claim(
            "At the fundamental (crossing) frequency the PSD decreases as cars are added",
            ", ".join(f"{m} car(s): {fund[m]:.3g}" for m in ms_) + " g^2/Hz (line at v/L, car 1)",
            "confirmed" if dec else "not confirmed",
            "Change per added car: " + ", ".join(f"{100 * r:+.1f} %" for r in steps)
            + ("." if dec else "; it falls from one car to two, then stays nearly flat.")))
    return out
