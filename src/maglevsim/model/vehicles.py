"""The vehicle library: the classical moving-load models beside Cai & Chen's maglev vehicle.

Every entry is a preset of the one vehicle model of :mod:`maglevsim.model.vehicle` (M cars x N
magnets, each car body on secondary springs and dampers over its magnets, each magnet on the
primary spring-damper in point contact with the guideway) together with the coupling scheme that
gives the classical model its meaning. The guideway equations are those of
:mod:`maglevsim.model.guideway` (Eq. 25 of the paper)::

    q_n'' + 2 zeta_n w_n q_n' + w_n^2 q_n = (1 / (m L)) sum_j F_j phi_n(x_j(t))        (G)

with ``F_j`` the force of contact ``j`` on the guideway (upward positive) at
``x_j(t) = x_0 + v t - d_j``.

``moving-force``
    One constant force ``F = -P`` (Fryba 1999, "Vibration of solids and structures under
    moving loads", 3rd ed., Thomas Telford, Ch. 1: the modal series of a simply supported beam
    under a moving force). Realised as the one-magnet vehicle run with the ``uncoupled``
    scheme: the guideway is loaded by the vehicle's static load ``P = (m_s + m_p) g`` whatever
    the vehicle does (:func:`maglevsim.solver.schemes`). ``P`` is the weight of Cai & Chen's
    Table 1 car (m_s = 45 700 kg, m_p = 1016 kg: P = 458.3 kN).
``moving-forces``
    A train of constant forces, the magnets' load pattern: ``F_j = -P_j`` at the offsets
    ``d_j`` of the magnets of M cars x N magnets (Fryba 1999, Ch. 1, a series of moving
    forces is the superposition of single ones). Default: the shipped default case's 2 cars x
    8 magnets of Table 1 (each magnet carries ``(m_s / N + m_p / N) g``), ``uncoupled``.
``quarter-car``
    A body on a suspension over one unsprung mass in contact with the guideway through a
    contact spring (the standard two-mass quarter car; e.g. Yang, Yau & Wu 2004,
    "Vehicle-bridge interaction dynamics", World Scientific, the suspended-mass models of
    Ch. 2-3)::

        m_s y_s'' = -k_s (y_s - y_u) - c_s (y_s' - y_u') - m_s g
        m_u y_u'' =  k_s (y_s - y_u) + c_s (y_s' - y_u') - F - m_u g
        F = k_c (y_u - w(x, t)) + c_c (y_u' - dw/dt)

    the one-car one-magnet vehicle, ``coupled``. Numbers: Table 1 as corrected (m_s, m_u =
    m_p, k_s = 2.26e5 N/m, c_s = 2.15e4 N s/m, k_c = k_p = 1.45e6 N/m, c_c = c_p = 3.45e4 N s/m;
    :mod:`maglevsim.presets`, DESIGN.md section 2).

The rigid-contact models (the moving mass, the sprung mass directly on the guideway with no
unsprung mass, Biggs' two-mass vehicle with a rigid unsprung contact) need the contact as a
constraint, not a spring: :mod:`maglevsim.model.contact`. They run single passages only
(``maglevsim run CASE.toml --vehicle NAME --passage`` over the case's ``[passage]`` viaduct,
:func:`maglevsim.runs.contact.simulate_passage`; ``contact.passage`` over one unit); they are not
yet presets of :func:`maglevsim.simulate`'s steady state: :func:`get` refuses their names with
a one-line "not yet" error naming the single passage as the way.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

from ..errors import ParameterError, check_choice, check_keywords
from . import params
from .presets import CORRECTIONS, TABLE1
from .vehicle import Vehicle

__all__ = ["VehiclePreset", "LIBRARY", "NOT_YET", "get", "names", "moving_force",
           "moving_forces", "quarter_car"]


@dataclass(frozen=True)
class VehiclePreset:
    """A vehicle of the library: the :class:`~maglevsim.Vehicle` and how it is run.

    Attributes
    ----------
    name : str
        Its library name (``maglevsim run --vehicle NAME``).
    vehicle : Vehicle
    coupling : str
        The coupling scheme that makes it the named model (``"uncoupled"``: a moving force).
    model : str
        One line: the model and its source (the module docstring has the equations).
    """

    name: str
    vehicle: Vehicle
    coupling: str
    model: str

    @property
    def static_load(self) -> float:
        """Total static load of the contacts on the guideway, N (positive: downward)."""
        return float(-self.vehicle.static_magnet_forces().sum())


def _table1_vehicle(n_cars: int, n_magnets: int, corrected: bool) -> Vehicle:
    """Table 1's vehicle (per-magnet values / N, :mod:`maglevsim.presets`)."""
    t = dict(TABLE1)
    if corrected:
        t.update(CORRECTIONS)
    n = float(n_magnets)
    return Vehicle(
        n_cars=n_cars, n_magnets=n_magnets, car_length=t["car_length"],
        car_body_mass=t["car_body_mass"], magnet_mass=t["magnet_mass"] / n,
        primary_stiffness=t["primary_stiffness"] / n, primary_damping=t["primary_damping"] / n,
        secondary_stiffness=t["secondary_stiffness"] / n,
        secondary_damping=t["secondary_damping"] / n,
        intercar_stiffness=t["intercar_stiffness"], intercar_damping=t["intercar_damping"])


