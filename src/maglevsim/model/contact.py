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

This module holds their data (:class:`RigidContactVehicle`, :data:`RIGID_LIBRARY`); the runs
are in :mod:`maglevsim.runs.contact`. Two ways to run them: :func:`passage`, one passage over
one simply supported unit from rest
(sine modes, whose curvature ``-(lam/L)^2 phi`` the constraint needs; the rear contact's exit
instant recorded on the span it leaves); and :func:`simulate_passage`
(:mod:`maglevsim.runs.contact`), a single passage over a
:class:`~maglevsim.model.viaduct.Viaduct` as built -- single and two-span units, each its own span,
EI, m and damping, rigid approach and exit, constant speed or a
:class:`~maglevsim.model.viaduct.SpeedProfile` -- returning a
:class:`maglevsim.runs.passage.PassageResult`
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

from ..errors import ParameterError, check_choice
from .presets import CORRECTIONS, TABLE1
from .vehicle import GRAVITY

__all__ = ["RigidContactVehicle", "RIGID_LIBRARY", "RIGID_MODELS", "rigid_vehicle"]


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
