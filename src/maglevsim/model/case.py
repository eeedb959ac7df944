"""A case: one vehicle, one guideway and the numerical settings, as plain frozen data."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace

from ..errors import check_instance, check_keywords
from . import params
from .ems import EmsSuspension
from .guideway import Guideway
from .irregularity import Irregularity
from .params import START_MODES
from .vehicle import Vehicle

__all__ = ["Case", "SolverSettings", "START_MODES"]


@dataclass(frozen=True)
class SolverSettings:
    """Numerical settings of a run.

    Parameters
    ----------
    dt : float, optional
        Fixed RK4 step, s; default chosen automatically (:func:`maglevsim.solver.choose_step`).
        A given step is shortened so that a whole number of steps crosses a unit.
    convective : bool
        Include the convective term ``v dw/dx`` in the primary damper's relative velocity.
    start : {"equilibrium", "rest"}
        Static equilibrium on a rigid approach (default) or zero initial conditions.
    steady_tol : float
        Tolerance of the steady-state test (relative change of the unit's peak deflection, and
        change of the vehicle's entry state measured in units of y_m of one car's weight, so
        that it does not loosen with the number of cars).
    max_units : int
        Cap on the number of units crossed.
    accelerate : bool
        Extrapolate the unit-to-unit sequence of entry states to its fixed point (the map is
        affine for the linear model) instead of waiting for slow vehicle transients to decay.
    iter_tol : float
        Tolerance on the interface forces of the ``iterated`` scheme, relative to the static load.
    max_iter : int
        Cap on passes per step of the ``iterated`` scheme.
    keep_history : bool
        Keep the vehicle's histories of the whole run (from the first unit) in the result;
        by default only the reported steady-state passage is kept, so memory does not grow
        with the number of units.
    kernel : {"auto", "scalar", "vector"}
        Compiled core: ``"auto"`` runs the 4-wide vector kernel for the passive model (no
        extension point in use) and the scalar core otherwise; both give the same bits.
    record_every : int
        Keep every k-th step of the histories in the result (the vehicle's histories and the
        reported unit's modal history); the peak deflection and the steady-state test still
        use every step. Default 1 (every step).
    max_steps : int
        Budget of RK4 steps, steps per unit x ``max_units``; a run that would exceed it is
        refused before it starts (:mod:`maglevsim.solver.budget`), naming what drives the cost.
        Default 1e9.
    max_memory : float
        Budget of memory, bytes, for the set-up and the recorded histories (estimated before
        the run, :mod:`maglevsim.solver.budget`). Default 2e9 (2 GB).
    support_record : {"leaving", "entering"}
        What the histories hold at a step start where a magnet is exactly on a support (a unit
        boundary): the interface force, guideway input ``u`` and accelerations on the span the
        magnet is **leaving** (the left-hand limit, as peer codes record it; default), or on
        the one it enters (the kernel's stage-1 values, the record before this setting). The
        integration is the same either way (:mod:`maglevsim.solver.leaving`).
    """

    dt: float | None = None
    convective: bool = True
    start: str = "equilibrium"
    steady_tol: float = 1e-4
    max_units: int = 100
    accelerate: bool = True
    iter_tol: float = 1e-10
    max_iter: int = 50
    keep_history: bool = False
    kernel: str = "auto"
    record_every: int = 1
    max_steps: int = 1_000_000_000
    max_memory: float = 2e9
    support_record: str = "leaving"

    def __post_init__(self) -> None:
        params.check_fields(self, params.SOLVER)  # the table maglevsim.model.params.SOLVER


@dataclass(frozen=True)
class Case:
    """Everything that defines a run except the speed and the coupling scheme.

    Parameters
    ----------
    vehicle : Vehicle
    guideway : Guideway
    solver : SolverSettings, optional
        Default: ``SolverSettings()``.
    name : str
        A label (presets: ``"cai-chen"``).
    ems : maglevsim.ems.EmsSuspension, optional
        EMS magnets with gap control in place of the passive primary (:mod:`maglevsim.ems`);
        ``None`` (default): the passive Cai-Chen primary, results unchanged.
    irregularity : Irregularity, optional
        A rough guideway (:mod:`maglevsim.model.irregularity`): the case is then run over a fixed
        length by :func:`maglevsim.runs.rough.simulate_rough`. Default None: the smooth guideway.

    Raises
    ------
    ParameterError
        For a field of the wrong type (``Case("abc", guideway)``); for a preset by name use
        :func:`maglevsim.model.presets.get`.
    """

    vehicle: Vehicle
    guideway: Guideway
    solver: SolverSettings = field(default_factory=SolverSettings)
    name: str = ""
    ems: EmsSuspension | None = None
    irregularity: Irregularity | None = None

    def __post_init__(self) -> None:
        hint = " (a preset by name: maglevsim.model.presets.get(name))"
        check_instance("vehicle", self.vehicle, Vehicle, "a maglevsim.Vehicle"
                       + (hint if isinstance(self.vehicle, str) else ""))
        check_instance("guideway", self.guideway, Guideway, "a maglevsim.Guideway")
        check_instance("solver", self.solver, SolverSettings, "a maglevsim.SolverSettings "
                       "(SolverSettings(**settings) for a dict of settings)")
        check_instance("name", self.name, str, "a string")
        if self.ems is not None:
            check_instance("ems", self.ems, EmsSuspension, "a maglevsim.ems.EmsSuspension or None")
        if self.irregularity is not None:
            check_instance("irregularity", self.irregularity, Irregularity,
                           "a maglevsim.model.irregularity.Irregularity, or None")

    def with_vehicle(self, **changes) -> Case:
        """Copy with vehicle fields changed."""
        check_keywords("Vehicle", changes, params.VEHICLE)
        return replace(self, vehicle=replace(self.vehicle, **changes))

    def with_guideway(self, **changes) -> Case:
        """Copy with guideway fields changed."""
        check_keywords("Guideway", changes, params.GUIDEWAY)
        return replace(self, guideway=replace(self.guideway, **changes))

    def with_solver(self, **changes) -> Case:
        """Copy with solver settings changed."""
        check_keywords("SolverSettings", changes, params.SOLVER)
        return replace(self, solver=replace(self.solver, **changes))

    def to_dict(self) -> dict:
        """Plain nested dict (TOML/JSON-able apart from ``None`` values)."""
        d = asdict(self)
        d["vehicle"].pop("_positions", None)
        if d["ems"] is None:  # the passive case's dict (and checkpoint keys) as before EMS
            del d["ems"]
        if d.get("irregularity", 0) is None:  # a smooth case's dict (and hash) as before
            del d["irregularity"]
        return d
