"""The paper's studies (Cai & Chen, Figs. 3-9), computed by maglevsim, and its claims checked.

This module computes data only (no plotting, no files): :func:`run_study` returns a
:class:`Study` for one preset; :func:`check_claims` (:mod:`maglevsim.paper.claims`) turns it into a
table of the paper's claims, each with our numbers, a verdict from a stated rule
(:mod:`maglevsim.paper.verdicts`) and a sentence. :mod:`maglevsim.paper.report` draws the figures
and
writes the report.

Beyond the figures a study holds the counter-experiments its explanations need: Figs. 6-8
with the intercar stiffness k_v = 0 (:attr:`Study.fig6_no_kv`), Figs. 6-9 under the other
reading of Table 1 (:attr:`Study.readings`), the units from rest to the steady state
(:attr:`Study.spans_from_rest`) and the readings of Fig. 3 (:attr:`Study.fig3_variants`,
:mod:`maglevsim.paper.variants`).

Numerical settings (recorded in the study): 10 modes per unit, automatic dt, steady-state
tolerance 1e-4, every point at steady state (Anderson-accelerated unit-to-unit iteration).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from .. import comfort
from ..batch.sweep import SweepResult, sweep
from ..errors import check_choice
from ..model import presets
from ..runs.result import Result
from ..runs.steady import simulate
from . import variants
from .claims import Claim, check_claims  # the claims' entry point stays here

__all__ = ["StudySettings", "Study", "run_study", "paper_sweeps", "check_claims", "FIGURES",
           "Claim", "periodic_record", "deflection_history", "READING_FIGURES"]

FIGURES = ("fig3", "fig4", "fig5", "fig6", "fig7", "fig8", "fig9")

#: the figures computed under the other reading of Table 1 (per magnet)
READING_FIGURES = ("fig6", "fig7", "fig8", "fig9")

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
    figures : tuple of str
        The figures to compute.
    variants : bool
        Compute the readings of Fig. 3 at every speed ratio (:mod:`maglevsim.paper.variants`).
    readings : bool
        Compute Figs. 6-9 under the other reading of Table 1 too.
    from_rest : bool
        Count the units from rest to the steady state at every speed ratio.
    """

    speed_ratios: tuple[float, ...] = tuple(np.round(np.linspace(0.05, 1.0, 96), 6))
    fig5_speeds: tuple[float, ...] = tuple(np.arange(10.0, 251.0, 5.0))
    speed: float = 100.0
    fig9_speeds: tuple[float, ...] = (50.0, 75.0, 100.0, 125.0, 150.0)
    n_modes: int = 10
    psd_record: float = 20.0
    workers: int = 1
    figures: tuple[str, ...] = FIGURES
    variants: bool = True
    readings: bool = True
    from_rest: bool = True

    def __post_init__(self) -> None:
        for f in self.figures:
            check_choice("figure", f, FIGURES)


@dataclass
class Study:
    """Everything computed for one preset (arrays and results; no plotting)."""

    preset: str
    settings: StudySettings
    #: reading of Table 1 of the figures (:func:`maglevsim.model.presets.cai_chen`, ``table1``)
    table1: str = "per-car"
    fig3: dict[tuple[str, str], SweepResult] = field(default_factory=dict)
    fig4: dict[int, Result] = field(default_factory=dict)
    fig5: dict[int, SweepResult] = field(default_factory=dict)
    fig6: dict[int, Result] = field(default_factory=dict)
    fig9: dict[float, Result] = field(default_factory=dict)
    psd_cars: dict[int, comfort.Spectrum] = field(default_factory=dict)
    psd_speeds: dict[float, comfort.Spectrum] = field(default_factory=dict)
    #: Fig. 3 under every plausible reading of the paper, at every speed ratio
    fig3_variants: list[variants.VariantRow] = field(default_factory=list)
    #: Figs. 6-8 with the intercar stiffness k_v = 0 (the counter-experiment of Fig. 7)
    fig6_no_kv: dict[int, Result] = field(default_factory=dict)
    #: Figs. 6-9 under the other reading of Table 1: reading -> its study
    readings: dict[str, Study] = field(default_factory=dict)
    #: (units, steady) from rest to the steady state at each speed ratio
    spans_from_rest: tuple[np.ndarray, np.ndarray] | None = None

    @property
    def all_results(self) -> list[Result]:
        return [*self.fig4.values(), *self.fig6.values(), *self.fig9.values()]


def periodic_record(result: Result, duration: float, car: int = 0) -> tuple[np.ndarray, float]:
    """One car's steady-state acceleration over ``duration`` s (m/s^2) and the sampling rate.

    See :meth:`maglevsim.Result.periodic_car_acceleration`.
    """
    _, acc = result.periodic_car_acceleration(duration)
    return acc[car], 1.0 / result.dt


