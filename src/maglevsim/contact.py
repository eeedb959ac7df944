"""Vehicles on a rigid contact: moving mass, sprung mass on a massless contact, Biggs' vehicle.

A rigid contact is a **constraint**: the contact point follows the guideway, ``y_c = w(x_c(t),
t)``, and the contact force is solved from the coupled equations at every RK4 stage (the
kernel's ``INTERFACE_RIGID``, :func:`maglevsim.solver.rk4._rigid_stage`), not a stiff spring,
so the step is that of the same guideway under a moving force. Each contact j (at ``d_j``
behind the front one) carries a mass ``m_c`` (>= 0) and, optionally, a body ``m_s`` on a
spring-damper ``k_s, c_s``::

    m_s y_s'' = -k_s (y_s - y_c) - c_s (y_s' - y_c') - m_s g                          (B)
    m_c y_c'' =  k_s (y_s - y_c) + c_s (y_s' - y_c') - m_c g - F                      (C)
    y_c = w(x_c, t),   y_c'' = w_tt + 2 v w_xt + v^2 w_xx (+ a w_x)                    (R)

with F the contact's force on the guideway (upward positive) and the guideway's Eq. 25. The
models of issue 11 are its special cases (:data:`RIGID_LIBRARY`):

``moving-mass``
    ``m_s = 0``, ``m_c = m`` (Fryba 1999, "Vibration of solids and structures under moving
    loads", Ch. 7, the moving mass; Akin & Mofid 1989, J. Struct. Eng. 115(1) 120-131).
``sprung-mass``
    ``m_c = 0``: the body on its spring-damper in point contact with the guideway, no unsprung
    mass (Fryba 1999, Ch. 8, the moving oscillator; Yang, Yau & Wu 2004, "Vehicle-bridge
    interaction dynamics", Ch. 2, the sprung-mass model).
``biggs``
    ``m_s`` on ``k_s`` over an unsprung ``m_c`` riding the beam (Biggs 1964, "Introduction to
    structural dynamics", McGraw-Hill, Ch. 8, the two-mass vehicle).

Their numbers are Cai & Chen's Table 1 car as corrected (:mod:`maglevsim.presets`): the body
``m_s = 45 700 kg``, the unsprung (magnet) mass ``1016 kg``, ``k_s = 2.26e5 N/m``,
``c_s = 2.15e4 N s/m``; the moving mass is the whole car's mass (46 716 kg). Not Biggs'
published example (its numbers were not found; ``assumption``: these are Table 1's).

Two ways to run them: :func:`passage`, one passage over one simply supported unit from rest
(sine modes, whose curvature ``-(lam/L)^2 phi`` the constraint needs; the rear contact's exit
instant recorded on the span it leaves); and :func:`simulate_passage`
(:mod:`maglevsim.contact_passage`), a single passage over a
:class:`~maglevsim.model.viaduct.Viaduct` as built -- single and two-span units, each its own span,
EI, m and damping, rigid approach and exit, constant speed or a
:class:`~maglevsim.model.viaduct.SpeedProfile` -- returning a
:class:`maglevsim.passage.PassageResult`
(``maglevsim run CASE.toml --vehicle NAME --passage`` on the command line). The curvature
under each contact is then that of its unit's modes at its position (the two-span unit's
symmetric modes included), read per slot by the kernel.

What is not done yet: the steady state over a series of units (:func:`maglevsim.simulate`,
``maglevsim run`` without ``--passage``) takes the spring-contact vehicles only; user modal
data units (no curvature table) and schemes other than ``coupled`` are refused.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import ParameterError, check_choice, check_positive
from .model.guideway import Guideway
from .model.presets import CORRECTIONS, TABLE1
from .model.vehicle import GRAVITY

__all__ = ["RigidContactVehicle", "Passage", "passage", "RIGID_LIBRARY", "RIGID_MODELS",
           "rigid_vehicle", "moving_force_step", "simulate_passage"]


@dataclass(frozen=True)
class RigidContactVehicle:
    """Contacts riding the guideway rigidly, each with an optional sprung body (Eqs. B, C, R).

    Parameters
    ----------
    contact_mass : float
        m_c of each contact, kg, >= 0 (0: a massless contact).
    body_mass : float
        m_s of the body on each contact, kg, >= 0 (0: no body, a moving mass).
    stiffness, damping : float
        k_s (N/m) and c_s (N s/m) between body and contact (ignored without a body).
    offsets : tuple of float
        Distance of each contact behind the front one, m (first 0).
    name : str
    """

    contact_mass: float
    body_mass: float = 0.0
    stiffness: float = 0.0
    damping: float = 0.0
    offsets: tuple[float, ...] = (0.0,)
    name: str = ""

    def __post_init__(self) -> None:
        for key in ("contact_mass", "body_mass", "stiffness", "damping"):
            v = getattr(self, key)
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not np.isfinite(v) \
                    or v < 0:
                raise ParameterError(key, v, "a finite number >= 0")
        if self.contact_mass + self.body_mass <= 0:
            raise ParameterError("contact_mass", self.contact_mass,
                                 "a contact or a body with mass (both are 0)")
        if self.body_mass > 0 and self.stiffness <= 0:
            raise ParameterError("stiffness", self.stiffness,
                                 "a spring > 0 N/m under a body (body_mass > 0)")
        offs = tuple(float(o) for o in self.offsets)
        if not offs or offs[0] != 0.0 or np.any(np.diff(offs) <= 0):
            raise ParameterError("offsets", list(offs), "increasing distances from 0, m")
        object.__setattr__(self, "offsets", offs)

    @property
    def has_body(self) -> bool:
        return self.body_mass > 0

    @property
    def n_contacts(self) -> int:
        return len(self.offsets)

    @property
    def n_dof(self) -> int:
        """Bodies first (if any), then the contacts."""
        return self.n_contacts * (2 if self.has_body else 1)

    @property
    def contact_dof(self) -> np.ndarray:
        return np.arange(self.n_dof - self.n_contacts, self.n_dof)

    @property
    def static_loads(self) -> np.ndarray:
        """Each contact's static force on the guideway, N (upward positive: negative)."""
        return np.full(self.n_contacts, -(self.contact_mass + self.body_mass) * GRAVITY)

    def static_state(self) -> np.ndarray:
        """Displacements at rest with the contacts at 0 (rigid approach), m."""
        y = np.zeros(self.n_dof)
        if self.has_body:
            y[:self.n_contacts] = -self.body_mass * GRAVITY / self.stiffness
        return y

    # -- the parts of the Vehicle interface a single passage and its results read (the
    #    driver solver.single_pass.run_passage, PassageResult, the bridge quantities): a
    #    contact stands where a Vehicle has a magnet, a body where it has a car body
    @property
    def magnet_offsets(self) -> np.ndarray:
        """Distance of each contact behind the front one, m, (n_contacts,) (as
        :attr:`maglevsim.Vehicle.magnet_offsets`)."""
        return np.array(self.offsets, dtype=float)

    @property
    def n_magnets_total(self) -> int:
        """The number of contacts (each loads the guideway where a magnet would)."""
        return self.n_contacts

    @property
    def magnet_dof(self) -> np.ndarray:
        """The contact DOFs (:attr:`contact_dof`)."""
        return self.contact_dof

    @property
    def length_loaded(self) -> float:
        """Distance from the front contact to the rear one, m."""
        return float(self.offsets[-1])

    @property
    def total_mass(self) -> float:
        """Mass of the whole vehicle, kg."""
        return self.n_contacts * (self.contact_mass + self.body_mass)

    @property
    def weight(self) -> float:
        """Weight of the whole vehicle, N."""
        return self.total_mass * GRAVITY

    @property
    def dof_labels(self) -> list[str]:
        """``car{j}`` for the body on contact j (if any), then ``contact{j}`` (1-based)."""
        bodies = [f"car{j + 1}" for j in range(self.n_contacts)] if self.has_body else []
        return bodies + [f"contact{j + 1}" for j in range(self.n_contacts)]

    def static_equilibrium(self) -> np.ndarray:
        """:meth:`static_state` (the name :class:`maglevsim.Vehicle` uses)."""
        return self.static_state()

    def static_magnet_forces(self) -> np.ndarray:
        """:attr:`static_loads` (the name :class:`maglevsim.Vehicle` uses), N."""
        return self.static_loads


