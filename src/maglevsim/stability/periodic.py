"""The stability of a periodic steady state, reported with the result that reached it.

A steady-state run (:func:`maglevsim.simulate`) and an EMS transit at speed
(:func:`maglevsim.runs.ems.transit`) can carry the spectral radius ``rho`` of the unit-to-unit
map at their speed (:func:`maglevsim.stability.monodromy.monodromy`: the monodromy over one unit
period, Floquet). The number is that function's, unchanged; this module decides whether to
compute it (its cost), which method (difference columns up to
:data:`COLUMNS_UP_TO` states, ARPACK above, as the studies do) and
states the verdict:

* ``"stable"`` when ``rho < 1 - MARGINAL_TOL``, ``"unstable"`` when ``rho > 1 + MARGINAL_TOL``
  (or ``rho = inf``: a unit period ran away), ``"marginal"`` in between: a perturbation
  neither grows nor decays by more than :data:`MARGINAL_TOL` per unit period, which is
  within the resolution of the computed ``rho`` (the two methods' values of the same map
  differ by up to ~1e-7 on the presets, ``tests/test_steady_stability.py``; the test pins
  that they agree to ``MARGINAL_TOL / 10``);
* the rate ``ln(rho) / T_u`` (1/s, ``T_u = L_u / v``): negative, perturbations decay.

**Cost** (unit periods integrated, ``n`` the entry state's size,
:attr:`~maglevsim.stability.monodromy.UnitMap.size`): columns ``2 n + 3`` for the passive
(affine) map (one Jacobian, then one or two Newton steps of one period each),
``(k + 1)(2 n + 1)`` for an EMS map with ``k = 3`` Newton steps (measured: 3 from the static
start on the EMS presets); ARPACK the fixed-point iterations (about the
run's own units) plus ``4 (2 m + 1)`` with ``m = 6`` multipliers (measured: 57 unit periods for
the 2 x 8 default case, whose run took 14 units). ``mode="auto"`` computes only when this
estimate is at most :data:`AUTO_MAX_UNIT_PERIODS`; otherwise the result says ``"not
computed"`` and why.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from .floquet import MARGINAL_TOL, verdict_of

__all__ = ["PeriodicStability", "MARGINAL_TOL", "COLUMNS_UP_TO", "AUTO_MAX_UNIT_PERIODS", "MODES",
           "verdict_of", "estimate_unit_periods", "not_computed", "periodic_stability",
           "check_mode"]

#: entry states up to this size get the monodromy by difference columns, larger ones by
#: ARPACK (:data:`maglevsim.stability_map.COLUMNS_UP_TO` is this number: the studies choose
#: the same way)
COLUMNS_UP_TO = 64


#: ``mode="auto"`` computes the stability when the estimated cost is at most this many unit
#: periods (a judgement: the 2 x 8 default case's 195 by columns, ~0.3 s, is about the most
#: one would add to a single run without asking)
AUTO_MAX_UNIT_PERIODS = 200

#: the ``stability`` argument of :func:`maglevsim.simulate` and ``transit``
MODES = (False, True, "auto")

#: Newton steps to the fixed point of an EMS (non-affine) map in the cost estimate
_NEWTON_STEPS = 3
#: multipliers ARPACK computes (``monodromy(n_eigenvalues=)``'s default)
_ARPACK_K = 6


@dataclass(frozen=True, eq=False)
class PeriodicStability:
    """The stability of the periodic steady state at the run's speed.

    Attributes
    ----------
    verdict : {"stable", "unstable", "marginal", "not computed"}
        :func:`verdict_of` the spectral radius (module docstring).
    spectral_radius : float
        ``rho = max |mu|`` of the unit-to-unit map (1; ``inf``: a unit period ran away;
        NaN when not computed).
    rate : float
        ``ln(rho) / T_u``, 1/s (NaN when not computed).
    method : {"columns", "arnoldi", ""}
        How the monodromy was obtained ("" when not computed).
    state_size : int
        Entry-state size ``n`` of the map.
    unit_periods : int
        Unit periods integrated for it (0 when not computed).
    estimated_unit_periods : int
        The cost estimate that decided ``mode="auto"`` (module docstring).
    fixed_point_found : bool
        The map's fixed point (the periodic steady state) was found to the tolerance.
    reason : str
        Why it was not computed ("" when it was).
    """

    verdict: str
    spectral_radius: float = math.nan
    rate: float = math.nan
    method: str = ""
    state_size: int = 0
    unit_periods: int = 0
    estimated_unit_periods: int = 0
    fixed_point_found: bool = False
    reason: str = ""

    @property
    def computed(self) -> bool:
        """Whether the spectral radius was computed."""
        return self.verdict != "not computed"

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, PeriodicStability):
            return NotImplemented

        def same(a, b) -> bool:
            if isinstance(a, float) and isinstance(b, float) and math.isnan(a):
                return math.isnan(b)
            return bool(a == b)

        return all(same(getattr(self, f.name), getattr(other, f.name)) for f in fields(self))

    __hash__ = None  # type: ignore[assignment]

    def summary(self) -> dict:
        """JSON-able: the fields, NaN and inf as ``None`` (JSON ``null``: strict JSON has
        neither; the verdict says which: "not computed" or "unstable")."""
        out: dict = {}
        for f in fields(self):
            v = getattr(self, f.name)
            out[f.name] = None if isinstance(v, float) and not math.isfinite(v) else v
        return out

    def text(self) -> str:
        """One line: ``spectral radius 0.9425 (stable; rate -1.2 1/s; columns, 51 unit
        periods)`` or ``not computed: <reason>``."""
        if not self.computed:
            return f"not computed: {self.reason}"
        if math.isinf(self.spectral_radius):
            return ("spectral radius of the unit-to-unit map inf (unstable: a unit period ran "
                    f"away from the equilibrium's entry state; {self.method})")
        fp = "" if self.fixed_point_found else "; fixed point not found to tolerance"
        return (f"spectral radius of the unit-to-unit map {self.spectral_radius:.6g} "
                f"({self.verdict}; rate {self.rate:.4g} 1/s; {self.method}, "
                f"{self.unit_periods} unit periods{fp})")


def check_mode(value: object, name: str = "stability") -> bool | str:
    """``value`` if it is one of :data:`MODES`, else a :class:`ParameterError`."""
    from ..errors import ParameterError

    if value is True or value is False or value == "auto":
        return value  # type: ignore[return-value]
    raise ParameterError(name, value, "True (compute the spectral radius of the unit-to-unit "
                         "map), False (do not) or 'auto' (compute it unless its estimated "
                         f"cost exceeds {AUTO_MAX_UNIT_PERIODS} unit periods)")


def estimate_unit_periods(size: int, affine: bool, units_run: int) -> tuple[str, int]:
    """The method and the estimated unit periods of the monodromy (module docstring)."""
    if size <= COLUMNS_UP_TO:
        return "columns", (2 * size + 3 if affine else (_NEWTON_STEPS + 1) * (2 * size + 1))
    return "arnoldi", int(units_run) + 4 * (2 * _ARPACK_K + 1)


def not_computed(reason: str, **known) -> PeriodicStability:
    """A :class:`PeriodicStability` saying why it was not computed."""
    return PeriodicStability(verdict="not computed", reason=reason, **known)


def periodic_stability(case, speed: float, coupling: str = "coupled", *, mode: bool | str,
                       dt: float | None = None, units_run: int = 0) -> PeriodicStability:
    """The stability of ``case``'s periodic steady state at ``speed`` (m/s), or why not.

    Parameters
    ----------
    case : Case
        Passive, or with ``case.ems`` (the EMS kernel's map).
    speed : float
        m/s.
    coupling : str
    mode : {True, False, "auto"}
        :data:`MODES`; False gives "not computed: not requested".
    dt : float, optional
        The step argument the run was given (s); the map chooses its step from it exactly as
        the run did.
    units_run : int
        Units the run took (the ARPACK cost estimate).

    Returns
    -------
    PeriodicStability
        Its ``spectral_radius`` and ``rate`` are :func:`~maglevsim.stability.monodromy.monodromy`'s
        with the method chosen here.
    """
    from .monodromy import UnitMap, monodromy

    mode = check_mode(mode)
    if mode is False:
        return not_computed("not requested (stability=False)")
    G = UnitMap(case, speed, coupling, dt=dt)
    method, est = estimate_unit_periods(G.size, G.affine, units_run)
    if mode == "auto" and est > AUTO_MAX_UNIT_PERIODS:
        return not_computed(f"its estimated cost, {est} unit periods ({method}, entry state "
                            f"of {G.size}), exceeds the bound of {AUTO_MAX_UNIT_PERIODS} "
                            "for stability='auto' (stability=True computes it)",
                            state_size=G.size, estimated_unit_periods=est, method="")
    m = monodromy(case, speed, coupling, method=method, dt=dt)
    rho = float(m.spectral_radius)
    return PeriodicStability(verdict=verdict_of(rho), spectral_radius=rho,
                             rate=float(m.rate), method=method, state_size=G.size,
                             unit_periods=int(m.applications), estimated_unit_periods=est,
                             fixed_point_found=bool(m.converged))