def moving_force() -> VehiclePreset:
    """One constant moving force, the weight of Table 1's car (Fryba 1999, Ch. 1).

    The vehicle is Table 1's one-magnet car as corrected; with the ``uncoupled`` scheme the
    guideway sees only its static load ``P = (m_s + m_p) g`` (458.3 kN).

    >>> round(moving_force().static_load / 1e3, 1)
    458.3
    """
    return VehiclePreset("moving-force", _table1_vehicle(1, 1, True), "uncoupled",
                         "constant moving force P (Fryba 1999, Ch. 1)")


def moving_forces(n_cars: int = 2, n_magnets: int = 8) -> VehiclePreset:
    """A train of constant moving forces at the magnets of ``n_cars`` x ``n_magnets``.

    Each force is one magnet's static load of Table 1's cars (Fryba 1999, Ch. 1: a series of
    moving forces); default the shipped default case's 2 x 8.

    >>> p = moving_forces()
    >>> p.vehicle.n_magnets_total, round(p.static_load / 1e3, 1)
    (16, 916.6)
    """
    n_cars = params.PRESET_OPTIONS["n_cars"].check(n_cars)
    n_magnets = params.PRESET_OPTIONS["n_magnets"].check(n_magnets)
    return VehiclePreset("moving-forces", _table1_vehicle(n_cars, n_magnets, True),
                         "uncoupled", "train of constant moving forces (Fryba 1999, Ch. 1)")


def quarter_car() -> VehiclePreset:
    """Body + unsprung mass with a contact spring-damper: Table 1's car as corrected, one
    magnet as the unsprung mass, its primary suspension as the contact (Yang, Yau & Wu 2004).

    >>> v = quarter_car().vehicle
    >>> v.n_dof, v.car_body_mass, v.magnet_mass, v.primary_stiffness
    (2, 45700.0, 1016.0, 1450000.0)
    """
    return VehiclePreset("quarter-car", _table1_vehicle(1, 1, True), "coupled",
                         "quarter car: body, suspension, unsprung mass, contact spring")


#: the library: name -> function building the preset (its keywords: the shape options)
LIBRARY: dict[str, Callable[..., VehiclePreset]] = {
    "moving-force": moving_force, "moving-forces": moving_forces, "quarter-car": quarter_car}

#: models named by issue 11 that the library does not provide yet, with the reason
_RIGID = ("a rigid contact: not yet the steady state of simulate(); a single passage is: "
          "'maglevsim run CASE.toml --vehicle {0} --passage', or "
          "maglevsim.runs.contact.simulate_passage({0!r}, viaduct, speed)")
NOT_YET = {name: _RIGID.format(name) for name in ("moving-mass", "sprung-mass", "biggs")}


def names() -> list[str]:
    """The library's vehicle names."""
    return list(LIBRARY)


def get(name: str, **kwargs) -> VehiclePreset:
    """The library vehicle ``name`` (:data:`LIBRARY`), built with ``kwargs``.

    Raises
    ------
    ParameterError
        For a name not in the library (a model of :data:`NOT_YET`: saying why), or a keyword
        the preset does not take.

    >>> get("quarter-car").coupling
    'coupled'
    """
    if isinstance(name, str) and name in NOT_YET:
        raise ParameterError("vehicle", name, f"one of {', '.join(map(repr, LIBRARY))} "
                             f"({name!r} is not available yet: {NOT_YET[name]})")
    fn = LIBRARY[check_choice("vehicle", name, LIBRARY)]
    import inspect

    check_keywords(name, kwargs, list(inspect.signature(fn).parameters))
    return fn(**kwargs)


def with_vehicle(case, preset: VehiclePreset):
    """``case`` with its vehicle replaced by the preset's (guideway and settings kept)."""
    return replace(case, vehicle=preset.vehicle, name=f"{case.name}+{preset.name}"
                   if case.name else preset.name)