def rigid_vehicle(name: str) -> RigidContactVehicle:
    """The library's rigid-contact vehicle ``name`` (:data:`RIGID_LIBRARY`)."""
    return RIGID_LIBRARY[check_choice("vehicle", name, RIGID_LIBRARY)]


_T = {**TABLE1, **CORRECTIONS}
#: the rigid-contact models of issue 11 with Table 1's numbers (module docstring)
RIGID_LIBRARY = {
    "moving-mass": RigidContactVehicle(_T["car_body_mass"] + _T["magnet_mass"],
                                       name="moving-mass"),
    "sprung-mass": RigidContactVehicle(0.0, _T["car_body_mass"], _T["secondary_stiffness"],
                                       _T["secondary_damping"], name="sprung-mass"),
    "biggs": RigidContactVehicle(_T["magnet_mass"], _T["car_body_mass"],
                                 _T["secondary_stiffness"], _T["secondary_damping"],
                                 name="biggs"),
}


#: one line per model of :data:`RIGID_LIBRARY`: what it is and its source (``maglevsim presets``)
RIGID_MODELS = {
    "moving-mass": "moving mass on a rigid contact (Fryba 1999, Ch. 7)",
    "sprung-mass": "sprung mass on a massless rigid contact (Fryba 1999, Ch. 8)",
    "biggs": "two-mass vehicle, rigid unsprung contact (Biggs 1964, Ch. 8)",
}


