"""Single-passage driver: a train crosses a viaduct as built once, at a given speed profile.

The units (each its own modal data) are held in a ring of ``n_slots`` slots of a per-slot
:class:`~.model.GuidewayModel` (:func:`~.model.viaduct_guideway_model`): unit ``u`` in slot
``u % n_slots``. The scalar core finds the unit under each magnet from the unit boundaries
(positions, not call boundaries), so a kernel call may end anywhere; the driver ends one
where something changes:

* the front magnet is about to enter a unit (the midpoint of the next step lies on it): the
  unit's modal data are loaded into its slot, its coordinates start at zero;
* the rear magnet has left a unit (the midpoint of the next step lies beyond it): the unit is
  released, its free vibration solved exactly (:mod:`.decay`), its slot freed;
* a piece of the speed profile ends (:class:`maglevsim.model.viaduct.Segment`): each piece of
  constant acceleration is stepped with ``dt_k = T / ceil(T / dt)`` over what remains of it
  (never above the ``dt`` chosen at the highest speed), so a change of acceleration falls on
  a step boundary and the motion within each call is the exact ``x0 + v0 t + a t^2 / 2`` of
  extension point 4;
* a magnet reaches a support (a unit boundary) inside the next step: one short step ends
  exactly there, so no step straddles a support (the kernel takes the unit of a step's
  midpoint for the whole step: a straddling step would be a first-order error), as the
  aligned steps of the steady driver ensure at constant speed; the grid then restarts.

``n_slots = min(n_units, 2 + ceil(D / L_min))`` (D: front-to-rear magnet distance, L_min: the
shortest unit): a slot is reused only after its unit's release, since when the front magnet
enters unit u the rear magnet is past the end of unit ``u - n_slots + 1`` (asserted).
The approach and the exit are rigid: a magnet off the units sees ``u = 0`` and loads nothing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import leaving
from .decay import free_decay_peak
from .model import (
    MOTION_ACCELERATING,
    MOTION_CONSTANT,
    Motion,
    State,
    build_model,
    controls,
    load_slot,
    new_history,
    viaduct_guideway_model,
)
from .schemes import Scheme
from .steady import check_piece, select_kernel

__all__ = ["UnitRecord", "PassageRecord", "run_passage", "passage_slots"]

#: steps per kernel call at most (bounds the recycled history buffer)
MAX_CALL_STEPS = 20_000


@dataclass
class UnitRecord:
    """One unit's modal history: ``q`` and ``qd`` (n_modes, n_t; m, m/s) at ``time`` (s),
    loaded phase (the kernel's values at step starts) then the exact free vibration after
    ``released_at`` (s)."""

    index: int
    loaded_at: float
    released_at: float = math.nan
    time: np.ndarray = field(default_factory=lambda: np.zeros(0))
    q: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    qd: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    parts_t: list = field(default_factory=list)
    parts_q: list = field(default_factory=list)
    parts_qd: list = field(default_factory=list)


def free_velocity(q0, qd0, w, zeta, t) -> np.ndarray:
    """Time derivative of :func:`.decay.free_response` (m/s), (n_modes, len(t))."""
    wd = w * np.sqrt(1.0 - zeta**2)
    b = (qd0 + zeta * w * q0) / wd
    env = np.exp(-np.outer(zeta * w, t))
    arg = np.outer(wd, t)
    c, s = np.cos(arg), np.sin(arg)
    return env * ((-(zeta * w) * q0)[:, None] * c - ((zeta * w) * b)[:, None] * s
                  - (q0 * wd)[:, None] * s + (b * wd)[:, None] * c)


@dataclass
class PassageRecord:
    """What :func:`run_passage` returns (raw arrays, SI, first axis time)."""

    time: np.ndarray        # (n,)
    position: np.ndarray    # (n,) front magnet, m
    speed: np.ndarray       # (n,) m/s
    accel: np.ndarray       # (n,) m/s^2 (of the profile piece)
    y: np.ndarray           # (n, nv)
    yd: np.ndarray
    ydd: np.ndarray
    force: np.ndarray       # (n, nmag) N on the guideway
    u: np.ndarray           # (n, nmag) m
    dt: np.ndarray          # (n,) s, the step taken from each sample
    units: list             # UnitRecord per unit
    n_slots: int
    steps: int
    calls: int
    rhs_evals: int
    passes_total: int
    passes_max: int


def passage_slots(vehicle, viaduct) -> int:
    """Slots of the ring: ``min(n_units, 2 + ceil(D / L_min))`` (module docstring)."""
    l_min = min(g.unit_length for g in viaduct.units)
    return int(min(viaduct.n_units, 2 + math.ceil(vehicle.length_loaded / l_min - 1e-9)))


def _mid(kind: int, x0: float, v0: float, a: float, dt: float, i: int, frac: float) -> float:
    """The kernel's position formula (:func:`.hooks.front_position`), same operations."""
    if kind == MOTION_CONSTANT:
        return x0 + v0 * dt * (i + frac)
    t = dt * (i + frac)
    return x0 + v0 * t + 0.5 * a * t * t


def _first_step(kind, x0, v0, a, dt, target, frac, n_max) -> int:
    """Smallest ``i`` in ``[1, n_max]`` with ``_mid(i, frac) >= target`` (else ``n_max``)."""
    if _mid(kind, x0, v0, a, dt, n_max, frac) < target:
        return n_max
    d = target - x0
    if kind == MOTION_CONSTANT or a == 0.0:
        tau = d / v0
    else:
        disc = v0 * v0 + 2.0 * a * d
        tau = 2.0 * d / (v0 + math.sqrt(max(disc, 0.0)))
    i = min(max(1, int(math.ceil(tau / dt - frac))), n_max)
    while i > 1 and _mid(kind, x0, v0, a, dt, i - 1, frac) >= target:
        i -= 1
    while i < n_max and _mid(kind, x0, v0, a, dt, i, frac) < target:
        i += 1
    return i


def run_passage(vehicle, viaduct, segments, scheme: Scheme, dt_max: float, obs_xi, *,
                start: str = "equilibrium", convective: bool = True, iter_tol: float = 1e-10,
                max_iter: int = 50, kernel: str = "auto",
                max_call_steps: int = MAX_CALL_STEPS, base_model=None,
                support_record: str = "leaving", progress=None) -> PassageRecord:
    """Integrate one passage of ``vehicle`` over ``viaduct`` along ``segments``.

    Parameters
    ----------
    vehicle : Vehicle
    viaduct : maglevsim.model.viaduct.Viaduct
    segments : list of maglevsim.model.viaduct.Segment
        The speed profile's pieces from the start to the end of the run
        (:meth:`SpeedProfile.segments`): the run ends with the last piece, where every unit
        must have been left by the rear magnet.
    scheme : Scheme
    dt_max : float
        Largest step, s (chosen at the highest speed).
    obs_xi : list of ndarray
        Observation points of each unit, span lengths (for the free vibration's search).
    start : {"equilibrium", "rest"}
    base_model : Model, optional
        A model built by the caller, whose vehicle and extension points are used instead of
        those built from ``vehicle`` (a rigid-contact vehicle, :mod:`maglevsim.runs.contact`:
        its kernel arrays and ``INTERFACE_RIGID``); its guideway and controls are replaced by
        the viaduct's and the call's. ``vehicle`` then needs only ``n_dof``,
        ``n_magnets_total``, ``magnet_offsets``, ``length_loaded`` and
        ``static_equilibrium()``.
    support_record : {"leaving", "entering"}
        The record where a magnet is exactly on a support: the span it is leaving (including
        the last unit's end for a magnet going onto the rigid exit), or the kernel's
        stage-1 record of the one it enters (:mod:`.leaving`).
    progress : callable, optional
        ``progress(done, total)`` after each kernel call: the run's time done and in all, ms
        (integers), for a progress bar.

    Returns
    -------
    PassageRecord
    """
    units = viaduct.units
    nu = len(units)
    bounds = viaduct.bounds
    ns = passage_slots(vehicle, viaduct)
    big = max(units, key=lambda g: g.n_modes)
    nm, nv, nmag = big.n_modes, vehicle.n_dof, vehicle.n_magnets_total
    gm = viaduct_guideway_model(units, bounds, ns)
    if base_model is None:
        model = build_model(vehicle, big, ns, scheme, dt_max, convective=convective,
                            iter_tol=iter_tol, max_iter=max_iter, guideway_arrays=gm)
    else:  # the caller's vehicle arrays and extension points (a rigid contact)
        model = base_model._replace(guideway=gm, controls=controls(
            scheme, dt_max, convective, iter_tol, max_iter))
    rear = float(vehicle.length_loaded)
    y = vehicle.static_equilibrium() if start == "equilibrium" else np.zeros(nv)
    yd = np.zeros(nv)
    q = np.zeros((ns, nm))
    qd = np.zeros((ns, nm))
    e = np.zeros(nmag * model.extra.per_magnet)
    st = State(y, yd, q, qd, e)
    recs = [UnitRecord(u, math.nan) for u in range(nu)]
    slot_of = np.full(nu, -1)
    occupant = np.full(ns, -1)
    loaded = np.zeros(nu, dtype=bool)
    released = np.zeros(nu, dtype=bool)
    buf = None
    parts: dict[str, list] = {k: [] for k in ("time", "position", "speed", "accel", "y", "yd",
                                              "ydd", "force", "u", "dt")}
    steps = calls = passes_total = passes_max = 0

    def release(u: int, t_now: float, dt_dec: float) -> None:
        s = slot_of[u]
        g = units[u]
        n = g.n_modes
        md = g.modes
        phi = g.shapes(np.asarray(obs_xi[u]) * g.span_length)[0].T
        loaded_q = (np.concatenate(recs[u].parts_q, axis=1) if recs[u].parts_q
                    else np.zeros((n, 0)))
        loaded_qd = (np.concatenate(recs[u].parts_qd, axis=1) if recs[u].parts_qd
                     else np.zeros((n, 0)))
        loaded_t = (np.concatenate(recs[u].parts_t) if recs[u].parts_t else np.zeros(0))
        start_max = np.abs(phi @ loaded_q).max(axis=1) if loaded_q.size else None
        _, td, qdec = free_decay_peak(q[s, :n].copy(), qd[s, :n].copy(), md.freq_rad,
                                      md.damping_ratio, phi, dt_dec, start_max=start_max)
        recs[u].time = np.concatenate([loaded_t, t_now + td])
        recs[u].q = np.concatenate([loaded_q, qdec], axis=1)
        recs[u].qd = np.concatenate([loaded_qd, free_velocity(q[s, :n], qd[s, :n], md.freq_rad,
                                                              md.damping_ratio, td)], axis=1)
        recs[u].parts_q, recs[u].parts_qd, recs[u].parts_t = [], [], []
        recs[u].released_at = t_now
        released[u] = True
        occupant[s] = -1
        q[s] = 0.0
        qd[s] = 0.0

    # every magnet's support crossings (front-magnet positions), in order: a step ends on each
    cross = np.unique((bounds[:, None] + np.asarray(vehicle.magnet_offsets)[None, :]).ravel())
    ic = 0
    t_total_ms = int(math.ceil(1e3 * (segments[-1].t0 + segments[-1].duration)))
    for k, seg in enumerate(segments):
        last = k == len(segments) - 1
        kind = MOTION_CONSTANT if seg.a == 0.0 else MOTION_ACCELERATING
        tau = 0.0  # time into the piece
        while True:
            remaining = seg.duration - tau
            if remaining <= 1e-12 * seg.duration:  # the piece is done
                if last:  # it ends at the end of the run: every unit has been left
                    for u in map(int, np.flatnonzero(loaded & ~released)):
                        release(u, seg.t0 + seg.duration, dt_max)
                break
            n_rem = max(1, math.ceil(remaining / dt_max - 1e-9))
            dt = remaining / n_rem
            x0, v0 = seg.position(tau), seg.speed(tau)
            t_now = seg.t0 + tau
            # -- the next support crossing: on the grid (to round-off), or a short step to it
            tol = leaving.ON_SUPPORT_TOL * v0 * dt
            while ic < cross.size and cross[ic] <= x0 + tol:
                ic += 1
            short = 0.0
            n_cross = n_rem
            if ic < cross.size:
                i1 = _first_step(kind, x0, v0, seg.a, dt, cross[ic], 0.0, n_rem)
                if _mid(kind, x0, v0, seg.a, dt, i1, 0.0) >= cross[ic] + tol:  # inside step
                    n_cross = i1 - 1                                            # i1 - 1
                    if n_cross == 0:
                        short = type(seg)(0.0, x0, v0, seg.a, math.inf).time_to(cross[ic])
                        n_cross = 1
            dt_call = short if short > 0.0 else dt
            xm = _mid(kind, x0, v0, seg.a, dt_call, 0, 0.5)
            # the slots as they are at this instant, before any release or load (the record
            # on the span a magnet exactly on a support is leaving: leaving.py)
            q0, qd0, gm0 = q.copy(), qd.copy(), leaving.snapshot(gm)
            # -- release the units the rear magnet has left, then load those the front enters
            for u in map(int, np.flatnonzero(loaded & ~released)):
                if xm - rear >= bounds[u + 1]:
                    release(u, t_now, dt_max)
            for u in range(nu):
                if not loaded[u] and xm >= bounds[u]:
                    sl = u % ns
                    if occupant[sl] >= 0:  # pragma: no cover - excluded by passage_slots
                        raise AssertionError(f"slot {sl} of unit {u} still holds unit "
                                             f"{occupant[sl]}")
                    load_slot(gm, sl, units[u])
                    q[sl] = 0.0
                    qd[sl] = 0.0
                    occupant[sl] = u
                    slot_of[u] = sl
                    loaded[u] = True
                    recs[u].loaded_at = t_now
            # -- the call: up to the next crossing, load or release, or the end of the piece
            n_max = min(n_cross, max_call_steps)
            n = n_max
            if short == 0.0:
                nxt = [bounds[u] for u in range(nu) if not loaded[u]][:1]
                nxt += [bounds[u + 1] + rear for u in np.flatnonzero(loaded & ~released)][:1]
                for target in nxt:
                    n = min(n, _first_step(kind, x0, v0, seg.a, dt, target, 0.5, n_max))
            if buf is None or buf.y.shape[0] < n:
                buf = new_history(max(n, min(n_rem, max_call_steps)), nv, ns, nm, nmag,
                                  e.size, 0)
            h = type(buf)(*(a[:n] for a in buf))
            mdl = model._replace(motion=Motion(kind, float(x0), float(v0), float(seg.a)),
                                 controls=controls(scheme, dt_call, convective, iter_tol,
                                                   max_iter))
            if support_record == "entering":
                done = select_kernel(mdl, kernel)(mdl, n, st, h)
            else:
                done = leaving.advance(select_kernel(mdl, kernel), mdl, n, st, h, q0, qd0, gm0)
            check_piece(done, n, (y, yd, q, qd), f"at t = {t_now:.4g} s (x = {x0:.4g} m)", dt)
            tt = dt_call * np.arange(n)
            parts["time"].append(t_now + tt)
            parts["position"].append(x0 + v0 * tt + 0.5 * seg.a * tt * tt)
            parts["speed"].append(v0 + seg.a * tt)
            parts["accel"].append(np.full(n, seg.a))
            parts["dt"].append(np.full(n, dt_call))
            for name in ("y", "yd", "ydd", "force", "u"):
                parts[name].append(getattr(h, name).copy())
            for u in map(int, np.flatnonzero(loaded & ~released)):
                sl = slot_of[u]
                recs[u].parts_t.append(t_now + tt)
                recs[u].parts_q.append(h.q[:, sl, :units[u].n_modes].T.copy())
                recs[u].parts_qd.append(h.qd[:, sl, :units[u].n_modes].T.copy())
            passes_total += int(h.passes.sum())
            passes_max = max(passes_max, int(h.passes.max()))
            steps += n
            calls += 1
            tau = tau + n * dt_call if n < n_rem or short > 0.0 else seg.duration
            if progress is not None:
                progress(int(1e3 * (seg.t0 + tau)), t_total_ms)
        if last:
            break
    if progress is not None:
        progress(t_total_ms, t_total_ms)
    out = {k: np.concatenate(v) for k, v in parts.items()}
    return PassageRecord(
        time=out["time"], position=out["position"], speed=out["speed"], accel=out["accel"],
        y=out["y"], yd=out["yd"], ydd=out["ydd"], force=out["force"], u=out["u"],
        dt=out["dt"], units=recs, n_slots=ns, steps=steps, calls=calls,
        rhs_evals=scheme.rhs_per_pass * passes_total, passes_total=passes_total,
        passes_max=passes_max)
