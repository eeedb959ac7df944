"""Drivers of EMS runs: :func:`hover` at standstill and :func:`transit` at speed.

Both step the scalar RK4 core (``solver/rk4.py``; the vector kernel runs the passive model
only) with the EMS extension points (``solver/hooks.py``, kind 2) from the exact static
equilibrium (:func:`maglevsim.solver.ems.static_state`), in chunks; after each chunk the
recorded gaps are checked against ``gap_min`` / ``gap_max``, and the run ends at the first step
beyond either (status ``"contact"`` / ``"loss_of_levitation"``, with its time and magnet; the
histories end at that step, so a result never holds a NaN). A coil's current demand reaching
its limit (0 or ``current_max``) or its voltage reaching ``voltage_max`` ends the run the same
way (status ``"current_limit"`` / ``"voltage_limit"``, at the first step that starts with the
coil on its limit); with ``stop_at_limits=False`` the run
goes on with the limited (anti-windup) controller and the first time and magnet at each
limit are recorded. The coupling is monolithic (``"coupled"``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError, check_instance, check_int, check_positive, check_range
from ..model.case import Case
from ..model.params import Param, check_fields
from ..solver import ems as control
from .ems_result import EmsResult

__all__ = ["hover", "transit", "EmsRun", "RUN"]

#: the fields of :class:`EmsRun` (the ``[ems]`` case-file table's own keys)
RUN: dict[str, Param] = {p.name: p for p in (
    Param("hover", "bool", "hover at standstill instead of running at speed"),
    Param("x_front", "float", "front magnet's position when hovering (default: the rear "
          "magnet at the first span's middle)", "m", optional=True),
    Param("duration", "float", "hover duration", "s", lo=0.0, lo_open=True),
    Param("gap_error", "float", "initial gap error of every magnet", "m"),
    Param("n_units", "int", "units the front magnet crosses at speed", lo=1),
    Param("stop_at_limits", "bool", "end the run when a coil reaches its current or voltage "
          "limit (false: go on, limited)"),
)}


@dataclass(frozen=True)
class EmsRun:
    """What ``maglevsim run`` does with an EMS case (the ``[ems]`` table's own keys).

    Parameters
    ----------
    hover : bool
        Hover at standstill (:func:`hover`) instead of a transit at speed (:func:`transit`).
    x_front : float, optional
        The front magnet's position when hovering, m (default: the rear magnet at the first
        unit's midspan, ``length_loaded + L / 2``).
    duration : float
        Hover duration, s.
    gap_error : float
        Initial gap error of every magnet, m.
    n_units : int
        Units the front magnet crosses at speed.
    stop_at_limits : bool
        End the run when a coil reaches its current or voltage limit (default); false: go on
        with the limited controller.
    """

    hover: bool = False
    x_front: float | None = None
    duration: float = 2.0
    gap_error: float = 0.0
    n_units: int = 3
    stop_at_limits: bool = True

    def __post_init__(self) -> None:
        check_fields(self, RUN)

    def position(self, case: Case) -> float:
        """The hover position (m): :attr:`x_front`, or the rear magnet at midspan."""
        if self.x_front is not None:
            return float(self.x_front)
        return case.vehicle.length_loaded + 0.5 * case.guideway.span_length


def _check(case: object) -> Case:
    checked: Case = check_instance("case", case, Case, "a maglevsim.Case")  # type: ignore
    if checked.ems is None:
        raise ParameterError("case.ems", None, "an EmsSuspension: an EMS run needs EMS "
                             "magnets (Case(..., ems=EmsSuspension(magnet, controller)))")
    return checked


def hover(case: Case, x_front: float, duration: float, *, dt: float | None = None,
          gap_error: float = 0.0, guideway_input=None, record_every: int = 1,
          chunk_steps: int = 4000, stop_at_limits: bool = True) -> EmsResult:
    """Hover at standstill: v = 0 with the front magnet at ``x_front`` for ``duration``.

    Parameters
    ----------
    case : Case
        With ``case.ems`` set.
    x_front : float
        The front magnet's position (m) on the series of units (``x = 0`` at the start of
        the first); magnets at ``x < 0`` hang under the rigid approach (u = 0).
    duration : float
        s.
    dt : float, optional
        RK4 step, s (default :func:`maglevsim.solver.ems.default_step`; ``case.solver.dt``
        if set).
    gap_error : float
        Initial gap error, m: every magnet starts this much below its equilibrium (the gap
        is ``delta0 + gap_error``); the rest of the state is the static equilibrium.
    guideway_input : maglevsim.solver.model.GuidewayInput, optional
        r(x) (extension point 3), e.g. from ``solver.model.profile_input``.
    record_every : int
        Keep every k-th step.
    chunk_steps : int
        Steps per kernel call (events are checked after each).
    stop_at_limits : bool
        End the run when a coil reaches its current or voltage limit (status
        ``"current_limit"`` / ``"voltage_limit"``); ``False``: go on with the limited
        controller (the first time and magnet at each limit are still recorded).

    Returns
    -------
    EmsResult

    Raises
    ------
    ParameterError
        For bad arguments, before anything runs.
    """
    case = _check(case)
    x0 = check_range("x_front", x_front)
    dur = check_positive("duration", duration)
    step = _step(case, dt)
    n = max(1, int(round(dur / step)))
    return _drive(case, x0, 0.0, n, step, gap_error, guideway_input, record_every,
                  check_int("chunk_steps", chunk_steps, 1), release=False,
                  stop_at_limits=_flag("stop_at_limits", stop_at_limits))


def transit(case: Case, speed: float, n_units: int = 3, *, dt: float | None = None,
            gap_error: float = 0.0, guideway_input=None, record_every: int = 1,
            stop_at_limits: bool = True, stability: bool | str = False) -> EmsResult:
    """The train at constant ``speed`` (m/s) from the rigid approach over ``n_units`` units.

    The front magnet starts at ``x = 0`` (all magnets on the rigid approach, in their exact
    static equilibrium) and runs until the front magnet has crossed ``n_units`` units; units
    the rear magnet has left are released (their slot restarts at rest) as in the passive
    driver. The step is shortened to a whole number of steps per unit. ``stability``
    (False, True or "auto", :func:`maglevsim.simulate`'s) adds the stability of the periodic
    steady state at ``speed`` (:attr:`EmsResult.stability`: the spectral radius of the EMS
    unit-to-unit map, :mod:`maglevsim.stability.periodic`; the run itself does not reach it:
    the map's fixed point is found by Newton's method); a rough guideway
    (``guideway_input``) has none. The other arguments are :func:`hover`'s.
    """
    from ..stability.periodic import check_mode, not_computed, periodic_stability

    case = _check(case)
    v = check_positive("speed", speed)
    nu = check_int("n_units", n_units, 1)
    check_mode(stability)
    step0 = _step(case, dt)
    per_unit = max(1, math.ceil(case.guideway.unit_length / (v * step0)))
    step = case.guideway.unit_length / (v * per_unit)
    res = _drive(case, 0.0, v, nu * per_unit, step, gap_error, guideway_input, record_every,
                 per_unit, release=True,
                 stop_at_limits=_flag("stop_at_limits", stop_at_limits))
    if guideway_input is not None:
        res.stability = not_computed("a rough guideway (guideway_input) has no periodic "
                                     "steady state")
    else:  # the map steps from the same step argument as the run (stability_map's dt)
        res.stability = periodic_stability(case, v, "coupled", mode=stability, dt=step0,
                                           units_run=nu)
    return res


def _flag(name: str, value: object) -> bool:
    if not isinstance(value, bool):
        raise ParameterError(name, value, "True or False")
    return value


def _step(case: Case, dt: float | None) -> float:
    if dt is not None:
        return check_positive("dt", dt)
    if case.solver.dt is not None:
        return float(case.solver.dt)
    return control.default_step(case)[0]


def _drive(case: Case, x_front: float, speed: float, n_total: int, dt: float,
           gap_error: float, guideway_input, record_every: int, chunk: int,
           release: bool, stop_at_limits: bool = True, rigid: bool = False) -> EmsResult:
    from ..solver import get_scheme, slots_needed
    from ..solver.model import (
        EMS_STATES,
        Motion,
        ShapeTable,
        State,
        build_model,
        ems_containers,
        new_history,
        no_extensions,
    )
    from ..solver.rk4 import advance

    gap_error = check_range("gap_error", gap_error)
    every = check_int("record_every", record_every, 1)
    veh, gw = case.vehicle, case.guideway
    mag = case.ems.magnet  # type: ignore[union-attr]
    ns = slots_needed(veh, gw)
    nv, nm, nmag = veh.n_dof, gw.n_modes, veh.n_magnets_total
    _check_budget(case, n_total, every, chunk, nv, ns * nm, nmag, speed)
    y, q, u0, params, e = control.static_state(case, x_front, ns)
    if guideway_input is not None:  # u includes r(x): delta_ref = delta0 - (w + r) + y_p
        params[:, 1] -= _interp(guideway_input, x_front - veh.magnet_offsets,
                                guideway_input.r)
    dof = veh.magnet_dof
    y[dof] -= gap_error
    yd = np.zeros(nv)
    qd = np.zeros_like(q)
    itf, extra = ems_containers(params)
    given = {"interface": itf, "extra": extra}
    if guideway_input is not None:
        given["input"] = guideway_input
    ext = no_extensions(nmag, nm, **given)
    gw_arrays = None
    if rigid:  # the modal loads off (1 / (m L) = 0): q stays exactly zero, u = r(x)
        from ..solver.model import guideway_model

        if np.any(q != 0.0):
            raise ParameterError("rigid", True, "a rigid guideway from a start with every "
                                 "magnet on the rigid approach (x_front <= 0)")
        gw_arrays = guideway_model(gw, ns)._replace(inv_ml=0.0)
    model = build_model(veh, gw, ns, get_scheme("coupled"), dt, convective=True,
                        extensions=ext, guideway_arrays=gw_arrays)
    empty = np.zeros((1, nm))
    shapes = ShapeTable(False, 0, np.zeros(nmag, dtype=np.int64), 1, empty, empty)
    ne = len(EMS_STATES)
    keep: dict[str, list[np.ndarray]] = {k: [] for k in ("y", "yd", "ydd", "u", "e", "q", "qd",
                                                         "o")}
    status, t_event, m_event = "ok", float("nan"), -1
    done_total = 0
    released = 0
    lu = gw.unit_length
    while done_total < n_total:
        nstep = min(chunk, n_total - done_total)
        xc = x_front + speed * dt * done_total
        mdl = model._replace(shapes=shapes, motion=Motion(0, float(xc), float(speed), 0.0))
        h = new_history(nstep, nv, ns, nm, nmag, e.size, 0)
        done = advance(mdl, nstep, State(y, yd, q, qd, e), h)
        rows = slice(0, done)
        xm = xc + speed * dt * np.arange(done)[:, None] - veh.magnet_offsets[None, :]
        _, ud = control.guideway_rates(gw, xm, speed, h.q[rows], h.qd[rows])
        if guideway_input is not None:
            ud = ud + speed * _interp(guideway_input, xm, guideway_input.dr)
        out = control.outputs(params, dof, h.y[rows], h.yd[rows], h.u[rows], ud, h.e[rows])
        gap = out[:, :, 0]
        bad_lo = gap < mag.gap_min
        bad_hi = gap > mag.gap_max
        bad = bad_lo | bad_hi | ~np.isfinite(out).all(axis=2)
        if stop_at_limits:  # a step that starts with a coil on its limit (its time there > 0)
            ee = h.e[rows].reshape(done, nmag, ne)
            at_i, at_u = ee[:, :, 5] > 0.0, ee[:, :, 6] > 0.0
            bad = bad | at_i | at_u
        last = done
        if bad.any():
            i = int(np.argmax(bad.any(axis=1)))
            m = int(np.argmax(bad[i]))
            status = ("contact" if bad_lo[i, m] else "loss_of_levitation" if bad_hi[i, m]
                      else "diverged" if not np.isfinite(out[i, m]).all()
                      else "current_limit" if at_i[i, m] else "voltage_limit")
            t_event, m_event = (done_total + i) * dt, m
            last = i + 1
        elif done < nstep:
            status, t_event, m_event = "diverged", (done_total + done) * dt, -1
        sel = slice((-done_total) % every, last, every)
        for key, arr in (("y", h.y), ("yd", h.yd), ("ydd", h.ydd), ("u", h.u), ("e", h.e),
                         ("q", h.q), ("qd", h.qd), ("o", out)):
            keep[key].append(np.array(arr[sel]))
        done_total += last
        if status != "ok":
            break
        if release:  # units the rear magnet has left restart at rest (steady.py's release)
            x_rear = x_front + speed * dt * done_total - veh.length_loaded
            while (released + 1) * lu <= x_rear + 1e-9 * lu:
                q[released % ns] = 0.0
                qd[released % ns] = 0.0
                released += 1
    cat = {k: np.concatenate(v) for k, v in keep.items()}
    n_kept = cat["y"].shape[0]
    time = (np.arange(n_total)[0:done_total:every][:n_kept]) * dt
    o = cat["o"]
    e_all = cat["e"].reshape(n_kept, nmag, ne)

    def first(col: int) -> tuple:
        hit = e_all[:, :, col] > 0.0
        if not hit.any():
            return (float("nan"), -1)
        i = int(np.argmax(hit.any(axis=1)))
        return (float(time[max(i - 1, 0)]), int(np.argmax(hit[i])))

    label = "" if m_event < 0 else f" at {control.magnet_label(veh, m_event)}"
    words = {"ok": "completed", "contact": "contact (gap below gap_min)",
             "loss_of_levitation": "loss of levitation (gap above gap_max)",
             "current_limit": "the current demand reached its limit (0 or current_max)",
             "voltage_limit": "the coil voltage reached voltage_max",
             "diverged": "the state became non-finite"}[status]
    message = (f"ok: {time[-1] + dt:.4g} s simulated" if status == "ok"
               else f"{status}: {words} at t = {t_event:.6g} s{label}")
    return EmsResult(
        case=case, speed=speed, x_front=x_front, dt=dt, time=time,
        dof_labels=tuple(veh.dof_labels), displacement=cat["y"].T, velocity=cat["yd"].T,
        gap=o[:, :, 0].T, gap_rate=o[:, :, 1].T, current=o[:, :, 2].T, voltage=o[:, :, 3].T,
        magnet_force=o[:, :, 4].T, guideway_input=cat["u"].T,
        electrical_input=e_all[:, :, 3].T, resistive_loss=e_all[:, :, 4].T,
        modal=np.moveaxis(cat["q"], 0, -1), modal_velocity=np.moveaxis(cat["qd"], 0, -1),
        status=status, event_time=t_event, event_magnet=m_event,
        current_limit=first(5), voltage_limit=first(6), message=message,
        acceleration=cat["ydd"].T,
        extra={"params": params, "states": e_all})


def _check_budget(case: Case, n_total: int, every: int, chunk: int, nv: int, n_modal: int,
                  nmag: int, speed: float) -> None:
    """Refuse a run beyond ``solver.max_steps`` or whose kept histories (and one chunk's
    buffers) exceed ``solver.max_memory`` (:mod:`maglevsim.solver.budget`'s budgets), before it
    runs."""
    from ..errors import BudgetExceeded
    from ..solver.model import EMS_STATES

    what = "duration" if speed == 0 else "n_units"
    settings = case.solver
    if n_total > settings.max_steps:
        raise BudgetExceeded(what, n_total, f"a run within solver.max_steps = "
                             f"{settings.max_steps} RK4 steps ({n_total} asked: a shorter "
                             f"run or a larger dt)")
    per_step = 8 * (2 * nv + 2 * n_modal + nmag * (len(EMS_STATES) + 6))
    need = per_step * (n_total // every + 1) * 2 + per_step * min(chunk, n_total) * 3
    if need > settings.max_memory:
        raise BudgetExceeded(what, n_total // every, f"histories within solver.max_memory = "
                             f"{settings.max_memory:.3g} bytes (about {need:.3g} needed: a "
                             f"shorter run or record_every > {every})")


def _interp(inp, x: np.ndarray, values: np.ndarray) -> np.ndarray:
    """The kernel's linear interpolation of ``values`` sampled like ``inp.r`` (0 outside)."""
    s = (x - inp.x0) / inp.dx
    j = np.floor(s).astype(int)
    ok = (j >= 0) & (j < values.size - 1)
    jj = np.clip(j, 0, max(values.size - 2, 0))
    w = s - jj
    return np.where(ok, (1 - w) * values[jj] + w * values[jj + 1], 0.0)