def _vehicle_arrays(veh: RigidContactVehicle):
    """The kernel's :class:`~maglevsim.solver.model.VehicleModel` of ``veh``: body rows in
    accelerations (``-K / m_s``, ``-g``), contact rows in forces (``-K``, ``-m_c g``)."""
    from .solver.model import VehicleModel, _csr

    n, nc = veh.n_dof, veh.n_contacts
    K = np.zeros((n, n))
    C = np.zeros((n, n))
    grav = np.zeros(n)
    cdof = veh.contact_dof
    if veh.has_body:
        for j in range(nc):
            e = np.zeros(n)
            e[j], e[cdof[j]] = 1.0, -1.0
            K += veh.stiffness * np.outer(e, e)
            C += veh.damping * np.outer(e, e)
        grav[:nc] = -GRAVITY
    grav[cdof] = -veh.contact_mass * GRAVITY
    scale = np.ones(n)
    if veh.has_body:
        scale[:nc] = 1.0 / veh.body_mass
    ay_ptr, ay_idx, ay_val = _csr(-(scale[:, None] * K))
    av_ptr, av_idx, av_val = _csr(-(scale[:, None] * C))

    def f(a):
        return np.ascontiguousarray(a, dtype=np.float64)

    z = np.zeros(nc)
    return VehicleModel(ay_ptr=ay_ptr, ay_idx=ay_idx, ay_val=ay_val,
                        av_ptr=av_ptr, av_idx=av_idx, av_val=av_val, grav=f(grav),
                        mag_dof=np.ascontiguousarray(cdof, dtype=np.int64),
                        offs=f(veh.offsets), kp=f(z), cp=f(z), kpm=f(z), cpm=f(z), minv=f(z),
                        fstat=f(veh.static_loads))


