"""Linear stability of EMS levitation about the static equilibrium (issue 13, part D).

Equations and sign convention are those of :mod:`maglevsim.model.ems` (G1, M1-M4, C1-C4).
The system: the vehicle of :class:`maglevsim.Vehicle` (car bodies, magnets, secondary and
intercar suspensions; its linear primary is taken out) hanging on EMS magnets
(:class:`maglevsim.model.ems.EmsMagnet`) held by a gap controller
(:class:`maglevsim.model.ems.GapController`), on a rigid guideway or at rest on a flexible
one (the modes of every unit a magnet stands on). Nonlinear equations (SI, heave positive up;
``y`` the vehicle displacements of :class:`~maglevsim.Vehicle`, ``q`` the modal coordinates of
the loaded units, ``P`` the rows of the magnet DOFs, ``Phi`` the mode shapes at the magnets)::

    gap      delta = delta_ref + Phi q - P y         (L1; delta_ref: the static gap is delta0)
    force    F = C_e (i / delta)^2,  C_e = mu0 N^2 A / 4      (L2; up on the magnet)
    vehicle  M y'' = f_g - C0 y' - K0 y + P^T F      (L3; C0, K0 without k_p, c_p)
    guideway q'' = -Omega^2 q - 2 Z Omega q' - Phi^T F / (m L)             (L4)
    coil     d(L i)/dt = u - R i,  L = 2 C_e / delta, so
             i' = (u - R i) delta / (2 C_e) + (i / delta) delta'            (L5)
    "pd"     u = R i + k_I (i_ref - i),  i_ref = i0 + k_p (delta - delta0) + k_d r   (L6)
             r = delta' (rate "gap") or -P y' (rate "absolute": the gap rate over a rigid
             guideway, i.e. minus the magnet's absolute velocity)
    "pid"    i_ref = i0 + k_p e + k_i s + k_d r_f,  e = delta - delta0,
             s' = e,  r_f' = (r - r_f) / T_f,  i' = (i_ref - i) / T_c       (L7)

The state is ``z = [y, y', q, q', i, controller states]`` (:attr:`LinearSystem.labels`).
The equilibrium is the kernel's start (:func:`static_state`, as
:func:`maglevsim.solver.ems.static_state`): each magnet carries its static load
``-Vehicle.static_magnet_forces()``, the guideway is deflected by them, every gap is delta0
(through ``delta_ref``) and i0 carries the load (``EmsMagnet.equilibrium_current``). The state
matrix ``A = df/dz`` is written out analytically (:func:`linearise`) and checked against
central differences of :func:`rhs` (an independent nonlinear implementation of L1-L7) in
``tests/test_ems_linear.py``, and against the EMS kernel's step in
``tests/test_ems_hover_linear.py``.

Stability rule (Lyapunov's indirect method): the equilibrium is asymptotically stable when the
spectral abscissa ``alpha = max Re(lambda)`` is negative and unstable when it is positive;
``|alpha|`` below ``MARGINAL_RTOL * max|lambda|`` (the size of the eigenvalues' round-off) is
reported as marginal. The margin is ``-alpha`` (1/s: the decay rate of the slowest mode;
negative when unstable, its growth rate).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from ..errors import ParameterError, check_choice, check_range
from ..model.guideway import Guideway
from ..model.vehicle import Vehicle

__all__ = ["LinearSystem", "Stability", "linearise", "static_state", "rhs", "analyse",
           "root_locus", "MARGINAL_RTOL", "magnet_positions"]

#: |alpha| below this times max|lambda| is numerically zero: a marginal verdict. LAPACK's
#: eigenvalues of a balanced matrix are accurate to about eps ||A|| (1e-16 relative); 1e-9
#: leaves room for the conditioning of close pairs (a judgement).
MARGINAL_RTOL = 1e-9


def magnet_positions(vehicle: Vehicle, x_front: float) -> np.ndarray:
    """Positions of the magnets along the guideway, m, with the front magnet at ``x_front``."""
    return float(x_front) - vehicle.magnet_offsets


@dataclass(frozen=True)
class LinearSystem:
    """The linearised EMS system: ``z' = A (z - z0)`` near the equilibrium ``z0``.

    Attributes
    ----------
    A : ndarray, (n, n)
        State matrix, SI units of the states per second.
    z0 : ndarray, (n,)
        Equilibrium state (m, m/s, m, m/s, A, controller states).
    labels : list of str
        The states' names, e.g. ``y:car1``, ``v:magnet1.1``, ``q:u0.m1``, ``i:magnet1.1``.
    i0 : ndarray, (N,)
        Equilibrium currents, A. ``forces``: the static magnet forces, N (up on the magnet).
        ``gap_ref``: the gap reference of L1 (m), as the kernel's (:func:`static_state`).
    """

    A: np.ndarray
    z0: np.ndarray
    labels: list[str]
    i0: np.ndarray
    forces: np.ndarray
    gap_ref: np.ndarray
    parts: _Parts

    @property
    def n_states(self) -> int:
        return self.A.shape[0]


@dataclass(frozen=True)
class _Parts:
    """Everything the right-hand side needs (built once by :func:`_parts`)."""

    vehicle: Vehicle
    magnet: object
    controller: object
    M: np.ndarray
    C0: np.ndarray
    K0: np.ndarray
    fg: np.ndarray
    P: np.ndarray  # (N, nd)
    Phi: np.ndarray  # (N, nq)
    omega: np.ndarray  # (nq,)
    zeta: np.ndarray  # (nq,)
    inv_mL: float
    unit_of_mode: np.ndarray  # (nq,)

    @property
    def nd(self) -> int:
        return self.M.shape[0]

    @property
    def nq(self) -> int:
        return self.omega.size

    @property
    def nmag(self) -> int:
        return self.P.shape[0]

    @property
    def n_ctrl(self) -> int:
        return 2 if _law(self.controller) == "pid" else 0


def _law(controller) -> str:
    return check_choice("law", getattr(controller, "law", "pd"), ("pd", "pid"))


def _parts(vehicle: Vehicle, magnet, controller, guideway: Guideway | None,
           x_front: float | None) -> _Parts:
    M, C, K = vehicle.matrices()
    mag = vehicle.magnet_dof
    C0, K0 = C.copy(), K.copy()
    K0[mag, mag] -= vehicle.primary_stiffness
    C0[mag, mag] -= vehicle.primary_damping
    nd, nmag = vehicle.n_dof, vehicle.n_magnets_total
    P = np.zeros((nmag, nd))
    P[np.arange(nmag), mag] = 1.0
    if guideway is None:
        Phi = np.zeros((nmag, 0))
        omega = zeta = np.zeros(0)
        units = np.zeros(0, dtype=np.int64)
        inv_mL = 0.0
    else:
        if x_front is None:
            raise ParameterError("x_front", None, "the front magnet's position on the guideway "
                                 "(m) for a flexible guideway")
        x = magnet_positions(vehicle, check_range("x_front", x_front))
        Lu = guideway.unit_length
        unit = np.floor(x / Lu).astype(np.int64)
        local = x - unit * Lu
        loaded = np.unique(unit[x >= 0.0])  # x < 0: the rigid approach (as the kernel)
        md = guideway.modes
        nm = md.freq_rad.size
        Phi = np.zeros((nmag, loaded.size * nm))
        for k, u in enumerate(loaded):
            on = (unit == u) & (x >= 0.0)
            phi, _ = guideway.shapes(local[on])
            Phi[np.flatnonzero(on), k * nm:(k + 1) * nm] = phi.T
        omega = np.tile(md.freq_rad, loaded.size)
        zeta = np.tile(md.damping_ratio, loaded.size)
        units = np.repeat(loaded, nm)
        inv_mL = 1.0 / (guideway.mass_per_length * guideway.span_length)
    return _Parts(vehicle=vehicle, magnet=magnet, controller=controller, M=M, C0=C0, K0=K0,
                  fg=vehicle.gravity_load(), P=P, Phi=Phi, omega=omega, zeta=zeta,
                  inv_mL=inv_mL, unit_of_mode=units)


def static_state(parts: _Parts) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The static equilibrium the EMS runs start from: ``(y, q, F, gap_ref)``.

    As :func:`maglevsim.solver.ems.static_state` (the kernel's start): the vehicle at
    ``Vehicle.static_equilibrium()``, each magnet carrying ``F = -static_magnet_forces()``
    (N, up on the magnet; the vehicle's internal statics depend only on these forces, L3 at
    rest), the units deflected by them (``q = -Omega^-2 Phi^T F / (m L)``, L4 at rest) and the
    gap reference ``gap_ref = delta0 - Phi q + P y`` that makes every gap delta0 (L1).
    """
    veh = parts.vehicle
    y = veh.static_equilibrium()
    F = -np.asarray(veh.static_magnet_forces(), dtype=float)
    if parts.nq:
        q = -(parts.inv_mL / parts.omega**2) * (parts.Phi.T @ F)
    else:
        q = np.zeros(0)
    d0 = float(parts.magnet.nominal_gap)  # type: ignore[attr-defined]
    gap_ref = d0 - parts.Phi @ q + parts.P @ y
    return y, q, F, gap_ref