def deflection_history(result: Result, xi: float = 0.5, *, decay_to: float = 0.05
                       ) -> tuple[np.ndarray, np.ndarray]:
    """Deflection of the reported unit at ``xi`` (m) from the front magnet's entry to the end
    of its free vibration, and the time (s, from the entry).

    The recorded history ends shortly after the unit is released (the peak search stops
    there). The free vibration after it is exact for each mode,
    ``q_n(t) = exp(-zeta_n w_n tau) (A cos w_dn tau + B sin w_dn tau)``, with A, B from the
    last two recorded samples; it is continued until every mode has decayed to ``decay_to``
    of its amplitude at the last sample (``ln(1 / decay_to) / min(zeta_n w_n)`` s).
    """
    gw = result.case.guideway
    modes = gw.modes
    w, z = modes.freq_rad, modes.damping_ratio
    t, q = result.unit_time, result.unit_modal
    h = float(t[-1] - t[-2])
    wd = w * np.sqrt(1.0 - z ** 2)
    a = q[:, -1]
    # q(t_last - h) = exp(zeta w h) (A cos(w_d h) - B sin(w_d h))
    b = (a * np.cos(wd * h) - q[:, -2] * np.exp(-z * w * h)) / np.sin(wd * h)
    t_end = float(np.log(1.0 / decay_to) / np.min(z * w))
    step = min(h * max(1, int(round(0.02 * 2 * np.pi / float(w[0]) / h))), t_end / 50)
    tau = np.arange(1, int(np.ceil(t_end / step)) + 1) * step
    tail = np.exp(-np.outer(z * w, tau)) * (a[:, None] * np.cos(np.outer(wd, tau))
                                            + b[:, None] * np.sin(np.outer(wd, tau)))
    q_all = np.concatenate([q, tail], axis=1)
    t_all = np.concatenate([t, t[-1] + tau]) - t[0]
    return t_all, gw.deflection(q_all, np.array([xi]) * gw.span_length)[0]


def _spectrum(result: Result, duration: float, car: int = 0) -> comfort.Spectrum:
    sig, fs = periodic_record(result, duration, car)
    return comfort.psd(sig, fs, segment_length=sig.size, window="boxcar",
                       method="periodogram", units="g")


def _work(s: StudySettings) -> int:
    """Simulations of :func:`run_study` (for the progress bar)."""
    figs = set(s.figures)
    total = 0
    if "fig3" in figs:
        total += 4 * len(s.speed_ratios)
        if s.variants:
            total += 2 * len(variants.variant_cases(1)) * len(s.speed_ratios)
        if s.from_rest:
            total += len(s.speed_ratios)
    if "fig4" in figs:
        total += 4
    if "fig5" in figs:
        total += 4 * len(s.fig5_speeds)
    if figs & {"fig6", "fig7", "fig8"}:
        total += 8
    if "fig9" in figs:
        total += len(s.fig9_speeds)
    if s.readings and figs & set(READING_FIGURES):
        total += _work(replace(s, figures=tuple(f for f in s.figures if f in READING_FIGURES),
                               variants=False, readings=False, from_rest=False))
    return total


def paper_sweeps(name: str, preset: str, table1: str, speeds: dict[str, tuple],
                 fixed: dict[str, object]) -> dict[tuple, tuple]:
    """The sweeps of the shipped study file ``data/studies/<name>.toml`` (the one
    ``maglevsim study`` runs) for ``preset`` read as ``table1``.

    ``speeds`` replaces the file's speed axis (``{"speed_ratio": values}`` or
    ``{"speed": values}``); ``fixed`` sets case parameters by their study-file path, a value
    for every point or, for a linked parameter, one value per value of its axis (the file's
    ``guideway.n_modes``). Returns ``{(other axis value, coupling): (case, {speed axis:
    values})}`` in grid order: each entry one :func:`maglevsim.sweep` of the figure.
    """
    from .. import study as studies  # study files: config (pydantic) only for reproduce

    st = studies.load_study(studies.shipped(name))
    base: dict[str, Any] = dict(st.base, preset=preset)
    base["preset_options"] = {**base.get("preset_options", {}), "table1": table1}
    linked = dict(st.linked)
    for path, value in fixed.items():
        if path in linked:
            axis, old = linked[path]
            linked[path] = (axis, tuple(value) if isinstance(value, tuple) else (value,) * len(old))
        else:
            table, _, field_name = path.partition(".")
            base[table] = {**base.get(table, {}), field_name: value}
    st = replace(st, base=base, linked=linked)
    ((axis, values),) = speeds.items()
    st = st.with_axis(axis, list(values))
    groups: dict[tuple, tuple] = {}
    for point, (case, coupling, _) in zip(st.points(), studies.cases(st), strict=True):
        other = tuple(v for k, v in point.items() if k not in (axis, "coupling")
                      and k not in linked)
        key = (*other, coupling)
        if key not in groups:
            groups[key] = (case, {axis: list(values)})
    return groups