def moving_force_step(guideway: Guideway, speed: float) -> tuple[float, int]:
    """The step (s) and steps per unit that :func:`maglevsim.simulate` chooses for the
    library's moving force on ``guideway`` at ``speed``: the rigid contact runs with it."""
    from .model import vehicles
    from .solver import System, choose_step, slots_needed

    veh = vehicles.get("moving-force").vehicle
    system = System(veh, guideway, slots_needed(veh, guideway))
    step = choose_step(system, speed, coupled=False)
    return step.dt, step.steps_per_unit


@dataclass
class Passage:
    """One passage of a rigid-contact vehicle over one unit, values at every step start.

    ``time`` (s, the front contact at the unit's start at 0); ``y``, ``yd``, ``ydd`` (n, n_dof)
    the vehicle (contact DOFs: the guideway's deflection, velocity and acceleration at the
    contact); ``force`` (n, n_contacts) the contact forces on the guideway (N, upward
    positive); ``u`` (n, n_contacts) the guideway deflection under each contact; ``q``
    (n, n_modes) the unit's modal coordinates; ``dt`` the step.
    """

    time: np.ndarray
    y: np.ndarray
    yd: np.ndarray
    ydd: np.ndarray
    force: np.ndarray
    u: np.ndarray
    q: np.ndarray
    dt: float


def passage(vehicle: RigidContactVehicle | str, guideway: Guideway, speed: float, *,
            dt: float | None = None, coupling: str = "coupled") -> Passage:
    """One passage of ``vehicle`` over one unit of ``guideway`` at rest, at ``speed`` (m/s).

    The front contact enters at t = 0 with the vehicle at rest on the rigid approach; the run
    ends when the rear contact leaves the unit (``(L + D) / v``). ``dt`` defaults to the
    moving force's (:func:`moving_force_step`), shortened to a whole number of steps per
    unit.

    Raises
    ------
    ParameterError
        For a guideway other than a simply supported single span (not yet), a scheme other
        than ``coupled``, or a bad speed or step.
    """
    from .solver import get_scheme, rk4
    from .solver.model import (
        INTERFACE_RIGID,
        Interface,
        Model,
        Motion,
        ShapeTable,
        State,
        controls,
        guideway_model,
        new_history,
        no_extensions,
    )

    if isinstance(vehicle, str):
        vehicle = rigid_vehicle(vehicle)
    if not isinstance(guideway, Guideway) or guideway.span_type != "single" \
            or np.any(guideway.modes.kind != 0):
        raise ParameterError("guideway", getattr(guideway, "span_type", guideway),
                             "a single-span guideway with its built-in sine modes (not yet "
                             "here: a two-span unit runs in contact.simulate_passage over a "
                             "Viaduct; user modal data not yet)")
    if coupling != "coupled":
        raise ParameterError("coupling", coupling, "'coupled' (a rigid contact is a "
                             "constraint of the coupled equations)")
    v = check_positive("speed", speed)
    L = guideway.unit_length
    if dt is None:
        dt, n_unit = moving_force_step(guideway, v)
    else:
        n_unit = max(1, int(np.ceil(L / (v * check_positive("dt", dt)) - 1e-9)))
        dt = L / (v * n_unit)
    D = vehicle.offsets[-1]
    n_slots = 1 + int(np.ceil(D / L - 1e-9))
    n_steps = int(round((L + D) / (v * dt)))
    nmag, nm = vehicle.n_contacts, guideway.n_modes
    ext = no_extensions(nmag, nm)._replace(
        interface=Interface(INTERFACE_RIGID, np.full((nmag, 1), float(vehicle.contact_mass))))

    empty = np.zeros((1, nm))
    model = Model(
        vehicle=_vehicle_arrays(vehicle), guideway=guideway_model(guideway, n_slots),
        shapes=ShapeTable(False, 0, np.zeros(nmag, dtype=np.int64), 1, empty, empty),
        motion=Motion(0, 0.0, float(v), 0.0), interface=ext.interface, extra=ext.extra,
        input=ext.input, probes=ext.probes, controls=controls(get_scheme("coupled"), dt))
    y = vehicle.static_state()
    st = State(y, np.zeros(vehicle.n_dof), np.zeros((n_slots, nm)), np.zeros((n_slots, nm)),
               np.zeros(0))
    h = new_history(n_steps, vehicle.n_dof, n_slots, nm, nmag)
    done = rk4.advance(model, n_steps, st, h)
    if done != n_steps:  # pragma: no cover - the constraint adds no stiffness
        raise RuntimeError("rigid-contact passage became non-finite")
    last = _record_leaving(vehicle, guideway, st, v * dt * n_steps, v)
    return Passage(time=np.arange(n_steps + 1) * dt,
                   y=np.vstack([h.y, last[0]]), yd=np.vstack([h.yd, last[1]]),
                   ydd=np.vstack([h.ydd, last[2]]), force=np.vstack([h.force, last[3]]),
                   u=np.vstack([h.u, last[4]]), q=np.vstack([h.q[:, 0], st.q[0]]),
                   dt=float(dt))