def _magnet_numbers(parts: _Parts, F: np.ndarray) -> tuple[float, float, np.ndarray]:
    mg = parts.magnet
    ce = float(mg.coefficient)  # type: ignore[attr-defined]
    d0 = float(mg.nominal_gap)  # type: ignore[attr-defined]
    labels = parts.vehicle.dof_labels
    i0 = np.empty(F.size)
    for j, load in enumerate(F):
        name = labels[parts.vehicle.magnet_dof[j]]
        if load <= 0.0:
            raise ParameterError("static load", float(load), f"a positive (upward) force on "
                                 f"{name}: an EMS magnet can only attract")
        i0[j] = mg.equilibrium_current(float(load), name)  # type: ignore[attr-defined]
    return ce, d0, i0


def _sizes(parts: _Parts) -> tuple[int, int, int, int]:
    nd, nq, nmag = parts.nd, parts.nq, parts.nmag
    return nd, nq, nmag, parts.n_ctrl


def _labels(parts: _Parts) -> list[str]:
    dof = parts.vehicle.dof_labels
    mag = [dof[k] for k in parts.vehicle.magnet_dof]
    nm = int(np.sum(parts.unit_of_mode == parts.unit_of_mode[0])) if parts.nq else 0
    modes = [f"u{u}.m{k % nm + 1}" for k, u in enumerate(parts.unit_of_mode)] if nm else []
    out = [f"y:{d}" for d in dof] + [f"v:{d}" for d in dof]
    out += [f"q:{m}" for m in modes] + [f"qd:{m}" for m in modes] + [f"i:{m}" for m in mag]
    if parts.n_ctrl:
        out += [f"s:{m}" for m in mag] + [f"rf:{m}" for m in mag]
    return out


