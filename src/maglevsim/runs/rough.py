"""Rough-guideway runs: a fixed length of guideway with an irregularity, and its statistics.

:func:`simulate_rough` runs a case whose ``irregularity`` (:class:`~maglevsim.model.irregularity.
Irregularity`) is set: K units of the guideway series from static equilibrium
(:func:`maglevsim.solver.passage.run_units`, no steady-state stop), the profile seen by each
magnet at its own position through extension point 3 (:class:`~maglevsim.solver.model.
GuidewayInput`: ``u = w + r(x)``, ``u' = w' + v r'(x)``, so the slope enters the primary
damper and the interface force acts on the guideway). The statistics leave out the first
``settle`` metres of travel (the start transient from static equilibrium) and give, per car:
the r.m.s. (mean removed) and max |a| of the car body's acceleration, ISO 2631-1 a_w (Wk,
spectral) with its comfort band, Sperling's Wz (:mod:`maglevsim.comfort`) and EN 12299's
N_MV (:mod:`maglevsim.comfort.en12299`) with its band.

The cost is estimated before the run (:func:`check_cost`: steps and memory against
``solver.max_steps`` / ``max_memory``), refusing with one line naming ``length``/``units``,
``sample_rate`` or ``dx``.

This module is physics-side: numpy (scipy through comfort); no plotting, config or xarray.
"""

from __future__ import annotations

import json
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import comfort
from ..errors import BudgetExceeded, ParameterError, check_callable, check_positive
from ..model.case import Case
from ..model.irregularity import Irregularity, _step_of, profile_of, record_every, run_length
from ..solver import budget
from .steady import LagWarning, check_case, resolve_speed

__all__ = ["RoughResult", "simulate_rough", "ride_statistics", "check_cost", "STATISTICS",
           "rigid_case"]

#: the statistics of a run, per car: name -> (units, long name)
STATISTICS: dict[str, tuple[str, str]] = {
    "rms": ("m/s^2", "r.m.s. of the car-body acceleration (mean removed)"),
    "max": ("m/s^2", "max |car-body acceleration|"),
    "a_w": ("m/s^2", "ISO 2631-1 Wk-weighted r.m.s. acceleration (spectral)"),
    "sperling_wz": ("1", "Sperling's ride index Wz (vertical, spectral form)"),
    "n_mv": ("1", "EN 12299 mean comfort index N_MV, simplified method, vertical only (a "
             "lower bound: no lateral or longitudinal terms)"),
}


def rigid_case(case: Case) -> Case:
    """The case a rigid-guideway run integrates: one guideway mode (its modal loads are off,
    so it stays exactly zero; the guideway then costs nothing and does not set the step)."""
    return case.with_guideway(n_modes=1) if case.guideway.n_modes != 1 else case


def _n_mv(acc: np.ndarray, fs: float, settle_time: float) -> tuple[float, str]:
    """EN 12299 N_MV, vertical only (a lower bound of the full index: the lateral and
    longitudinal terms are not modelled), and its band
    (:func:`maglevsim.comfort.en12299.mean_comfort`: Wb weighting applied to the whole record,
    the first ``settle_time`` s of the weighted signal dropped, 5-s windows, 95th percentile)."""
    from ..comfort import en12299 as en

    try:
        ci = en.mean_comfort(acc, fs, discard=settle_time)
    except ParameterError as exc:
        if exc.name in ("window", "discard"):
            raise ParameterError(
                "length", f"{(acc.size / fs - settle_time):.3g} s of record after settling",
                f"a run with at least one EN 12299 window ({en.WINDOW:g} s) after the "
                "settling length: lengthen the run") from None
        raise
    return ci.n_mv, ci.band


