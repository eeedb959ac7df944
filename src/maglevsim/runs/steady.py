"""The front door: :func:`simulate` one case at one speed to the steady state."""

from __future__ import annotations

import warnings
from collections.abc import Callable

import numpy as np

from ..errors import ParameterError, check_callable, check_instance, check_positive
from ..model import plausibility
from ..model.case import Case
from ..model.params import PLAUSIBLE, check_plausible
from ..solver import System, budget, choose_step, get_scheme, run_steady, slots_needed
from .result import Result, SolverInfo, run_message

__all__ = ["simulate", "resolve_speed", "check_case", "LagWarning"]


class LagWarning(UserWarning):
    """A one-pass partitioned scheme is used where its one-step lag is not small
    (:func:`maglevsim.solver.budget.lag_warning`)."""


def check_case(case: object) -> Case:
    """``case`` if it is a :class:`Case`, else a :class:`ParameterError` naming ``case``."""
    hint = (" (a preset by name: maglevsim.model.presets.get(" + repr(case) + "))"
            if isinstance(case, str) else "")
    return check_instance("case", case, Case, "a maglevsim.Case" + hint)  # type: ignore


def resolve_speed(case: Case, speed: float | None, speed_ratio: float | None) -> float:
    """Speed in m/s from exactly one of ``speed`` (m/s) and ``speed_ratio`` (v / v_c).

    ``speed`` may be a :class:`maglevsim.model.viaduct.SpeedProfile` that does not vary (its
    speed); a varying one is refused: the steady state is undefined when the speed varies.
    """
    from ..model.viaduct import SpeedProfile  # numpy only

    if isinstance(speed, SpeedProfile):
        if speed.varies:
            raise ParameterError(
                "speed", f"<SpeedProfile {speed.kind}>",
                "a constant speed: the steady state over identical units is undefined when "
                "the speed varies; run a single passage instead (maglevsim.simulate_passage, "
                "or 'maglevsim run CASE.toml --passage')")
        speed = float(speed.speed if speed.speed is not None else speed.v[0])  # type: ignore[index]
    if (speed is None) == (speed_ratio is None):
        raise ParameterError("speed", speed, "exactly one of speed (m/s) or speed_ratio (v/v_c)")
    if speed is not None:
        return check_plausible("speed", check_positive("speed", speed))
    v = check_positive("speed_ratio", speed_ratio) * case.guideway.critical_speed
    try:
        return check_plausible("speed", v)
    except ParameterError:
        rng = PLAUSIBLE["speed"]
        raise ParameterError(
            "speed_ratio", speed_ratio,
            f"a ratio giving a plausible speed: {speed_ratio:g} x v_c = {v:.4g} m/s is outside "
            f"[{rng.lo:g}, {rng.hi:g}] m/s ({rng.reason}); v_c = "
            f"{case.guideway.critical_speed:.4g} m/s") from None


def _joined(records: list, name: str) -> np.ndarray:
    """The field ``name`` of the kept unit periods, joined along time, time last (a transposed
    view, as ``np.concatenate(...).T``); each record's array is dropped once copied, so the
    peak is the records plus one unit period, not twice the records."""
    first = getattr(records[0], name)
    out = np.empty((sum(getattr(r, name).shape[0] for r in records), first.shape[1]))
    del first
    k = 0
    for r in records:
        part = getattr(r, name)
        out[k:k + part.shape[0]] = part
        k += part.shape[0]
        setattr(r, name, None)
        del part
    return out.T