def run_study(preset: str, settings: StudySettings | None = None,
              progress: Callable[[int, int, str], None] | None = None, *,
              table1: str = "per-car") -> Study:
    """Compute the figures' data for ``preset`` (``"cai-chen"`` or ``"cai-chen-corrected"``).

    ``progress(done, total, label)`` is called after each simulation. ``table1`` is the
    reading of Table 1 of the figures; with ``settings.readings`` Figs. 6-9 are computed
    under the other reading too (:attr:`Study.readings`).
    """
    check_choice("preset", preset, presets.PRESETS)
    s = settings or StudySettings()
    study = Study(preset=preset, settings=s, table1=table1)
    figs = set(s.figures)
    total = _work(s)
    done = 0

    def _case(name: str, **kw):
        return presets.get(name, table1=table1, **kw)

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
        # the shipped study file data/studies/fig3.toml (what `maglevsim study` runs), for this
        # preset and reading: the same modes per span (a two-span unit gets twice the modes)
        fig3 = paper_sweeps("fig3", preset, table1, {"speed_ratio": s.speed_ratios},
                            {"guideway.n_modes": (s.n_modes, 2 * s.n_modes)})
        for (gw, coupling), (case, speeds) in fig3.items():
            study.fig3[(gw, coupling)] = sweep(
                case, **speeds, coupling=coupling, workers=s.workers,
                progress=sweep_progress(f"fig3 {gw} {coupling}"))
        # does any reading of the paper bring the coupled peak down to its 1.5 at 0.4?
        if s.variants:
            study.fig3_variants = variants.run_variants(
                s.speed_ratios, n_modes=s.n_modes, workers=s.workers,
                progress=sweep_progress("fig3 readings of the paper"))
        if s.from_rest:
            study.spans_from_rest = variants.spans_from_rest(
                preset, s.speed_ratios, n_modes=s.n_modes, workers=s.workers,
                progress=sweep_progress("units from rest to the steady state"))
    if "fig4" in figs:
        for n in (1, 2, 4, 8):
            study.fig4[n] = simulate(_case(preset, n_magnets=n, n_modes=s.n_modes),
                                     speed=s.speed)
            tick(f"fig4 {n} magnets")
    if "fig5" in figs:  # data/studies/fig5.toml
        fig5 = paper_sweeps("fig5", preset, table1, {"speed": s.fig5_speeds},
                            {"guideway.n_modes": s.n_modes})
        for (n, coupling), (case, speeds) in fig5.items():
            study.fig5[n] = sweep(case, **speeds, coupling=coupling, workers=s.workers,
                                  progress=sweep_progress(f"fig5 N={n}"))
    if figs & {"fig6", "fig7", "fig8"}:
        for m in (1, 2, 3, 4):
            res = simulate(_case(preset, n_cars=m, n_magnets=8, n_modes=s.n_modes),
                           speed=s.speed)
            study.fig6[m] = res
            study.psd_cars[m] = _spectrum(res, s.psd_record)
            tick(f"fig6-8 {m} cars")
        for m in (1, 2, 3, 4):  # the counter-experiment of Fig. 7: no intercar restraint
            case = _case(preset, n_cars=m, n_magnets=8, n_modes=s.n_modes)
            study.fig6_no_kv[m] = simulate(case.with_vehicle(intercar_stiffness=0.0),
                                           speed=s.speed)
            tick(f"fig7 {m} cars, k_v = 0")
    if "fig9" in figs:
        for v in s.fig9_speeds:
            res = simulate(_case(preset, n_cars=2, n_magnets=8, n_modes=s.n_modes), speed=v)
            study.fig9[v] = res
            study.psd_speeds[v] = _spectrum(res, s.psd_record)
            tick(f"fig9 {v:g} m/s")
    sub = tuple(f for f in s.figures if f in READING_FIGURES)
    if s.readings and sub:
        other = "per-magnet" if table1 == "per-car" else "per-car"

        def sub_progress(d: int, _t: int, label: str) -> None:
            if progress is not None:
                progress(done + d, total, f"{label} ({other})")
        study.readings[other] = run_study(
            preset, replace(s, figures=sub, variants=False, readings=False, from_rest=False),
            sub_progress, table1=other)
    return study