def ride_statistics(time: np.ndarray, car_acceleration: np.ndarray,
                    settle_time: float = 0.0) -> dict[str, Any]:
    """The statistics of :data:`STATISTICS` for each car, after ``settle_time``.

    Parameters
    ----------
    time : ndarray, (n,)
        s, uniformly sampled from 0.
    car_acceleration : ndarray, (n_cars, n)
        m/s^2.
    settle_time : float
        s left out at the start (N_MV: its weighting filter runs over the whole record and
        the first ``settle_time`` s of its output are dropped).

    Returns
    -------
    dict
        ``rms``, ``max``, ``a_w``, ``sperling_wz``, ``n_mv``: arrays (n_cars,);
        ``iso_band``, ``en_band``: tuples of str (ISO 2631-1 Annex C, EN 12299 bands).
    """
    t_all = np.asarray(time, dtype=float)
    a_all = np.atleast_2d(np.asarray(car_acceleration, dtype=float))
    keep = t_all >= settle_time - 1e-12 * max(1.0, settle_time)
    t, a = t_all[keep], a_all[:, keep]
    if t.size < 64:
        raise ParameterError("length", f"{t.size} recorded samples after settling",
                             "a run that records at least 64 samples after the settling "
                             "length (lengthen the run or raise sample_rate)")
    fs = 1.0 / float(t_all[1] - t_all[0])
    out: dict[str, Any] = {"rms": np.std(a, axis=1), "max": np.abs(a).max(axis=1)}
    out["a_w"] = np.atleast_1d(comfort.weighted_rms(a, fs, method="spectral"))
    out["sperling_wz"] = np.atleast_1d(comfort.sperling_wz(a, fs))
    out["iso_band"] = tuple(comfort.iso_comfort_band(x) for x in out["a_w"])
    nmv = [_n_mv(row, fs, float(t[0] - t_all[0])) for row in a_all]
    out["n_mv"] = np.array([v for v, _ in nmv])
    out["en_band"] = tuple(b for _, b in nmv)
    return out