def rhs(parts: _Parts, z: np.ndarray, i0: np.ndarray, gap_ref: np.ndarray) -> np.ndarray:
    """The nonlinear right-hand side ``z' = f(z)`` of L1-L7 (no limits), SI.

    Independent of :func:`linearise` (used to check its Jacobian by finite differences).
    """
    nd, nq, nmag, nc = _sizes(parts)
    mg, ct = parts.magnet, parts.controller
    ce = float(mg.coefficient)  # type: ignore[attr-defined]
    d0 = float(mg.nominal_gap)  # type: ignore[attr-defined]
    y, v = z[:nd], z[nd:2 * nd]
    q, qd = z[2 * nd:2 * nd + nq], z[2 * nd + nq:2 * nd + 2 * nq]
    k = 2 * nd + 2 * nq
    i = z[k:k + nmag]
    gap = gap_ref + parts.Phi @ q - parts.P @ y
    gap_rate = parts.Phi @ qd - parts.P @ v
    F = ce * (i / gap) ** 2
    acc = np.linalg.solve(parts.M, parts.fg - parts.C0 @ v - parts.K0 @ y + parts.P.T @ F)
    qdd = (-parts.omega**2 * q - 2.0 * parts.zeta * parts.omega * qd
           - parts.inv_mL * (parts.Phi.T @ F))
    e = gap - d0
    out = np.concatenate([v, acc, qd, qdd, np.zeros(nmag * (1 + nc))])
    if _law(ct) == "pd":
        rate = gap_rate if ct.rate == "gap" else -(parts.P @ v)  # type: ignore[attr-defined]
        iref = i0 + ct.kp * e + ct.kd * rate  # type: ignore[attr-defined]
        u_minus_ri = ct.current_gain * (iref - i)  # type: ignore[attr-defined]
        out[k:k + nmag] = u_minus_ri * gap / (2.0 * ce) + i / gap * gap_rate
    else:
        s = z[k + nmag:k + 2 * nmag]
        rf = z[k + 2 * nmag:k + 3 * nmag]
        rate = gap_rate if ct.rate == "gap" else -(parts.P @ v)  # type: ignore[attr-defined]
        tf, tc = ct.derivative_filter, ct.current_lag  # type: ignore[attr-defined]
        iref = i0 + ct.kp * e + ct.ki * s + ct.kd * rf  # type: ignore[attr-defined]
        out[k:k + nmag] = (iref - i) / tc
        out[k + nmag:k + 2 * nmag] = e
        out[k + 2 * nmag:k + 3 * nmag] = (rate - rf) / tf
    return out


