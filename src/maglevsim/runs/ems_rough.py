"""An EMS train at speed over a rough guideway (``case.irregularity``): the run and its
statistics.

:func:`rough_transit` runs the EMS kernel (:func:`maglevsim.runs.ems.transit`'s driver) over
the run length of the irregularity (:func:`maglevsim.model.irregularity.run_length`: whole units,
the settling length left out of the statistics), the profile under every magnet through
extension point 3 (:func:`maglevsim.model.irregularity.profile_of`, the same profile a passive
rough run sees: the gap includes ``r(x)``, the gap rate ``v r'(x)``), on the flexible guideway
or, with ``rigid_guideway = true``, a rigid one (the modal loads off: ``u = r(x)``). The
static equilibrium it starts from makes every gap ``delta0`` with the profile under it.

Statistics after the settling length (:data:`STATISTICS`): per magnet the least gap margin
(``min(gap - gap_min, gap_max - gap)``), the least gap, the r.m.s. current and the r.m.s. of
its fluctuation; per car the ride statistics of :func:`maglevsim.runs.rough.ride_statistics`
(r.m.s. and max car-body acceleration, ISO 2631-1 a_w and band, Sperling Wz, EN 12299 N_MV
and band), computed by that function. A run ended by an event (contact, loss of levitation,
a limit) has its status and no statistics.

numpy (scipy through comfort); no plotting, config or xarray.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import ParameterError
from ..model.case import Case
from .ems_result import EmsResult

__all__ = ["rough_transit", "EmsRoughResult", "STATISTICS"]

#: the magnets' statistics after settling: name -> (units, long name); the cars' are those
#: of :data:`maglevsim.runs.rough.STATISTICS`
STATISTICS: dict[str, tuple[str, str]] = {
    "min_gap_margin": ("m", "least of gap - gap_min and gap_max - gap"),
    "min_gap": ("m", "least gap"),
    "current_rms": ("A", "r.m.s. current"),
    "current_fluctuation_rms": ("A", "r.m.s. of the current about its mean"),
}


@dataclass(eq=False)
class EmsRoughResult:
    """An EMS run over a rough guideway: the run's :class:`EmsResult` and its statistics.

    Attributes
    ----------
    result : EmsResult
        Histories (with ``acceleration``), status, events.
    settle : float
        Travel left out of the statistics, m.
    units : int
        Guideway units the front magnet crossed.
    profile_x, profile_r : ndarray
        The profile (m), x from the rear magnet's start.
    spectrum : str
        What made the profile (a spectrum's name, "harmonic", "given", or "" for a measured one).
    statistics : dict
        :data:`STATISTICS` per magnet and :data:`maglevsim.runs.rough.STATISTICS` per car (arrays;
        the bands tuples of str); empty when the run ended by an event.
    """

    result: EmsResult
    settle: float
    units: int
    profile_x: np.ndarray
    profile_r: np.ndarray
    spectrum: str
    statistics: dict[str, Any] = field(default_factory=dict)

    def summary(self) -> dict:
        """The run's :meth:`EmsResult.summary` with ``rough``: the settling length, the units,
        the profile's source and the statistics (lists; ``{}`` after an event)."""
        stats = {k: (list(v) if isinstance(v, tuple) else np.asarray(v).tolist())
                 for k, v in self.statistics.items()}
        return {**self.result.summary(),
                "rough": {"settle": float(self.settle), "units": int(self.units),
                          "spectrum": self.spectrum,
                          "rigid_guideway": bool(self.result.case.irregularity.rigid_guideway),  # type: ignore[union-attr]
                          "statistics": stats}}


def rough_transit(case: Case, speed: float | None = None, *, speed_ratio: float | None = None,
                  dt: float | None = None, gap_error: float = 0.0,
                  stop_at_limits: bool = True,
                  profile: tuple[np.ndarray, np.ndarray] | None = None) -> EmsRoughResult:
    """Run the EMS ``case`` over its irregularity at one speed (module docstring).

    Parameters
    ----------
    case : Case
        With ``case.ems`` and ``case.irregularity`` (one sample: ``samples = 1``).
    speed, speed_ratio : float, optional
        m/s or v / v_c (exactly one).
    dt : float, optional
        Step, s (default :func:`maglevsim.solver.ems.default_step`; shortened to a whole
        number of steps per unit).
    gap_error : float
        Initial gap error of every magnet, m.
    stop_at_limits : bool
        As :func:`maglevsim.runs.ems.transit`.
    profile : (ndarray, ndarray), optional
        ``(x, r)`` (m), equally spaced, instead of the irregularity's source; must cover the
        run, ``[-D, K L_u]`` (D: front-to-rear magnet distance). Its slope: central
        differences (the kernel's).

    Returns
    -------
    EmsRoughResult

    Raises
    ------
    ParameterError
        No EMS magnets or no irregularity, Monte Carlo samples, bad input, a run over budget.
    """
    from ..model import irregularity as irm
    from ..solver.model import profile_input
    from ..stability.periodic import not_computed
    from .ems import _check, _drive, _flag, _step
    from .rough import rigid_case
    from .steady import resolve_speed

    case = _check(case)
    irr = case.irregularity
    if not isinstance(irr, irm.Irregularity):
        raise ParameterError("irregularity", None, "an [irregularity] table for a rough EMS "
                             "run (maglevsim.runs.ems.transit runs the smooth guideway)")
    if irr.samples != 1:
        raise ParameterError("samples", irr.samples, "1 for an EMS case (Monte Carlo samples "
                             "of EMS runs: not yet; run the samples one by one with sample =)")
    v = resolve_speed(case, speed, speed_ratio)
    run_case = rigid_case(case) if irr.rigid_guideway else case
    veh, gw = run_case.vehicle, run_case.guideway
    K, settle = irm.run_length(irr, veh, gw, v)
    step0 = _step(run_case, dt)
    lu = gw.unit_length
    per_unit = max(1, math.ceil(lu / (v * step0)))
    step = lu / (v * per_unit)
    every = irm.record_every(irr, step, run_case.solver.record_every)
    x_start, x_end = -float(veh.length_loaded), K * lu
    if profile is None:
        px, pr, slope, info = irm.profile_of(irr, veh, v, x_start, x_end)
        spectrum = str(info["spectrum"])
    else:
        px, pr = (np.ascontiguousarray(a, dtype=float) for a in profile)
        slope = None
        spectrum = "given"
        if px.ndim != 1 or px.size < 2 or px[0] > x_start or px[-1] < x_end:
            raise ParameterError("profile", f"x in [{px.min():g}, {px.max():g}] m",
                                 f"a profile covering the run, [{x_start:g}, {x_end:g}] m")
    try:
        gin = profile_input(px, pr)
    except ValueError as exc:
        raise ParameterError("profile", "unequally spaced x", "a profile sampled at equal "
                             f"steps ({exc})") from None
    if slope is not None:  # the profile's own (exact) slope, as the passive rough run
        gin = gin._replace(dr=np.ascontiguousarray(slope, dtype=float))
    res = _drive(run_case, 0.0, v, K * per_unit, step, gap_error, gin, every, per_unit,
                 release=True, stop_at_limits=_flag("stop_at_limits", stop_at_limits),
                 rigid=bool(irr.rigid_guideway))
    res.stability = not_computed("a rough guideway has no periodic steady state")
    out = EmsRoughResult(result=res, settle=float(settle), units=int(K), profile_x=px,
                         profile_r=pr, spectrum=spectrum)
    if res.status == "ok":
        out.statistics = _statistics(res, settle / v)
    return out


def _statistics(res: EmsResult, settle_time: float) -> dict[str, Any]:
    """:data:`STATISTICS` per magnet and the cars' ride statistics, after ``settle_time``."""
    from .rough import ride_statistics

    keep = res.time >= settle_time - 1e-12 * max(1.0, settle_time)
    mag = res.case.ems.magnet  # type: ignore[union-attr]
    gap = res.gap[:, keep]
    cur = res.current[:, keep]
    out: dict[str, Any] = {
        "min_gap_margin": np.minimum(gap - mag.gap_min, mag.gap_max - gap).min(axis=1),
        "min_gap": gap.min(axis=1),
        "current_rms": np.sqrt(np.mean(cur**2, axis=1)),
        "current_fluctuation_rms": np.std(cur, axis=1),
    }
    out.update(ride_statistics(res.time, res.car_acceleration, settle_time))
    return out