@dataclass(eq=False)
class RoughResult:
    """A rough-guideway run: histories over the whole run, the profile, and statistics.

    Attributes
    ----------
    case : Case
    speed : float
        m/s.
    coupling : str
    time : ndarray, (n,)
        s, from the start (front magnet at x = 0 at t = 0), every ``record_every``-th step.
    dof_labels : tuple of str
    displacement, velocity, acceleration : ndarray, (n_dof, n)
        Vehicle histories, m, m/s, m/s^2 (absolute, upward positive).
    magnet_force : ndarray, (n_magnets, n)
        N, on the guideway, upward positive.
    guideway_input : ndarray, (n_magnets, n)
        m, guideway deflection plus irregularity under each magnet.
    profile_x, profile_r : ndarray, (n_x,)
        The profile, m (x of the front magnet's frame: the rear magnet starts at -D).
    spectrum : str
        The spectrum's name (or PSD file, ``"harmonic"``, ``""`` for a measured profile).
    band : ndarray, (2,)
        Wavelength band of the generated profile, m (NaN for a measured one).
    dx : float
        Profile step, m.
    seed, master_seed, sample : int
        The single run's seed; the Monte Carlo master seed and sample index (-1: none).
    settle : float
        Travel left out of the statistics, m.
    units : int
        Units crossed.
    dt : float
        RK4 step, s; ``record_every`` steps between records.
    steps, rhs_evals : int
    max_deflection : ndarray, (n_xi,)
        Peak |w| over the released units at the observation points, m (0 when rigid).
    obs_xi : ndarray, (n_xi,)
    rigid_guideway : bool
    profile_metadata : str
        JSON of what made the profile (:meth:`maglevsim.model.roughness.Profile.metadata`: the
        spectrum's formula, constants, source and how far they were confirmed, the band, seed
        and spawn key, dx, the cosine lines; for a harmonic its amplitude and wavelength).
    statistics : dict
        :func:`ride_statistics` over the record after ``settle``.
    """

    case: Case
    speed: float
    coupling: str
    time: np.ndarray
    dof_labels: tuple[str, ...]
    displacement: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    magnet_force: np.ndarray
    guideway_input: np.ndarray
    profile_x: np.ndarray
    profile_r: np.ndarray
    spectrum: str
    band: np.ndarray
    dx: float
    seed: int
    master_seed: int
    sample: int
    settle: float
    units: int
    dt: float
    record_every: int
    steps: int
    rhs_evals: int
    max_deflection: np.ndarray
    obs_xi: np.ndarray
    rigid_guideway: bool
    profile_metadata: str = "{}"
    statistics: dict = field(default_factory=dict)

    # -------------------------------------------------------------- views
    @property
    def car_acceleration(self) -> np.ndarray:
        """(n_cars, n) car-body accelerations, m/s^2."""
        idx = [i for i, lab in enumerate(self.dof_labels) if lab.startswith("car")]
        return self.acceleration[idx]

    @property
    def settled(self) -> np.ndarray:
        """Mask of the samples after the settling length (front magnet past ``settle``)."""
        return self.time * self.speed >= self.settle - 1e-9

    @property
    def sample_rate(self) -> float:
        """Recorded samples per second, Hz."""
        return 1.0 / (self.dt * self.record_every)

    @property
    def n_cars(self) -> int:
        return int(self.case.vehicle.n_cars)

    def summary(self) -> dict:
        """JSON-able summary: the run and, per car, every statistic."""
        st = self.statistics
        out: dict[str, Any] = {
            "case": self.case.name, "speed": self.speed, "coupling": self.coupling,
            "spectrum": self.spectrum,
            "band": ([float(b) for b in self.band] if np.all(np.isfinite(self.band))
                     else None),  # None: a measured or given profile (JSON has no NaN)
            "dx": self.dx, "seed": self.seed, "master_seed": self.master_seed,
            "sample": self.sample, "length": self.units * self.case.guideway.unit_length,
            "units": self.units, "settle": self.settle, "rigid_guideway": self.rigid_guideway,
            "dt": self.dt, "sample_rate": self.sample_rate, "steps": self.steps,
            "max_deflection": [float(x) for x in self.max_deflection],
        }
        for name in STATISTICS:
            out[name] = [float(x) for x in st[name]]
        out["iso_band"] = list(st["iso_band"])
        out["en_band"] = list(st["en_band"])
        return out

    def to_dataframe(self, which: str = "statistics"):
        """``"statistics"``: one row per car, a column per statistic (``df.attrs["units"]``);
        ``"vehicle"``: the histories over ``time``; ``"profile"``: x, r."""
        import pandas as pd

        from ..errors import check_choice

        which = check_choice("which", which, ("statistics", "vehicle", "profile"))
        if which == "statistics":
            st = self.statistics
            df = pd.DataFrame({**{k: st[k] for k in STATISTICS},
                               "iso_band": list(st["iso_band"]),
                               "en_band": list(st["en_band"])},
                              index=pd.Index(np.arange(1, self.n_cars + 1), name="car"))
            df.attrs["units"] = {k: u for k, (u, _) in STATISTICS.items()}
            return df
        if which == "profile":
            df = pd.DataFrame({"r": self.profile_r},
                              index=pd.Index(self.profile_x, name="x"))
            df.attrs["units"] = {"x": "m", "r": "m"}
            return df
        cols: dict[str, np.ndarray] = {}
        units: dict[str, str] = {}
        for i, lab in enumerate(self.dof_labels):
            for q, arr, u in (("displacement", self.displacement, "m"),
                              ("velocity", self.velocity, "m/s"),
                              ("acceleration", self.acceleration, "m/s^2")):
                cols[f"{lab}_{q}"] = arr[i]
                units[f"{lab}_{q}"] = u
        for j in range(self.magnet_force.shape[0]):
            cols[f"magnet{j + 1}_force"] = self.magnet_force[j]
            cols[f"magnet{j + 1}_guideway_input"] = self.guideway_input[j]
            units[f"magnet{j + 1}_force"] = "N"
            units[f"magnet{j + 1}_guideway_input"] = "m"
        df = pd.DataFrame(cols, index=pd.Index(self.time, name="time"))
        df.attrs["units"] = {"time": "s", **units}
        return df

    def __repr__(self) -> str:
        st = self.statistics
        cars = ", ".join(f"car {i + 1}: rms {st['rms'][i]:.3g} m/s^2, a_w {st['a_w'][i]:.3g}"
                         f" m/s^2, Wz {st['sperling_wz'][i]:.3g}, N_MV {st['n_mv'][i]:.3g}"
                         for i in range(self.n_cars))
        return (f"RoughResult({self.case.name or 'case'} at {self.speed:g} m/s, "
                f"{self.spectrum or 'measured profile'}, {self.units} units; {cars})")

    def plot(self, kind: str = "acceleration_psd", ax=None, **kw: Any):
        """Draw with :mod:`maglevsim.plotting.rough` (``"profile"``, ``"profile_psd"``,
        ``"acceleration_psd"``, ``"history"``)."""
        from ..plotting import rough as pr

        return pr.plot(self, kind, ax=ax, **kw)


