"""Fixed-length driver: K units of the series from static equilibrium, no steady-state stop.

A rough guideway (extension point 3, :class:`~.model.GuidewayInput`) makes the response
aperiodic, so the steady-state driver (:func:`.steady.run_steady`) does not apply. This driver
crosses exactly ``n_units`` units, one kernel call (:func:`.steady.advance_chunk`) per unit
period as the steady driver does, releasing each unit the rear magnet has left (its free
vibration's peak from :mod:`.decay`), and keeps the vehicle's histories of the whole run at
every ``record_every``-th step (by absolute step index, as :func:`.steady.run_steady`).

With ``rigid`` the guideway's modal loads are switched off (``1 / (m L) = 0`` in the
:class:`~.model.GuidewayModel`): the modal coordinates start at zero and stay exactly zero, so
each magnet sees only the irregularity under it, ``u = r(x)``, ``u' = v r'(x)``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..model.case import SolverSettings
from .decay import free_decay_peak
from .model import Extensions, build_model
from .schemes import Scheme, get_scheme
from .steady import Chunk, _keep_left, _left_state, advance_chunk, check_piece, piece_steps
from .system import System
from .timestep import StepChoice

__all__ = ["PassageRun", "run_units"]


@dataclass
class PassageRun:
    """The histories of a fixed-length run (raw arrays, SI, first axis time).

    ``y, yd, ydd`` (n_kept, n_vehicle), ``force, u`` (n_kept, n_magnets): at the steps whose
    absolute index is a multiple of ``record_every`` (the first at t = 0). ``unit_peaks``
    (n_released, n_obs): peak |w| of each released unit at the observation points, m.
    """

    y: np.ndarray
    yd: np.ndarray
    ydd: np.ndarray
    force: np.ndarray
    u: np.ndarray
    record_every: int
    unit_peaks: np.ndarray
    units_simulated: int
    rhs_evals: int
    passes_total: int
    passes_max: int
    steps: int


def run_units(system: System, speed: float, scheme: Scheme | str, step: StepChoice,
              settings: SolverSettings, n_units: int, obs_xi: np.ndarray, *,
              extensions: Extensions | None = None, record_every: int = 1,
              rigid: bool = False,
              progress: Callable[[int, int, float], None] | None = None) -> PassageRun:
    """Cross ``n_units`` units from the start state of ``settings.start``; keep everything.

    Parameters
    ----------
    system, speed, scheme, step, settings
        As for :func:`.steady.run_steady` (``settings.max_units`` and the steady-state
        settings are not used: the run's length is ``n_units``).
    n_units : int
        Units crossed by the front magnet (its travel is ``n_units L_u``).
    obs_xi : ndarray
        Observation points of the released units' peaks, span lengths.
    extensions : Extensions, optional
        Extension points 1, 2, 3, 5 (the irregularity is point 3).
    record_every : int
        Keep every k-th step (absolute index).
    rigid : bool
        Hold the guideway rigid (module docstring).
    progress : callable, optional
        ``progress(units_done, n_units, 0.0)`` after each unit.
    """
    sch = get_scheme(scheme)
    veh, gw = system.vehicle, system.guideway
    ns, nv, nm, nmag = system.n_slots, veh.n_dof, gw.n_modes, veh.n_magnets_total
    n, dt, Lu = step.steps_per_unit, step.dt, gw.unit_length
    md = gw.modes
    phi_obs = gw.shapes(obs_xi * gw.span_length)[0].T  # (n_obs, n_modes)
    gw_arrays = system.guideway_model
    if rigid:
        gw_arrays = gw_arrays._replace(inv_ml=0.0)
    model = build_model(veh, gw, ns, sch, dt, convective=settings.convective,
                        iter_tol=settings.iter_tol, max_iter=settings.max_iter,
                        extensions=extensions, vehicle_arrays=system.vehicle_model,
                        guideway_arrays=gw_arrays)
    y = veh.static_equilibrium() if settings.start == "equilibrium" else np.zeros(nv)
    yd = np.zeros(nv)
    q = np.zeros((ns, nm))
    qd = np.zeros((ns, nm))
    e = np.zeros(nmag * model.extra.per_magnet)
    every = int(record_every)
    total = n * int(n_units)
    n_kept = len(range(0, total, every))
    out = {name: np.empty((n_kept, w)) for name, w in
           (("y", nv), ("yd", nv), ("ydd", nv), ("force", nmag), ("u", nmag))}
    piece = piece_steps(nv, ns * nm, nmag, e.size, model.probes.n * ns, n)
    buf: Chunk | None = None
    slot_max = np.zeros((ns, phi_obs.shape[0]))
    peaks: list[np.ndarray] = []
    released = 0
    passes_total = passes_max = steps = 0
    r0 = 0
    record = settings.support_record
    left: tuple[np.ndarray, np.ndarray] | None = None  # slots at a boundary, before release
    for b in range(int(n_units)):
        k0 = 0
        while k0 < n:
            m = min(piece, n - k0)
            start = b * n + k0
            ch, done = advance_chunk(system, sch, m, dt, b * Lu + k0 * (speed * dt), speed,
                                     y, yd, q, qd, model=model, e=e, kernel=settings.kernel,
                                     out=buf, support_record=record,
                                     **_left_state(left if k0 == 0 else None, q, qd))
            if buf is None:
                buf = ch
            steps += m
            check_piece(done, m, (y, yd, q, qd), f"in unit {b} at speed {speed:g} m/s", dt)
            passes_total += int(ch.passes.sum())
            passes_max = max(passes_max, int(ch.passes.max()))
            kept = slice((-start) % every, m, every)
            cnt = len(range(*kept.indices(m)))
            for name, arr in out.items():
                arr[r0:r0 + cnt] = getattr(ch, name)[kept]
            if not rigid:
                w_obs = np.einsum("tsn,on->tso", ch.q, phi_obs)
                slot_max = np.maximum(slot_max, np.abs(w_obs).max(axis=0))
            r0 += cnt
            k0 += m
        x_rear = (b + 1) * Lu - veh.length_loaded
        left = None
        while (released + 1) * Lu <= x_rear + 1e-9 * Lu:
            s = released % ns
            left = _keep_left(left, s, q, qd)
            if rigid:
                peaks.append(np.zeros(phi_obs.shape[0]))
            else:
                peak, _, _ = free_decay_peak(q[s].copy(), qd[s].copy(), md.freq_rad,
                                             md.damping_ratio, phi_obs, dt,
                                             start_max=slot_max[s])
                peaks.append(np.maximum(slot_max[s], peak))
            q[s] = 0.0
            qd[s] = 0.0
            slot_max[s] = 0.0
            released += 1
        if progress is not None:
            progress(b + 1, int(n_units), 0.0)
    return PassageRun(
        y=out["y"], yd=out["yd"], ydd=out["ydd"], force=out["force"], u=out["u"],
        record_every=every,
        unit_peaks=np.array(peaks) if peaks else np.zeros((0, phi_obs.shape[0])),
        units_simulated=int(n_units), rhs_evals=sch.rhs_per_pass * passes_total,
        passes_total=passes_total, passes_max=passes_max, steps=steps)