def simulate(case: Case, speed: float | None = None, *, speed_ratio: float | None = None,
             coupling: str = "coupled", dt: float | None = None,
             progress: Callable[[int, int, float], None] | None = None,
             stability: bool | str = False) -> Result:
    """Run ``case`` at one speed to the steady state.

    Parameters
    ----------
    case : Case
    speed : float, optional
        Vehicle speed v, m/s.
    speed_ratio : float, optional
        v / v_c instead of ``speed``.
    coupling : {"coupled", "uncoupled", "staggered", "iterated"}
    dt : float, optional
        Step, s (overrides ``case.solver.dt``); shortened to fit a whole number of steps per
        unit; refused beyond RK4's stability limit.
    progress : callable, optional
        Called after each unit as ``progress(units_done, max_units, change)``.
    stability : {False, True, "auto"}
        Also compute the stability of the periodic steady state (:attr:`Result.stability`:
        the spectral radius of the unit-to-unit map, :mod:`maglevsim.stability.periodic`) when
        the steady state was found: ``True`` always, ``"auto"`` unless its estimated cost
        exceeds :data:`~maglevsim.stability.periodic.AUTO_MAX_UNIT_PERIODS` unit periods,
        ``False`` (default: ``simulate`` is the inner loop of sweeps, studies and the
        reproduction, whose cost must not change) not; the field then says "not computed"
        and why. ``maglevsim run`` computes it unless ``--no-stability``.

    Returns
    -------
    Result
        The passage of one unit in steady state (or the last one, with ``steady_state=False``).

    Raises
    ------
    ParameterError
        For an argument of the wrong type or out of range, before anything runs.

    Examples
    --------
    >>> import maglevsim as ms
    >>> case = ms.presets.cai_chen(n_modes=3)
    >>> res = ms.simulate(case, speed_ratio=0.3, coupling="uncoupled")
    >>> round(res.deflection_ratio[0.5], 2)
    1.37
    """
    check_case(case)
    if case.irregularity is not None:  # never a rough case run as a smooth one, silently
        raise ParameterError("irregularity", case.irregularity.source,
                             "None for simulate() (the periodic steady state of a smooth "
                             "guideway): a rough guideway runs with "
                             "maglevsim.runs.rough.simulate_rough (or maglevsim.batch.montecarlo)")
    if getattr(case, "ems", None) is not None:  # nor EMS magnets run as the passive primary
        raise ParameterError("ems", "an EmsSuspension", "None for simulate() (the steady "
                             "state of the passive model): EMS magnets run with "
                             "maglevsim.runs.ems.transit (at speed) or hover (at rest)")
    v = resolve_speed(case, speed, speed_ratio)
    scheme = get_scheme(coupling)
    check_callable("progress", progress, "a function progress(units_done, max_units, change), "
                   "or None")
    from ..stability.periodic import check_mode, not_computed, periodic_stability

    check_mode(stability)
    settings = case.solver
    if dt is not None:
        check_positive("dt", dt)
    step_dt = dt if dt is not None else settings.dt
    budget.check_setup(case)  # before any matrix is built
    system = System(case.vehicle, case.guideway, slots_needed(case.vehicle, case.guideway))
    step = choose_step(system, v, dt=step_dt, convective=settings.convective,
                       coupled=scheme.guideway_sees_vehicle)
    # steps and memory against the budgets, before anything is integrated or recorded
    budget.check_run(case, step, v, dt_given=step_dt is not None,
                     speed_name="speed" if speed is not None else "speed_ratio")
    lag = budget.lag_warning(case, step, scheme)
    if lag is not None:
        warnings.warn(lag, LagWarning, stacklevel=2)
    gw = case.guideway
    obs = gw.observation_points
    plausibility.warn_implausible(case.vehicle, stacklevel=3)  # a run that goes ahead
    raw = run_steady(system, v, scheme, step, settings, obs, progress=progress)
    every = raw.record_every
    ch = raw.chunks
    n = sum(c.y.shape[0] for c in ch if c.y is not None)  # steps kept (all set here)
    n_run = len(ch) * step.steps_per_unit  # steps of the kept unit periods
    if every == 1:
        time = raw.t0 + np.arange(n) * step.dt
    else:
        time = raw.t0 + (raw.first_offset + np.arange(n) * every) * step.dt
    y, yd, ydd, force, u = (_joined(ch, name) for name in ("y", "yd", "ydd", "force", "u"))
    q_pass = raw.unit_q.T
    t_rel = raw.t0 + n_run * step.dt
    n_decay = raw.unit_modal_decay.shape[1]
    if every == 1:
        decay_time = t_rel + np.arange(n_decay) * step.dt
    else:
        d0 = (-(raw.units_simulated * step.steps_per_unit)) % every
        decay_time = t_rel + (d0 + np.arange(n_decay) * every) * step.dt
    unit_time = np.concatenate([time[time.size - q_pass.shape[1]:], decay_time])
    unit_modal = np.concatenate([q_pass, raw.unit_modal_decay], axis=1)
    y_m = gw.static_midspan_deflection(case.vehicle.weight)
    peak = raw.unit_peaks[-1]
    for arr in (y, yd, ydd, force, u, unit_modal, peak):
        if not np.all(np.isfinite(arr)):  # pragma: no cover - guarded in the driver
            raise RuntimeError("non-finite values in a result")
    solver = SolverInfo(
        dt=step.dt, dt_criterion=step.criterion, steps_per_unit=step.steps_per_unit,
        dt_aligned=bool(step.aligned), stability_limit=float(step.stability_limit),
        n_slots=int(system.n_slots), units_simulated=raw.units_simulated,
        steady_state=raw.converged,
        message=run_message(raw.converged, raw.units_simulated, raw.change_history,
                            settings.steady_tol, settings.max_units),
        extrapolations=raw.extrapolations, rhs_evals=raw.rhs_evals, steps=raw.steps,
        passes_total=raw.passes_total, passes_max=raw.passes_max,
        change_history=raw.change_history)
    if raw.converged:
        stab = periodic_stability(case, v, coupling, mode=stability, dt=dt,
                                  units_run=raw.units_simulated)
    else:
        stab = not_computed("the steady state was not found (no periodic state to assess)")
    return Result(
        case=case, speed=v, coupling=coupling, time=time,
        dof_labels=tuple(case.vehicle.dof_labels), displacement=y, velocity=yd,
        acceleration=ydd, magnet_force=force, guideway_input=u, unit_time=unit_time,
        unit_modal=unit_modal, obs_xi=obs, max_deflection=peak, unit_peaks=raw.unit_peaks,
        static_deflection=y_m, solver=solver, stability=stab)
