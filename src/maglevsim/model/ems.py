"""The EMS electromagnet and its gap controller: plain frozen data with their checks.

Shared by the time-domain kernel (:mod:`maglevsim.solver.ems`, ``solver/hooks.py``) and the
linear stability analysis: both code against :class:`EmsMagnet`, :class:`GapController` and
:class:`EmsSuspension` exactly as written here.

Sign convention of the gap
--------------------------
All displacements are upward positive (DESIGN.md section 5). The magnet hangs *below* the
guideway's rail and attracts it. Its gap is

.. math:: \\delta = \\delta_{ref} + u - y_p                                        (G1)

with ``y_p`` the magnet's vertical displacement, ``u`` the guideway's vertical displacement
under the magnet (beam deflection ``w`` plus the guideway input ``r(x)``, extension point 3)
and ``delta_ref`` the constant that makes ``delta = delta0`` (:attr:`EmsMagnet.nominal_gap`) in
the static equilibrium the run starts from. So the gap **grows** when the guideway rises or the
magnet drops, and its rate is ``delta' = u' - y_p'`` (``u'`` the total derivative along the
moving magnet). The attraction

.. math:: F = C_e (i / \\delta)^2 \\ge 0,\\qquad C_e = \\mu_0 N^2 A / 4          (M1)

pulls the magnet **up** (``+F`` on the magnet) and the guideway **down**: the kernel's force on
the guideway, upward positive, is ``-F`` (negative at rest, as the passive primary's).
``mu0`` is ``scipy.constants.mu_0`` (CODATA 2018, 1.25663706212e-6 N/A^2; no longer exactly
``4e-7 pi`` since the 2019 SI; the relative difference is 5.5e-10).

Coil: ``d(L i)/dt = u - R i`` with ``L(delta) = 2 C_e / delta`` (M2), i.e.
``L di/dt = u - R i + (2 C_e i / delta^2) delta'`` (the back-EMF of the gap rate).

Controllers (:class:`GapController`), ``e = delta - delta0`` the gap error:

* ``"pd"``: ``i_ref = i0 + k_p e + k_d rate`` (C1) and the current loop
  ``u = R i + k_I (i_ref - i)`` (C2);
* ``"pid"``: ``i_ref = i0 + k_p e + k_i integral(e) + k_d rate_f`` (C3) with ``rate_f`` the rate
  through a first-order filter of time constant ``T_f`` (:attr:`GapController.derivative_filter`),
  and a first-order current lag ``di/dt = (i_ref - i) / T_c`` (C4) imposed by the voltage
  ``u = R i - (2 C_e i / delta^2) delta' + L(delta) (i_ref - i) / T_c``.

``rate`` is the gap rate ``delta'`` (``rate="gap"``) or the magnet's absolute velocity taken
downward positive, ``-y_p'`` (``rate="absolute"``: the gap rate over a rigid smooth guideway, so
that the same positive ``k_d`` damps in both cases). Limits: ``i_ref`` is clipped to
``[0, current_max]`` and ``u`` to ``[-voltage_max, voltage_max]``; with ``anti_windup`` the
integral of ``"pid"`` stops while its output is held at a limit in the direction of the error.

Static equilibrium: ``i0 = delta0 sqrt(W / C_e)`` for a static load ``W`` (N) (M3); the
open-loop magnetic stiffness ``dF/d(delta) = -2 F / delta0`` (N/m, negative: the attraction
grows as the gap closes) and the current gain ``dF/di = 2 F / i0`` (N/A) (M4).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import ParameterError, check_instance
from .params import Param, check_fields

__all__ = ["EmsMagnet", "GapController", "EmsSuspension", "MAGNET", "CONTROLLER", "LAWS",
           "RATES", "mu_0"]


def mu_0() -> float:
    """The magnetic constant (N/A^2): ``scipy.constants.mu_0`` (CODATA)."""
    from scipy import constants  # here: the module is light, but keep import maglevsim light

    return float(constants.mu_0)


#: the controller laws
LAWS = ("pd", "pid")
#: what the derivative term feeds back
RATES = ("gap", "absolute")

#: the fields of :class:`EmsMagnet` (the table pattern of :mod:`maglevsim.model.params`)
MAGNET: dict[str, Param] = {p.name: p for p in (
    Param("turns", "int", "coil turns N", lo=1),
    Param("pole_area", "float", "pole area A", "m^2", lo=0.0, lo_open=True),
    Param("nominal_gap", "float", "nominal gap delta0", "m", lo=0.0, lo_open=True,
          rule="strictly between gap_min and gap_max"),
    Param("gap_min", "float", "gap below which the magnet touches the rail (event)", "m",
          lo=0.0, lo_open=True),
    Param("gap_max", "float", "gap above which levitation is lost (event)", "m",
          lo=0.0, lo_open=True),
    Param("resistance", "float", "coil resistance R", "ohm", lo=0.0, lo_open=True),
    Param("current_max", "float", "largest coil current (current limited to [0, max])", "A",
          lo=0.0, lo_open=True),
    Param("voltage_max", "float", "largest coil voltage magnitude", "V", lo=0.0,
          lo_open=True),
)}

#: the fields of :class:`GapController`
CONTROLLER: dict[str, Param] = {p.name: p for p in (
    Param("law", "choice", "control law", choices=LAWS),
    Param("kp", "float", "gap feedback gain k_p", "A/m", lo=0.0, lo_open=True,
          hint="> 0: a gap larger than nominal raises the current"),
    Param("kd", "float", "rate feedback gain k_d", "A s/m", lo=0.0),
    Param("rate", "choice", "what the derivative term feeds back", choices=RATES),
    Param("current_gain", "float", "current-loop gain k_I of 'pd'", "V/A", lo=0.0,
          rule="> 0 for 'pd', 0 for 'pid'"),
    Param("ki", "float", "integral gain of 'pid'", "A/(m s)", lo=0.0,
          rule="0 for 'pd'"),
    Param("derivative_filter", "float", "derivative filter time constant T_f of 'pid'", "s",
          lo=0.0, rule="> 0 for 'pid', 0 for 'pd'"),
    Param("current_lag", "float", "current lag time constant T_c of 'pid'", "s", lo=0.0,
          rule="> 0 for 'pid', 0 for 'pd'"),
    Param("anti_windup", "bool", "stop the integral while the output is at a limit"),
)}


@dataclass(frozen=True)
class EmsMagnet:
    """One electromagnet (all magnets of a car alike); Eqs. (G1), (M1)-(M4) of this module.

    Parameters
    ----------
    turns : int
        N, coil turns (> 0).
    pole_area : float
        A, m^2 (> 0).
    nominal_gap : float
        delta0, m (> 0, strictly between ``gap_min`` and ``gap_max``).
    gap_min : float
        m: contact below it (an event that ends the run).
    gap_max : float
        m: loss of levitation above it (an event that ends the run).
    resistance : float
        R, ohm (> 0).
    current_max : float
        A: the current reference is limited to ``[0, current_max]``.
    voltage_max : float
        V: ``|u| <= voltage_max``.

    Raises
    ------
    ParameterError
        Naming the field, its value and what is allowed.

    Examples
    --------
    >>> m = EmsMagnet(270, 0.115, 0.010, 0.001, 0.025, 1.0, 60.0, 300.0)
    >>> round(m.coefficient, 6)
    0.002634
    """

    turns: int
    pole_area: float
    nominal_gap: float
    gap_min: float
    gap_max: float
    resistance: float
    current_max: float
    voltage_max: float

    def __post_init__(self) -> None:
        check_fields(self, MAGNET)
        if not self.gap_min < self.gap_max:
            raise ParameterError("gap_max", self.gap_max, f"a gap > gap_min = {self.gap_min:g} m")
        if not self.gap_min < self.nominal_gap < self.gap_max:
            raise ParameterError(
                "nominal_gap", self.nominal_gap,
                f"a gap strictly between gap_min = {self.gap_min:g} m and gap_max = "
                f"{self.gap_max:g} m")

    @property
    def coefficient(self) -> float:
        """``C_e = mu0 N^2 A / 4`` (N m^2/A^2), Eq. (M1)."""
        return mu_0() * self.turns**2 * self.pole_area / 4.0

    def force(self, current: float, gap: float) -> float:
        """Attraction ``C_e (i / delta)^2`` (N) at current ``i`` (A) and gap ``delta`` (m)."""
        return self.coefficient * (current / gap) ** 2

    def inductance(self, gap: float) -> float:
        """``L = 2 C_e / delta`` (H) at gap ``delta`` (m), Eq. (M2)."""
        return 2.0 * self.coefficient / gap

    def equilibrium_current(self, load: float, magnet: str = "the magnet") -> float:
        """``i0 = delta0 sqrt(W / C_e)`` (A) holding the static load ``W`` (N, > 0) at the
        nominal gap, Eq. (M3).

        Raises
        ------
        ParameterError
            For a load that is not a positive number, or one that needs more than
            ``current_max`` (naming ``magnet`` and by how much).
        """
        from ..errors import check_positive

        w = check_positive("load", load, allowed="a static magnet load > 0 (N)")
        i0 = self.nominal_gap * math.sqrt(w / self.coefficient)
        if i0 > self.current_max:
            most = self.force(self.current_max, self.nominal_gap)
            raise ParameterError(
                "current_max", self.current_max,
                f"at least i0 = {i0:.4g} A, the current that holds {magnet}'s static load "
                f"{w:.4g} N at the nominal gap {self.nominal_gap:g} m (current_max carries "
                f"{most:.4g} N: short by {i0 - self.current_max:.3g} A, "
                f"{w - most:.4g} N) (A)")
        return i0

    def open_loop_stiffness(self, load: float) -> float:
        """``dF/d(delta) = -2 F / delta0`` (N/m) at the equilibrium under ``load`` (N), (M4)."""
        self.equilibrium_current(load)
        return -2.0 * float(load) / self.nominal_gap

    def current_gain(self, load: float) -> float:
        """``dF/di = 2 F / i0`` (N/A) at the equilibrium under ``load`` (N), Eq. (M4)."""
        return 2.0 * float(load) / self.equilibrium_current(load)


@dataclass(frozen=True)
class GapController:
    """A gap controller, Eqs. (C1)-(C4) of this module.

    Parameters
    ----------
    law : {"pd", "pid"}
        ``"pd"``: ``i_ref = i0 + k_p e + k_d rate`` with the current loop
        ``u = R i + k_I (i_ref - i)``; ``"pid"``: PID on the gap with a filtered derivative and
        a first-order current lag.
    kp : float
        A/m (> 0: a gap larger than nominal raises the current).
    kd : float
        A s/m (>= 0).
    rate : {"gap", "absolute"}
        The derivative term's input: the gap rate ``delta'``, or the magnet's absolute
        velocity downward positive ``-y_p'``.
    current_gain : float
        k_I, V/A, of the ``"pd"`` current loop (> 0 for ``"pd"``, 0 for ``"pid"``).
    ki : float
        A/(m s), integral gain (``"pid"``; 0 for ``"pd"``).
    derivative_filter : float
        T_f, s (> 0 for ``"pid"``; 0 for ``"pd"``).
    current_lag : float
        T_c, s (> 0 for ``"pid"``; 0 for ``"pd"``).
    anti_windup : bool
        Stop the integral while the output is at a limit in the error's direction.

    Raises
    ------
    ParameterError
        Naming the field, its value and what is allowed (a gain of the wrong sign, a field
        the law does not use set to non-zero).
    """

    law: str = "pd"
    kp: float = 0.0
    kd: float = 0.0
    rate: str = "gap"
    current_gain: float = 0.0
    ki: float = 0.0
    derivative_filter: float = 0.0
    current_lag: float = 0.0
    anti_windup: bool = True

    def __post_init__(self) -> None:
        check_fields(self, CONTROLLER)
        if self.law == "pd":
            if not self.current_gain > 0:
                raise ParameterError("current_gain", self.current_gain,
                                     "a finite number > 0 for law 'pd' (V/A)")
            for name in ("ki", "derivative_filter", "current_lag"):
                if getattr(self, name) != 0:
                    raise ParameterError(name, getattr(self, name),
                                         "0 for law 'pd' (it is a parameter of 'pid')")
        else:
            for name in ("derivative_filter", "current_lag"):
                if not getattr(self, name) > 0:
                    raise ParameterError(name, getattr(self, name),
                                         "a finite number > 0 for law 'pid' (s)")
            if self.current_gain != 0:
                raise ParameterError("current_gain", self.current_gain,
                                     "0 for law 'pid' (its current loop is the lag "
                                     "current_lag)")


@dataclass(frozen=True)
class EmsSuspension:
    """EMS magnets in place of the passive primary: every magnet of the vehicle is ``magnet``
    held by ``controller`` (``Case.ems``; ``None`` there is the passive Cai-Chen primary).

    Parameters
    ----------
    magnet : EmsMagnet
    controller : GapController
    """

    magnet: EmsMagnet
    controller: GapController

    def __post_init__(self) -> None:
        check_instance("magnet", self.magnet, EmsMagnet, "a maglevsim.ems.EmsMagnet")
        check_instance("controller", self.controller, GapController,
                       "a maglevsim.ems.GapController")
