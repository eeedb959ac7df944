"""Runs of the rigid-contact vehicles (:mod:`maglevsim.model.contact`): one unit, or a viaduct.

* :func:`passage`: one passage over one simply supported unit from rest (the rear contact's exit
  instant recorded on the span it leaves), with :func:`moving_force_step`, the step it takes;
* :func:`simulate_passage`: a single passage over a viaduct as built (below).

Rigid-contact vehicles over a viaduct as built, at a constant or varying speed (issue 11).

:func:`simulate_passage` runs a :class:`~maglevsim.model.contact.RigidContactVehicle` (the library's
``moving-mass``, ``sprung-mass``, ``biggs`` or any other) once over a
:class:`~maglevsim.model.viaduct.Viaduct`, through the single-passage driver
(:func:`maglevsim.solver.single_pass.run_passage`) and the per-slot scalar core, and returns a
:class:`~maglevsim.runs.passage.PassageResult` of the same shape as the Cai-Chen vehicle's.

The rigid contact is the kernel's ``INTERFACE_RIGID`` constraint (:mod:`maglevsim.model.contact`,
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
  the :class:`~maglevsim.model.contact.RigidContactVehicle`, whose ``magnet_offsets``,
  ``n_magnets_total``, ``weight``, ``dof_labels`` and ``static_magnet_forces()`` mean what a
  Vehicle's do with "contact" for "magnet"; ``case.solver`` the settings used.

Not yet: user modal data units (``guideway.KIND_TABLE``: no curvature table; refused naming
the unit), other coupling schemes than ``coupled`` (a constraint of the coupled equations),
``convective = false`` (the constraint's velocity includes ``v w'`` by definition), the steady
state of :func:`maglevsim.simulate` (refused by :func:`maglevsim.model.vehicles.get`), and the
left-hand record of a contact exactly on a support (:func:`maglevsim.model.contact.passage` has it
for one unit; here the span it enters, unlike the Cai-Chen passage, whose default
``support_record = "leaving"`` records the span it leaves: the post-pass of
:mod:`maglevsim.solver.leaving` does not apply to a constraint, whose contact DOF is the
guideway's state).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from ..errors import ParameterError, Shown, check_instance, check_positive
from ..model.case import SolverSettings
from ..model.contact import RIGID_LIBRARY, RigidContactVehicle, rigid_vehicle
from ..model.guideway import Guideway
from ..model.params import check_plausible
from ..model.vehicle import GRAVITY
from ..model.viaduct import SpeedProfile, Viaduct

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
        :func:`maglevsim.config.case.load_case` reads: the rigid vehicle is not a ``[vehicle]``)."""
        v = self.vehicle
        lines = ["# a rigid-contact vehicle (maglevsim.model.contact), not a maglevsim case file",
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

    The moving force's (:func:`maglevsim.model.contact.moving_force_step`'s choice, the library's
    moving force ``uncoupled`` on each distinct unit, the smallest): the constraint adds no
    stiffness. Bounded by ``VEHICLE_LAMBDA_DT`` over the vehicle's own rate
    (:func:`_body_rate`; never binding for the library's vehicles). A given ``dt`` is checked
    against RK4's stability limit of the same frozen systems and of that rate.
    """
    from ..model import vehicles
    from ..solver import System, choose_step, slots_needed
    from ..solver.timestep import RK4_HALF_DISK_RADIUS, VEHICLE_LAMBDA_DT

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
    from ..model.guideway import KIND_TABLE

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
        Or a name of :data:`maglevsim.model.contact.RIGID_LIBRARY`.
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
    maglevsim.runs.passage.PassageResult
        ``case`` a :class:`RigidCase` (module docstring).

    Examples
    --------
    >>> import maglevsim as ms
    >>> g = ms.presets.cai_chen(n_modes=2).guideway
    >>> res = simulate_passage("moving-mass", Viaduct((g, g)), speed=50.0)
    >>> [round(r.deflection_ratio[0.5], 2) for r in res.units]
    [1.32, 1.32]
    """
    from ..solver import get_scheme
    from ..solver.model import (
        INTERFACE_RIGID,
        Interface,
        Model,
        Motion,
        ShapeTable,
        controls,
        no_extensions,
    )
    from ..solver.single_pass import run_passage
    from .passage import PassageResult, _profile, passage_budget, passage_end, unit_responses

    if isinstance(vehicle, str):
        vehicle = rigid_vehicle(vehicle)
    check_instance("vehicle", vehicle, RigidContactVehicle,
                   "a maglevsim.model.contact.RigidContactVehicle or one of "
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


def _vehicle_arrays(veh: RigidContactVehicle):
    """The kernel's :class:`~maglevsim.solver.model.VehicleModel` of ``veh``: body rows in
    accelerations (``-K / m_s``, ``-g``), contact rows in forces (``-K``, ``-m_c g``)."""
    from ..solver.model import VehicleModel, _csr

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
    from ..model import vehicles
    from ..solver import System, choose_step, slots_needed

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
    from ..solver import get_scheme, rk4
    from ..solver.model import (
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
