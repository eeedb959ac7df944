"""Steady-state driver: unit after unit until the vehicle's entry state repeats.

The front magnet enters unit ``b`` at time ``b T_u`` (``T_u = L_u / v``); one kernel call
("chunk") advances the system by ``T_u``. After each chunk the units the rear magnet has left
are released: their free vibration is solved exactly (:mod:`.decay`) and their peak deflection
recorded. The run is in steady state when the entry state (vehicle plus the units it loads,
aligned unit by unit) changes by less than ``steady_tol`` (in units of y_m and y_m w_1, y_m of
one car's weight: :func:`steady_scale`) and the
peak deflection of the last released unit by less than ``steady_tol`` relative.

With ``accelerate`` (default) the unit-to-unit map of entry states, which is affine for the
linear model once the whole train is on the flexible guideway, is driven to its fixed point by
Anderson acceleration (equivalent to GMRES for an affine map): each unit is still simulated, but
from the accelerated entry state. Steady state is declared only after the entry state has
changed by less than the tolerance over as many units as the reported passage spans, so the
reported unit is a simulated passage from a periodic state.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError, SimulationDiverged, check_choice
from ..model.case import SolverSettings
from ..model.params import KERNELS, SUPPORT_RECORDS
from . import leaving, rk4, vector
from .decay import free_decay_peak
from .model import (
    INPUT_NONE,
    INTERFACE_LINEAR,
    MOTION_ACCELERATING,
    MOTION_CONSTANT,
    Extensions,
    History,
    Model,
    Motion,
    State,
    build_model,
    new_history,
)
from .schemes import Scheme, get_scheme
from .system import System, units_behind
from .timestep import StepChoice

#: the histories of one kernel call (one unit period, or a piece of it): a
#: :class:`~.model.History`, first axis time (values at step starts)
Chunk = History


@dataclass
class Record:
    """What the driver keeps of one unit period for the Result: the vehicle's histories at
    every ``record_every``-th step (first axis time). A field is set to ``None`` once it has
    been copied into the Result (:func:`maglevsim.runs.steady.simulate`)."""

    y: np.ndarray | None  # (n_kept, n_vehicle)
    yd: np.ndarray | None
    ydd: np.ndarray | None
    force: np.ndarray | None  # (n_kept, n_magnets)
    u: np.ndarray | None


@dataclass
class SteadyRun:
    """What the driver hands to :class:`maglevsim.runs.result.Result` (raw arrays, SI).

    ``chunks`` are the kept unit periods (:class:`Record`, the reported passage, or the whole
    run with ``keep_history``); ``unit_q`` is the modal history of the reported unit over its
    passage, (n_kept, n_modes). Histories keep the steps whose index counted from the start of
    the run is a multiple of ``record_every``; ``first_offset`` is the index of the first kept
    step after ``t0``.
    """

    t0: float
    chunks: list[Record]
    unit_index: int
    unit_slot: int
    unit_modal_decay: np.ndarray  # (n_modes, n_decay)
    n_window: int  # the last n_window chunks are the reported unit's passage
    unit_q: np.ndarray  # (n_kept, n_modes): the reported unit's modal history over its passage
    unit_peaks: np.ndarray  # (n_released, n_obs) peak |w| / 1, m
    units_simulated: int
    converged: bool
    change_history: np.ndarray  # (n_checks,)
    extrapolations: int
    rhs_evals: int
    passes_total: int
    passes_max: int
    steps: int
    record_every: int = 1
    first_offset: int = 0


def _aligned_state(y, yd, q, qd, b, ns, y_ref, disp_scale, vel_scale, pitch_dof, lever):
    """Entry state at boundary b, unit b - r in position r, scaled to O(1) per y_m."""
    order = [(b - r) % ns for r in range(ns)]
    dy = (y - y_ref).copy()
    dv = yd.copy()
    if pitch_dof.size:
        dy[pitch_dof] *= lever
        dv[pitch_dof] *= lever
    return np.concatenate([dy / disp_scale, dv / vel_scale, q[order].ravel() / disp_scale,
                           qd[order].ravel() / vel_scale])


def _restore_state(z, y, yd, q, qd, b, ns, y_ref, disp_scale, vel_scale, pitch_dof, lever):
    nv = y.size
    nm = q.shape[1]
    order = [(b - r) % ns for r in range(ns)]
    dy = z[:nv] * disp_scale
    dv = z[nv:2 * nv] * vel_scale
    if pitch_dof.size:
        dy[pitch_dof] /= lever
        dv[pitch_dof] /= lever
    y[:] = y_ref + dy
    yd[:] = dv
    k = 2 * nv
    q[order] = (z[k:k + ns * nm] * disp_scale).reshape(ns, nm)
    qd[order] = (z[k + ns * nm:] * vel_scale).reshape(ns, nm)


def advance_chunk(system: System, scheme: Scheme | str, n_steps: int, dt: float,
                  x_front0: float, speed: float, y: np.ndarray, yd: np.ndarray, q: np.ndarray,
                  qd: np.ndarray, *, convective: bool = True, iter_tol: float = 1e-10,
                  max_iter: int = 50, model: Model | None = None, e: np.ndarray | None = None,
                  accel: float = 0.0, kernel: str = "auto",
                  out: Chunk | None = None, support_record: str = "entering",
                  start: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[Chunk, int]:
    """Advance ``(y, yd, q, qd)`` (and the extra states ``e``) in place by ``n_steps`` steps.

    ``x_front0`` is the front magnet's position at the start (m), ``speed`` its speed (m/s),
    ``accel`` its acceleration (m/s^2; non-zero: positions ``x0 + v t + a t^2 / 2`` and the
    shapes evaluated at them); ``q`` has shape (n_slots, n_modes). ``model`` is the run's
    :class:`~.model.Model` (:func:`~.model.build_model`; built here with the no-op extensions
    when not given). ``kernel`` picks the compiled core (:func:`select_kernel`). ``out``: a
    chunk of at least ``n_steps`` steps whose arrays (their first ``n_steps`` rows) are reused
    for the histories (the driver recycles one buffer: no new pages per call). Returns the
    :class:`Chunk` and the number of steps completed (fewer than ``n_steps`` if the state
    became non-finite).

    ``support_record="leaving"`` rewrites the samples where a magnet is exactly on a support
    on the span it is leaving (:mod:`.leaving`; the default ``"entering"`` keeps the kernel's
    stage-1 record); ``start = (q0, qd0)`` (each (n_slots, n_modes)) is then every slot's
    state at the first step as it was before the units released there were zeroed (default:
    ``q``, ``qd`` as given).
    """
    if model is None:
        sch = get_scheme(scheme)
        key = (sch.name, dt, bool(convective), iter_tol, max_iter)
        model = system.models.get(key)
        if model is None:
            model = system.models[key] = build_model(
                system.vehicle, system.guideway, system.n_slots, sch, dt,
                convective=convective, iter_tol=iter_tol, max_iter=max_iter,
                vehicle_arrays=system.vehicle_model, guideway_arrays=system.guideway_model)
    nv, (ns, nm), nmag = y.size, q.shape, system.vehicle.n_magnets_total
    e = np.zeros(nmag * model.extra.per_magnet) if e is None else e
    if out is not None and out.y.shape[0] >= n_steps and out.e.shape[1] == e.size \
            and out.probe.shape[2] == model.probes.n:
        h = History(*(a[:n_steps] for a in out))  # leading rows: still C-contiguous
    else:
        h = new_history(n_steps, nv, ns, nm, nmag, e.size, model.probes.n)
    if accel == 0.0:
        shapes = system.shape_table(dt, speed, x_front0)
        motion = Motion(MOTION_CONSTANT, float(x_front0), float(speed), 0.0)
    else:  # shapes in place (user modal data: their splines, GuidewayModel.s_tc)
        shapes = model.shapes._replace(use=False)
        motion = Motion(MOTION_ACCELERATING, float(x_front0), float(speed), float(accel))
    model = model._replace(shapes=shapes, motion=motion)
    core = select_kernel(model, kernel)
    if support_record == "entering":
        done = core(model, n_steps, State(y, yd, q, qd, e), h)
    else:
        check_choice("support_record", support_record, SUPPORT_RECORDS)
        q0, qd0 = (None, None) if start is None else start
        done = leaving.advance(core, model, n_steps, State(y, yd, q, qd, e), h, q0, qd0)
    return h, done


def _keep_left(left: tuple[np.ndarray, np.ndarray] | None, slot: int, q: np.ndarray,
               qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The state of slot ``slot`` before its release at a boundary, kept for the next call's
    first-step record on the span the magnets there are leaving (:mod:`.leaving`):
    ``(q_rel, qd_rel)`` with NaN in the rows of the slots not released."""
    if left is None:
        left = (np.full_like(q, np.nan), np.full_like(qd, np.nan))
    left[0][slot] = q[slot]
    left[1][slot] = qd[slot]
    return left


