"""Bounded work: the cost of a run, estimated before it starts, against a stated budget.

:func:`simulate` calls :func:`check_setup` before the solver's set-up (the dense matrices of
the stability check grow with the square of the state size) and :func:`check_run` once the
step is chosen, before anything is integrated or recorded. Both raise :class:`BudgetExceeded`
(a :class:`~maglevsim.errors.ParameterError`) whose message names **the parameter that drives
the cost** (the highest guideway mode, the stiffest suspension element, the speed, an explicit
``dt``, the number of cars and magnets, ``max_units``) and what to change.

The budgets are :class:`~maglevsim.SolverSettings` fields: ``max_steps`` (default 1e9 RK4
steps, steps per unit x ``max_units``: hours of computing for a large train) and
``max_memory`` (default 2e9 bytes). Both defaults are judgements: large enough for every
preset and the paper's studies, small enough to stop a typo before it asks for terabytes.

The memory estimate (:func:`estimate`) counts what :func:`maglevsim.solver.run_steady` and
:func:`simulate` allocate, array by array: one recycled history buffer (a unit period, or
pieces of it within ``solver.steady.HISTORY_BUFFER_BYTES``), the
vehicle's histories of the kept unit periods (the reported passage, ``1 + ceil(D / L_u)``
periods, or ``max_units`` with ``keep_history``), the modal histories of the units still on
the guideway, the Result's copies, the shape table and the free-vibration samples of a
released unit; and, for the set-up, the stability check's frozen matrices. It bounds the
peak of a run within a factor of 2 (a test compares with ``tracemalloc``).

This module is physics-side: numpy only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import BudgetExceeded
from .steady import piece_steps
from .system import MAX_TABLE_ROWS, slots_needed, units_behind
from .timestep import SCAN_POSITIONS, StepChoice

__all__ = ["Estimate", "estimate", "check_setup", "check_run", "units_required",
           "lag_warning", "DECAY_MAX_PERIODS", "GB"]

GB = 1e9
#: the cap of :func:`maglevsim.solver.decay.free_decay_peak` (fundamental periods)
DECAY_MAX_PERIODS = 50.0
_F8 = 8  # bytes of a float64


@dataclass(frozen=True)
class Estimate:
    """The cost of a run, known before it starts.

    Attributes
    ----------
    steps_per_unit : int
    units_min : int
        Fewest units for a steady-state result (:func:`units_required`).
    units_max : int
        ``max_units``.
    total_steps : int
        ``steps_per_unit * max_units`` (the most the run can take).
    state_size : int
        Values of the state: ``2 (n_vehicle + n_slots n_modes)``.
    setup_bytes : int
        Peak of the stability check's matrices.
    record_bytes : int
        Peak of the run: history buffer, kept histories, Result copies, decay samples.
    parts : dict
        ``record_bytes`` by part (bytes).
    """

    steps_per_unit: int
    units_min: int
    units_max: int
    total_steps: int
    state_size: int
    setup_bytes: int
    record_bytes: int
    parts: dict

    @property
    def peak_bytes(self) -> int:
        """The larger of the set-up and the run."""
        return max(self.setup_bytes, self.record_bytes)


def units_required(vehicle, guideway) -> int:
    """Fewest units for a steady-state result: ``2 + ceil(D / L_u)``.

    A unit is released at the first boundary after the rear magnet has left it, so the first
    release is after ``1 + ceil(D / L_u)`` units (D: front-to-rear magnet distance, L_u: unit
    length); the steady-state test compares the peaks of two released units.
    """
    return 1 + slots_needed(vehicle, guideway)


def setup_bytes(vehicle, guideway) -> int:
    """Peak memory of the set-up, bytes: the vehicle's dense M, C, K and eigenvalue matrix,
    and the stability check's stacked frozen matrices (``Kf``, ``Cf``: n x n, ``A``:
    2n x 2n at each of the scan positions, and LAPACK's copy of ``A``)."""
    nv = vehicle.n_dof
    n = nv + slots_needed(vehicle, guideway) * guideway.n_modes
    veh = (3 + 2 * 4) * nv * nv  # M, C, K; the 2 nv x 2 nv block matrix and its work copy
    frozen = SCAN_POSITIONS * (2 * n * n + 2 * 4 * n * n)
    return _F8 * max(veh, frozen)


