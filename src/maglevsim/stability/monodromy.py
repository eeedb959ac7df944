"""Stability of the periodic steady state: the spectral radius of the unit-to-unit map.

:func:`.steady.run_steady` advances the entry state (the vehicle plus the units it loads,
aligned unit by unit and scaled by y_m, y_m w_1: ``steady._aligned_state``) from one unit
boundary to the next. Once the whole train is on the flexible guideway this map ``z -> G(z)``
is the same at every boundary; for the passive (linear) model it is affine,
``G(z) = Phi z + c``, and ``Phi`` is the monodromy matrix over one unit period. The periodic
steady state ``z* = G(z*)`` is stable when the spectral radius ``rho(Phi) < 1`` (Floquet:
a perturbation shrinks by ``rho`` per unit, and ``ln(rho) / T_u`` is the slowest rate, 1/s)
and unstable when ``rho > 1``.

This module applies the same map (the kernel's :func:`.steady.advance_chunk` over one unit
period, then the release of the units the rear magnet has left) to chosen entry states,
without touching :func:`~.steady.run_steady`:

* ``method="columns"``: ``Phi`` column by column from central differences of the map about the
  fixed point (exact, but for round-off, for the affine map; O(h^2) for a nonlinear one),
  the fixed point found by Newton's method on ``z - G(z)`` with that Jacobian (one step for
  the affine map), the Jacobian taken again at the fixed point for a nonlinear map;
  ``2 n + 1`` unit periods per Jacobian with ``n`` the entry state's size;
* ``method="arnoldi"``: the largest eigenvalues of ``Phi`` by ARPACK (:func:`scipy.sparse.
  linalg.eigs`) from map applications (directional differences about the fixed point found
  by plain iteration of the map with Anderson acceleration, as the steady driver does): for
  large systems, ``k`` eigenvalues from about ``2k + 1``.. a few tens of applications per
  restart.

With extra states (EMS controllers: extension point 1) they are part of the entry state here
(unscaled, A for currents), since the map acts on them too. An EMS case (``case.ems``) gets
the EMS kernel's extension points (as :func:`maglevsim.runs.ems.transit`); only its states that
feed back (current; gap integral and filtered rate of "pid") are in the map.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError, SimulationDiverged, check_choice, check_int
from ..model.case import Case
from ..solver.model import Extensions, build_model
from ..solver.schemes import get_scheme
from ..solver.steady import _aligned_state, _anderson, _restore_state, advance_chunk, steady_scale
from ..solver.system import System, slots_needed, units_behind
from .floquet import MARGINAL_TOL, verdict_of  # noqa: F401 - re-exported

__all__ = ["UnitMap", "Monodromy", "monodromy", "METHODS", "MARGINAL_TOL", "verdict_of"]

METHODS = ("columns", "arnoldi")


class UnitMap:
    """The unit-to-unit map of entry states of ``case`` at ``speed`` (module docstring).

    Parameters
    ----------
    case : Case
    speed : float
        m/s.
    coupling : str
        A registered coupling scheme.
    extensions : Extensions, optional
        The kernel's extension points (default: the passive model).
    dt : float, optional
        Step, s (default: :func:`~.timestep.choose_step`'s).
    """

    def __init__(self, case: Case, speed: float, coupling: str = "coupled",
                 extensions: Extensions | None = None, dt: float | None = None):
        from ..solver.timestep import choose_step

        self.case = case
        veh, gw = case.vehicle, case.guideway
        self.scheme = get_scheme(coupling)
        self.system = System(veh, gw, slots_needed(veh, gw))
        st = case.solver
        self.step = choose_step(self.system, speed, dt=dt if dt is not None else st.dt,
                                convective=st.convective,
                                coupled=self.scheme.guideway_sees_vehicle)
        self.speed = float(speed)
        self.e0 = np.zeros(0)
        self.dynamic = np.zeros(0, dtype=np.int64)
        if extensions is None and getattr(case, "ems", None) is not None:
            extensions, self.e0, self.dynamic = _ems_extensions(case, self.system.n_slots)
        self.model = build_model(veh, gw, self.system.n_slots, self.scheme, self.step.dt,
                                 convective=st.convective, iter_tol=st.iter_tol,
                                 max_iter=st.max_iter, extensions=extensions,
                                 vehicle_arrays=self.system.vehicle_model,
                                 guideway_arrays=self.system.guideway_model)
        self.ns = self.system.n_slots
        self.nv, self.nm = veh.n_dof, gw.n_modes
        if self.e0.size == 0:  # extra states of another model: all of them in the map
            self.e0 = np.zeros(veh.n_magnets_total * self.model.extra.per_magnet)
            self.dynamic = np.arange(self.e0.size)
        self.ne = self.dynamic.size
        from ..solver.steady import is_passive

        #: the passive model's map is affine (its Jacobian is the same everywhere)
        self.affine = is_passive(self.model)
        self.y_ref = veh.static_equilibrium()
        self.y_m = steady_scale(veh, gw)  # the steady driver's scale (one car's y_m)
        self.w1 = float(gw.modes.freq_rad[0])
        self.lever = 0.5 * veh.car_length
        #: the boundary the map starts from: the whole train on the flexible guideway
        self.b = units_behind(veh, gw) + 1
        self.applications = 0

    @property
    def size(self) -> int:
        """Entry-state size ``2 n_dof + 2 n_slots n_modes + n_extra``."""
        return 2 * self.nv + 2 * self.ns * self.nm + self.ne

    @property
    def unit_time(self) -> float:
        """One unit period ``L_u / v``, s."""
        return self.case.guideway.unit_length / self.speed

    def start(self) -> np.ndarray:
        """The entry state of a train at rest in static equilibrium on a flat guideway."""
        veh = self.case.vehicle
        z = _aligned_state(self.y_ref.copy(), np.zeros(self.nv), np.zeros((self.ns, self.nm)),
                           np.zeros((self.ns, self.nm)), self.b, self.ns, self.y_ref,
                           self.y_m, self.y_m * self.w1, veh.pitch_dof, self.lever)
        return np.concatenate([z, self.e0[self.dynamic]])

    def __call__(self, z: np.ndarray) -> np.ndarray:
        """``G(z)``: the entry state at boundary ``b + 1`` from ``z`` at boundary ``b``."""
        veh, gw = self.case.vehicle, self.case.guideway
        nv, ns, nm = self.nv, self.ns, self.nm
        y, yd = np.empty(nv), np.empty(nv)
        q, qd = np.zeros((ns, nm)), np.zeros((ns, nm))
        b = self.b
        n0 = z.size - self.ne
        _restore_state(z[:n0], y, yd, q, qd, b, ns, self.y_ref, self.y_m, self.y_m * self.w1,
                       veh.pitch_dof, self.lever)
        q[b % ns] = 0.0  # the unit the front magnet enters is at rest (as in the driver)
        qd[b % ns] = 0.0
        e = self.e0.copy()  # the states that do not feed back restart (energies, timers)
        e[self.dynamic] = z[n0:]
        Lu = gw.unit_length
        n = self.step.steps_per_unit
        _, done = advance_chunk(self.system, self.scheme, n, self.step.dt, b * Lu, self.speed,
                                y, yd, q, qd, model=self.model, e=e,
                                kernel=self.case.solver.kernel)
        self.applications += 1
        if done < n or not np.all(np.isfinite(y)):
            raise SimulationDiverged(f"one unit period at {self.speed:g} m/s became "
                                     "non-finite from the entry state")
        # release the units the rear magnet has left by boundary b + 1 (as run_steady)
        x_rear = (b + 1) * Lu - veh.length_loaded
        for r in range(ns):
            unit = b - r
            if unit >= 0 and (unit + 1) * Lu <= x_rear + 1e-9 * Lu:
                q[unit % ns] = 0.0
                qd[unit % ns] = 0.0
        out = _aligned_state(y, yd, q, qd, b + 1, ns, self.y_ref, self.y_m,
                             self.y_m * self.w1, veh.pitch_dof, self.lever)
        return np.concatenate([out, e[self.dynamic]])


def _ems_extensions(case: Case, n_slots: int):
    """The EMS kernel's extension points for a train at speed (as ``ems.run.transit``: the
    static state with every magnet on the rigid approach, so the gap reference is
    ``delta0 + y_p``), its extra states at rest, and the indices of those that feed back:
    the current ("pd"), and the gap integral and filtered rate too ("pid"); the energies
    and limit timers only accumulate."""
    from ..solver import ems as control
    from ..solver.model import EMS_STATES, ems_containers, no_extensions

    veh, gw = case.vehicle, case.guideway
    _, _, _, params, e = control.static_state(case, 0.0, n_slots)
    itf, extra = ems_containers(params)
    ext = no_extensions(veh.n_magnets_total, gw.n_modes, interface=itf, extra=extra)
    per = len(EMS_STATES)
    own = (0,) if case.ems.controller.law == "pd" else (0, 1, 2)  # type: ignore[union-attr]
    dynamic = np.array([m * per + k for m in range(veh.n_magnets_total) for k in own],
                       dtype=np.int64)
    return ext, e, dynamic


@dataclass(frozen=True)
class Monodromy:
    """The monodromy over one unit at the periodic steady state.

    Attributes
    ----------
    spectral_radius : float
        ``rho = max |mu|`` (1: per unit period).
    eigenvalues : ndarray of complex
        Floquet multipliers ``mu`` (all of them with ``"columns"``, the ``k`` largest with
        ``"arnoldi"``), by decreasing modulus.
    rate : float
        ``ln(rho) / T_u``, 1/s (negative: perturbations decay).
    verdict : {"stable", "marginal", "unstable"}
        :func:`verdict_of` ``rho``. A unit period that runs away (non-finite) from the
        equilibrium's entry state is reported as unstable with ``rho = inf``.
    unit_time : float
        ``T_u = L_u / v``, s.
    applications : int
        Unit periods integrated.
    fixed_point : ndarray
        The periodic steady state's entry state (scaled as the steady driver's).
    matrix : ndarray or None
        ``Phi`` (``"columns"`` only).
    converged : bool
        The fixed point was found: ``|G(z*) - z*| <= tol`` (y_m units).
    """

    spectral_radius: float
    eigenvalues: np.ndarray
    rate: float
    verdict: str
    unit_time: float
    applications: int
    fixed_point: np.ndarray
    matrix: np.ndarray | None
    converged: bool = True

    def summary(self) -> dict:
        return {"spectral_radius": self.spectral_radius, "rate": self.rate,
                "verdict": self.verdict, "unit_time": self.unit_time,
                "applications": self.applications, "converged": self.converged}


def _jacobian(G: UnitMap, z: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    n = z.size
    J = np.empty((n, n))
    g0 = G(z)
    for k in range(n):
        zp, zm = z.copy(), z.copy()
        zp[k] += h
        zm[k] -= h
        J[:, k] = (G(zp) - G(zm)) / (2 * h)
    return J, g0


def monodromy(case: Case, speed: float, coupling: str = "coupled", *,
              method: str = "columns", n_eigenvalues: int = 6, step: float = 1e-4,
              newton_steps: int = 8, extensions: Extensions | None = None,
              dt: float | None = None, tol: float = 1e-10) -> Monodromy:
    """Spectral radius of the unit-to-unit map at the periodic steady state of ``case``.

    Parameters
    ----------
    case : Case
    speed : float
        m/s.
    coupling : str
    method : {"columns", "arnoldi"}
        See the module docstring. "columns" integrates ``2 n + 1`` unit periods per Jacobian
        (n: :attr:`UnitMap.size`); affordable for small systems (a 1 x 1 or 2 x 2 case with a
        few modes: n = 10-100).
    n_eigenvalues : int
        Multipliers computed with "arnoldi".
    step : float
        Difference step in the scaled entry state (units of y_m): exact for the affine map
        at any size; for a nonlinear map the error is O(step^2).
    newton_steps : int
        Cap on Newton steps to the fixed point ("columns"; the passive map's is exact after
        one, the EMS map's takes 3-4 from the static start).
    tol : float
        Newton stops when the fixed-point residual ``|G(z) - z|`` is below it (y_m units).
    """
    check_choice("method", method, METHODS)
    if step <= 0.0:
        raise ParameterError("step", step, "a difference step > 0 (y_m units)")
    G = UnitMap(case, speed, coupling, extensions=extensions, dt=dt)
    try:
        return _monodromy(G, method, n_eigenvalues, step, newton_steps, tol)
    except SimulationDiverged:
        # a unit period from (near) the equilibrium's entry state ran away: no bounded
        # periodic state is reached from there; reported as unstable with rho = inf
        return Monodromy(spectral_radius=float("inf"), eigenvalues=np.zeros(0, complex),
                         rate=float("inf"), verdict="unstable", unit_time=G.unit_time,
                         applications=G.applications, fixed_point=np.zeros(0), matrix=None,
                         converged=False)


def _monodromy(G: UnitMap, method: str, n_eigenvalues: int, step: float, newton_steps: int,
               tol: float) -> Monodromy:
    case = G.case
    z = G.start()
    J: np.ndarray | None = None
    if method == "columns":
        J, g0 = _jacobian(G, z, step)
        at = z
        for _ in range(check_int("newton_steps", newton_steps, 1)):
            res = g0 - z
            if np.abs(res).max(initial=0.0) <= tol:
                break
            z = z + np.linalg.solve(np.eye(z.size) - J, res)
            if G.affine:  # the same Jacobian everywhere: one more application checks
                g0 = G(z)
            else:  # Newton: the Jacobian at the new iterate
                J, g0 = _jacobian(G, z, step)
                at = z
        converged = bool(np.abs(g0 - z).max(initial=0.0) <= tol)
        if not G.affine and z is not at:  # pragma: no cover - J is always taken at z
            J, _ = _jacobian(G, z, step)
        mu = np.linalg.eigvals(J)
    else:
        k = check_int("n_eigenvalues", n_eigenvalues, 1, G.size - 2)
        xs: list[np.ndarray] = []
        fs: list[np.ndarray] = []
        converged = False
        for _ in range(case.solver.max_units):
            g = G(z)
            res = g - z
            if np.abs(res).max(initial=0.0) <= tol:
                converged = True
                break
            xs.append(z)
            fs.append(res)
            del xs[:-31], fs[:-31]
            nxt = _anderson(xs, fs)
            z = g if nxt is None else nxt
        from scipy.sparse.linalg import LinearOperator, eigs

        z0 = z.copy()

        def matvec(v: np.ndarray) -> np.ndarray:
            v = np.asarray(v, dtype=float).ravel()
            nrm = float(np.linalg.norm(v))
            if nrm == 0.0:
                return np.zeros_like(v)
            d = v * (step / nrm)
            return (G(z0 + d) - G(z0 - d)) * (nrm / (2 * step))

        op = LinearOperator((G.size, G.size), matvec=matvec, dtype=float)
        mu = eigs(op, k=k, which="LM", return_eigenvectors=False, tol=1e-10)
    mu = mu[np.argsort(-np.abs(mu))]
    rho = float(np.abs(mu[0]))
    return Monodromy(spectral_radius=rho, eigenvalues=mu,
                     rate=float(np.log(rho) / G.unit_time) if rho > 0 else -np.inf,
                     verdict=verdict_of(rho), unit_time=G.unit_time,
                     applications=G.applications, fixed_point=z,
                     matrix=J if method == "columns" else None, converged=converged)
