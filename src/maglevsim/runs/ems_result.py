"""The result of an EMS run (hover at standstill or a transit at speed): histories, status."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..model.case import Case

__all__ = ["EmsResult", "STATUSES", "EMS_FIELDS"]

#: how a run ended: normally, at contact (gap < gap_min), at loss of levitation
#: (gap > gap_max), or with a non-finite state
STATUSES = ("ok", "contact", "loss_of_levitation", "diverged")

#: the per-magnet histories of an :class:`EmsResult` (magnet, time), with units
EMS_FIELDS = {"gap": "m", "gap_rate": "m/s", "current": "A", "voltage": "V",
              "magnet_force": "N", "guideway_input": "m", "electrical_input": "J",
              "resistive_loss": "J"}


@dataclass(eq=False)
class EmsResult:
    """Histories of an EMS run, time last, and how it ended.

    Attributes
    ----------
    case : Case
    speed : float
        m/s (0: hover at standstill).
    x_front : float
        The front magnet's position at t = 0, m.
    dt : float
        RK4 step, s.
    time : ndarray (n,)
        s, at the recorded steps.
    dof_labels : tuple of str
    displacement, velocity : ndarray (n_dof, n)
        m, m/s.
    gap, gap_rate, current, voltage, magnet_force, guideway_input : ndarray (n_magnets, n)
        m, m/s, A, V, N (the attraction, >= 0), m (deflection plus r under the magnet).
    electrical_input, resistive_loss : ndarray (n_magnets, n)
        J: ``integral(u i dt)`` and ``integral(R i^2 dt)`` from t = 0 (kernel states).
    modal, modal_velocity : ndarray (n_slots, n_modes, n)
        The units' modal coordinates (m, m/s).
    status : str
        One of :data:`STATUSES`.
    event_time : float
        s, when the run ended by an event (NaN for ``"ok"``).
    event_magnet : int
        Flat magnet index of the event (-1 for ``"ok"``).
    current_limit, voltage_limit : tuple
        ``(time s, magnet)`` when a current reference / the voltage first reached its limit,
        ``(nan, -1)`` if never; the run goes on (the limits are part of the controller).
    message : str
        One line: the status with time and magnet.
    acceleration : ndarray (n_dof, n) or None
        m/s^2 (the kernel's, at the recorded steps); not in the netCDF file (``None`` when
        read back).
    extra : dict
        ``"params"``: the kernel's parameter rows (n_magnets, 16,
        ``ems.control.EMS_PARAMS``); ``"states"``: the extra states at the recorded steps
        (n, n_magnets, 7, ``solver.model.EMS_STATES``: current, gap-error integral, filtered
        rate, energies, times at the limits); not in the netCDF file.
    stability : maglevsim.stability.periodic.PeriodicStability or None
        At speed: the stability of the periodic steady state at this speed (spectral radius
        of the unit-to-unit map; ``transit(stability=...)``); ``None`` when hovering.
    """

    case: Case
    speed: float
    x_front: float
    dt: float
    time: np.ndarray
    dof_labels: tuple
    displacement: np.ndarray
    velocity: np.ndarray
    gap: np.ndarray
    gap_rate: np.ndarray
    current: np.ndarray
    voltage: np.ndarray
    magnet_force: np.ndarray
    guideway_input: np.ndarray
    electrical_input: np.ndarray
    resistive_loss: np.ndarray
    modal: np.ndarray
    modal_velocity: np.ndarray
    status: str = "ok"
    event_time: float = float("nan")
    event_magnet: int = -1
    current_limit: tuple = (float("nan"), -1)
    voltage_limit: tuple = (float("nan"), -1)
    message: str = ""
    stability: Any = None
    acceleration: Any = None
    extra: dict = field(default_factory=dict)

    @property
    def magnet_labels(self) -> list[str]:
        """``magnet{i}.{j}`` per magnet (the vehicle's DOF labels)."""
        return [lab for lab in self.dof_labels if lab.startswith("magnet")]

    @property
    def car_acceleration(self) -> np.ndarray:
        """Car-body heave accelerations, m/s^2, (n_cars, n) (needs :attr:`acceleration`)."""
        rows = [i for i, lab in enumerate(self.dof_labels) if lab.startswith("car")]
        return np.asarray(self.acceleration)[rows]

    def min_gap_margin(self) -> np.ndarray:
        """Per magnet, the least of ``gap - gap_min`` and ``gap_max - gap`` over the run, m."""
        mag = self.case.ems.magnet  # type: ignore[union-attr]
        return np.minimum(self.gap - mag.gap_min, mag.gap_max - self.gap).min(axis=1)

    def summary(self) -> dict:
        """Maxima and margins per magnet (lists over magnets) and the status; times of
        events that did not happen are ``None`` (JSON ``null``)."""

        def when(t: float) -> float | None:
            return None if t != t else float(t)

        return {
            "status": self.status, "message": self.message,
            "event_time": when(self.event_time), "event_magnet": self.event_magnet,
            "duration": float(self.time[-1] - self.time[0]) if self.time.size else 0.0,
            "min_gap": self.gap.min(axis=1).tolist(), "max_gap": self.gap.max(axis=1).tolist(),
            "min_gap_margin": self.min_gap_margin().tolist(),
            "max_current": self.current.max(axis=1).tolist(),
            "max_voltage": np.abs(self.voltage).max(axis=1).tolist(),
            "max_magnet_force": self.magnet_force.max(axis=1).tolist(),
            "current_limit_time": when(self.current_limit[0]),
            "current_limit_magnet": self.current_limit[1],
            "voltage_limit_time": when(self.voltage_limit[0]),
            "voltage_limit_magnet": self.voltage_limit[1],
            **({"stability": self.stability.summary()} if self.stability is not None else {}),
        }

    def __repr__(self) -> str:
        return (f"<EmsResult {self.case.name or 'case'} v={self.speed:g} m/s, "
                f"{self.time.size} samples, {self.message}>")