def linearise(vehicle: Vehicle, magnet, controller, guideway: Guideway | None = None, *,
              x_front: float | None = None) -> LinearSystem:
    """The analytic state matrix of the EMS system about its static equilibrium.

    Parameters
    ----------
    vehicle : Vehicle
        Its primary ``k_p``, ``c_p`` are not used (the magnets replace them).
    magnet : EmsMagnet
        One magnet (all magnets alike). ``controller``: a :class:`GapController`.
    guideway : Guideway, optional
        ``None``: rigid guideway. Else the vehicle stands still with its front magnet at
        ``x_front`` (m, along the series of units; unit ``k`` spans ``[k L_u, (k+1) L_u]``), and
        the modes of every unit a magnet stands on are states.

    Returns
    -------
    LinearSystem

    Notes
    -----
    With ``k_F = 2 F0 / i0`` (current gain) and ``k_d = 2 F0 / delta0`` (minus the open-loop
    stiffness) for each magnet, ``dF = k_F di - k_d d(delta)`` (L2 linearised), and with
    ``a = k_I delta0 / (2 C_e)``, the "pd" coil row is
    ``di' = a (k_p d(delta) + k_d dr - di) + (i0 / delta0) d(delta')`` (L5-L6 linearised; the
    factor ``i_ref - i`` vanishes at equilibrium, so the derivative of ``delta / (2 C_e)``
    drops out).
    """
    parts = _parts(vehicle, magnet, controller, guideway, x_front)
    y0, q0, F0, gap_ref = static_state(parts)
    ce, d0, i0 = _magnet_numbers(parts, F0)
    nd, nq, nmag, nc = _sizes(parts)
    n = 2 * nd + 2 * nq + nmag * (1 + nc)
    kF = 2.0 * F0 / i0
    kD = 2.0 * F0 / d0
    P, Phi = parts.P, parts.Phi
    Minv = np.linalg.inv(parts.M)
    A = np.zeros((n, n))
    Y, V = slice(0, nd), slice(nd, 2 * nd)
    Q, QD = slice(2 * nd, 2 * nd + nq), slice(2 * nd + nq, 2 * nd + 2 * nq)
    k = 2 * nd + 2 * nq
    Ii = slice(k, k + nmag)
    A[Y, V] = np.eye(nd)
    # dF = kF di - kD (Phi dq - P dy)
    A[V, Y] = Minv @ (-parts.K0 + P.T @ np.diag(kD) @ P)
    A[V, V] = -Minv @ parts.C0
    A[V, Q] = -Minv @ P.T @ np.diag(kD) @ Phi
    A[V, Ii] = Minv @ P.T @ np.diag(kF)
    A[Q, QD] = np.eye(nq)
    A[QD, Q] = -np.diag(parts.omega**2) + parts.inv_mL * Phi.T @ np.diag(kD) @ Phi
    A[QD, Y] = -parts.inv_mL * Phi.T @ np.diag(kD) @ P
    A[QD, QD] = -np.diag(2.0 * parts.zeta * parts.omega)
    A[QD, Ii] = -parts.inv_mL * Phi.T @ np.diag(kF)
    ct = controller
    if _law(ct) == "pd":
        a = ct.current_gain * d0 / (2.0 * ce)
        b = np.diag(i0 / d0)
        kp, kd = ct.kp, ct.kd
        A[Ii, Y] = -a * kp * P
        A[Ii, Q] = a * kp * Phi
        A[Ii, V] = -(a * kd * P + b @ P)
        A[Ii, QD] = (a * kd * Phi if ct.rate == "gap" else 0.0) + b @ Phi
        A[Ii, Ii] = -a * np.eye(nmag)
    else:
        S, Rf = slice(k + nmag, k + 2 * nmag), slice(k + 2 * nmag, k + 3 * nmag)
        tf, tc = ct.derivative_filter, ct.current_lag
        A[Ii, Y] = -ct.kp / tc * P
        A[Ii, Q] = ct.kp / tc * Phi
        A[Ii, Ii] = -np.eye(nmag) / tc
        A[Ii, S] = ct.ki / tc * np.eye(nmag)
        A[Ii, Rf] = ct.kd / tc * np.eye(nmag)
        A[S, Y] = -P
        A[S, Q] = Phi
        A[Rf, V] = -P / tf
        if ct.rate == "gap":
            A[Rf, QD] = Phi / tf
        A[Rf, Rf] = -np.eye(nmag) / tf
    z0 = np.concatenate([y0, np.zeros(nd), q0, np.zeros(nq), i0, np.zeros(nmag * nc)])
    return LinearSystem(A=A, z0=z0, labels=_labels(parts), i0=i0, forces=F0,
                        gap_ref=gap_ref, parts=parts)


