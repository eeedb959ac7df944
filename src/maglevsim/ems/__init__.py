"""Controlled EMS levitation (issue 13): electromagnets with gap control on the guideway.

A case gets EMS magnets through ``Case.ems``, an :class:`EmsSuspension` (one
:class:`EmsMagnet` and one :class:`GapController` for every magnet of the vehicle); with
``Case.ems = None`` (the default) the primary is the passive Cai-Chen spring and damper and the
results are bit for bit those without this package. With EMS the primary spring and damper
(``Vehicle.primary_stiffness``, ``primary_damping``) are not used: the magnet force replaces
them. The gap's sign convention and the equations are in :mod:`maglevsim.model.ems`.
"""

from __future__ import annotations

from ..model.ems import CONTROLLER, LAWS, MAGNET, RATES, EmsMagnet, EmsSuspension, GapController

__all__ = ["EmsMagnet", "GapController", "EmsSuspension", "MAGNET", "CONTROLLER", "LAWS",
           "RATES"]
