"""A single passage over a viaduct as built, at a constant or varying speed (issue 11).

:func:`simulate_passage` is the front door: the case's vehicle crosses a
:class:`~maglevsim.model.viaduct.Viaduct` once, starting in static equilibrium on the rigid approach
and leaving over the rigid exit, along a :class:`~maglevsim.model.viaduct.SpeedProfile`. The driver
is :func:`maglevsim.solver.single_pass.run_passage`; every unit's response includes its exact
free vibration after the train has left it (:mod:`maglevsim.solver.decay`).

The steady state of :func:`maglevsim.simulate` is defined for a constant speed over identical
units only; a varying speed is refused there (use this function), and a viaduct of identical
units at a constant speed tends to it unit by unit (``tests/test_passage.py``).

The step is chosen at the highest speed of the profile (:func:`maglevsim.solver.choose_step`
for each distinct unit, the smallest), then shortened per piece of constant acceleration.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import BudgetExceeded, ParameterError, check_instance, check_positive
from ..model.case import Case
from ..model.guideway import Guideway
from ..model.params import check_plausible
from ..model.viaduct import SpeedProfile, Viaduct

__all__ = ["simulate_passage", "PassageResult", "UnitResponse", "passage_end", "passage_plan",
           "passage_budget",
           "PassagePlan"]


@dataclass(frozen=True)
class UnitResponse:
    """One unit's response over the passage.

    Attributes
    ----------
    index : int
        The unit's place in the viaduct (0: the first crossed).
    start : float
        Its first support, m.
    guideway : Guideway
        Its data (span type, span, EI, m, modes, damping).
    unit_time : ndarray, (n_u,)
        Times of ``unit_modal``, s: from the front magnet's entry to the end of the free
        vibration's search (the layout of :attr:`maglevsim.Result.unit_time`).
    unit_modal : ndarray, (n_modes, n_u)
        Modal coordinates, m (as :attr:`maglevsim.Result.unit_modal`).
    unit_modal_velocity : ndarray, (n_modes, n_u)
        Their time derivatives, m/s.
    obs_xi : ndarray, (n_obs,)
        Observation points, span lengths (midspans by default).
    max_deflection : ndarray, (n_obs,)
        Peak |w| at each observation point, m (loaded phase and free vibration).
    peak_time : ndarray, (n_obs,)
        When each peak occurs, s.
    released_at : float
        When the rear magnet had left the unit, s (free vibration after it).
    static_deflection : float
        ``y_m = W L^3 / (48 EI)`` of this unit's span for the whole vehicle's weight, m.
    """

    index: int
    start: float
    guideway: Guideway
    unit_time: np.ndarray
    unit_modal: np.ndarray
    unit_modal_velocity: np.ndarray
    obs_xi: np.ndarray
    max_deflection: np.ndarray
    peak_time: np.ndarray
    released_at: float
    static_deflection: float

    def deflection(self, xi) -> np.ndarray:
        """Deflection at ``xi = x / L`` over :attr:`unit_time`, m, (n_x, n_u)."""
        g = self.guideway
        return g.deflection(self.unit_modal, np.atleast_1d(xi) * g.span_length)

    @property
    def deflection_ratio(self) -> dict[float, float]:
        """Peak |w| / y_m at each observation point."""
        return {float(x): float(p / self.static_deflection)
                for x, p in zip(self.obs_xi, self.max_deflection, strict=True)}


@dataclass(frozen=True)
class PassageResult:
    """A single passage: the vehicle's histories and each unit's response (arrays time last).

    ``time`` (n,), ``position`` / ``speed`` / ``accel`` (n,): the front magnet (m, m/s,
    m/s^2); ``displacement`` / ``velocity`` / ``acceleration`` (n_dof, n), ``magnet_force``
    (N, on the guideway, upward positive) and ``guideway_input`` (m) (n_magnets, n), all at
    the start of each step, as in :class:`maglevsim.Result`; ``dt`` (n,) the step taken from
    each sample; ``units``: one :class:`UnitResponse` per unit.
    """

    case: Case
    viaduct: Viaduct
    profile: SpeedProfile
    coupling: str
    time: np.ndarray
    position: np.ndarray
    speed: np.ndarray
    accel: np.ndarray
    dof_labels: tuple
    displacement: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    magnet_force: np.ndarray
    guideway_input: np.ndarray
    dt: np.ndarray
    units: tuple
    n_slots: int
    steps: int
    rhs_evals: int

    def car_acceleration(self) -> np.ndarray:
        """Car-body vertical accelerations, m/s^2, (n_cars, n)."""
        rows = [i for i, lab in enumerate(self.dof_labels) if lab.startswith("car")]
        return self.acceleration[rows]

    def peaks(self) -> list[dict]:
        """One row per unit: index, start (m), span type and length, the peak |w| (m), its
        ratio to the unit's y_m and its time (s) at each observation point."""
        rows = []
        for r in self.units:
            for xi, p, t in zip(r.obs_xi, r.max_deflection, r.peak_time, strict=True):
                rows.append({"unit": r.index, "start": r.start,
                             "span_type": r.guideway.span_type,
                             "span_length": r.guideway.span_length, "xi": float(xi),
                             "max_deflection": float(p),
                             "max_deflection_ratio": float(p / r.static_deflection),
                             "peak_time": float(t)})
        return rows

    def summary(self) -> dict:
        """The passage in a few numbers (SI); ``max_car_acceleration`` is None for a vehicle
        without a car body (a moving mass)."""
        best = max(self.peaks(), key=lambda row: row["max_deflection"])
        acc = self.car_acceleration()
        return {"units": len(self.units), "viaduct_length": self.viaduct.length,
                "duration": float(self.time[-1] + self.dt[-1]),
                "speed_min": float(self.speed.min()), "speed_max": float(self.speed.max()),
                "max_deflection": best["max_deflection"], "max_deflection_unit": best["unit"],
                "max_deflection_xi": best["xi"], "max_deflection_time": best["peak_time"],
                # None (JSON null) for a vehicle without a car body (a moving mass)
                "max_car_acceleration": float(np.abs(acc).max()) if acc.size else None,
                "steps": self.steps, "n_slots": self.n_slots, "coupling": self.coupling}