# ---------------------------------------------------------------------------------- cost
def check_cost(case: Case, step, speed: float, n_units: int, every: int, profile_points: int,
               *, length_name: str = "length") -> int:
    """Refuse a run whose steps or memory exceed ``solver.max_steps`` / ``max_memory``; else
    return the memory estimate, bytes.

    Steps: ``n_units x steps_per_unit``. Memory: the recycled history buffer and set-up of
    :func:`maglevsim.solver.budget.estimate`, the kept vehicle histories of the whole run
    (``(3 n_dof + 2 n_magnets)`` floats per recorded sample, and the Result's copy) and the
    profile: 24 floats per point (generation: the FFT of up to 2 n points, its complex
    lines, normal draws, r and r'; then x, r, r' in the kernel's input and the result).

    Raises
    ------
    BudgetExceeded
        Naming ``length`` / ``units`` (the steps, or the recorded histories: with the
        alternative ``sample_rate``), or ``dx`` (the profile).
    """
    st = case.solver
    n = int(step.steps_per_unit)
    total = n * int(n_units)
    if total > st.max_steps:
        raise BudgetExceeded(
            length_name, f"{n_units} units",
            f"a run within max_steps = {st.max_steps:.3g}: {n_units} units x {n} steps per "
            f"unit (dt = {step.dt:.3g} s) = {total:.3g} steps; shorten the run or raise "
            "solver.max_steps")
    veh = case.vehicle
    width = 3 * veh.n_dof + 2 * veh.n_magnets_total
    kept = -(-total // every)
    est = budget.estimate(case, step, speed)
    hist = 2 * 8 * kept * width
    prof = 24 * 8 * int(profile_points)
    fixed = est.parts["history buffer"] + est.parts["shape table"]
    if fixed + hist + prof > st.max_memory:
        if prof > hist:
            raise BudgetExceeded(
                "dx", f"{profile_points} profile points",
                f"a profile within max_memory = {st.max_memory / 1e9:.3g} GB: it needs "
                f"{prof / 1e9:.3g} GB; raise dx or shorten the run")
        raise BudgetExceeded(
            length_name, f"{n_units} units",
            f"a run within max_memory = {st.max_memory / 1e9:.3g} GB: its histories "
            f"({kept} samples x {width} values) need {hist / 1e9:.3g} GB; shorten the run, "
            "lower irregularity.sample_rate or raise solver.max_memory")
    return int(fixed + hist + prof)


# ---------------------------------------------------------------------------------- run
def simulate_rough(case: Case, speed: float | None = None, *, speed_ratio: float | None = None,
                   coupling: str = "coupled", dt: float | None = None,
                   profile: tuple[np.ndarray, np.ndarray] | None = None,
                   progress: Callable[[int, int, float], None] | None = None) -> RoughResult:
    """Run ``case`` over its rough guideway (``case.irregularity``) at one speed.

    Parameters
    ----------
    case : Case
        With ``irregularity`` set.
    speed, speed_ratio : float, optional
        m/s, or v / v_c (exactly one).
    coupling : {"coupled", "uncoupled", "staggered", "iterated"}
    dt : float, optional
        Step, s (as :func:`maglevsim.simulate`).
    profile : (ndarray, ndarray), optional
        ``(x, r)`` (m) equally spaced, used instead of the irregularity's source (the run's
        extent, settling and rigidity still from ``case.irregularity``); must cover
        ``[-D, K L_u]`` (D: front-to-rear magnet distance).
    progress : callable, optional
        ``progress(units_done, units, 0.0)`` after each unit.

    Returns
    -------
    RoughResult

    Raises
    ------
    ParameterError
        No irregularity; bad input of the irregularity (a band the run cannot resolve, a
        measured profile shorter than the run, a settling length longer than the run); a run
        over budget (:func:`check_cost`), before anything is integrated.
    """
    from ..solver import System, choose_step, get_scheme, slots_needed
    from ..solver.model import no_extensions, profile_input
    from ..solver.passage import run_units

    check_case(case)
    irr = case.irregularity
    if not isinstance(irr, Irregularity):
        raise ParameterError("irregularity", None, "an [irregularity] table (a "
                             "maglevsim.model.irregularity.Irregularity) for a rough run; "
                             "maglevsim.simulate runs the smooth guideway")
    v = resolve_speed(case, speed, speed_ratio)
    scheme = get_scheme(coupling)
    check_callable("progress", progress, "a function progress(units_done, units, 0.0), or None")
    if dt is not None:
        check_positive("dt", dt)
    run_case = rigid_case(case) if irr.rigid_guideway else case
    veh, gw = run_case.vehicle, run_case.guideway
    K, settle = run_length(irr, veh, gw, v)
    length_name = "units" if irr.units is not None else "length"
    Lu = gw.unit_length
    D = float(veh.length_loaded)
    x_start, x_end = -D, K * Lu
    budget.check_setup(run_case)
    system = System(veh, gw, slots_needed(veh, gw))
    settings = run_case.solver
    step_dt = dt if dt is not None else settings.dt
    step = choose_step(system, v, dt=step_dt, convective=settings.convective,
                       coupled=scheme.guideway_sees_vehicle and not irr.rigid_guideway)
    every = record_every(irr, step.dt, settings.record_every)
    lag = budget.lag_warning(run_case, step, scheme)
    if lag is not None:  # a one-pass partitioned scheme near its limit, as simulate() warns
        warnings.warn(lag, LagWarning, stacklevel=2)
    if profile is None:
        # steps, histories and the profile's points, before the profile is made
        step_x = _step_of(irr, veh, v)
        if step_x > 0:
            check_cost(run_case, step, v, K, every, int((x_end - x_start) / step_x) + 3,
                       length_name=length_name)
        px, pr, slope, info = profile_of(irr, veh, v, x_start, x_end)
    else:
        px, pr = (np.ascontiguousarray(a, dtype=float) for a in profile)
        slope = None
        if px.ndim != 1 or px.size < 2 or px[0] > x_start or px[-1] < x_end:
            raise ParameterError("profile", f"x in [{px.min():g}, {px.max():g}] m",
                                 f"a profile covering the run, [{x_start:g}, {x_end:g}] m")
        info = {"spectrum": "given", "band": (np.nan, np.nan),
                "dx": float((px[-1] - px[0]) / (px.size - 1)), "seed": -1,
                "master_seed": -1, "sample": -1}
    check_cost(run_case, step, v, K, every, px.size, length_name=length_name)
    try:
        gin = profile_input(px, pr)
    except ValueError as exc:
        raise ParameterError("profile_file" if irr.profile_file else "profile",
                             "unequally spaced x", "a profile sampled at equal steps "
                             f"({exc})") from None
    if slope is not None:  # the profile's own (exact) slope instead of central differences
        gin = gin._replace(dr=np.ascontiguousarray(slope, dtype=float))
    ext = no_extensions(veh.n_magnets_total, gw.n_modes, input=gin)
    obs = gw.observation_points
    raw = run_units(system, v, scheme, step, settings, K, obs, extensions=ext,
                    record_every=every, rigid=irr.rigid_guideway, progress=progress)
    n = raw.y.shape[0]
    time = np.arange(n) * (every * step.dt)
    acc = raw.ydd.T
    res = RoughResult(
        case=case, speed=v, coupling=coupling, time=time, dof_labels=tuple(veh.dof_labels),
        displacement=raw.y.T, velocity=raw.yd.T, acceleration=acc,
        magnet_force=raw.force.T, guideway_input=raw.u.T, profile_x=px, profile_r=pr,
        spectrum=str(info["spectrum"]), band=np.asarray(info["band"], dtype=float),
        dx=float(info["dx"]), seed=int(info["seed"]), master_seed=int(info["master_seed"]),
        sample=int(info["sample"]), settle=float(settle), units=K, dt=float(step.dt),
        record_every=every, steps=raw.steps, rhs_evals=raw.rhs_evals,
        max_deflection=(raw.unit_peaks.max(axis=0) if raw.unit_peaks.size
                        else np.zeros(obs.size)),
        obs_xi=np.asarray(obs, dtype=float), rigid_guideway=bool(irr.rigid_guideway),
        profile_metadata=json.dumps(info.get("metadata", {"source": "given"})))
    for arr in (acc, raw.y, raw.force):
        if not np.all(np.isfinite(arr)):  # pragma: no cover - guarded in the driver
            raise RuntimeError("non-finite values in a rough result")
    res.statistics = ride_statistics(time, res.car_acceleration, settle / v)
    return res
