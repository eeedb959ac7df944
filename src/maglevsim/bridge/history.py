"""What a bridge engineer reads from a run: histories along a unit.

From a unit's modal history (``Result.unit_modal`` over ``Result.unit_time`` for a steady
run's reported unit, ``UnitResponse.unit_modal`` for any unit of a single passage: its passage,
then its free vibration after the train has left) and the recorded interface forces
(``magnet_force``; magnet ``j`` at ``x_j(t) = v t - d_j`` in a steady run, at the recorded
front position minus ``d_j`` in a passage, :attr:`Vehicle.magnet_offsets`):

* ``w = sum q_n phi_n``, ``w' = sum q_n phi_n'``, ``M = EI sum q_n phi_n''``,
  ``V = EI sum q_n phi_n'''`` (signs: :mod:`maglevsim.bridge.beam`);
* support reactions ``R_k = EI sum q_n [phi_n'''(x_k+) - phi_n'''(x_k-)]``;
* deck acceleration ``a = sum q_n'' phi_n`` with ``q_n''`` from the modal equations (Eq. 25)
  and the recorded forces, ``q_n'' = (1/(m L)) sum_j F_j phi_n(x_j) - 2 zeta_n w_n q_n' -
  w_n^2 q_n``; ``q_n'`` recorded by a passage; for a steady run (not kept) by fourth-order
  central differences of ``q_n`` (error ``(w_n h)^4 / 30`` relative, ``h`` the record step; it
  enters only through the damping term), the unit being at rest before the front magnet
  enters it.

**Static (mode-acceleration) correction** (``static_correction=True``): the truncated higher
modes respond quasi-statically to the instantaneous loads, so their contribution is the exact
static response minus the static response of the retained modes,
``X_corr(x, t) = sum_j F_j(t) [G_X(x, x_j) - sum_n phi_n(x_j) X_n(x) / (m L w_n^2)]``, with
``G_X`` the closed-form influence line (:func:`.beam.static_influence`). Added to w, w', M, V and
the reactions (not to the deck acceleration, which has no static part). With it the sum of the
reactions satisfies the unit's equilibrium exactly: ``sum_k R_k = -sum_j F_j + m int (a +
damping) dx``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError, Shown, check_bool, check_int, check_numbers
from .beam import (
    QUANTITIES,
    modal_stiffness,
    shape_derivatives,
    static_influence,
    static_reactions,
    support_positions,
)

__all__ = ["UnitHistory", "unit_history", "modal_history", "loads_on_unit", "modal_velocity",
           "passage_unit"]


@dataclass(frozen=True, eq=False)
class UnitHistory:
    """Histories of one unit at positions ``x`` (arrays (n_x, n_t); reactions (n_supports, n_t)).

    Attributes
    ----------
    x : ndarray, m
    time : ndarray, s
    deflection, slope, moment, shear, acceleration : ndarray
        m, rad, N m (sagging positive), N (dM/dx), m/s^2 (upward).
    reactions : ndarray
        Support reactions, N, upward positive, at :attr:`supports`.
    supports : ndarray, m
    load_positions : ndarray, (n_magnets, n_t), m
        Magnet positions relative to the unit's start.
    forces : ndarray, (n_magnets, n_t), N
        Forces of the magnets on the guideway (0 once the train has left), upward positive.
    modal_velocity, modal_acceleration : ndarray, (n_modes, n_t)
        q' (m/s, differences) and q'' (m/s^2, modal equations).
    n_modes : int
    static_correction : bool
    """

    x: np.ndarray
    time: np.ndarray
    deflection: np.ndarray
    slope: np.ndarray
    moment: np.ndarray
    shear: np.ndarray
    acceleration: np.ndarray
    reactions: np.ndarray
    supports: np.ndarray
    load_positions: np.ndarray
    forces: np.ndarray
    modal_velocity: np.ndarray
    modal_acceleration: np.ndarray
    n_modes: int
    static_correction: bool

    def get(self, quantity: str) -> np.ndarray:
        """The history of one of ``deflection, slope, moment, shear, acceleration``."""
        return getattr(self, quantity)


def loads_on_unit(result, unit=None) -> tuple[np.ndarray, np.ndarray, float]:
    """Positions (relative to the unit) and forces of the magnets over the unit's history.

    Parameters
    ----------
    result : Result or PassageResult
        A steady run (its reported unit) or a single passage (:mod:`maglevsim.runs.passage`).
    unit : int or UnitResponse, optional
        For a passage: the unit (its index in ``result.units``, or the response itself).

    Returns
    -------
    positions : ndarray, (n_magnets, n_u), m
        Steady run: magnet j at ``v t - d_j``. Passage: the **recorded** front position
        ``PassageResult.position`` (any speed profile) minus ``d_j``; during the free vibration
        (no load) interpolated on the record, beyond its end at the last speed.
    forces : ndarray, (n_magnets, n_u), N
        ``magnet_force`` during the passage, 0 during the free vibration.
    unit_start : float
        Position of the unit's start along the guideway, m.
    """
    if unit is not None or not hasattr(result, "unit_time"):
        return _passage_loads(result, unit)
    gw, veh = result.case.guideway, result.case.vehicle
    t = np.asarray(result.unit_time)
    n_pass = int(np.searchsorted(t, result.time[-1], side="right"))
    lu = gw.unit_length
    k = np.floor(result.speed * t[0] / lu + 1e-6)  # the unit the front magnet entered at t[0]
    start = float(k * lu)
    pos = result.speed * t[None, :] - veh.magnet_offsets[:, None] - start
    forces = np.zeros((veh.n_magnets_total, t.size))
    forces[:, :n_pass] = result.magnet_force[:, result.time.size - n_pass:]
    return pos, forces, start


def passage_unit(result, unit):
    """The :class:`~maglevsim.runs.passage.UnitResponse` of ``result`` named by ``unit`` (its index
    or itself); a one-line :class:`ParameterError` otherwise."""
    from ..runs.passage import PassageResult, UnitResponse

    if not isinstance(result, PassageResult):
        raise ParameterError("result", Shown(f"<{type(result).__name__}>"),
                             "a maglevsim.Result or a maglevsim.runs.passage.PassageResult")
    if isinstance(unit, UnitResponse):
        if not any(unit is u for u in result.units):
            raise ParameterError("unit", Shown(f"<UnitResponse {unit.index}>"),
                                 "a unit of this passage")
        return unit
    n = len(result.units)
    if unit is None:
        raise ParameterError("unit", None, f"the index of a unit of the passage (0 to {n - 1})")
    return result.units[check_int("unit", unit, 0, n - 1)]


def _passage_loads(result, unit) -> tuple[np.ndarray, np.ndarray, float]:
    """:func:`loads_on_unit` of a passage unit: the loaded samples of ``unit_time`` are the
    run's own step starts (``PassageResult.time``), so positions and forces are the recorded
    ones at those samples."""
    u = passage_unit(result, unit)
    offsets = np.asarray(result.case.vehicle.magnet_offsets, float)
    t = np.asarray(u.unit_time)
    n_pass = int(np.searchsorted(t, u.released_at, side="left"))
    i0 = int(np.searchsorted(result.time, t[0], side="left"))
    if not np.array_equal(result.time[i0:i0 + n_pass], t[:n_pass]):  # pragma: no cover
        raise AssertionError(f"unit {u.index}: its loaded samples are not the run's steps")
    front = np.empty(t.size)
    front[:n_pass] = result.position[i0:i0 + n_pass]
    rest = t[n_pass:]  # free vibration: no load, positions for the record only
    end = float(result.time[-1])
    front[n_pass:] = np.where(rest <= end, np.interp(rest, result.time, result.position),
                              result.position[-1] + result.speed[-1] * (rest - end))
    pos = front[None, :] - offsets[:, None] - u.start
    forces = np.zeros((offsets.size, t.size))
    forces[:, :n_pass] = result.magnet_force[:, i0:i0 + n_pass]
    return pos, forces, float(u.start)


def modal_velocity(q: np.ndarray, h: float) -> np.ndarray:
    """``dq/dt`` by fourth-order central differences, zero history before the first sample.

    ``q`` is (n_modes, n_t) at spacing ``h``; the last two samples use the fourth-order
    one-sided formulas.
    """
    n = q.shape[1]
    if n < 5:
        raise ParameterError("unit_time", n, "at least 5 samples of the unit's history")
    p = np.concatenate([np.zeros((q.shape[0], 2)), q, np.zeros((q.shape[0], 2))], axis=1)
    d = (p[:, :-4] - 8 * p[:, 1:-3] + 8 * p[:, 3:-1] - p[:, 4:]) / (12.0 * h)
    # the last two samples: backward differences of fourth order
    for i in (n - 2, n - 1):
        s = q[:, i - 4:i + 1]
        d[:, i] = (3 * s[:, 0] - 16 * s[:, 1] + 36 * s[:, 2] - 48 * s[:, 3] + 25 * s[:, 4]) / (
            12.0 * h)
    return d


def _check_x(guideway, x) -> np.ndarray:
    lu = guideway.unit_length
    allowed = f"positions within the unit, in [0, {lu:g}] m"
    xs = np.atleast_1d(np.asarray(check_numbers("x", x, scalar=True, allowed=allowed),
                                  dtype=float))
    bad = (xs < 0) | (xs > lu)
    if xs.size == 0 or bad.any():
        raise ParameterError("x", float(xs[bad][0]) if bad.any() else [], allowed)
    return xs


def _static_part(gw, nm, x, pos, forces, what: str) -> np.ndarray:
    """``sum_j F_j [G(x, x_j) - sum_n phi_n(x_j) X_n(x) / k_n]`` for ``what`` in QUANTITIES or
    ``"reactions"``: (n_x or n_supports, n_t)."""
    k = modal_stiffness(gw, nm)
    if what == "reactions":
        sup = support_positions(gw)
        ei = gw.bending_stiffness
        d = _jumps(gw, nm) * ei  # (n_supports, n_modes)
        n_out = sup.size
    else:
        order = QUANTITIES[what][0]
        d = shape_derivatives(gw, x, order, n_modes=nm).T * (gw.bending_stiffness
                                                             if order >= 2 else 1.0)
        n_out = x.size
    out = np.zeros((n_out, pos.shape[1]))
    lu = gw.unit_length
    for j in range(pos.shape[0]):
        on = np.flatnonzero((pos[j] >= 0) & (pos[j] <= lu) & (forces[j] != 0))
        if on.size == 0:
            continue
        a = pos[j, on]
        exact = (static_reactions(gw, a) if what == "reactions"
                 else static_influence(gw, x, a, what))
        phi_a = shape_derivatives(gw, a, 0, n_modes=nm)  # (nm, n_on)
        modal = d @ (phi_a / k[:, None])
        out[:, on] += (exact - modal) * forces[j, on][None, :]
    return out


def _jumps(gw, nm) -> np.ndarray:
    """``phi_n'''(x_k+) - phi_n'''(x_k-)`` at each support, (n_supports, n_modes), 1/m^3."""
    sup = support_positions(gw)
    right = shape_derivatives(gw, sup, 3, n_modes=nm, side=+1)
    left = shape_derivatives(gw, sup, 3, n_modes=nm, side=-1)
    right[:, -1] = 0.0  # beyond the last support
    left[:, 0] = 0.0  # before the first
    return (right - left).T


def unit_history(result, x=None, *, unit=None, n_modes: int | None = None,
                 static_correction: bool = False) -> UnitHistory:
    """Deflection, slope, moment, shear, deck acceleration and reactions of a unit.

    One code path for a steady run's reported unit and for any unit of a single passage:
    only the unit's data (:func:`loads_on_unit`; ``q'`` recorded by a passage, by differences
    for a steady run) differ.

    Parameters
    ----------
    result : Result or PassageResult
    x : array_like, optional
        Positions within the unit, m (default 40 intervals per span).
    unit : int or UnitResponse, optional
        For a passage: which unit (index in ``result.units``); not for a steady run.
    n_modes : int, optional
        Use only the leading modes (default all of the unit's): for convergence studies.
    static_correction : bool
        Add the static response of the truncated modes (module docstring).

    Returns
    -------
    UnitHistory
    """
    if unit is None and hasattr(result, "unit_time"):  # a steady run's reported unit
        gw = result.case.guideway
        t = np.asarray(result.unit_time)
        q_all = np.asarray(result.unit_modal)
        qd_all = None
    else:
        u = passage_unit(result, unit)
        gw = u.guideway
        t = np.asarray(u.unit_time)
        q_all = np.asarray(u.unit_modal)
        qd_all = np.asarray(u.unit_modal_velocity)
    nm = gw.n_modes if n_modes is None else check_int("n_modes", n_modes, 1, gw.n_modes)
    static_correction = check_bool("static_correction", static_correction)
    xs = (np.linspace(0.0, gw.unit_length, 40 * gw.n_spans + 1) if x is None
          else _check_x(gw, x))
    q = q_all[:nm]
    pos, forces, _ = loads_on_unit(result, unit)
    if qd_all is None:
        h = float(t[1] - t[0])
        qd = modal_velocity(q, h)
    else:
        qd = qd_all[:nm]
    return modal_history(gw, t, q, qd, pos, forces, xs, nm, static_correction)


def modal_history(gw, t, q, qd, pos, forces, xs, nm: int,
                  static_correction: bool) -> UnitHistory:
    """The histories of one unit from its modal history and the loads on it (arrays, SI).

    Parameters
    ----------
    gw : Guideway
        The unit.
    t : ndarray, (n_t,), s
    q, qd : ndarray, (nm, n_t)
        Modal coordinates (m) and their time derivatives (m/s).
    pos, forces : ndarray, (n_magnets, n_t)
        Load positions relative to the unit's start (m) and forces (N, upward positive; 0
        when a magnet is not on the unit).
    xs : ndarray
        Positions within the unit, m (checked by the caller).
    nm : int
        Leading modes used.
    static_correction : bool

    Returns
    -------
    UnitHistory
    """
    md = gw.modes
    w, z = md.freq_rad[:nm, None], md.damping_ratio[:nm, None]
    phi_loads = np.zeros((nm, t.size))
    for j in range(pos.shape[0]):
        phi_loads += shape_derivatives(gw, pos[j], 0, n_modes=nm) * forces[j][None, :]
    qdd = phi_loads / (gw.mass_per_length * gw.span_length) - 2 * z * w * qd - w**2 * q
    ei = gw.bending_stiffness
    out: dict[str, np.ndarray] = {}
    for name, (order, _units) in QUANTITIES.items():
        d = shape_derivatives(gw, xs, order, n_modes=nm)
        out[name] = d.T @ q * (ei if order >= 2 else 1.0)
    out["acceleration"] = shape_derivatives(gw, xs, 0, n_modes=nm).T @ qdd
    reactions = ei * (_jumps(gw, nm) @ q)
    if static_correction:
        for name in QUANTITIES:
            out[name] = out[name] + _static_part(gw, nm, xs, pos, forces, name)
        reactions = reactions + _static_part(gw, nm, xs, pos, forces, "reactions")
    return UnitHistory(x=xs, time=t, reactions=reactions, supports=support_positions(gw),
                       load_positions=pos, forces=forces, n_modes=nm,
                       static_correction=static_correction, modal_acceleration=qdd,
                       modal_velocity=qd, **out)