def finite_difference_jacobian(lin: LinearSystem, rel_step: float = 1e-6) -> np.ndarray:
    """Central differences of :func:`rhs` about ``lin.z0``, column by column.

    Step per state: ``rel_step`` times the state's scale (the nominal gap for displacements
    and modal coordinates, gap x 100 1/s for velocities, i0 for currents, the gap for the
    controller's states); the error is O(step^2) f''' (the rhs is smooth near equilibrium).
    """
    parts = lin.parts
    d0 = float(parts.magnet.nominal_gap)  # type: ignore[attr-defined]
    nd, nq, nmag, nc = _sizes(parts)
    scale = np.concatenate([np.full(nd, d0), np.full(nd, 100 * d0), np.full(nq, d0),
                            np.full(nq, 100 * d0), lin.i0, np.full(nmag * nc, d0)])
    J = np.empty_like(lin.A)
    for c in range(lin.n_states):
        h = rel_step * scale[c]
        zp, zm = lin.z0.copy(), lin.z0.copy()
        zp[c] += h
        zm[c] -= h
        J[:, c] = (rhs(parts, zp, lin.i0, lin.gap_ref)
                   - rhs(parts, zm, lin.i0, lin.gap_ref)) / (2 * h)
    return J


@dataclass(frozen=True)
class Stability:
    """Eigen-analysis of a :class:`LinearSystem` (the rule: module docstring).

    Attributes
    ----------
    eigenvalues : ndarray of complex, (n,)
        Sorted by decreasing real part, 1/s.
    spectral_abscissa : float
        ``alpha = max Re(lambda)``, 1/s.
    verdict : {"stable", "unstable", "marginal"}
    margin : float
        ``-alpha``, 1/s (positive: stable).
    frequency : float
        The dominant (rightmost) mode's frequency ``|Im lambda| / (2 pi)``, Hz.
    damping_ratio : float
        Its damping ratio ``-Re lambda / |lambda|`` (negative: growing).
    shape : ndarray of complex, (n,)
        Its eigenvector, scaled so that its largest displacement-like entry (y or q) is 1.
    labels : list of str
    """

    eigenvalues: np.ndarray
    spectral_abscissa: float
    verdict: str
    margin: float
    frequency: float
    damping_ratio: float
    shape: np.ndarray
    labels: list[str]

    def summary(self) -> dict:
        """Plain numbers (JSON-able)."""
        return {"verdict": self.verdict, "spectral_abscissa": self.spectral_abscissa,
                "margin": self.margin, "dominant_frequency": self.frequency,
                "dominant_damping_ratio": self.damping_ratio}

    def shape_table(self, n: int = 6) -> list[tuple[str, float, float]]:
        """The ``n`` largest entries of the dominant shape among displacements and modal
        coordinates: (label, |entry|, phase in degrees)."""
        idx = [k for k, lab in enumerate(self.labels) if lab.startswith(("y:", "q:"))]
        mag = np.abs(self.shape[idx])
        order = np.argsort(-mag)[:n]
        return [(self.labels[idx[k]], float(mag[k]),
                 float(np.degrees(np.angle(self.shape[idx[k]])))) for k in order]


