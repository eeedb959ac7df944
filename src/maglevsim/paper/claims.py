"""The paper's claims checked against a :class:`maglevsim.paper.reproduce.Study`.

Each :class:`Claim` carries the numbers its verdict is computed from and the name of the rule
of :mod:`maglevsim.paper.verdicts` applied to them (``verdicts.judge(claim.rule_name,
claim.numbers) == claim.verdict`` always holds; a test recomputes the numbers from the study).
A claim the paper argues for a speed range is judged on that range (``scope``); the other
range is a separate row, marked as outside the paper's argument. An explanation the paper
gives (a cause) is judged by a computed counter-experiment.

This module computes data only (numpy; no plotting, no files).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import comfort
from ..errors import ParameterError
from . import verdicts
from .variants import REST_MAX_UNITS

if TYPE_CHECKING:  # pragma: no cover
    from ..batch.sweep_result import SweepResult
    from .reproduce import Study

__all__ = ["Claim", "check_claims", "criterion", "line_powers", "deflection_duration",
           "ARGUED", "OUTSIDE", "STAGGERED_TOL", "N_HARMONICS", "DURATION_LEVEL"]

#: scope words of a row judged on the range the paper argues for, and of the other range
ARGUED = "the paper's range"
OUTSIDE = "outside the paper's argument"
#: staggered (the paper's step-lagged sequence) against coupled: largest relative error of
#: Y_g called adequate (judgement: a fifth of the 5 % "good agreement" of the paper's
#: coupled/uncoupled comparison, so that the scheme cannot decide that comparison)
STAGGERED_TOL = 0.01
#: harmonics of v / L checked in Figs. 8-9 (the fundamental and the next four)
N_HARMONICS = 5
#: the deflection "lasts" while |w(L/2)| exceeds this fraction of its maximum (Fig. 6; half:
#: above the free vibration after the train, below the loaded level)
DURATION_LEVEL = 0.5


@dataclass(frozen=True)
class Claim:
    """One claim of the paper and what maglevsim finds.

    Attributes
    ----------
    claim, ours, verdict, explanation : str
        The claim (the paper's words, shortened), our numbers in words, the verdict
        (:data:`maglevsim.paper.verdicts.VERDICTS`) and one or two sentences.
    rule : str
        The rule in words, tolerances filled in.
    rule_name : str
        Key of :data:`maglevsim.paper.verdicts.RULES`.
    numbers : dict
        The keywords of the rule: ``verdicts.judge(rule_name, numbers) == verdict``.
    key : str
        Stable identifier (``"fig3-coupled-peak"``).
    scope : str
        :data:`ARGUED`, :data:`OUTSIDE` or empty (the whole range).
    """

    claim: str
    ours: str
    verdict: str
    explanation: str
    rule: str = ""
    rule_name: str = "not_checkable"
    numbers: dict[str, Any] = field(default_factory=dict)
    key: str = ""
    scope: str = ""


def _claim(key: str, claim: str, ours: str, rule: str, numbers: dict, explanation: str,
           scope: str = "") -> Claim:
    clean = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in numbers.items()}
    return Claim(claim, ours, verdicts.judge(rule, clean), explanation,
                 rule=verdicts.rule_text(rule, clean), rule_name=rule, numbers=clean, key=key,
                 scope=scope)


def _yg(sw: SweepResult, xi: float = 0.5) -> np.ndarray:
    k = [float(x) for x in sw.obs_xi].index(xi)
    return sw.max_deflection_ratio[:, k]


def criterion():
    """The PSD criterion to judge Figs. 8-9 by: UTACV if shipped, else None (and why)."""
    try:
        return comfort.load_criterion("utacv"), ""
    except ParameterError:
        return None, ("The UTACV PSD curve is not shipped: no public source for its "
                      "breakpoints was found, and maglevsim does not invent them "
                      "(data/criteria/README.md).")


def line_powers(spectrum: comfort.Spectrum, f0: float, n: int = N_HARMONICS) -> np.ndarray:
    """Mean square (``spectrum``'s units x Hz) of the lines at ``f0, 2 f0, ... n f0``.

    The PSD of a whole number of periods with a rectangular window puts each harmonic in one
    bin; PSD x resolution is then the line's mean square, whatever the record length.
    """
    k = np.rint(np.arange(1, n + 1) * f0 / spectrum.resolution).astype(int)
    return spectrum.psd[..., k] * spectrum.resolution


def deflection_duration(result, level: float = DURATION_LEVEL) -> float:
    """Time (s) from the first to the last sample where |w(L/2)| >= ``level`` x its maximum
    (the passage and the free vibration after it)."""
    w = np.abs(result.deflection(0.5)[0])
    idx = np.flatnonzero(w >= level * w.max())
    return float(result.unit_time[idx[-1]] - result.unit_time[idx[0]])


def _fig3(study: Study) -> list[Claim]:
    f3 = study.fig3
    out: list[Claim] = []
    a = f3[("single", "uncoupled")].speed_ratio
    yu = _yg(f3[("single", "uncoupled")])
    yc = _yg(f3[("single", "coupled")])
    iu, ic = int(np.argmax(yu)), int(np.argmax(yc))
    out.append(_claim(
        "fig3-uncoupled-peak", "Uncoupled single span: peak Y_g about 1.7 at v/v_c = 0.6",
        f"peak {yu[iu]:.3f} at v/v_c = {a[iu]:.2f}", "peak_at",
        {"value": yu[iu], "location": a[iu], "paper_value": 1.7, "paper_location": 0.6},
        "The moving-force peak of a damped simple span (closed form 1.6586 at 0.6 for "
        "zeta = 3 %)."))
    hits = [r.name for r in study.fig3_variants if r.ran
            and verdicts.peak_at(*r.peak, 1.5, 0.4) == verdicts.CONFIRMED]
    tried = sum(r.ran for r in study.fig3_variants)
    out.append(_claim(
        "fig3-coupled-peak", "Coupled single span: the peak declines to 1.5 at v/v_c = 0.4",
        f"coupled peak {yc[ic]:.3f} at v/v_c = {a[ic]:.2f}", "peak_at",
        {"value": yc[ic], "location": a[ic], "paper_value": 1.5, "paper_location": 0.4},
        (f"Of the {tried} readings of the paper tried (table of readings), "
         + (f"{len(hits)} match by the same rule: {', '.join(hits)}." if hits else
            "none matches by the same rule.")) if tried else
        "Readings of the paper not computed in this study."))
    out.append(_claim(
        "fig3-coupled-lower", "Coupled single span: the peak is lower than uncoupled",
        f"coupled {yc[ic]:.3f} vs uncoupled {yu[iu]:.3f}", "all_below",
        {"values": [yc[ic]], "references": [yu[iu]]},
        "The direction of the paper's statement, without its numbers: lower by "
        f"{100 * (1 - yc[ic] / yu[iu]):.1f} %, not by the paper's 12 %."))
    low = a < 0.4
    rel = np.abs(yc[low] - yu[low]) / yu[low]
    out.append(_claim(
        "fig3-agree-low", "Coupled and uncoupled in good agreement below v/v_c = 0.4",
        f"max |coupled - uncoupled| / uncoupled = {100 * rel.max():.2f} % for v/v_c < 0.4",
        "at_most", {"value": float(rel.max()), "limit": verdicts.AGREEMENT_TOL},
        "Relative to the uncoupled run at each speed ratio below 0.4; the largest is shown."))
    two_c, two_u = f3[("two-span", "coupled")], f3[("two-span", "uncoupled")]
    y2 = np.maximum(_yg(two_c, 0.5), _yg(two_c, 1.5))
    d1 = np.abs(yc - yu)
    d2 = np.maximum(np.abs(_yg(two_c, 0.5) - _yg(two_u, 0.5)),
                    np.abs(_yg(two_c, 1.5) - _yg(two_u, 1.5)))
    sc = f3[("single", "coupled")]
    for scope, sel, words in ((ARGUED, a < 0.5, "v/v_c < 0.5"),
                              (OUTSIDE, a >= 0.5, "v/v_c >= 0.5")):
        tag = "argued" if scope == ARGUED else "outside"
        out.append(_claim(
            f"fig3-two-span-smaller-{tag}",
            f"Two-span Y_g at xi = 0.5 and 1.5 much smaller than single span ({words})",
            f"two-span (larger of the two points) / single: {np.min(y2[sel] / yc[sel]):.2f} "
            f".. {np.max(y2[sel] / yc[sel]):.2f}, coupled", "all_below",
            {"values": y2[sel], "references": yc[sel]},
            "Coupled runs; at low speed the ratio tends to the static one of a continuous "
            "two-span beam, 23/32 (closed form)."
            if scope == ARGUED else "The paper argues for v/v_c < 0.5 only.", scope))
        out.append(_claim(
            f"fig3-two-span-differences-{tag}",
            f"Coupled/uncoupled differences smaller on the two-span guideway ({words})",
            f"max |coupled - uncoupled| of Y_g: two-span {d2[sel].max():.4f}, single "
            f"{d1[sel].max():.4f}", "all_below",
            {"values": [float(d2[sel].max())], "references": [float(d1[sel].max())]},
            "Compared as the largest difference over the range, the larger of xi = 0.5 and 1.5 "
            "on the two-span unit.", scope))
        tm, sm = two_c.max_magnet_acceleration[sel], sc.max_magnet_acceleration[sel]
        tcar, scar = two_c.max_car_acceleration[sel], sc.max_car_acceleration[sel]
        out.append(_claim(
            f"fig3-two-span-accelerations-{tag}",
            f"Magnet and car-body accelerations lower on the two-span guideway ({words})",
            f"largest magnet {tm.max():.3g} vs {sm.max():.3g} m/s^2, car body "
            f"{tcar.max():.3g} vs {scar.max():.3g} m/s^2 (two-span vs single, coupled)",
            "all_below", {"values": [float(tm.max()), float(tcar.max())],
                          "references": [float(sm.max()), float(scar.max())]},
            "Largest of the steady-state passage over the range, both suspensions.", scope))
    return out


def _variants(study: Study) -> list[Claim]:
    rows = {r.name: r for r in study.fig3_variants}
    stag = rows.get("staggered (the paper's sequence)")
    base = rows.get("baseline (Table 1 as printed, per car)")
    out: list[Claim] = []
    if stag is None or base is None:
        return out
    err = np.abs(stag.coupled - base.coupled) / base.coupled
    for scope, sel, words in ((ARGUED, stag.speed_ratio <= 0.5, "v/v_c <= 0.5"),
                              (OUTSIDE, stag.speed_ratio > 0.5, "v/v_c > 0.5")):
        if not np.any(sel):
            continue
        k = int(np.argmax(np.where(sel, err, -1.0)))
        tag = "argued" if scope == ARGUED else "outside"
        out.append(_claim(
            f"staggered-{tag}",
            f"The step-lagged sequence is adequate (weak coupling, {words})",
            f"largest |staggered - coupled| / coupled of Y_g: {100 * err[k]:.3f} % at v/v_c = "
            f"{stag.speed_ratio[k]:.2f} (automatic dt; the paper does not state its step)",
            "at_most", {"value": float(err[k]), "limit": STAGGERED_TOL},
            "Table 1 as printed; the staggered scheme's one-step lag against the monolithic "
            "coupled reference.", scope))
    return out


def _steady(study: Study) -> list[Claim]:
    if study.spans_from_rest is None:
        return []
    units, steady = study.spans_from_rest
    a = np.asarray(study.settings.speed_ratios)
    k = int(np.argmax(units))
    most = int(units[k]) if bool(np.all(steady)) else REST_MAX_UNITS
    return [_claim(
        "steady-from-rest", "From zero initial conditions, fewer than 100 spans to the steady "
        "state", f"{int(units.min())} .. {int(units.max())} units (most at v/v_c = {a[k]:.2f});"
        f" steady at {int(np.sum(steady))} of {steady.size} speeds within {REST_MAX_UNITS}",
        "at_most", {"value": most, "limit": 99},
        f"1 car x 1 magnet, single span, {study.settings.n_modes} modes, coupled, from rest, "
        "no acceleration of the iteration, the preset's steady-state tolerance.")]


def _fig5(study: Study) -> list[Claim]:
    f5 = study.fig5
    v = f5[1].speed
    y = np.array([f5[n].max_deflection[:, 0] for n in (1, 2, 4, 8)])
    frac = float(np.mean(np.argmax(y, axis=0) == 0))
    hi = v > 50
    d48 = np.abs(y[2][hi] - y[3][hi]) / y[3][hi]
    out = [
        _claim("fig5-one-magnet", "The one-magnet case causes the largest deflection",
               f"1 magnet largest at {100 * frac:.0f} % of {v.size} speeds", "at_least",
               {"value": frac, "limit": 1.0},
               "Largest midspan deflection of Fig. 5, coupled, compared speed by speed."),
        _claim("fig5-four-eight", "Four and eight magnets almost the same above 50 m/s",
               f"max |4 - 8| / 8 = {100 * d48.max():.1f} % above 50 m/s", "at_most",
               {"value": float(d48.max()), "limit": verdicts.SAME_TOL},
               f"'Almost the same' taken as within {verdicts.SAME_TOL:.0%}."),
    ]
    for what, attr in (("magnet", "max_magnet_acceleration"),
                       ("car-body", "max_car_acceleration")):
        acc = np.array([getattr(f5[n], attr) for n in (1, 2, 4, 8)])
        fr = float(np.mean(np.argmax(acc, axis=0) == 0))
        out.append(_claim(
            f"conclusion2-{what}",
            f"A concentrated load (1 magnet) gives the largest {what} accelerations "
            "(conclusion 2)",
            f"1 magnet largest at {100 * fr:.0f} % of speeds; largest "
            + ", ".join(f"N={n}: {acc[i].max():.3g}" for i, n in enumerate((1, 2, 4, 8)))
            + " m/s^2", "at_least", {"value": fr, "limit": 1.0},
            "Fig. 5's vehicle (1 car, Table 1 per car), coupled, at every speed of Fig. 5."))
    return out


def _p2p(results: dict) -> dict[int, float]:
    return {m: float(r.car_acceleration_peak_to_peak[0]) for m, r in results.items()}


def _fig6(study: Study) -> list[Claim]:
    mx = {m: float(r.max_deflection[0]) for m, r in study.fig6.items()}
    spread = (max(mx.values()) - min(mx.values())) / max(mx.values())
    dur = {m: deflection_duration(r) for m, r in study.fig6.items()}
    ms_ = sorted(dur)
    p2p = _p2p(study.fig6)
    car = next(iter(study.fig6.values())).case.vehicle.car_length
    out = [
        _claim("fig6-max-same", "Maximum deflection the same whatever the number of cars",
               "max midspan deflection " + ", ".join(f"{m}: {1e3 * d:.2f} mm"
                                                    for m, d in mx.items())
               + f" (spread {100 * spread:.2f} %)", "at_most",
               {"value": spread, "limit": verdicts.AGREEMENT_TOL},
               "Absolute deflection (the ratio to y_m would fall as 1/M: y_m uses the whole "
               "vehicle's weight)."),
        _claim("fig6-duration", "The duration of the deflection grows with the number of cars",
               f"|w(L/2)| above {100 * DURATION_LEVEL:.0f} % of its maximum for " + ", ".join(
                   f"{m}: {dur[m]:.2f} s" for m in ms_), "increasing",
               {"values": [dur[m] for m in ms_]},
               "Each car adds its length to the loaded passage ("
               f"{car:g} m at {study.settings.speed:g} m/s: {car / study.settings.speed:.2f} s)."),
        _claim("fig7-p2p", "Multicar vehicles: smaller car-body peak-to-peak acceleration",
               "car 1, last steady period: " + ", ".join(f"{m}: {v:.4g}"
                                                         for m, v in p2p.items()) + " m/s^2",
               "all_below", {"values": [p2p[m] for m in p2p if m > 1],
                             "references": [p2p[1]] * (len(p2p) - 1)},
               "The observation, judged on one steady-state period."),
    ]
    if study.fig6_no_kv:
        free = _p2p(study.fig6_no_kv)
        shares = []
        for m in p2p:
            if m == 1:
                continue
            drop = 1.0 - p2p[m] / p2p[1]
            drop0 = 1.0 - free[m] / free[1]
            shares.append((drop - drop0) / drop if drop != 0 else 0.0)
        out.append(_claim(
            "fig7-cause", "...because intercar restraints affect vehicle motions",
            "reduction of car 1's peak to peak from 1 car: Table 1 k_v "
            + ", ".join(f"{m}: {100 * (1 - p2p[m] / p2p[1]):.1f} %" for m in p2p if m > 1)
            + "; k_v = 0 " + ", ".join(f"{m}: {100 * (1 - free[m] / free[1]):.1f} %"
                                      for m in free if m > 1),
            "at_least", {"value": float(min(shares)), "limit": verdicts.CAUSE_SHARE},
            "Counter-experiment: the same trains with the intercar stiffness k_v = 0. The "
            "share of the reduction that the restraint explains is (drop - drop at k_v = 0) / "
            "drop. The drop stays without the restraint: the restraint does not cause it (what "
            "does is not established by this report)."))
    return out


def _fig8(study: Study) -> list[Claim]:
    crit, why = criterion()
    out: list[Claim] = []
    if crit is None:
        a_w = {m: float(r.comfort(duration=0.0, criteria=())[0]["a_w"])
               for m, r in study.fig6.items()}
        out.append(_claim(
            "fig8-utacv", "The PSDs satisfy the UTACV ride-comfort criterion",
            "UTACV not available; ISO 2631-1 a_w of car 1: "
            + ", ".join(f"{m}: {v:.3g}" for m, v in a_w.items()) + " m/s^2 ("
            + comfort.iso_comfort_band(max(a_w.values())) + ")", "not_checkable", {},
            why + " ISO 2631-1 is shown instead; it is not the paper's criterion."))
    span = next(iter(study.fig6.values())).case.guideway.span_length
    f0 = study.settings.speed / span
    lines = {m: line_powers(sp, f0)[0] if sp.psd.ndim > 1 else line_powers(sp, f0)
             for m, sp in study.psd_cars.items()}
    ms_ = sorted(lines)
    fund = [float(lines[m][0]) for m in ms_]
    out.append(_claim(
        "fig8-fundamental", "At the fundamental frequency the PSD decreases as cars are added",
        "line at v/L (car 1): " + ", ".join(f"{m}: {lines[m][0]:.3g}" for m in ms_) + " g^2",
        "decreasing", {"values": fund},
        "The line's mean square (PSD x resolution), independent of the record length."))
    series = [[float(lines[m][h]) for m in ms_] for h in range(1, N_HARMONICS)]
    out.append(_claim(
        "fig8-harmonics", "At higher harmonics the decrease with cars is less clear",
        "; ".join(f"{h + 1} v/L: " + ", ".join(f"{x:.2g}" for x in s)
                  for h, s in enumerate(series, start=1)) + " g^2 (1..4 cars)",
        "not_all_decreasing", {"series": series},
        "Confirmed when at least one of harmonics 2..5 does not fall with every added car."))
    return out


def _fig9(study: Study) -> list[Claim]:
    flags, words = [], []
    for v, sp in study.psd_speeds.items():
        psd = sp.psd[0] if sp.psd.ndim > 1 else sp.psd
        top = np.argsort(psd[1:])[::-1][:3] + 1
        f0 = v / study.fig9[v].case.guideway.span_length
        mult = sp.freq[top] / f0
        flags.append(bool(np.all(np.abs(mult - np.rint(mult)) <= 1e-6)))
        words.append(f"{v:g} m/s: " + ", ".join(f"{f:.2f}" for f in sorted(sp.freq[top]))
                     + " Hz")
    return [_claim(
        "fig9-lines", "The harmonic frequencies vary with the speed (multiples of v/L)",
        "strongest three lines " + "; ".join(words), "all_true", {"flags": flags},
        "Each strongest line at a whole multiple of v/L within 1e-6: the periodic steady state "
        "of a smooth guideway has lines only there.")]


def check_claims(study: Study) -> list[Claim]:
    """The paper's claims, each with our numbers, a verdict from a stated rule and a note."""
    out: list[Claim] = []
    if study.fig3:
        out += _fig3(study)
    out += _variants(study)
    out += _steady(study)
    if study.fig5:
        out += _fig5(study)
    if study.fig6:
        out += _fig6(study)
    if study.psd_cars and study.fig6:
        out += _fig8(study)
    if study.psd_speeds:
        out += _fig9(study)
    return out