def _left_state(left: tuple[np.ndarray, np.ndarray] | None, q: np.ndarray,
                qd: np.ndarray) -> dict:
    """``start`` of :func:`advance_chunk`: the slots' state at the call's start, the released
    ones (:func:`_keep_left`) as they were before their release."""
    if left is None:
        return {}
    rel = ~np.isnan(left[0][:, 0])
    return {"start": (np.where(rel[:, None], left[0], q), np.where(rel[:, None], left[1], qd))}


def check_piece(done: int, n_steps: int, state: tuple, where: str, dt: float) -> None:
    """Raise :class:`SimulationDiverged` when a kernel call stopped early (``done <
    n_steps``: the state became non-finite) or left a state array non-finite or beyond
    ``_RUNAWAY``: every driver's check after every kernel call (``where``: "in unit 3 at
    speed 100 m/s", ...)."""
    if done < n_steps or not all(np.isfinite(a).all() and np.abs(a).max(initial=0.0) < _RUNAWAY
                                 for a in state):
        raise SimulationDiverged(
            f"the integration diverged {where} with dt={dt:.4g} s (state became "
            "non-finite); try a smaller dt or fewer modes")


def is_passive(model: Model) -> bool:
    """Whether every extension point of ``model`` holds its default (the paper's model)."""
    return (model.interface.kind == INTERFACE_LINEAR and model.extra.per_magnet == 0
            and model.input.kind == INPUT_NONE and model.probes.n == 0
            and model.motion.kind == MOTION_CONSTANT
            and not model.guideway.per_slot)  # a viaduct as built: the scalar core


