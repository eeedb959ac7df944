"""The kernel's extension points: small numba functions inlined into :mod:`.rk4`.

Each takes its container from :mod:`.model` and dispatches on its ``kind``; ``kind = 0`` is
the no-op default (the passive Cai-Chen model, unchanged bit for bit). A new model adds a kind
code in :mod:`.model`, a branch here and a test; the RK4 core does not change. What each hook
must return, in which units, is written in ``docs/architecture.md`` ("The kernel contract").
"""

from __future__ import annotations

import math

from numba import njit

from . import _cache  # noqa: F401  (cache keyed on all kernel sources: before any @njit)

__all__ = ["front_position", "front_speed", "input_at", "interface_force", "extra_rhs",
           "shape_eval"]


# ------------------------------------------------------------------ 4: motion x(t)
# Hooks take their container's fields (unpacked once per kernel call: reading an array from a
# named tuple inside the step loop would cost a reference count each time).
@njit(cache=True, inline="always")
def front_position(kind, x0, v0, accel, dt, i, frac):
    """Front magnet's position (m) at ``t = dt (i + frac)`` of the call (:class:`.Motion`)."""
    if kind == 0:
        return x0 + v0 * dt * (i + frac)
    t = dt * (i + frac)
    return x0 + v0 * t + 0.5 * accel * t * t


@njit(cache=True, inline="always")
def front_speed(kind, v0, accel, dt, i, frac):
    """Speed (m/s) at ``t = dt (i + frac)`` of the call (:class:`.Motion`)."""
    if kind == 0:
        return v0
    return v0 + accel * (dt * (i + frac))


# ------------------------------------------------------------------ 3: guideway input r(x)
@njit(cache=True, inline="always")
def input_at(kind, x0, dx, r, dr, x):
    """``(r, r')`` (m, 1) of the guideway input (:class:`.GuidewayInput`) at ``x`` (m); zero
    outside the sampled range."""
    if kind == 0:
        return 0.0, 0.0
    s = (x - x0) / dx
    j = int(math.floor(s))
    if j < 0 or j >= r.size - 1:
        return 0.0, 0.0
    w = s - j
    return (1.0 - w) * r[j] + w * r[j + 1], (1.0 - w) * dr[j] + w * dr[j + 1]


# ------------------------------------------------------------------ 2: interface force
@njit(cache=True, inline="always")
def interface_force(kind, params, m, kp, cp, kpm, cpm, minv, yv, ydv, u, ud, S, k, eo):
    """Force of magnet ``m`` on the guideway (N, upward positive) and the acceleration it
    adds to the magnet's DOF (m/s^2) (:class:`.Interface`).

    ``kp, cp, kpm, cpm, minv``: the magnet's primary constants (N/m, N s/m, 1/s^2, 1/s, 1/kg);
    ``yv, ydv``: its displacement and velocity; ``u, ud``: the guideway input under it
    (deflection plus r, and their total time derivative); ``S[k, eo:]``: its extra states at
    stage ``k`` (``S``: the stage values of the flat state).
    Linear default: ``F = k_p (y - u) + c_p (y' - u')``; its vehicle part ``-k_p y - c_p y'`` is
    in the vehicle matrices, so the magnet gets ``(k_p u + c_p u') / m_p`` here.
    """
    if kind == 0:
        return kp * (yv - u) + cp * (ydv - ud), kpm * u + cpm * ud
    f = kp * (yv - u) + cp * (ydv - ud)
    return f, -f * minv


# ------------------------------------------------------------------ 1: extra vehicle states
@njit(cache=True, inline="always")
def extra_rhs(kind, params, m, yv, ydv, u, ud, S, k, eo, D):
    """Derivatives of magnet ``m``'s extra states ``S[k, eo : eo + per_magnet]`` at stage ``k``
    into ``D[k, eo:]``
    (:class:`.ExtraStates`).

    Gap integral: ``d/dt e = (y - u) - params[m, 0]``, the deviation of the gap from its
    static value (m; e in m s), the state a controller's integral term needs.
    """
    if kind == 1:
        D[k, eo] = (yv - u) - params[m, 0]


# ------------------------------------------------------------------ mode shapes
@njit(cache=True, inline="always")
def shape_eval(xi, span, kind, lam, amp, slam, phi, dphi, row):
    """Shapes (1) and slopes (1/m) of all modes at local position ``xi`` (m) of a unit into
    row ``row`` of ``phi`` and ``dphi`` (simply supported sines, or the symmetric modes of the
    two-span unit: ``guideway.py``)."""
    for n in range(lam.size):
        if kind[n] == 0:
            arg = lam[n] * xi / span
            phi[row, n] = amp[n] * math.sin(arg)
            dphi[row, n] = amp[n] * lam[n] / span * math.cos(arg)
        else:
            if xi > span:
                s = (2.0 * span - xi) / span
                sgn = -1.0
            else:
                s = xi / span
                sgn = 1.0
            la = lam[n]
            den = 1.0 - math.exp(-2.0 * la)
            a = math.exp(la * (s - 1.0))
            b = math.exp(-la * (s + 1.0))
            phi[row, n] = amp[n] * (math.sin(la * s) - slam[n] * (a - b) / den)
            dphi[row, n] = sgn * amp[n] * la / span * (math.cos(la * s) - slam[n] * (a + b) / den)
