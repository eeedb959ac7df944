"""The declared model a kernel call steps: typed containers of arrays, built by pure functions.

The compiled core (:mod:`.rk4`) takes one :class:`Model` (a tree of named tuples, so numba
compiles it once for every case), one :class:`State` it advances in place and one
:class:`History` it fills. Everything the step needs is a named field here; nothing is passed
positionally. See ``docs/architecture.md``, "The kernel contract", for what each extension point
must provide and what the kernel guarantees.

Units are SI throughout (m, s, kg, N); positions along the guideway are those of the front
magnet on the series of flexible units, ``x = 0`` at the start of the first one.

Extension points (each a container with a ``kind`` code; ``kind = 0`` is the no-op default,
which reproduces the passive Cai-Chen model bit for bit):

1. :class:`ExtraStates` -- extra vehicle states per magnet with their own right-hand side;
2. :class:`Interface` -- the interface force between magnet and guideway;
3. :class:`GuidewayInput` -- a guideway input r(x) and its slope under each magnet;
4. :class:`Motion` -- the front magnet's position x(t) and speed;
5. :class:`Probes` -- extra guideway outputs (deflection, slope, curvature) recorded per step.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .schemes import Scheme

__all__ = [
    "VehicleModel", "GuidewayModel", "ShapeTable", "Motion", "Interface", "ExtraStates",
    "GuidewayInput", "Probes", "Controls", "Model", "State", "History",
    "INTERFACE_LINEAR", "INTERFACE_EXPLICIT", "INTERFACE_RIGID", "EXTRA_NONE", "EXTRA_GAP_INTEGRAL",
    "INPUT_NONE", "INPUT_PROFILE", "MOTION_CONSTANT", "MOTION_ACCELERATING", "Extensions",
    "build_model", "gap_integral", "explicit_interface", "vehicle_model", "guideway_model",
    "no_extensions", "controls", "profile_input", "viaduct_guideway_model", "load_slot",
    "probes_at", "new_state", "new_history", "mode_curvatures",
    "INTERFACE_EMS", "EXTRA_EMS", "EMS_STATES", "ems_containers",
]

# ------------------------------------------------------------------ kind codes
#: linear primary spring and damper, its vehicle part folded into the vehicle matrices (default)
INTERFACE_LINEAR = 0
#: the same spring and damper evaluated as a force (the path a nonlinear magnet takes)
INTERFACE_EXPLICIT = 1
#: a rigid contact: the magnet DOF follows the guideway, the contact force is solved from the
#: coupled equations at every stage (a constraint, not a spring; ``rk4._rigid_stage``;
#: params[:, 0]: the contact's mass, kg; the magnet's row of the vehicle model holds forces).
#: 9: kinds 2.. are left to the magnet models
INTERFACE_RIGID = 9
#: no extra vehicle states (default)
EXTRA_NONE = 0
#: one state per magnet: the time integral of the gap deviation, m s
EXTRA_GAP_INTEGRAL = 1
#: EMS magnet force C_e (i / delta)^2 (maglevsim.ems): params C_e, delta_ref per magnet
INTERFACE_EMS = 2
#: EMS coil current and controller states per magnet (maglevsim.ems): :data:`EMS_STATES`
EXTRA_EMS = 2
#: the extra states of an EMS magnet, in order (A, m s, m/s, J, J, s, s)
EMS_STATES = ("current", "gap_integral", "filtered_rate", "electrical_input",
              "resistive_loss", "time_at_current_limit", "time_at_voltage_limit")
#: smooth guideway (default)
INPUT_NONE = 0
#: a sampled profile r(x) with its slope, linearly interpolated
INPUT_PROFILE = 1
#: x(t) = x0 + v0 t (default)
MOTION_CONSTANT = 0
#: x(t) = x0 + v0 t + a t^2 / 2
MOTION_ACCELERATING = 1


class VehicleModel(NamedTuple):
    """The vehicle as the kernel sees it (``nv`` DOFs, ``nmag`` magnets).

    ``y'' = A_y y + A_v y' + grav`` plus the interface terms on the magnet rows, with
    ``A_y = -M^-1 K`` and ``A_v = -M^-1 C`` in CSR form (``*_ptr``, ``*_idx``, ``*_val``,
    1/s^2 and 1/s). With the linear interface, K and C include the primary k_p, c_p.
    """

    ay_ptr: np.ndarray   # (nv + 1,) int64
    ay_idx: np.ndarray   # int64
    ay_val: np.ndarray   # 1/s^2
    av_ptr: np.ndarray
    av_idx: np.ndarray
    av_val: np.ndarray   # 1/s
    grav: np.ndarray     # (nv,) m/s^2, gravity load / mass per DOF
    mag_dof: np.ndarray  # (nmag,) int64, each magnet's DOF
    offs: np.ndarray     # (nmag,) m, distance behind the front magnet
    kp: np.ndarray       # (nmag,) N/m, primary stiffness
    cp: np.ndarray       # (nmag,) N s/m, primary damping
    kpm: np.ndarray      # (nmag,) 1/s^2, k_p / m_p
    cpm: np.ndarray      # (nmag,) 1/s, c_p / m_p
    minv: np.ndarray     # (nmag,) 1/kg, 1 / m_p
    fstat: np.ndarray    # (nmag,) N, static magnet loads on the guideway (upward positive)


class GuidewayModel(NamedTuple):
    """The units held in the ring of ``n_slots`` slots, ``nm`` modes each (Eq. 25)."""

    n_slots: int
    unit_len: float      # m
    span: float          # m
    inv_ml: float        # 1/kg, 1 / (m L)
    kind: np.ndarray     # (nm,) int64, mode shape family (guideway.MODE_*)
    lam: np.ndarray      # (nm,) shape parameters
    amp: np.ndarray      # (nm,) normalisation amplitudes
    slam: np.ndarray     # (nm,) sin(lam)
    w2: np.ndarray       # (nm,) rad^2/s^2, omega_n^2
    nc2: np.ndarray      # (nm,) rad/s, -2 zeta_n omega_n
    # -- a viaduct as built (``per_slot``): each slot holds its own unit's modal data, and the
    #    unit a magnet is on is found from the unit boundaries ``bounds`` (m, front-magnet
    #    coordinates; off ``[bounds[0], bounds[-1])`` the guideway is rigid). Unit ``u`` is in
    #    slot ``u % n_slots``. Unused (size-0 / placeholder arrays) for the series of
    #    identical units, whose arithmetic is unchanged. See :func:`viaduct_guideway_model`.
    per_slot: bool = False
    bounds: np.ndarray = np.zeros(0)      # (n_units + 1,) m
    s_span: np.ndarray = np.zeros(0)      # (n_slots,) m, span length of the slot's unit
    s_inv_ml: np.ndarray = np.zeros(0)    # (n_slots,) 1/kg
    s_kind: np.ndarray = np.zeros((0, 0), dtype=np.int64)  # (n_slots, nm)
    s_lam: np.ndarray = np.zeros((0, 0))  # (n_slots, nm), padded modes: lam = amp = 0
    s_amp: np.ndarray = np.zeros((0, 0))
    s_slam: np.ndarray = np.zeros((0, 0))
    s_w2: np.ndarray = np.zeros((0, 0))   # rad^2/s^2
    s_nc2: np.ndarray = np.zeros((0, 0))  # rad/s
    # -- user modal data in a viaduct as built (``per_slot``; guideway.KIND_TABLE modes): the
    #    spline of each slot's unit, ``s_tn`` knots (0: no tabulated modes) at ``s_tx`` (m)
    #    with coefficients ``s_tc`` (hooks.table_eval; ModalGuideway.spline_coefficients),
    #    padded to the most knots of any unit. Written by :func:`load_slot`.
    s_tn: np.ndarray = np.zeros(0, dtype=np.int64)  # (n_slots,)
    s_tx: np.ndarray = np.zeros((0, 0))             # (n_slots, n_knots) m
    s_tc: np.ndarray = np.zeros((0, 4, 0, 0))       # (n_slots, 4, n_knots - 1, nm)


class ShapeTable(NamedTuple):
    """Mode shapes on the half-step grid (used when ``use``; otherwise evaluated in place)."""

    use: bool
    h0: int              # the front magnet's start, half steps
    moff: np.ndarray     # (nmag,) int64, magnet offsets, half steps
    two_n: int           # unit length, half steps
    phi: np.ndarray      # (two_n + 1, nm), 1
    dphi: np.ndarray     # (two_n + 1, nm), 1/m


class Motion(NamedTuple):
    """Extension point 4: the front magnet's position ``x(t)`` over the call (t from 0)."""

    kind: int            # MOTION_*
    x0: float            # m
    v0: float            # m/s
    accel: float         # m/s^2 (MOTION_ACCELERATING)


