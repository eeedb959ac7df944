"""Free vibration of a guideway unit after the vehicle has left it (exact modal solution).

Each mode decays as a damped oscillator::

    q(t) = exp(-zeta w t) [q0 cos(w_d t) + (q0' + zeta w q0) / w_d sin(w_d t)],
    w_d = w sqrt(1 - zeta^2)

The maximum of ``|w(x_obs, t)|`` is found by sampling at the integration step, block by block,
until the envelope ``sum_n |phi_n(x_obs)| A_n exp(-zeta_n w_n t)`` falls below the largest value
found (then no later sample can exceed it), capped at ``max_periods`` fundamental periods for an
undamped guideway.
"""

from __future__ import annotations

import numpy as np


def free_response(q0: np.ndarray, qd0: np.ndarray, w: np.ndarray, zeta: np.ndarray,
                  t: np.ndarray) -> np.ndarray:
    """Modal coordinates ``q(t)`` of free vibration, shape (n_modes, len(t)), m."""
    wd = w * np.sqrt(1.0 - zeta**2)
    env, cos, sin = _basis(w, zeta, t)
    b = (qd0 + zeta * w * q0) / wd
    return env * (q0[:, None] * cos + b[:, None] * sin)


def _basis(w: np.ndarray, zeta: np.ndarray, t: np.ndarray) -> tuple:
    """``exp(-zeta w t)``, ``cos(w_d t)``, ``sin(w_d t)`` (n_modes, len(t)); the same for every
    unit released in a run (same modes, same sample times), so kept for the last few grids."""
    key = (w.tobytes(), zeta.tobytes(), t.tobytes())
    hit = _BASES.get(key)
    if hit is None:
        wd = w * np.sqrt(1.0 - zeta**2)
        arg = np.outer(wd, t)
        hit = (np.exp(-np.outer(zeta * w, t)), np.cos(arg), np.sin(arg))
        if 3 * arg.nbytes > _BASIS_MAX_BYTES:
            return hit
        if len(_BASES) >= _BASES_KEPT:
            _BASES.pop(next(iter(_BASES)))
        _BASES[key] = hit
    return hit


#: sample grids whose basis is kept (a run uses one or two blocks of its grid)
_BASES_KEPT = 4
#: a basis larger than this (bytes) is not kept
_BASIS_MAX_BYTES = 16 * 2**20
_BASES: dict = {}


def free_decay_peak(q0: np.ndarray, qd0: np.ndarray, w: np.ndarray, zeta: np.ndarray,
                    phi_obs: np.ndarray, dt: float, start_max: np.ndarray | None = None,
                    max_periods: float = 50.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Largest ``|w|`` at the observation points during free vibration.

    Parameters
    ----------
    q0, qd0 : ndarray, (n_modes,)
        Modal state when the unit is released, m and m/s.
    w, zeta : ndarray, (n_modes,)
        Circular frequencies (rad/s) and damping ratios.
    phi_obs : ndarray, (n_obs, n_modes)
        Shapes at the observation points.
    dt : float
        Sampling step, s (the integration step).
    start_max : ndarray, (n_obs,), optional
        Largest value already seen (the loaded phase); the search stops once the envelope is
        below the larger of it and the free-vibration maximum.
    max_periods : float
        Cap on the search, in fundamental periods.

    Returns
    -------
    peak : ndarray, (n_obs,)
        Largest |w| in free vibration, m.
    t : ndarray
        Sample times searched, s (from release).
    q : ndarray, (n_modes, len(t))
        Modal coordinates at those times, m.
    """
    n_obs = phi_obs.shape[0]
    best = np.zeros(n_obs)
    floor = np.zeros(n_obs) if start_max is None else np.asarray(start_max, float)
    wd = w * np.sqrt(1.0 - zeta**2)
    amp = np.sqrt(q0**2 + ((qd0 + zeta * w * q0) / wd) ** 2)
    period = 2 * np.pi / w.min()
    block = max(8, int(np.ceil(period / dt)))
    n_max = int(np.ceil(max_periods * period / dt))
    ts, qs = [], []
    k0 = 0
    while k0 < n_max:
        t = (k0 + np.arange(block)) * dt
        q = free_response(q0, qd0, w, zeta, t)
        ts.append(t)
        qs.append(q)
        best = np.maximum(best, np.abs(phi_obs @ q).max(axis=1))
        k0 += block
        envelope = np.abs(phi_obs) @ (amp * np.exp(-zeta * w * k0 * dt))
        if np.all(envelope <= np.maximum(best, floor)):
            break
    return best, np.concatenate(ts), np.concatenate(qs, axis=1)