def unit_responses(raw, viaduct: Viaduct, obs, weight: float) -> tuple:
    """Each unit's :class:`UnitResponse` from the driver's records (``raw``:
    :class:`maglevsim.solver.single_pass.PassageRecord`): its modal history, the peak |w| at
    its observation points ``obs`` (span lengths) and their times, and y_m of ``weight`` (N)."""
    bounds = viaduct.bounds
    units = []
    for rec, g, xi in zip(raw.units, viaduct.units, obs, strict=True):
        w = g.deflection(rec.q, xi * g.span_length)  # (n_obs, n_u)
        k = np.abs(w).argmax(axis=1)
        units.append(UnitResponse(
            index=rec.index, start=float(bounds[rec.index]), guideway=g,
            unit_time=rec.time, unit_modal=rec.q, unit_modal_velocity=rec.qd,
            obs_xi=np.asarray(xi, float),
            max_deflection=np.abs(w)[np.arange(w.shape[0]), k], peak_time=rec.time[k],
            released_at=rec.released_at,
            static_deflection=g.static_midspan_deflection(weight)))
    return tuple(units)


def passage_end(vehicle, viaduct: Viaduct) -> tuple[float, float]:
    """``(x_start, x_end)`` of the front magnet, m: the start of the approach, and the end of
    the exit or, if later, where the rear magnet leaves the last unit."""
    b = viaduct.bounds
    return (float(b[0] - viaduct.approach),
            float(b[-1] + max(viaduct.exit, vehicle.length_loaded)))


def _profile(speed, profile) -> SpeedProfile:
    if (speed is None) == (profile is None):
        raise ParameterError("speed", speed, "exactly one of speed (m/s) or profile (a "
                             "SpeedProfile)")
    if profile is None:
        return SpeedProfile.constant(check_plausible("speed", check_positive("speed", speed)))
    check_instance("profile", profile, SpeedProfile, "a maglevsim.model.viaduct.SpeedProfile")
    return profile


def simulate_passage(case: Case, viaduct: Viaduct, speed: float | None = None, *,
                     profile: SpeedProfile | None = None, coupling: str = "coupled",
                     dt: float | None = None, progress=None) -> PassageResult:
    """One passage of ``case.vehicle`` over ``viaduct`` (``case.guideway`` is not used).

    Parameters
    ----------
    case : Case
        The vehicle and the solver settings (``dt``, ``convective``, ``start``, ``iter_tol``,
        ``max_iter``, ``kernel``, ``max_steps``).
    viaduct : Viaduct
    speed : float, optional
        A constant speed, m/s (or give ``profile``).
    profile : SpeedProfile, optional
    coupling : {"coupled", "uncoupled", "staggered", "iterated"}
    dt : float, optional
        Largest step, s (overrides ``case.solver.dt``); refused beyond RK4's stability limit
        for any unit at the highest speed.
    progress : callable, optional
        ``progress(done, total)``: the passage's time integrated and in all, ms (integers),
        after each kernel call.

    Returns
    -------
    PassageResult

    Examples
    --------
    >>> import maglevsim as ms
    >>> from maglevsim.model.viaduct import Viaduct
    >>> case = ms.presets.cai_chen(n_modes=2)
    >>> res = simulate_passage(case, Viaduct.series(case.guideway, 2), speed=50.0)
    >>> [round(r.deflection_ratio[0.5], 2) for r in res.units]
    [1.04, 1.04]
    """
    from ..errors import check_callable
    from ..solver.single_pass import run_passage

    check_callable("progress", progress, "a function progress(done, total), or None")
    plan = passage_plan(case, viaduct, speed, profile=profile, coupling=coupling, dt=dt)
    prof, scheme, segments, dt_max = plan.profile, plan.scheme, plan.segments, plan.dt
    settings, veh = case.solver, case.vehicle
    obs = [g.observation_points for g in viaduct.units]
    raw = run_passage(veh, viaduct, segments, scheme, dt_max, obs, start=settings.start,
                      convective=settings.convective, iter_tol=settings.iter_tol,
                      max_iter=settings.max_iter, kernel=settings.kernel,
                      support_record=settings.support_record, progress=progress)
    units = unit_responses(raw, viaduct, obs, veh.weight)
    return PassageResult(
        case=case, viaduct=viaduct, profile=prof, coupling=scheme.name, time=raw.time,
        position=raw.position, speed=raw.speed, accel=raw.accel,
        dof_labels=tuple(veh.dof_labels), displacement=raw.y.T, velocity=raw.yd.T,
        acceleration=raw.ydd.T, magnet_force=raw.force.T, guideway_input=raw.u.T, dt=raw.dt,
        units=units, n_slots=raw.n_slots, steps=raw.steps, rhs_evals=raw.rhs_evals)