def _decay_samples(guideway, dt: float) -> int:
    """Samples of a released unit's free vibration: two search blocks of one fundamental
    period each. The search of :func:`maglevsim.solver.decay.free_decay_peak` ends after the
    first block when the loaded phase's peak exceeds the free vibration's envelope (every
    preset and the paper's cases, damped or not); it can run to :data:`DECAY_MAX_PERIODS`
    periods only when the free vibration outgrows the loaded peak (not counted)."""
    period = 2 * math.pi / float(np.min(guideway.modes.freq_rad))
    return 2 * max(8, math.ceil(period / dt))


def estimate(case, step: StepChoice, speed: float, n_extra: int = 0,
             n_probes: int = 0) -> Estimate:
    """The steps, state size and memory of running ``case`` at ``speed`` with ``step``.

    Parameters
    ----------
    case : Case
    step : StepChoice
        From :func:`maglevsim.solver.choose_step` (only ``steps_per_unit`` and ``dt`` are read).
    speed : float
        m/s.
    n_extra, n_probes : int
        Extra states and probes of an extended model (0 for the paper's model).
    """
    veh, gw, st = case.vehicle, case.guideway, case.solver
    nv, nm, nmag = veh.n_dof, gw.n_modes, veh.n_magnets_total
    ns = slots_needed(veh, gw)
    n_window = 1 + units_behind(veh, gw)
    n = int(step.steps_per_unit)
    every = int(st.record_every)
    kept = -(-n // every)  # kept steps of one unit period
    n_keep = st.max_units if st.keep_history else n_window
    vehicle_width = 3 * nv + 2 * nmag
    piece = piece_steps(nv, ns * nm, nmag, n_extra, ns * n_probes, n)  # steps per call
    buffer = piece * (3 * nv + 2 * ns * nm + 2 * nmag + 1 + n_extra + 3 * ns * n_probes)
    records = n_keep * kept * vehicle_width
    unit_q = (n_window * (n_window + 1) // 2) * kept * nm  # per unit still on the guideway
    obs = 2 * piece * ns * gw.n_spans  # the observation points' deflections of one call
    n_decay = _decay_samples(gw, step.dt)
    decay = 6 * n_decay * nm  # basis (3), samples, their join, the Result's copy
    table = 2 * (2 * n + 1) * (-(-nm // 4) * 4) if 2 * n <= MAX_TABLE_ROWS else 0
    result = (n_keep * kept + n_window * kept * nm + n_decay // every * nm
              + kept * vehicle_width)  # time, unit_modal, one record in flight while joining
    parts = {"history buffer": buffer, "kept histories": records, "unit modal histories":
             unit_q, "observation": obs, "free vibration": decay, "shape table": table,
             "result": result}
    parts = {k: _F8 * int(v) for k, v in parts.items()}
    return Estimate(steps_per_unit=n, units_min=units_required(veh, gw),
                    units_max=int(st.max_units), total_steps=n * int(st.max_units),
                    state_size=2 * (nv + ns * nm), setup_bytes=setup_bytes(veh, gw),
                    record_bytes=sum(parts.values()), parts=parts)


def _gb(x: float) -> str:
    return f"{x / GB:.3g} GB"


def check_setup(case) -> None:
    """Refuse, before any matrix is built, what is known from the case alone.

    ``max_units`` below ``1 + ceil(D / L_u)`` (no unit could be released, so nothing could
    be reported: the first unit is released only after the whole train has crossed it), and
    a state so large that the set-up's matrices exceed ``max_memory`` (cars x magnets, modes).

    Raises
    ------
    BudgetExceeded
    """
    veh, gw, st = case.vehicle, case.guideway, case.solver
    need = units_required(veh, gw)
    if st.max_units < need - 1:
        raise BudgetExceeded(
            "max_units", st.max_units,
            f">= {need - 1} for this train: its magnets span D = {veh.length_loaded:g} m, so "
            f"a unit of L_u = {gw.unit_length:g} m is released (and can be reported) only after "
            f"1 + ceil(D / L_u) = {need - 1} units, and the steady-state test compares two "
            f"released units ({need}); raise solver.max_units to a few times {need}")
    b = setup_bytes(veh, gw)
    if b > st.max_memory:
        nv = veh.n_dof
        n = nv + slots_needed(veh, gw) * gw.n_modes
        if veh.n_cars * veh.n_magnets >= gw.n_modes * slots_needed(veh, gw) \
                or nv * nv > SCAN_POSITIONS * n * n / 4:
            name, value = ("n_magnets", veh.n_magnets) if veh.n_magnets >= veh.n_cars \
                else ("n_cars", veh.n_cars)
        else:
            name, value = "n_modes", gw.n_modes
        raise BudgetExceeded(
            name, value,
            f"a smaller model: {veh.n_cars} cars x {veh.n_magnets} magnets and "
            f"{gw.n_modes} modes on {slots_needed(veh, gw)} units give {n} degrees of freedom, "
            f"whose stability check needs {_gb(b)} of dense matrices, beyond "
            f"max_memory = {_gb(st.max_memory)}; use fewer cars, magnets or modes, or raise "
            f"solver.max_memory")


def _rates(case) -> dict[str, float]:
    """Characteristic rates (rad/s or 1/s) of each suspension element, by the parameter."""
    v = case.vehicle
    mp, ms = v.magnet_mass, v.car_body_mass
    return {
        "primary_stiffness": math.sqrt(v.primary_stiffness / mp),
        "primary_damping": v.primary_damping / mp,
        "secondary_stiffness": math.sqrt(v.secondary_stiffness / mp),
        "secondary_damping": v.secondary_damping / mp,
        "intercar_stiffness": math.sqrt(2 * v.intercar_stiffness / ms) if v.n_cars > 1 else 0,
        "intercar_damping": 2 * v.intercar_damping / ms if v.n_cars > 1 else 0.0,
    }


def _step_driver(case, step: StepChoice, speed: float, dt_given: bool,
                 speed_name: str) -> tuple[str, object, str]:
    """(parameter, value, words): what sets the step and what to change."""
    veh, gw = case.vehicle, case.guideway
    if dt_given or step.criterion == "user":
        return ("dt", step.dt, f"the explicit step dt = {step.dt:.3g} s; leave dt out for the "
                f"automatic step or give a larger one")
    w_max = float(gw.modes.freq_rad.max())
    rates = _rates(case)
    elem = max(rates, key=rates.__getitem__)
    mass = "magnet_mass" if not elem.startswith("intercar") else "car_body_mass"
    if step.criterion == "unit crossing":
        return (speed_name, speed, f"the speed {speed:g} m/s (the step is 1/200 of a unit "
                f"crossing); use a lower speed")
    growth = float(getattr(step, "growth_rate", 0.0))
    if step.criterion == "stability" and growth > 0 and gw.damping_ratio == 0:
        return ("damping_ratio", gw.damping_ratio,
                f"RK4's stability limit of a frozen system that grows (Re lambda = "
                f"{growth:.3g} 1/s) at {speed:g} m/s, {speed / gw.critical_speed:.3g} x the "
                f"critical speed {gw.critical_speed:.4g} m/s, on an undamped guideway; give the "
                f"guideway damping (damping_ratio > 0) or lower the speed")
    if step.criterion == "stability" and growth > 0:
        return ("bending_stiffness", gw.bending_stiffness,
                f"RK4's stability limit of a frozen system that grows (Re lambda = "
                f"{growth:.3g} 1/s) at {speed:g} m/s, {speed / gw.critical_speed:.3g} x the "
                f"critical speed {gw.critical_speed:.4g} m/s of bending_stiffness = "
                f"{gw.bending_stiffness:g} N m^2 and mass_per_length = {gw.mass_per_length:g} "
                f"kg/m; check those values (an EI 1000x too small?) or lower the speed")
    if step.criterion == "highest guideway mode" or (step.criterion == "stability"
                                                      and w_max >= rates[elem]):
        return ("n_modes", gw.n_modes,
                f"the highest guideway mode ({gw.n_modes} modes: {w_max / (2 * math.pi):.4g} Hz "
                f"from bending_stiffness = {gw.bending_stiffness:g} N m^2, mass_per_length = "
                f"{gw.mass_per_length:g} kg/m); use fewer modes (n_modes) or check EI and m")
    value = getattr(veh, elem)
    return (elem, value, f"the stiffest suspension element, {elem} = {value:g} with "
            f"{mass} = {getattr(veh, mass):g} kg (rate {rates[elem]:.3g} 1/s); check those "
            f"values")


def check_run(case, step: StepChoice, speed: float, *, dt_given: bool = False,
              speed_name: str = "speed", n_extra: int = 0, n_probes: int = 0) -> Estimate:
    """Refuse a run whose steps or memory exceed the case's budgets; else its estimate.

    Parameters
    ----------
    case : Case
    step : StepChoice
    speed : float
        m/s.
    dt_given : bool
        The step was given explicitly (the message then names ``dt``).
    speed_name : str
        How the speed was given (``"speed"`` or ``"speed_ratio"``).

    Raises
    ------
    BudgetExceeded
        Naming the parameter that drives the cost and what to change.
    """
    st = case.solver
    est = estimate(case, step, speed, n_extra, n_probes)
    if est.total_steps > st.max_steps:
        per_unit_ok = est.steps_per_unit * est.units_min <= st.max_steps
        if per_unit_ok:
            raise BudgetExceeded(
                "max_units", st.max_units,
                f"at most {st.max_steps // est.steps_per_unit} here: {est.steps_per_unit} steps "
                f"per unit x max_units = {est.total_steps:.3g} steps exceed max_steps = "
                f"{st.max_steps:.3g}; lower solver.max_units or raise solver.max_steps")
        name, value, words = _step_driver(case, step, speed, dt_given, speed_name)
        raise BudgetExceeded(
            name, value,
            f"a run within max_steps = {st.max_steps:.3g}: dt = {step.dt:.3g} s gives "
            f"{est.steps_per_unit:.3g} steps per unit ({case.guideway.unit_length:g} m at "
            f"{speed:g} m/s) and {est.total_steps:.3g} steps for max_units = {st.max_units}; "
            f"the step is set by {words} (or raise solver.max_steps)")
    if est.record_bytes > st.max_memory:
        big = max(est.parts, key=est.parts.__getitem__)
        name, value, words = _step_driver(case, step, speed, dt_given, speed_name)
        if est.steps_per_unit <= 10 * 200 and not st.keep_history:
            veh = case.vehicle
            name, value = ("n_magnets", veh.n_magnets) if veh.n_magnets >= veh.n_cars \
                else ("n_cars", veh.n_cars)
            words = (f"the train's size ({veh.n_cars} cars x {veh.n_magnets} magnets, "
                     f"{case.guideway.n_modes} modes)")
        keep = " (keep_history keeps every unit: set it false)" if st.keep_history else ""
        every = max(2, math.ceil(est.record_bytes / st.max_memory * st.record_every))
        raise BudgetExceeded(
            name, value,
            f"a run within max_memory = {_gb(st.max_memory)}: it would record "
            f"{_gb(est.record_bytes)} (largest part: {big}, {_gb(est.parts[big])}; "
            f"{est.steps_per_unit} steps per unit){keep}; the steps are set by {words}; or "
            f"keep fewer steps (solver.record_every = {every}) or raise solver.max_memory")
    return est


def lag_warning(case, step: StepChoice, scheme) -> str | None:
    """A warning when a one-pass partitioned scheme (``staggered``) is inaccurate.

    The vehicle pass sees the guideway frozen at the step start: the interface force lags by
    a step. Its error relative to the force is of order ``omega_c dt`` with ``omega_c`` the
    rate of the primary acting on the guideway's modal mass and on the magnet,
    ``sqrt(k_p (1 / m_p + N_loaded / (m L)))``; beyond :data:`LAG_LIMIT` (a judgement: the
    first-order lag error is then of the order of the force itself) the result is
    not trustworthy. ``None`` when the scheme iterates or is monolithic.
    """
    if not (scheme.partitioned and not scheme.iterate):
        return None
    veh, gw = case.vehicle, case.guideway
    per_unit = veh.n_magnets_total / max(1, slots_needed(veh, gw) - 1)
    w_c = math.sqrt(veh.primary_stiffness * (1.0 / veh.magnet_mass + max(1.0, per_unit)
                                             * 2.0 / (gw.mass_per_length * gw.span_length)))
    lag = w_c * step.dt
    if lag <= LAG_LIMIT:
        return None
    return (f"coupling {scheme.name!r}: the one-step lag of the interface force is not small "
            f"(omega_c dt = {lag:.3g} > {LAG_LIMIT:g}, omega_c = sqrt(k_p (1/m_p + 2 n/(m L)))"
            f" = {w_c:.3g} rad/s with primary_stiffness = {veh.primary_stiffness:g} N/m, dt = "
            f"{step.dt:.3g} s): the result may be wrong; use coupling 'iterated' or 'coupled', "
            f"or a smaller dt")


#: largest ``omega_c dt`` of the staggered scheme without a warning (judgement)
LAG_LIMIT = 1.0