def simulate_passage(vehicle, viaduct, speed=None, **kw):
    """A single passage of a rigid-contact ``vehicle`` over a viaduct as built:
    :func:`maglevsim.contact_passage.simulate_passage` (same arguments; returns a
    :class:`maglevsim.passage.PassageResult`)."""
    from .contact_passage import simulate_passage as run

    return run(vehicle, viaduct, speed, **kw)


def _record_leaving(veh: RigidContactVehicle, gw: Guideway, st, x_front: float, v: float):
    """The record of the instant the rear contact is exactly on the unit's exit support, on
    the span it is **leaving** (the left limit: its slope ``phi'(L)``), from the state at that
    instant (the kernel's step-start record would take the span it enters, decided at the
    next step's midpoint). Evaluates (C) and (R) for every contact, each on the unit it is on
    (a contact exactly on a support: the unit it leaves); returns y, y', y'', F, u."""
    L = gw.unit_length
    md = gw.modes
    k = md.lam / gw.span_length
    n = veh.n_contacts
    x = x_front - np.array(veh.offsets)
    unit = np.floor(x / L + 1e-9).astype(int)
    xi = x - unit * L
    on_support = np.abs(xi) <= 1e-9 * L
    unit[on_support] -= 1
    xi[on_support] = L
    y, yd = st.y.copy(), st.yd.copy()
    u, ud, bc = np.zeros(n), np.zeros(n), np.zeros(n)
    phi = np.zeros((n, gw.n_modes))
    ns = st.q.shape[0]
    for j in range(n):
        if unit[j] < 0:
            continue
        q, qd = st.q[unit[j] % ns], st.qd[unit[j] % ns]
        ph, dph = (a[:, 0] for a in gw.shapes(xi[j]))
        phi[j] = ph
        u[j] = q @ ph
        ud[j] = qd @ ph + v * (q @ dph)
        Q = -2 * md.damping_ratio * md.freq_rad * qd - md.freq_rad**2 * q
        bc[j] = ph @ Q + 2 * v * (dph @ qd) - v * v * ((k**2 * ph) @ q)
    cd = veh.contact_dof
    y[cd], yd[cd] = u, ud
    G = -veh.contact_mass * GRAVITY * np.ones(n)
    ydd = np.zeros(veh.n_dof)
    if veh.has_body:
        fs = veh.stiffness * (y[:n] - u) + veh.damping * (yd[:n] - ud)
        G = G + fs
        ydd[:n] = -fs / veh.body_mass - GRAVITY
    same = unit[:, None] == unit[None, :]
    gram = np.where(same & (unit[:, None] >= 0), phi @ phi.T, 0.0) / (
        gw.mass_per_length * gw.span_length)
    F = np.linalg.solve(np.eye(n) + veh.contact_mass * gram, G - veh.contact_mass * bc)
    ydd[cd] = bc + gram @ F
    return y, yd, ydd, F, u
