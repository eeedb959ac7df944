"""Rigid-contact vehicles over a viaduct as built, at a constant or varying speed (issue 11).

:func:`simulate_passage` runs a :class:`~maglevsim.contact.RigidContactVehicle` (the library's
``moving-mass``, ``sprung-mass``, ``biggs`` or any other) once over a
:class:`~maglevsim.model.viaduct.Viaduct`, through the single-passage driver
(:func:`maglevsim.solver.single_pass.run_passage`) and the per-slot scalar core, and returns a
:class:`~maglevsim.passage.PassageResult` of the same shape as the Cai-Chen vehicle's.

The rigid contact is the kernel's ``INTERFACE_RIGID`` constraint (:mod:`maglevsim.contact`,
Eqs. B, C, R there): the contact DOFs follow the guideway, the contact forces solve the
coupled equations at every RK4 stage. On a viaduct each contact reads the modal data of the
unit it is on (``1/(m L)`` of its slot) and the curvature ``phi''`` of that unit's modes at its
position (closed forms for single-span units and both mode families of the two-span unit,
``solver.rk4._rigid_curv_viaduct``), so single and two-span units, each with its own span, EI,
m and damping, are taken alike. A massless contact stays a constraint: no stiff spring, and
the step is the moving force's on the same units (:func:`passage_step`).

What the result holds (the field meanings of the Cai-Chen passage):

* ``magnet_force`` (n_contacts, n): the contact forces on the guideway, N, upward positive;
  ``guideway_input``: the deflection under each contact, m; ``displacement`` / ``velocity`` /
  ``acceleration`` (n_dof, n): the bodies (``car{j}``, the body on contact j) then the
  contacts (``contact{j}``: the guideway's deflection, velocity and acceleration ``u''``
  under it), all at the step starts (a contact exactly on a support: the span it enters);
* ``units``: each unit's modal history and its free vibration after the train has left;
* ``case``: a :class:`RigidCase` (there is no :class:`maglevsim.Vehicle`): ``case.vehicle`` is
  the :class:`~maglevsim.contact.RigidContactVehicle`, whose ``magnet_offsets``,
  ``n_magnets_total``, ``weight``, ``dof_labels`` and ``static_magnet_forces()`` mean what a
  Vehicle's do with "contact" for "magnet"; ``case.solver`` the settings used.

Not yet: user modal data units (``guideway.KIND_TABLE``: no curvature table; refused naming
the unit), other coupling schemes than ``coupled`` (a constraint of the coupled equations),
``convective = false`` (the constraint's velocity includes ``v w'`` by definition), the steady
state of :func:`maglevsim.simulate` (refused by :func:`maglevsim.model.vehicles.get`), and the
left-hand record of a contact exactly on a support (:func:`maglevsim.contact.passage` has it
for one unit; here the span it enters, unlike the Cai-Chen passage, whose default
``support_record = "leaving"`` records the span it leaves: the post-pass of
:mod:`maglevsim.solver.leaving` does not apply to a constraint, whose contact DOF is the
guideway's state).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from .contact import RIGID_LIBRARY, RigidContactVehicle, _vehicle_arrays, rigid_vehicle
from .errors import ParameterError, Shown, check_instance, check_positive
from .model.case import SolverSettings
from .model.params import check_plausible
from .model.viaduct import SpeedProfile, Viaduct

__all__ = ["RigidCase", "simulate_passage", "passage_step"]


@dataclass(frozen=True)
class RigidCase:
    """What :attr:`PassageResult.case` holds for a rigid-contact vehicle.

    Attributes
    ----------
    vehicle : RigidContactVehicle
    solver : SolverSettings
        The settings used (``dt``, ``start``, ``kernel``, ``max_steps``, ``max_memory``).
    name : str
    """

    vehicle: RigidContactVehicle
    solver: SolverSettings = field(default_factory=SolverSettings)
    name: str = ""

    def to_toml(self) -> str:
        """A TOML record of the case (written into a passage's netCDF file; not a case file
        :func:`maglevsim.config.load_case` reads: the rigid vehicle is not a ``[vehicle]``)."""
        v = self.vehicle
        lines = ["# a rigid-contact vehicle (maglevsim.contact), not a maglevsim case file",
                 f"name = {self.name!r}", "", "[rigid_vehicle]", f"name = {v.name!r}"]
        for key in ("contact_mass", "body_mass", "stiffness", "damping"):
            lines.append(f"{key} = {float(getattr(v, key))!r}")
        lines.append(f"offsets = {[float(o) for o in v.offsets]!r}")
        lines += ["", "[solver]"]
        for key, value in asdict(self.solver).items():
            if value is None:
                continue
            text = ("true" if value else "false") if isinstance(value, bool) else (
                f'"{value}"' if isinstance(value, str) else repr(value))
            lines.append(f"{key} = {text}")
        return "\n".join(lines) + "\n"


def _body_rate(veh: RigidContactVehicle, m_l_min: float) -> float:
    """The rigid vehicle's fastest rate of its own, rad/s: the body's spring-damper between
    the body and the lighter of the contact (rigid: the guideway) and the lightest unit's
    modal mass ``m L / 2`` (the largest ``phi^2`` is 2; a judgement bound, like
    ``timestep.VEHICLE_LAMBDA_DT``'s vehicle eigenvalue); 0 without a body."""
    if not veh.has_body:
        return 0.0
    inv = 1.0 / veh.body_mass + 2.0 / m_l_min
    roots = np.roots([1.0, veh.damping * inv, veh.stiffness * inv])
    return float(np.abs(roots).max())


def passage_step(vehicle: RigidContactVehicle, viaduct: Viaduct, v_max: float,
                 dt: float | None = None) -> float:
    """The largest step, s, of a rigid-contact passage at the profile's highest speed.

    The moving force's (:func:`maglevsim.contact.moving_force_step`'s choice, the library's
    moving force ``uncoupled`` on each distinct unit, the smallest): the constraint adds no
    stiffness. Bounded by ``VEHICLE_LAMBDA_DT`` over the vehicle's own rate
    (:func:`_body_rate`; never binding for the library's vehicles). A given ``dt`` is checked
    against RK4's stability limit of the same frozen systems and of that rate.
    """
    from .model import vehicles
    from .solver import System, choose_step, slots_needed
    from .solver.timestep import RK4_HALF_DISK_RADIUS, VEHICLE_LAMBDA_DT

    mf = vehicles.get("moving-force").vehicle
    step = math.inf
    for g in dict.fromkeys(viaduct.units):  # each distinct unit once
        system = System(mf, g, slots_needed(mf, g))
        step = min(step, choose_step(system, v_max, dt=dt, coupled=False, align=False).dt)
    rate = _body_rate(vehicle, min(g.mass_per_length * g.span_length for g in viaduct.units))
    if rate > 0.0:
        if dt is None:
            step = min(step, VEHICLE_LAMBDA_DT / rate)
        elif dt > RK4_HALF_DISK_RADIUS / rate:
            raise ParameterError("dt", dt, f"a step <= {RK4_HALF_DISK_RADIUS / rate:.4g} s "
                                 f"(RK4's stability limit of the body's suspension, "
                                 f"|lambda| = {rate:.4g} rad/s)")
    return step


def _check_units(viaduct: Viaduct) -> None:
    from .model.guideway import KIND_TABLE

    for i, g in enumerate(viaduct.units):
        if int(np.max(g.modes.kind)) >= KIND_TABLE:
            raise ParameterError(f"units[{i}]", Shown("<ModalGuideway>"), "a unit with "
                                 "built-in modes (not yet: a rigid contact on user modal data, "
                                 "whose curvatures phi'' the constraint needs)")


def simulate_passage(vehicle: RigidContactVehicle | str, viaduct: Viaduct,
                     speed: float | None = None, *, profile: SpeedProfile | None = None,
                     coupling: str = "coupled", dt: float | None = None,
                     solver: SolverSettings | None = None, name: str = ""):
    """One passage of a rigid-contact ``vehicle`` over ``viaduct``.

    The vehicle starts in static equilibrium (``solver.start``) on the rigid approach, front
    contact at ``-viaduct.approach``; the run ends when the front contact reaches the exit's
    end, or the rear contact has left the last unit if that is later (as
    :func:`maglevsim.simulate_passage`).

    Parameters
    ----------
    vehicle : RigidContactVehicle or str
        Or a name of :data:`maglevsim.contact.RIGID_LIBRARY`.
    viaduct : Viaduct
        Single and two-span units with built-in modes.
    speed : float, optional
        A constant speed, m/s (or give ``profile``).
    profile : SpeedProfile, optional
    coupling : {"coupled"}
        The only scheme of a constraint.
    dt : float, optional
        Largest step, s (overrides ``solver.dt``; default :func:`passage_step`).
    solver : SolverSettings, optional
        ``start``, ``kernel``, ``max_steps``, ``max_memory``, ``dt`` (the others do not
        apply: ``convective = false`` is refused).
    name : str
        The case's name (:class:`RigidCase`).

    Returns
    -------
    maglevsim.passage.PassageResult
        ``case`` a :class:`RigidCase` (module docstring).

    Examples
    --------
    >>> import maglevsim as ms
    >>> g = ms.presets.cai_chen(n_modes=2).guideway
    >>> res = simulate_passage("moving-mass", Viaduct((g, g)), speed=50.0)
    >>> [round(r.deflection_ratio[0.5], 2) for r in res.units]
    [1.32, 1.32]
    """
    from .passage import PassageResult, _profile, passage_budget, passage_end, unit_responses
    from .solver import get_scheme
    from .solver.model import (
        INTERFACE_RIGID,
        Interface,
        Model,
        Motion,
        ShapeTable,
        controls,
        no_extensions,
    )
    from .solver.single_pass import run_passage

    if isinstance(vehicle, str):
        vehicle = rigid_vehicle(vehicle)
    check_instance("vehicle", vehicle, RigidContactVehicle,
                   "a maglevsim.contact.RigidContactVehicle or one of "
                   + ", ".join(map(repr, RIGID_LIBRARY)))
    check_instance("viaduct", viaduct, Viaduct, "a maglevsim.model.viaduct.Viaduct")
    _check_units(viaduct)
    if solver is not None:
        check_instance("solver", solver, SolverSettings, "a maglevsim.SolverSettings")
    settings = SolverSettings() if solver is None else solver
    if coupling != "coupled":
        raise ParameterError("coupling", coupling, "'coupled' (a rigid contact is a "
                             "constraint of the coupled equations)")
    if not settings.convective:
        raise ParameterError("convective", False, "true with a rigid contact (the contact "
                             "follows the guideway: its velocity includes v w' by definition)")
    if int(settings.record_every) != 1:  # not silently ignored
        raise ParameterError("record_every", settings.record_every, "1 for a single passage "
                             "(not yet: a passage keeps every step)")
    prof = _profile(speed, profile)
    if dt is not None:
        check_positive("dt", dt)
    step_dt = dt if dt is not None else settings.dt
    x_start, x_end = passage_end(vehicle, viaduct)
    segments = prof.segments(x_start, x_end)
    v_max = prof.max_speed(x_start, x_end)
    check_plausible("speed", v_max, "profile" if profile is not None else "speed")
    dt_max = passage_step(vehicle, viaduct, v_max, step_dt)
    passage_budget(vehicle, viaduct, segments, dt_max, settings)  # as a maglev passage's
    nmag = vehicle.n_contacts
    nm = max(g.n_modes for g in viaduct.units)
    scheme = get_scheme("coupled")
    ext = no_extensions(nmag, nm)._replace(interface=Interface(
        INTERFACE_RIGID, np.full((nmag, 1), float(vehicle.contact_mass))))
    empty = np.zeros((1, nm))
    base = Model(
        vehicle=_vehicle_arrays(vehicle), guideway=None,  # type: ignore[arg-type]
        shapes=ShapeTable(False, 0, np.zeros(nmag, dtype=np.int64), 1, empty, empty),
        motion=Motion(0, 0.0, 0.0, 0.0), interface=ext.interface, extra=ext.extra,
        input=ext.input, probes=ext.probes, controls=controls(scheme, dt_max))
    obs = [g.observation_points for g in viaduct.units]
    raw = run_passage(vehicle, viaduct, segments, scheme, dt_max, obs, start=settings.start,
                      convective=True, kernel=settings.kernel, base_model=base,
                      support_record="entering")  # solver.leaving leaves rigid contacts alone
    units = unit_responses(raw, viaduct, obs, vehicle.weight)
    return PassageResult(
        case=RigidCase(vehicle, settings, name or vehicle.name),  # type: ignore[arg-type]
        viaduct=viaduct, profile=prof, coupling=scheme.name, time=raw.time,
        position=raw.position, speed=raw.speed, accel=raw.accel,
        dof_labels=tuple(vehicle.dof_labels), displacement=raw.y.T, velocity=raw.yd.T,
        acceleration=raw.ydd.T, magnet_force=raw.force.T, guideway_input=raw.u.T, dt=raw.dt,
        units=units, n_slots=raw.n_slots, steps=raw.steps, rhs_evals=raw.rhs_evals)
