"""Choice of the fixed RK4 step: accuracy criteria, alignment with the magnets, stability.

The step is chosen so that a whole number of steps crosses one unit (the front magnet reaches
each unit boundary at a step boundary) and, where the magnet spacing allows it with a modest
number of steps, every magnet reaches every support at a step boundary (no kink of the
guideway slope inside a step, so RK4 keeps its order).

RK4's stability limit is computed from the eigenvalues of the frozen coupled system (the
magnets held at their positions, :meth:`System.frozen_matrix`) at :data:`SCAN_POSITIONS`
positions of the train along one unit. This set-up is kept cheap:

* the frozen matrices of all positions are built at once (:func:`frozen_matrices`, entry for
  entry the same floating-point operations as :meth:`System.frozen_matrix`) and their
  eigenvalues come from one batched :func:`numpy.linalg.eigvals` call;
* the small dense eigenvalue solves run on **one** BLAS thread (:func:`blas_single_thread`):
  on a busy 2-core machine the default multi-threaded BLAS is 5-10x slower for these sizes,
  and sweep workers would oversubscribe the cores;
* the per-eigenvalue scan and bisection of :func:`rk4_stability_limit` is skipped for an
  eigenvalue that provably cannot set the minimum: RK4 is stable on the closed left half-disk
  of radius :data:`RK4_HALF_DISK_RADIUS`, so an eigenvalue with ``Re lambda <= 0`` has a
  limit of at least ``RK4_HALF_DISK_RADIUS / |lambda|``; once a limit below that is known the
  eigenvalue is skipped. The result is the same number, bit for bit, as scanning every
  eigenvalue (a test compares with that plain reference).

Positions equivalent by the mirror symmetry of a span are *not* skipped: the convective term
``v dphi/dx`` changes sign under the mirror, so their eigenvalues differ.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from ..errors import ParameterError
from .system import System

#: steps per period of the highest retained guideway mode
STEPS_PER_MODE_PERIOD = 20
#: largest |lambda| dt allowed for the fastest vehicle eigenvalue (accuracy, not stability)
VEHICLE_LAMBDA_DT = 0.3
#: fewest steps per unit crossing
MIN_STEPS_PER_UNIT = 200
#: the automatic step is at most this fraction of RK4's stability limit
STABILITY_SAFETY = 0.5
#: train positions along one unit at which the frozen system's eigenvalues are taken (the
#: midpoints of as many equal parts of the unit, the whole train on the flexible guideway)
SCAN_POSITIONS = 4
#: the scan for the first unstable step of one eigenvalue covers ``h |lambda|`` in
#: ``(0, SCAN_RANGE]`` ...
SCAN_RANGE = 3.2
#: ... at this many equally spaced points
SCAN_POINTS = 320
#: bisection steps after the scan (the bracket shrinks by 2**-50: to round-off)
BISECTION_STEPS = 50
#: ``|R(lambda h)| > 1 + AMPLIFICATION_TOL`` counts as unstable (round-off margin)
AMPLIFICATION_TOL = 1e-12
#: RK4 is stable, ``|R(z)| <= 1``, on the closed left half-disk ``|z| <= 2.6, Re z <= 0``.
#: Proof: R is a polynomial, so by the maximum modulus principle the maximum of |R| over the
#: half-disk is reached on its boundary; on the imaginary segment
#: ``|R(iy)|^2 = 1 - y^6/72 + y^8/576 <= 1`` for ``y^2 <= 8``, and on the arc ``|z| = 2.6``
#: the maximum is 0.9813 (a dense scan in a test, with a Lipschitz margin). The true boundary
#: comes closest to the origin, at 2.6156, near ``arg z = 0.68 pi``.
RK4_HALF_DISK_RADIUS = 2.6
#: smallest limit of the magnet alignment's denominator, and its multiple of the steps needed
ALIGNMENT_LIMIT_MIN = 64
ALIGNMENT_LIMIT_FACTOR = 4
#: round-off allowance when counting steps and checking that a spacing ratio is rational
STEP_COUNT_TOL = 1e-9


@dataclass(frozen=True)
class StepChoice:
    """The step used and why.

    Attributes
    ----------
    dt : float
        Step, s (``unit crossing time / steps_per_unit``).
    steps_per_unit : int
    criterion : str
        Which criterion governed (``"highest guideway mode"``, ``"vehicle suspension"``,
        ``"unit crossing"``, ``"stability"`` or ``"user"``).
    aligned : bool
        Every magnet reaches the supports at step boundaries.
    stability_limit : float
        Largest stable dt for the frozen coupled system, s.
    growth_rate : float
        Largest real part of the frozen system's eigenvalues, 1/s (> 0: the frozen system
        grows, e.g. above a critical speed; the run's cost budget names it).
    """

    dt: float
    steps_per_unit: int
    criterion: str
    aligned: bool
    stability_limit: float
    growth_rate: float = 0.0


_CONTROLLER: tuple | None = None  # (len(sys.modules) when made, the controller)


def blas_single_thread():
    """Context manager: the BLAS libraries loaded in this process use one thread inside.

    The set-up's dense eigenvalue solves are small (tens to a few hundred rows), where
    threaded BLAS only costs: with another busy process on a 2-core machine it slows them
    5-10x. The :class:`threadpoolctl.ThreadpoolController` (it inspects the loaded libraries)
    is reused while no module has been imported since it was made: an import may load another
    BLAS (scipy's own), which an older controller would leave threaded.

    Examples
    --------
    >>> import numpy as np
    >>> with blas_single_thread():
    ...     lam = np.linalg.eigvals(np.diag([1.0, 2.0]))
    >>> sorted(lam.tolist())
    [1.0, 2.0]
    """
    global _CONTROLLER
    if _CONTROLLER is None or _CONTROLLER[0] != len(sys.modules):
        from threadpoolctl import ThreadpoolController

        _CONTROLLER = (len(sys.modules), ThreadpoolController())
    return _CONTROLLER[1].limit(limits=1, user_api="blas")


def rk4_amplification(z: np.ndarray) -> np.ndarray:
    """RK4 amplification factor ``R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24``.

    Examples
    --------
    >>> round(float(rk4_amplification(np.array(-1.0))), 12)
    0.375
    """
    return 1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24


def _limit_one(lam: complex) -> float:
    """Largest h with ``|R(lambda h)| <= 1`` on ``[0, h]`` for one eigenvalue, s.

    A scan of ``h |lambda|`` over ``(0, SCAN_RANGE]``, then bisection of the first unstable
    interval; ``inf`` when the scan finds no unstable step.
    """
    a = abs(lam)
    # |R| <= 1 on [0, h] up to the first crossing; scan coarsely then bisect
    hs = np.linspace(0, SCAN_RANGE / a, SCAN_POINTS + 1)[1:]
    bad = np.abs(rk4_amplification(lam * hs)) > 1 + AMPLIFICATION_TOL
    if not bad.any():
        return math.inf
    k = int(np.argmax(bad))
    lo = hs[k - 1] if k > 0 else 0.0
    hi = hs[k]
    for _ in range(BISECTION_STEPS):
        mid = 0.5 * (lo + hi)
        if abs(rk4_amplification(lam * mid)) > 1 + AMPLIFICATION_TOL:
            hi = mid
        else:
            lo = mid
    return lo


def rk4_stability_limit(eigs: np.ndarray) -> float:
    """Largest h with ``|R(lambda h)| <= 1`` for every eigenvalue (s), by a scan and bisection.

    Purely imaginary eigenvalues give ``2 sqrt(2) / |lambda|``; real negative ones
    ``2.7853 / |lambda|``. Eigenvalues are taken fastest first; one with ``Re lambda <= 0`` is
    skipped when ``RK4_HALF_DISK_RADIUS / |lambda|`` (a lower bound of its own limit) is not
    below the limit found so far, and repeated eigenvalues are taken once, so the answer is
    that of scanning each eigenvalue, at a fraction of the cost.

    Parameters
    ----------
    eigs : array_like of complex
        Eigenvalues, rad/s (zeros are ignored).

    Returns
    -------
    float
        The limit, s; ``inf`` if no eigenvalue restricts the step.

    Examples
    --------
    >>> round(float(rk4_stability_limit(np.array([-1.0, 10j, -10j]))), 6)
    0.282843
    """
    eigs = np.asarray(eigs)
    eigs = eigs[np.abs(eigs) > 0]
    if eigs.size == 0:
        return math.inf
    eigs = np.unique(eigs)  # the same eigenvalue gives the same limit
    eigs = eigs[np.argsort(-np.abs(eigs), kind="stable")]
    lim = math.inf
    for lam in eigs:
        if lam.real <= 0 and RK4_HALF_DISK_RADIUS / abs(lam) >= lim:
            continue  # its limit is >= RK4_HALF_DISK_RADIUS / |lambda| >= lim
        lim = min(lim, _limit_one(lam))
    return lim


def scan_positions(system: System, n_positions: int = SCAN_POSITIONS) -> np.ndarray:
    """Front-magnet positions (m) of the stability scan: the whole train on the flexible
    guideway, at the midpoints of ``n_positions`` equal parts of one unit."""
    Lu = system.guideway.unit_length
    D = system.vehicle.length_loaded
    return np.array([D + f * Lu for f in np.arange(n_positions) / n_positions
                     + 0.5 / n_positions])


def frozen_matrices(system: System, x_front: np.ndarray, speed: float, convective: bool = True,
                    coupled: bool = True) -> np.ndarray:
    """:meth:`System.frozen_matrix` at several front positions at once, stacked.

    Entry for entry the same floating-point operations in the same order as
    :meth:`System.frozen_matrix` (the magnets' contributions are added magnet by magnet), so
    each slice equals that method's matrix bit for bit; the mode shapes of every magnet at
    every position come from one :meth:`Guideway.shapes` call.

    Parameters
    ----------
    system : System
    x_front : array_like, (P,)
        Front-magnet positions on the series of units, m.
    speed : float
        m/s.
    convective, coupled : bool
        As for :meth:`System.frozen_matrix`.

    Returns
    -------
    ndarray, (P, 2 n, 2 n)
        With ``n = n_vehicle + n_slots n_modes``.
    """
    gw = system.guideway
    xf = np.atleast_1d(np.asarray(x_front, dtype=float))
    P = xf.size
    nv, nm, ns = system.n_vehicle, system.n_modes, system.n_slots
    n = nv + ns * nm
    Kf = np.zeros((P, n, n))
    Cf = np.zeros((P, n, n))
    Mi = np.zeros(n)
    Kf[:, :nv, :nv] = system.K
    Cf[:, :nv, :nv] = system.C
    Mi[:nv] = 1.0 / np.diag(system.M)
    Mi[nv:] = system.inv_ml
    gd = np.arange(nv, n)
    Kf[:, gd, gd] = np.tile(system.w2 / system.inv_ml, ns)
    Cf[:, gd, gd] = np.tile(system.c2 / system.inv_ml, ns)
    v_conv = speed if convective else 0.0
    Lu = gw.unit_length
    x = xf[:, None] - system.offs[None, :]  # (P, n_magnets)
    on = x >= 0
    unit = np.floor(x[on] / Lu)
    phi_all, dphi_all = gw.shapes(x[on] - unit * Lu)  # (n_modes, count)
    slot_all = unit.astype(np.int64) % ns
    # index of each (position, magnet) pair among the magnets on the guideway
    col = np.full(x.shape, -1, dtype=np.int64)
    col[on] = np.arange(int(on.sum()))
    modes = np.arange(nm)
    for m in range(system.offs.size):
        pp = np.flatnonzero(on[:, m])
        if pp.size == 0:
            continue
        c = col[pp, m]
        phi, dphi = phi_all[:, c].T, dphi_all[:, c].T  # (k, n_modes)
        g = nv + slot_all[c][:, None] * nm + modes[None, :]  # (k, n_modes)
        p = system.mag_dof[m]
        kp, cp = system.kp[m], system.cp[m]
        rows = pp[:, None]
        Kf[rows, p, g] += -kp * phi - cp * v_conv * dphi
        Cf[rows, p, g] += -cp * phi
        if coupled:
            Kf[rows, g, p] += -kp * phi
            Cf[rows, g, p] += -cp * phi
            pp3, gi, gj = pp[:, None, None], g[:, :, None], g[:, None, :]
            outer_pp = phi[:, :, None] * phi[:, None, :]
            outer_pd = phi[:, :, None] * dphi[:, None, :]
            Kf[pp3, gi, gj] += kp * outer_pp + cp * v_conv * outer_pd
            Cf[pp3, gi, gj] += cp * outer_pp
    A = np.zeros((P, 2 * n, 2 * n))
    A[:, :n, n:] = np.eye(n)
    A[:, n:, :n] = -Mi[:, None] * Kf
    A[:, n:, n:] = -Mi[:, None] * Cf
    return A


def frozen_eigenvalues(system: System, speed: float, convective: bool, coupled: bool,
                       n_positions: int = SCAN_POSITIONS) -> np.ndarray:
    """Eigenvalues of the frozen coupled system at a few vehicle positions along a unit.

    Returns
    -------
    ndarray of complex, (n_positions * 2 n,)
        Position after position, as :func:`numpy.linalg.eigvals` of each
        :meth:`System.frozen_matrix` (one batched solve on one BLAS thread).
    """
    A = frozen_matrices(system, scan_positions(system, n_positions), speed, convective, coupled)
    with blas_single_thread():
        return np.linalg.eigvals(A).ravel()


def _alignment_quantum(offsets: np.ndarray, unit_length: float, limit: int) -> int | None:
    """Smallest q with ``q d / L_u`` integral for every magnet offset d, if q <= limit."""
    q = 1
    for d in offsets:
        r = Fraction(float(d) / unit_length).limit_denominator(limit)
        if abs(float(r) - d / unit_length) > STEP_COUNT_TOL * max(1.0, d / unit_length):
            return None
        q = q * r.denominator // math.gcd(q, r.denominator)
        if q > limit:
            return None
    return q


def choose_step(system: System, speed: float, *, dt: float | None = None,
                convective: bool = True, coupled: bool = True,
                align: bool = True) -> StepChoice:
    """Pick the RK4 step for ``system`` at ``speed`` (m/s), or check a user ``dt``.

    The automatic step is the smallest of: a period of the highest guideway mode over
    :data:`STEPS_PER_MODE_PERIOD`, :data:`VEHICLE_LAMBDA_DT` over the fastest vehicle
    eigenvalue, the unit crossing time over :data:`MIN_STEPS_PER_UNIT` and
    :data:`STABILITY_SAFETY` times RK4's stability limit; it is then shortened to a whole
    number of steps per unit, aligned with the magnet spacing where that is cheap.

    Parameters
    ----------
    system : System
    speed : float
        m/s.
    dt : float, optional
        A user step, s: checked against the stability limit, then rounded to whole steps per
        unit the same way.
    convective, coupled : bool
        As for :meth:`System.frozen_matrix`.
    align : bool
        Align the steps with the magnet spacing where that is cheap (default): what the
        series of identical units needs for its half-step shape table. A single passage over a
        viaduct evaluates the shapes in place and ends a step on every support crossing, so
        it gains nothing from it and passes ``False`` (the step count per unit is then the
        smallest whole number within ``dt``: alignment can cost up to ``2 n + q`` steps).

    Returns
    -------
    StepChoice

    Raises
    ------
    ParameterError
        If ``dt`` is beyond RK4's stability limit for this case.
    """
    gw = system.guideway
    t_unit = gw.unit_length / speed
    eigs = frozen_eigenvalues(system, speed, convective, coupled)
    limit = rk4_stability_limit(eigs)
    w_max = float(gw.modes.freq_rad.max())
    with blas_single_thread():
        veh_eigs = system.vehicle.eigenvalues()
    lam_veh = float(np.abs(veh_eigs).max())
    if dt is None:
        cands = {
            "highest guideway mode": 2 * math.pi / w_max / STEPS_PER_MODE_PERIOD,
            "vehicle suspension": VEHICLE_LAMBDA_DT / lam_veh,
            "unit crossing": t_unit / MIN_STEPS_PER_UNIT,
            "stability": STABILITY_SAFETY * limit,
        }
        criterion = min(cands, key=cands.__getitem__)
        dt_max = cands[criterion]
    else:
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
            raise ParameterError("dt", dt, "a finite step > 0 s")
        if dt > limit:
            raise ParameterError(
                "dt", dt,
                f"a step <= {limit:.4g} s (RK4's stability limit for this case: fastest "
                f"eigenvalue |lambda| = {np.abs(eigs).max():.4g} rad/s)")
        criterion = "user"
        dt_max = float(dt)
    n_min = max(1, math.ceil(t_unit / dt_max - STEP_COUNT_TOL))
    q = _alignment_quantum(system.offs, gw.unit_length,
                           limit=max(ALIGNMENT_LIMIT_MIN, ALIGNMENT_LIMIT_FACTOR * n_min)
                           ) if align else None
    aligned = q is not None
    n = n_min if q is None else q * math.ceil(n_min / q)
    if q is not None and n > 2 * n_min + q:
        n, aligned = n_min, False
    return StepChoice(dt=t_unit / n, steps_per_unit=n, criterion=criterion, aligned=aligned,
                      stability_limit=limit, growth_rate=float(np.real(eigs).max(initial=0.0)))