class Interface(NamedTuple):
    """Extension point 2: the force between magnet and guideway.

    ``params`` is (nmag, k), the model's own constants per magnet (none for the built-in kinds).
    """

    kind: int
    params: np.ndarray


class ExtraStates(NamedTuple):
    """Extension point 1: ``per_magnet`` extra states for every magnet, ``e`` in the state.

    ``params`` (nmag, k): constants of the right-hand side per magnet (gap integral: the static
    gap reference ``y_p - u``, m).
    """

    kind: int
    per_magnet: int
    params: np.ndarray


class GuidewayInput(NamedTuple):
    """Extension point 3: r(x) (m) and r'(x) sampled at ``x0 + j dx`` (zero outside)."""

    kind: int
    x0: float
    dx: float
    r: np.ndarray
    dr: np.ndarray


class Probes(NamedTuple):
    """Extension point 5: shapes, slopes and curvatures at ``n`` points of every unit."""

    n: int
    phi: np.ndarray      # (n, nm)
    dphi: np.ndarray     # (n, nm), 1/m
    ddphi: np.ndarray    # (n, nm), 1/m^2


class Controls(NamedTuple):
    """The scheme's properties and the numerical settings of the call."""

    guideway_sees_vehicle: bool
    partitioned: bool
    iterate: bool
    convective: bool
    dt: float            # s
    iter_tol: float      # relative to the largest static load
    max_iter: int