@dataclass(frozen=True)
class PassagePlan:
    """What a passage will cost, known before it runs (:func:`passage_plan`).

    Attributes
    ----------
    profile : SpeedProfile
    scheme : Scheme
    segments : list of Segment
        The pieces of constant acceleration.
    dt : float
        The largest step, s.
    steps : int
        The steps the passage takes (a bound: the pieces' steps and the short steps at
        supports).
    memory : float
        Bytes of the kept histories (a bound, not an estimate).
    """

    profile: SpeedProfile
    scheme: Any
    segments: list
    dt: float
    steps: int
    memory: float


def passage_plan(case: Case, viaduct: Viaduct, speed: float | None = None, *,
                 profile: SpeedProfile | None = None, coupling: str = "coupled",
                 dt: float | None = None) -> PassagePlan:
    """Check the arguments of :func:`simulate_passage` and cost the passage (its steps and
    the memory of its histories) against ``case.solver.max_steps`` / ``max_memory``,
    before anything runs; the arguments as :func:`simulate_passage`'s.

    Raises
    ------
    ParameterError
        For a bad argument; :class:`~maglevsim.errors.BudgetExceeded` (naming ``max_steps``
        or ``max_memory``) for a passage beyond its budget.
    """
    from ..solver import System, choose_step, get_scheme, slots_needed
    from .steady import check_case

    check_case(case)
    check_instance("viaduct", viaduct, Viaduct, "a maglevsim.model.viaduct.Viaduct")
    prof = _profile(speed, profile)
    scheme = get_scheme(coupling)
    settings = case.solver
    if settings.record_every != 1:  # not silently ignored
        raise ParameterError("record_every", settings.record_every, "1 for a single passage "
                             "(not yet: a passage keeps every step; its memory is bounded "
                             "by max_memory)")
    if dt is not None:
        check_positive("dt", dt)
    step_dt = dt if dt is not None else settings.dt
    veh = case.vehicle
    x_start, x_end = passage_end(veh, viaduct)
    segments = prof.segments(x_start, x_end)
    v_max = prof.max_speed(x_start, x_end)
    check_plausible("speed", v_max, "profile" if profile is not None else "speed")
    dt_max = math.inf
    for g in dict.fromkeys(viaduct.units):  # each distinct unit once
        system = System(veh, g, slots_needed(veh, g))
        dt_max = min(dt_max, choose_step(system, v_max, dt=step_dt, align=False,
                                         convective=settings.convective,
                                         coupled=scheme.guideway_sees_vehicle).dt)
    n_steps, need = passage_budget(veh, viaduct, segments, dt_max, settings)
    return PassagePlan(prof, scheme, segments, dt_max, n_steps, need)


def passage_budget(vehicle, viaduct: Viaduct, segments, dt_max: float,
                   settings) -> tuple[int, float]:
    """``(steps, bytes)`` of a passage, refused beyond ``settings.max_steps`` /
    ``max_memory`` (:class:`BudgetExceeded`). The steps: each piece of the profile in steps
    of at most ``dt_max`` plus the short steps ending on supports; the memory: the kept
    histories (vehicle, and q, q' of at most n_slots loaded units per step), twice (the
    pieces and their concatenation): a bound, not an estimate. ``vehicle``: a Vehicle or a
    rigid-contact vehicle (``n_dof``, ``n_magnets_total``, what ``passage_slots`` reads)."""
    from ..solver.single_pass import passage_slots

    nmag = vehicle.n_magnets_total
    n_steps = sum(max(1, math.ceil(s.duration / dt_max - 1e-9)) for s in segments)
    n_steps += (viaduct.n_units + 1) * nmag  # the short steps at supports
    if n_steps > settings.max_steps:
        raise BudgetExceeded("max_steps", settings.max_steps,
                             f"an integer >= {n_steps} (the passage takes {n_steps} steps of "
                             f"<= {dt_max:.3g} s), or a shorter passage or larger dt")
    nm = max(g.n_modes for g in viaduct.units)
    per_step = 3 * vehicle.n_dof + 2 * nmag + 5 + 2 * passage_slots(vehicle, viaduct) * nm
    need = 2.0 * 8.0 * n_steps * per_step
    if need > settings.max_memory:
        raise BudgetExceeded("max_memory", settings.max_memory,
                             f"a budget >= {need:.3g} bytes (the passage keeps {n_steps} steps "
                             f"of histories), or a shorter passage or larger dt")
    return n_steps, need
