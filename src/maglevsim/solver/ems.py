"""EMS magnets in the kernel: their parameter rows, the static equilibrium, the step, outputs.

The physics (gap, force, coil, controllers) is written once, in the kernel's extension points
(``solver/hooks.py``: ``interface_force`` and ``extra_rhs`` of kind 2, ``ems_law``); this module
builds their containers from a :class:`~maglevsim.Case` with ``Case.ems`` set and evaluates the
recorded outputs with the same compiled formulas (``hooks.ems_outputs``). Equations and the gap's
sign convention: :mod:`maglevsim.model.ems`.

Static equilibrium (the run's start, exact): the vehicle at ``Vehicle.static_equilibrium()``
(its internal statics only depend on the magnet forces, which the EMS magnets carry as the
passive primary does: ``W_m = -static_magnet_forces()[m]``), the units under those static
loads (modal statics ``q_n = sum_m F_m phi_n(x_m) / (m L w_n^2)``), every current at
``i0 = delta0 sqrt(W_m / C_e)`` and ``delta_ref`` chosen so that every gap is ``delta0``.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError
from ..model.case import Case
from ..model.ems import EmsSuspension

__all__ = ["EMS_PARAMS", "magnet_label", "static_loads", "ems_params", "static_state",
           "default_step", "outputs", "guideway_rates", "EMS_LAMBDA_DT"]

#: the columns of an EMS magnet's parameter row (``solver/hooks.py`` reads them by index)
EMS_PARAMS = ("coefficient", "gap_ref", "nominal_gap", "i0", "resistance", "current_max",
              "voltage_max", "law", "kp", "kd", "rate", "current_gain", "ki",
              "derivative_filter", "current_lag", "anti_windup")

#: largest |lambda| dt of the fastest EMS time scale in the automatic step (accuracy; an
#: assumption of the same kind as ``solver.timestep.VEHICLE_LAMBDA_DT``)
EMS_LAMBDA_DT = 0.05


def magnet_label(vehicle, m: int) -> str:
    """``"magnet 3 of car 1"`` for the flat magnet index ``m`` (0-based)."""
    return f"magnet {m % vehicle.n_magnets + 1} of car {m // vehicle.n_magnets + 1}"


def _ems(case: Case) -> EmsSuspension:
    if case.ems is None:
        raise ParameterError("case.ems", None, "an EmsSuspension (the case has no EMS magnets)")
    return case.ems


def static_loads(case: Case) -> np.ndarray:
    """Static load W_m (N, > 0) each magnet carries: ``-Vehicle.static_magnet_forces()``."""
    return -np.asarray(case.vehicle.static_magnet_forces(), dtype=float)


def ems_params(case: Case, gap_ref: np.ndarray) -> np.ndarray:
    """The kernel's parameter rows (n_magnets, 16), columns :data:`EMS_PARAMS`.

    Raises
    ------
    ParameterError
        ``current_max`` when a magnet's static load needs more current (naming the magnet and
        by how much; :meth:`EmsMagnet.equilibrium_current`).
    """
    ems = _ems(case)
    mag, ctl = ems.magnet, ems.controller
    veh = case.vehicle
    loads = static_loads(case)
    rows = np.empty((veh.n_magnets_total, len(EMS_PARAMS)))
    for m, w in enumerate(loads):
        try:
            i0 = mag.equilibrium_current(float(w), magnet_label(veh, m))
        except ParameterError as exc:
            raise exc.at("ems.magnet." + exc.name) from None
        rows[m] = (mag.coefficient, gap_ref[m], mag.nominal_gap, i0, mag.resistance,
                   mag.current_max, mag.voltage_max, 0.0 if ctl.law == "pd" else 1.0, ctl.kp,
                   ctl.kd, 0.0 if ctl.rate == "gap" else 1.0, ctl.current_gain, ctl.ki,
                   ctl.derivative_filter, ctl.current_lag, 1.0 if ctl.anti_windup else 0.0)
    return rows


def _magnet_shapes(guideway, x: np.ndarray, n_slots: int):
    """Slots (-1: on the rigid approach, x < 0), shapes and slopes (nmag, nm) at positions x."""
    lu = guideway.unit_length
    unit = np.floor(x / lu)
    on = x >= 0.0
    local = np.where(on, x - unit * lu, 0.0)
    phi, dphi = guideway.shapes(local)
    phi = np.where(on[None, :], phi, 0.0).T
    dphi = np.where(on[None, :], dphi, 0.0).T
    slot = np.where(on, unit.astype(np.int64) % n_slots, -1)
    return slot, np.ascontiguousarray(phi), np.ascontiguousarray(dphi)


def static_state(case: Case, x_front: float, n_slots: int):
    """The exact static equilibrium with the front magnet at ``x_front`` (m).

    Returns ``(y, q, u, params, e)``: vehicle displacements (nv,), modal displacements
    (n_slots, nm), the guideway input under each magnet (nmag,), the parameter rows and the
    extra states (nmag * 7,) at rest (currents i0, the rest zero).
    """
    veh, gw = case.vehicle, case.guideway
    y = veh.static_equilibrium()
    x = x_front - veh.magnet_offsets
    slot, phi, _ = _magnet_shapes(gw, x, n_slots)
    fstat = -static_loads(case)  # force on the guideway, upward positive
    w2 = gw.modes.freq_rad ** 2
    ml = gw.mass_per_length * gw.span_length
    q = np.zeros((n_slots, gw.n_modes))
    for m in range(x.size):
        if slot[m] >= 0:
            q[slot[m]] += fstat[m] * phi[m] / (ml * w2)
    u = np.array([q[slot[m]] @ phi[m] if slot[m] >= 0 else 0.0 for m in range(x.size)])
    gap_ref = _ems(case).magnet.nominal_gap - u + y[veh.magnet_dof]  # Eq. (G1): delta = delta0
    params = ems_params(case, gap_ref)
    from .model import EMS_STATES

    e = np.zeros((x.size, len(EMS_STATES)))
    e[:, 0] = params[:, 3]
    return y, q, u, params, e.reshape(-1)


def default_step(case: Case) -> tuple[float, str]:
    """The automatic step (s) of an EMS run and what set it.

    The smallest of: a period of the highest guideway mode over 20 steps and 0.3 over the
    fastest vehicle eigenvalue (the passive run's accuracy criteria,
    ``solver.timestep``), and :data:`EMS_LAMBDA_DT` over the fastest EMS time scale: the
    current loop ``k_I / L0`` ("pd"), ``1 / T_c`` and ``1 / T_f`` ("pid"), the magnet's
    closed-loop frequency ``sqrt((k_F k_p + |dF/d delta|) / m_p)`` and rate ``k_F k_d / m_p``
    (``k_F = 2 F / i0`` the current gain). RK4 is stable far below these (|lambda| dt <= 2.6 on
    the left half-plane).
    """
    from .timestep import STEPS_PER_MODE_PERIOD, VEHICLE_LAMBDA_DT

    ems = _ems(case)
    mag, ctl = ems.magnet, ems.controller
    veh, gw = case.vehicle, case.guideway
    w = float(np.max(static_loads(case)))
    i0 = mag.equilibrium_current(w)
    kf = 2.0 * w / i0
    mp = float(veh.magnet_mass)
    lam = {"current loop": (ctl.current_gain + mag.resistance) / mag.inductance(mag.nominal_gap)}
    if ctl.law == "pid":
        lam = {"current lag": 1.0 / ctl.current_lag, "derivative filter":
               1.0 / ctl.derivative_filter}
    lam["magnet closed loop"] = math.sqrt((kf * ctl.kp + 2.0 * w / mag.nominal_gap) / mp)
    lam["magnet rate feedback"] = kf * ctl.kd / mp
    cands = {name: EMS_LAMBDA_DT / v for name, v in lam.items() if v > 0}
    cands["highest guideway mode"] = (2 * math.pi / float(gw.modes.freq_rad.max())
                                      / STEPS_PER_MODE_PERIOD)
    cands["vehicle suspension"] = VEHICLE_LAMBDA_DT / float(np.abs(_free_vehicle_eigs(veh)).max())
    name = min(cands, key=lambda k: cands[k])
    return float(cands[name]), name


def _free_vehicle_eigs(veh) -> np.ndarray:
    """Eigenvalues (rad/s) of the vehicle without its primary (the EMS magnets replace it)."""
    M, C, K = veh.matrices()
    dof = veh.magnet_dof
    K = K.copy()
    C = C.copy()
    K[dof, dof] -= veh.primary_stiffness
    C[dof, dof] -= veh.primary_damping
    n = veh.n_dof
    minv = 1.0 / np.diag(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-minv[:, None] * K, -minv[:, None] * C]])
    return np.linalg.eigvals(A)


def guideway_rates(guideway, x: np.ndarray, speed: float, q: np.ndarray, qd: np.ndarray,
                   r: np.ndarray | None = None, dr: np.ndarray | None = None):
    """``u`` and ``u'`` (m, m/s) under magnets at positions ``x`` (n, nmag) from the modal
    histories ``q, qd`` (n, n_slots, nm): ``u = sum q phi + r``,
    ``u' = sum q' phi + v (sum q phi' + r')`` (the kernel's interface, rk4.py)."""
    n, nmag = x.shape
    ns = q.shape[1]
    u = np.zeros((n, nmag))
    ud = np.zeros((n, nmag))
    for m in range(nmag):
        slot, phi, dphi = _magnet_shapes(guideway, x[:, m], ns)
        on = slot >= 0
        idx = np.nonzero(on)[0]
        qs = q[idx, slot[idx]]
        qds = qd[idx, slot[idx]]
        u[idx, m] = np.einsum("tn,tn->t", qs, phi[idx])
        ud[idx, m] = (np.einsum("tn,tn->t", qds, phi[idx])
                      + speed * np.einsum("tn,tn->t", qs, dphi[idx]))
    if r is not None and dr is not None:
        u = u + r
        ud = ud + speed * dr
    return u, ud


def outputs(params: np.ndarray, mag_dof: np.ndarray, y: np.ndarray, yd: np.ndarray,
            u: np.ndarray, ud: np.ndarray, e: np.ndarray) -> np.ndarray:
    """Gap, gap rate, current, voltage, force (n, nmag, 5) with the kernel's formulas
    (``hooks.ems_outputs``); inputs with the step first."""
    from .hooks import ems_outputs
    from .model import EMS_STATES

    f = np.ascontiguousarray
    out = np.empty((y.shape[0], mag_dof.size, 5))
    ems_outputs(f(params), f(mag_dof, dtype=np.int64), f(y), f(yd), f(u), f(ud), f(e),
                len(EMS_STATES), out)
    return out