class Model(NamedTuple):
    """Everything a kernel call reads."""

    vehicle: VehicleModel
    guideway: GuidewayModel
    shapes: ShapeTable
    motion: Motion
    interface: Interface
    extra: ExtraStates
    input: GuidewayInput
    probes: Probes
    controls: Controls


class Extensions(NamedTuple):
    """Extension points 1, 2, 3 and 5 of a run (4, the motion, is set per kernel call)."""

    interface: Interface
    extra: ExtraStates
    input: GuidewayInput
    probes: Probes


class State(NamedTuple):
    """The state advanced in place: vehicle ``y, yd`` (nv,), units ``q, qd`` (n_slots, nm),
    extra states ``e`` (nmag * per_magnet,)."""

    y: np.ndarray
    yd: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    e: np.ndarray


class History(NamedTuple):
    """Values at the start of every step (first axis: step)."""

    y: np.ndarray        # (n, nv)
    yd: np.ndarray
    ydd: np.ndarray
    q: np.ndarray        # (n, n_slots, nm)
    qd: np.ndarray
    force: np.ndarray    # (n, nmag) N, on the guideway
    u: np.ndarray        # (n, nmag) m, guideway input under each magnet
    passes: np.ndarray   # (n,) int64
    e: np.ndarray        # (n, n_extra)
    probe: np.ndarray    # (n, n_slots, n_probes, 3): w (m), w' (1), w'' (1/m)


# ------------------------------------------------------------------ builders (pure)
def _f(a) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64)


def _i(a) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.int64)