def analyse(lin: LinearSystem | np.ndarray, labels: Sequence[str] | None = None) -> Stability:
    """Eigenvalues, spectral abscissa, verdict, margin and dominant mode of ``lin``."""
    import scipy.linalg

    A = lin.A if isinstance(lin, LinearSystem) else np.asarray(lin, dtype=float)
    labs = list(lin.labels if isinstance(lin, LinearSystem) else
                (labels or [f"x{k}" for k in range(A.shape[0])]))
    lam, vec = scipy.linalg.eig(A)
    order = np.lexsort((-lam.imag, -lam.real))
    lam, vec = lam[order], vec[:, order]
    # the rightmost eigenvalue, the one with Im >= 0 of a pair
    top = int(np.flatnonzero(np.isclose(lam.real, lam[0].real, rtol=1e-12, atol=0.0)
                             & (lam.imag >= 0))[0]) if lam.size else 0
    alpha = float(lam[0].real)
    tol = MARGINAL_RTOL * float(np.abs(lam).max(initial=0.0))
    verdict = "marginal" if abs(alpha) <= tol else ("stable" if alpha < 0 else "unstable")
    lt = lam[top]
    shape = vec[:, top]
    disp = [k for k, lab in enumerate(labs) if lab.startswith(("y:", "q:"))]
    ref = disp[int(np.argmax(np.abs(shape[disp])))] if disp else int(np.argmax(np.abs(shape)))
    shape = shape / shape[ref]
    return Stability(eigenvalues=lam, spectral_abscissa=alpha, verdict=verdict, margin=-alpha,
                     frequency=float(abs(lt.imag) / (2 * np.pi)),
                     damping_ratio=float(-lt.real / abs(lt)) if abs(lt) > 0 else 0.0,
                     shape=shape, labels=labs)


GAINS = ("kp", "kd", "ki", "current_gain")


def root_locus(build: Callable[[object], LinearSystem], controller, gain: str,
               values: Sequence[float]) -> np.ndarray:
    """Eigenvalues over a controller gain: ``build(controller_with_gain)`` for each value.

    Returns an array (len(values), n_states) of complex eigenvalues, each row sorted by
    decreasing real part.
    """
    check_choice("gain", gain, GAINS)
    rows = []
    for g in values:
        rows.append(analyse(build(replace(controller, **{gain: float(g)}))).eigenvalues)
    return np.array(rows)