def select_kernel(model: Model, kernel: str = "auto"):
    """The compiled core for ``model``: ``"scalar"`` (:func:`.rk4.advance`, every model),
    ``"vector"`` (:func:`.vector.advance_model`, the passive model only) or ``"auto"`` (the
    vector kernel when the model is passive). Both give the same bits."""
    check_choice("kernel", kernel, KERNELS)
    passive = is_passive(model)
    if kernel == "vector" and not passive:
        raise ParameterError("kernel", kernel, "'auto' or 'scalar' for a model that uses an "
                             "extension point (the vector kernel runs the passive model only)")
    if kernel == "scalar" or not passive:
        return rk4.advance
    return vector.advance_model


#: bytes of the recycled history buffer above which a unit period is integrated in pieces
#: (a judgement: a few times the last-level cache of a small machine, far below its memory)
HISTORY_BUFFER_BYTES = 64 * 2**20


def piece_steps(n_vehicle: int, n_modal: int, n_magnets: int, n_extra: int, n_probe: int,
                steps_per_unit: int, limit: int | None = None) -> int:
    """Steps per kernel call so that the history buffer stays within ``limit`` bytes: the
    whole unit period when it fits (every preset), else the most that fit (at least 1).

    A piece boundary changes nothing on aligned steps (the shapes come from the half-step
    table); with shapes evaluated at float positions the positions of a later piece are
    ``x0' + v dt i`` instead of ``x0 + v dt (i + k0)``: a round-off difference.
    """
    limit = HISTORY_BUFFER_BYTES if limit is None else limit
    per_step = 8 * (3 * n_vehicle + 2 * n_modal + 2 * n_magnets + n_extra + 3 * n_probe + 1)
    return max(1, min(steps_per_unit, limit // per_step))


_ANDERSON_MEMORY = 30
#: a displacement (m) or velocity (m/s) beyond this means the run has diverged
_RUNAWAY = 1e8


def _anderson(xs: list[np.ndarray], fs: list[np.ndarray]) -> np.ndarray | None:
    """Anderson (type II) update for the fixed point of ``z -> z + f(z)``.

    ``xs[i]`` are the entry states and ``fs[i] = G(xs[i]) - xs[i]`` the changes over one unit.
    For an affine map this is equivalent to GMRES on ``(I - A) z = c``.
    """
    if len(xs) < 2:
        return None
    X = np.array(xs).T
    F = np.array(fs).T
    dF = np.diff(F, axis=1)
    dG = np.diff(X + F, axis=1)
    gamma, *_ = np.linalg.lstsq(dF, F[:, -1], rcond=1e-12)
    z = X[:, -1] + F[:, -1] - dG @ gamma
    if not np.all(np.isfinite(z)):
        return None
    return z


def steady_scale(vehicle, guideway) -> float:
    """The length scale of the steady-state test, m: ``y_m`` (Eq. 32) of one car's weight.

    The entry-state change is measured in units of this scale (and this scale times w_1 for
    velocities). The paper's ``y_m`` of the whole train's weight grows like the number of cars
    M while the guideway deflection does not, so a tolerance in those units would loosen like
    M; one car's ``y_m`` does not (for M = 1 the two are the same number).
    """
    return float(guideway.static_midspan_deflection(vehicle.weight / vehicle.n_cars))


def run_steady(system: System, speed: float, scheme: Scheme | str, step: StepChoice,
               settings: SolverSettings, obs_xi: np.ndarray,
               progress: Callable[[int, int, float], None] | None = None,
               extensions: Extensions | None = None) -> SteadyRun:
    """Run unit after unit to the steady state; return the last unit's passage.

    ``extensions`` (:class:`~.model.Extensions`) fills the kernel's extension points 1, 2, 3
    and 5 (default: the passive model).
    """
    sch = get_scheme(scheme)
    veh, gw = system.vehicle, system.guideway
    ns = system.n_slots
    nv, nm = veh.n_dof, gw.n_modes
    n = step.steps_per_unit
    dt = step.dt
    Lu = gw.unit_length
    behind = units_behind(veh, gw)
    n_window = 1 + behind
    md = gw.modes
    phi_obs, _ = gw.shapes(obs_xi * gw.span_length)
    phi_obs = phi_obs.T  # (n_obs, n_modes)
    # the entry state's scale: y_m of ONE car's weight (not the train's), so that the same
    # steady_tol asks the same deflection accuracy of a train of any length (issue 11: y_m of
    # the whole train grows like M while the deflection does not); for one car it is y_m
    y_m = steady_scale(veh, gw)
    w1 = float(md.freq_rad[0])

    y_ref = veh.static_equilibrium()
    y = y_ref.copy() if settings.start == "equilibrium" else np.zeros(nv)
    yd = np.zeros(nv)
    q = np.zeros((ns, nm))
    qd = np.zeros((ns, nm))
    model = build_model(veh, gw, ns, sch, dt, convective=settings.convective,
                        iter_tol=settings.iter_tol, max_iter=settings.max_iter,
                        extensions=extensions, vehicle_arrays=system.vehicle_model,
                        guideway_arrays=system.guideway_model)
    e = np.zeros(veh.n_magnets_total * model.extra.per_magnet)
    lever = 0.5 * veh.car_length

    every = int(getattr(settings, "record_every", 1))
    # Memory grows with what is reported, not with steps x state: one full history buffer is
    # recycled for every kernel call; of each call the driver keeps the vehicle's histories
    # (the reported passage spans the last n_window calls) and, per unit still on the
    # guideway, the modal history of its slot (the reported unit is only known at the end:
    # it is the last one released, whose record is complete at its release).
    window: deque[Record] = deque()
    buf: Chunk | None = None
    nmag = veh.n_magnets_total
    piece = piece_steps(nv, ns * nm, nmag, e.size, model.probes.n * ns, n)
    unit_rec: dict[int, list[np.ndarray]] = {}
    last_q: list[np.ndarray] = []
    slot_max = np.zeros((ns, phi_obs.shape[0]))
    released = 0  # next unit to release
    peaks: list[np.ndarray] = []
    changes: list[float] = []
    acc_x: list[np.ndarray] = []
    acc_f: list[np.ndarray] = []
    z_prev = _aligned_state(y, yd, q, qd, 0, ns, y_ref, y_m, y_m * w1, veh.pitch_dof, lever)
    converged = False
    extrapolations = 0
    passes_total = 0
    passes_max = 0
    steps = 0
    last_decay = np.zeros((nm, 0))
    last_unit = -1
    record = settings.support_record
    left: tuple[np.ndarray, np.ndarray] | None = None  # slots at a boundary, before release
    b = 0
    while b < settings.max_units:
        # the unit period, in pieces of at most `piece` steps (one piece but for big trains)
        start = b * n  # absolute index of this unit's first step
        nk = len(range((-start) % every, n, every))  # its kept steps
        rec = Record(y=np.empty((nk, nv)), yd=np.empty((nk, nv)), ydd=np.empty((nk, nv)),
                     force=np.empty((nk, nmag)), u=np.empty((nk, nmag)))
        uq = {unit: np.empty((nk, nm)) for unit in range(released, b + 1)}
        k0 = 0  # steps of the unit done
        r0 = 0  # kept rows written
        while k0 < n:
            m = min(piece, n - k0)
            ch, done = advance_chunk(system, sch, m, dt, b * Lu + k0 * (speed * dt), speed, y,
                                     yd, q, qd, model=model, e=e, kernel=settings.kernel,
                                     out=buf, support_record=record,
                                     **_left_state(left if k0 == 0 else None, q, qd))
            if buf is None:
                buf = ch
            steps += m
            check_piece(done, m, (y, yd, q, qd), f"in unit {b} at speed {speed:g} m/s", dt)
            passes_total += int(ch.passes.sum())
            passes_max = max(passes_max, int(ch.passes.max()))
            kept = slice((-(start + k0)) % every, m, every)
            cnt = len(range(*kept.indices(m)))
            for name in ("y", "yd", "ydd", "force", "u"):
                getattr(rec, name)[r0:r0 + cnt] = getattr(ch, name)[kept]
            for unit, arr in uq.items():
                arr[r0:r0 + cnt] = ch.q[kept, unit % ns, :]
            w_obs = np.einsum("tsn,on->tso", ch.q, phi_obs)
            slot_max = np.maximum(slot_max, np.abs(w_obs).max(axis=0))
            r0 += cnt
            k0 += m
        window.append(rec)
        if not settings.keep_history and len(window) > n_window:
            window.popleft()
        for unit, arr in uq.items():  # the units on the guideway in this period
            unit_rec.setdefault(unit, []).append(arr)
        b += 1
        # release the units the rear magnet has left by boundary b
        x_rear = b * Lu - veh.length_loaded
        left = None
        while (released + 1) * Lu <= x_rear + 1e-9 * Lu:
            s = released % ns
            left = _keep_left(left, s, q, qd)
            peak, _, qdec = free_decay_peak(q[s].copy(), qd[s].copy(), md.freq_rad,
                                            md.damping_ratio, phi_obs, dt,
                                            start_max=slot_max[s])
            peaks.append(np.maximum(slot_max[s], peak))
            last_decay, last_unit = qdec, released
            last_q = unit_rec.pop(released, [])
            q[s] = 0.0
            qd[s] = 0.0
            slot_max[s] = 0.0
            released += 1
        z = _aligned_state(y, yd, q, qd, b, ns, y_ref, y_m, y_m * w1, veh.pitch_dof, lever)
        change = float(np.abs(z - z_prev).max())
        changes.append(change)
        if progress is not None:
            progress(b, settings.max_units, change)
        recent = changes[-n_window:]
        if len(peaks) >= 2 and len(recent) == n_window and max(recent) <= settings.steady_tol:
            p1, p0 = peaks[-1], peaks[-2]
            rel = float(np.max(np.abs(p1 - p0) / np.maximum(np.abs(p1), 1e-300)))
            if rel <= settings.steady_tol:
                converged = True
                break
        # Anderson acceleration of the fixed point z = G(z) once the map is the periodic one
        # (whole train on the flexible guideway); a no-op when the iteration already converges
        if settings.accelerate and b > behind and b < settings.max_units:
            acc_x.append(z_prev)
            acc_f.append(z - z_prev)
            if len(acc_x) > _ANDERSON_MEMORY + 1:
                acc_x.pop(0)
                acc_f.pop(0)
            z_next = _anderson(acc_x, acc_f)
            if z_next is not None:
                _restore_state(z_next, y, yd, q, qd, b, ns, y_ref, y_m, y_m * w1,
                               veh.pitch_dof, lever)
                extrapolations += 1
                z = z_next
        z_prev = z
    if last_unit < 0:
        raise SimulationDiverged("no unit was released: max_units too small")  # pragma: no cover
    n_first = last_unit  # the window holds chunks last_unit .. b-1 when aligned
    t0 = (b - len(window)) * Lu / speed
    unit_rec.clear()
    d0 = (-(b * n)) % every  # the decay starts at absolute step b n
    return SteadyRun(
        t0=t0,
        chunks=list(window),
        unit_index=n_first,
        unit_slot=last_unit % ns,
        unit_modal_decay=last_decay[:, d0::every] if every > 1 else last_decay,
        n_window=n_window,
        unit_q=np.concatenate(last_q) if last_q else np.zeros((0, nm)),
        record_every=every,
        first_offset=(-((b - len(window)) * n)) % every,
        unit_peaks=np.array(peaks),
        units_simulated=b,
        converged=converged,
        change_history=np.array(changes),
        extrapolations=extrapolations,
        rhs_evals=sch.rhs_per_pass * passes_total,
        passes_total=passes_total,
        passes_max=passes_max,
        steps=steps,
    )


__all__ = ["run_steady", "steady_scale", "advance_chunk", "select_kernel", "is_passive",
           "piece_steps", "HISTORY_BUFFER_BYTES", "SteadyRun", "Chunk", "Record"]