def _csr(a: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Compressed sparse rows of the dense matrix ``a``: ``(indptr, indices, data)``, the
    nonzeros of each row in increasing column order (what ``scipy.sparse.csr_matrix(a)`` with
    sorted indices holds; numpy only: scipy.sparse costs 0.1-0.2 s of a CLI run to import)."""
    rows, cols = np.nonzero(a)
    ptr = np.zeros(a.shape[0] + 1, dtype=np.int64)
    np.cumsum(np.bincount(rows, minlength=a.shape[0]), out=ptr[1:])
    return ptr, _i(cols), _f(a[rows, cols])


def vehicle_model(vehicle, interface_kind: int = INTERFACE_LINEAR) -> VehicleModel:
    """Kernel arrays of ``vehicle`` (:class:`maglevsim.model.vehicle.Vehicle`).

    With an interface other than the linear default, the primary k_p, c_p are taken out of
    the vehicle matrices: the interface force then acts on the magnet as ``-F / m_p``.
    """
    M, C, K = vehicle.matrices()
    nmag = vehicle.n_magnets_total
    dof = vehicle.magnet_dof.astype(np.int64)
    kp = np.full(nmag, float(vehicle.primary_stiffness))
    cp = np.full(nmag, float(vehicle.primary_damping))
    if interface_kind != INTERFACE_LINEAR:
        K = K.copy()
        C = C.copy()
        np.subtract.at(K, (dof, dof), kp)
        np.subtract.at(C, (dof, dof), cp)
    minv = 1.0 / np.diag(M)
    ay_ptr, ay_idx, ay_val = _csr(-(minv[:, None] * K))
    av_ptr, av_idx, av_val = _csr(-(minv[:, None] * C))
    mp = float(vehicle.magnet_mass)
    return VehicleModel(
        ay_ptr=ay_ptr, ay_idx=ay_idx, ay_val=ay_val,
        av_ptr=av_ptr, av_idx=av_idx, av_val=av_val,
        grav=_f(vehicle.gravity_load() * minv), mag_dof=_i(dof),
        offs=_f(vehicle.magnet_offsets), kp=_f(kp), cp=_f(cp), kpm=_f(kp / mp),
        cpm=_f(cp / mp), minv=_f(np.full(nmag, 1.0 / mp)),
        fstat=_f(vehicle.static_magnet_forces()))


def guideway_model(guideway, n_slots: int) -> GuidewayModel:
    """Kernel arrays of ``guideway`` (:class:`maglevsim.model.guideway.Guideway`) on ``n_slots``.

    User modal data (a ``ModalGuideway``) also get their spline in ``s_tn``, ``s_tx``,
    ``s_tc`` (one row: the series' unit), read by the scalar core when it evaluates the shapes
    in place (an accelerating motion); built-in modes leave those fields empty."""
    md = guideway.modes
    knots, coeffs = _spline(guideway)
    gm = GuidewayModel(
        n_slots=int(n_slots), unit_len=float(guideway.unit_length),
        span=float(guideway.span_length),
        inv_ml=float(1.0 / (guideway.mass_per_length * guideway.span_length)),
        kind=_i(md.kind), lam=_f(md.lam), amp=_f(md.amp), slam=_f(np.sin(md.lam)),
        w2=_f(md.freq_rad**2), nc2=_f(-(2.0 * md.damping_ratio * md.freq_rad)),
        per_slot=False, bounds=np.zeros(0), s_span=np.zeros(0), s_inv_ml=np.zeros(0),
        s_kind=np.zeros((0, 0), dtype=np.int64), s_lam=np.zeros((0, 0)),
        s_amp=np.zeros((0, 0)), s_slam=np.zeros((0, 0)), s_w2=np.zeros((0, 0)),
        s_nc2=np.zeros((0, 0)), s_tn=np.zeros(0, dtype=np.int64), s_tx=np.zeros((0, 0)),
        s_tc=np.zeros((0, 4, 0, 0)))
    if knots.size:  # user modal data (guideway.KIND_TABLE)
        gm = gm._replace(s_tn=_i([knots.size]), s_tx=_f(knots[None]), s_tc=_f(coeffs[None]))
    return gm


def viaduct_guideway_model(guideways, bounds, n_slots: int) -> GuidewayModel:
    """Kernel arrays of a viaduct as built: unit ``u`` (``guideways[u]``, a
    :class:`maglevsim.model.guideway.Guideway`, from ``bounds[u]`` to ``bounds[u + 1]``, m) is held
    in slot ``u % n_slots``; the slots are filled with the first ``n_slots`` units and
    reloaded by :func:`load_slot` as the train moves on. Every unit's modes are padded to the
    most modes of any unit (``lam = amp = w^2 = 0``: a padded coordinate stays exactly 0).
    The scalar fields (``unit_len``, ``span``, ``inv_ml``, ``lam``, ...) are those of the first
    unit and are not read by the scalar core when ``per_slot``.
    """
    nm = max(g.n_modes for g in guideways)
    ns = int(n_slots)
    first = guideway_model(guideways[0], ns)
    z = np.zeros((ns, nm))
    nk = max([len(_spline(g)[0]) for g in guideways] + [1])  # user modal data: knots
    gm = first._replace(
        per_slot=True, bounds=_f(bounds), s_span=np.zeros(ns), s_inv_ml=np.zeros(ns),
        s_kind=np.zeros((ns, nm), dtype=np.int64), s_lam=z.copy(), s_amp=z.copy(),
        s_slam=z.copy(), s_w2=z.copy(), s_nc2=z.copy(), s_tn=np.zeros(ns, dtype=np.int64),
        s_tx=np.zeros((ns, nk)), s_tc=np.zeros((ns, 4, max(nk - 1, 0), nm)))
    for u in range(min(ns, len(guideways))):
        load_slot(gm, u % ns, guideways[u])
    return gm


def load_slot(gm: GuidewayModel, slot: int, guideway) -> None:
    """Write ``guideway``'s modal data into slot ``slot`` of a per-slot ``gm`` (in place)."""
    md = guideway.modes
    n = guideway.n_modes
    for arr in (gm.s_kind, gm.s_lam, gm.s_amp, gm.s_slam, gm.s_w2, gm.s_nc2):
        arr[slot] = 0
    gm.s_span[slot] = float(guideway.span_length)
    gm.s_inv_ml[slot] = float(1.0 / (guideway.mass_per_length * guideway.span_length))
    gm.s_kind[slot, :n] = md.kind
    gm.s_lam[slot, :n] = md.lam
    gm.s_amp[slot, :n] = md.amp
    gm.s_slam[slot, :n] = np.sin(md.lam)
    gm.s_w2[slot, :n] = md.freq_rad**2
    gm.s_nc2[slot, :n] = -(2.0 * md.damping_ratio * md.freq_rad)
    if gm.s_tn.size:  # user modal data (guideway.KIND_TABLE): the slot's spline
        knots, coeffs = _spline(guideway)
        gm.s_tn[slot] = knots.size
        gm.s_tx[slot] = 0.0
        gm.s_tc[slot] = 0.0
        if knots.size:
            gm.s_tx[slot, :knots.size] = knots
            gm.s_tc[slot, :, :knots.size - 1, :n] = coeffs


def _spline(guideway) -> tuple[np.ndarray, np.ndarray]:
    """Knots and coefficients of a unit's tabulated modes (a ``ModalGuideway``), or empty
    arrays for built-in modes."""
    if hasattr(guideway, "spline_coefficients"):
        return guideway.spline_coefficients()
    return np.zeros(0), np.zeros((4, 0, 0))


def no_extensions(n_magnets: int, n_modes: int, **given) -> Extensions:
    """The no-op defaults of extension points 1, 2, 3, 5, with the ``given`` ones instead
    (keywords ``interface``, ``extra``, ``input``, ``probes``)."""
    empty = np.zeros((n_magnets, 0))
    ext = Extensions(
        interface=Interface(INTERFACE_LINEAR, empty), extra=ExtraStates(EXTRA_NONE, 0, empty),
        input=GuidewayInput(INPUT_NONE, 0.0, 1.0, np.zeros(0), np.zeros(0)),
        probes=Probes(0, np.zeros((0, n_modes)), np.zeros((0, n_modes)),
                      np.zeros((0, n_modes))))
    return ext._replace(**given)


def gap_integral(vehicle) -> ExtraStates:
    """Extension point 1, :data:`EXTRA_GAP_INTEGRAL`: one state per magnet, the integral of
    ``(y_p - u) - (y_p - u)_static`` (m s), the static gap taken on a rigid guideway."""
    y0 = vehicle.static_equilibrium()[vehicle.magnet_dof]
    return ExtraStates(EXTRA_GAP_INTEGRAL, 1, _f(y0.reshape(-1, 1)))


def ems_containers(params: np.ndarray) -> tuple[Interface, ExtraStates]:
    """Extension points 2 and 1 of EMS magnets (:data:`INTERFACE_EMS`, :data:`EXTRA_EMS`)
    from their parameter rows ``params`` (nmag, 16): the columns of
    ``maglevsim.solver.ems.EMS_PARAMS`` (built by ``ems.control.ems_params``)."""
    p = _f(params)
    if p.ndim != 2 or p.shape[1] != 16:
        raise ValueError("ems_containers: params must have shape (n_magnets, 16)")
    return Interface(INTERFACE_EMS, p), ExtraStates(EXTRA_EMS, len(EMS_STATES), p)


def explicit_interface(n_magnets: int) -> Interface:
    """Extension point 2, :data:`INTERFACE_EXPLICIT`: the linear primary evaluated as a force
    (the code path of a nonlinear magnet; same physics as the default)."""
    return Interface(INTERFACE_EXPLICIT, np.zeros((n_magnets, 0)))


def build_model(vehicle, guideway, n_slots: int, scheme: Scheme, dt: float, *,
                convective: bool = True, iter_tol: float = 1e-10, max_iter: int = 50,
                extensions: Extensions | None = None,
                vehicle_arrays: VehicleModel | None = None,
                guideway_arrays: GuidewayModel | None = None) -> Model:
    """The :class:`Model` of a run (pure: no state, no caches).

    The shape table and the motion are placeholders: each kernel call sets them with
    ``model._replace(shapes=..., motion=...)``. ``vehicle_arrays`` / ``guideway_arrays``
    reuse containers already built for the same vehicle and guideway (the linear interface).
    """
    nmag = vehicle.n_magnets_total
    nm = guideway.n_modes
    ext = extensions if extensions is not None else no_extensions(nmag, nm)
    if ext.interface.kind != INTERFACE_LINEAR or vehicle_arrays is None:
        vehicle_arrays = vehicle_model(vehicle, ext.interface.kind)
    if guideway_arrays is None:
        guideway_arrays = guideway_model(guideway, n_slots)
    empty = np.zeros((1, nm))
    return Model(
        vehicle=vehicle_arrays, guideway=guideway_arrays,
        shapes=ShapeTable(False, 0, np.zeros(nmag, dtype=np.int64), 1, empty, empty),
        motion=Motion(MOTION_CONSTANT, 0.0, 0.0, 0.0),
        interface=ext.interface, extra=ext.extra, input=ext.input, probes=ext.probes,
        controls=controls(scheme, dt, convective, iter_tol, max_iter))


def controls(scheme: Scheme, dt: float, convective: bool = True, iter_tol: float = 1e-10,
             max_iter: int = 50) -> Controls:
    """The :class:`Controls` of a call with ``scheme`` and step ``dt`` (s)."""
    return Controls(bool(scheme.guideway_sees_vehicle), bool(scheme.partitioned),
                    bool(scheme.iterate), bool(convective), float(dt), float(iter_tol),
                    int(max_iter))


def profile_input(x: np.ndarray, r: np.ndarray,
                  slope: np.ndarray | None = None) -> GuidewayInput:
    """Extension point 3 from a profile ``r`` (m) sampled at equally spaced ``x`` (m).

    The slope r' (-) is ``slope`` where given (e.g. a generated profile's exact
    :attr:`maglevsim.model.roughness.Profile.slope`), else interpolated linearly from central
    differences at the samples (one-sided at the ends), so r and r' are consistent to O(dx^2).
    """
    x = _f(x)
    r = _f(r)
    if slope is not None and _f(slope).shape != r.shape:
        raise ValueError("profile_input: slope must have the shape of r")
    if x.ndim != 1 or x.size < 2 or x.shape != r.shape:
        raise ValueError("profile_input: x and r must be 1-D of equal length >= 2")
    # the spacing from the end points: x[1] - x[0] carries the rounding of x[1] (relative
    # error ~ eps |x0| / dx), which would shift the interpolant in proportion to x - x0
    dx = float((x[-1] - x[0]) / (x.size - 1))
    if not np.allclose(np.diff(x), dx, rtol=1e-9, atol=0.0) or dx <= 0:
        raise ValueError("profile_input: x must be increasing and equally spaced")
    dr = _f(np.gradient(r, dx)) if slope is None else _f(slope)
    return GuidewayInput(INPUT_PROFILE, float(x[0]), dx, r, dr)


def mode_curvatures(guideway, x: np.ndarray) -> np.ndarray:
    """Curvatures ``phi_n''(x)`` (1/m^2) of every mode at local positions ``x`` (m) of a unit.

    Closed form of the second derivative of the shapes of :mod:`maglevsim.model.guideway`:
    ``-(lam/L)^2 sin`` for simply supported spans; for the two-span unit (``s = x / L``
    mirrored about the middle support) ``(lam/L)^2 amp (-sin(lam s) - sin(lam) (a - b) / d)``
    with ``a = exp(lam (s - 1))``, ``b = exp(-lam (s + 1))``, ``d = 1 - exp(-2 lam)``.
    Returns shape (n_modes, len(x)).
    """
    md = guideway.modes
    # guideway.KIND_TABLE: user modal data (maglevsim.model.modal_data)
    if int(np.max(md.kind)) >= 2:
        raise ValueError("mode_curvatures: not yet for user modal data (tabulated shapes)")
    L = guideway.span_length
    x = np.atleast_1d(np.asarray(x, dtype=float))
    out = np.empty((md.lam.size, x.size))
    for n, (kind, la, amp) in enumerate(zip(md.kind, md.lam, md.amp, strict=True)):
        if kind == 0:
            out[n] = -amp * (la / L) ** 2 * np.sin(la * x / L)
        else:
            s = np.where(x > L, 2.0 * L - x, x) / L
            a = np.exp(la * (s - 1.0))
            b = np.exp(-la * (s + 1.0))
            den = 1.0 - math.exp(-2.0 * la)
            out[n] = amp * (la / L) ** 2 * (-np.sin(la * s) - math.sin(la) * (a - b) / den)
    return out


def probes_at(guideway, xi) -> Probes:
    """Extension point 5: probes at ``xi = x / L`` (span lengths) of every unit."""
    xi = np.atleast_1d(np.asarray(xi, dtype=float))
    if xi.size and (xi.min() < 0 or xi.max() > guideway.unit_length / guideway.span_length):
        top = guideway.unit_length / guideway.span_length
        raise ValueError(f"probes_at: xi must lie in [0, {top:g}]")
    x = xi * guideway.span_length
    phi, dphi = guideway.shapes(x)
    return Probes(int(xi.size), _f(np.asarray(phi).T.reshape(xi.size, -1)),
                  _f(np.asarray(dphi).T.reshape(xi.size, -1)),
                  _f(mode_curvatures(guideway, x).T))


def new_state(y, yd, q, qd, e=None) -> State:
    """A :class:`State` over the given arrays (used in place: pass C-contiguous float64)."""
    return State(y, yd, q, qd, np.zeros(0) if e is None else e)


def new_history(n: int, n_vehicle: int, n_slots: int, n_modes: int, n_magnets: int,
                n_extra: int = 0, n_probes: int = 0) -> History:
    """Empty histories for ``n`` steps."""
    return History(
        y=np.empty((n, n_vehicle)), yd=np.empty((n, n_vehicle)), ydd=np.empty((n, n_vehicle)),
        q=np.empty((n, n_slots, n_modes)), qd=np.empty((n, n_slots, n_modes)),
        force=np.empty((n, n_magnets)), u=np.empty((n, n_magnets)),
        passes=np.empty(n, dtype=np.int64), e=np.empty((n, n_extra)),
        probe=np.empty((n, n_slots, n_probes, 3)))

