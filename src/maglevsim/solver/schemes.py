"""Registry of coupling schemes: each a :class:`Scheme` object with the properties the kernel
and the drivers read (the way :mod:`scipy.integrate` registers its methods).

========== ===================================================================================
name       meaning
========== ===================================================================================
coupled    vehicle and all loaded units in one state vector, integrated together (reference)
uncoupled  moving constant forces: the guideway carries the static magnet loads only, the
           vehicle rides the resulting deflection
staggered  the paper's calculating sequence: per step the vehicle uses the guideway of the
           previous step, then the guideway is advanced with the new forces (first order lag)
iterated   the staggered step repeated until the interface forces at the RK4 stages converge;
           at convergence the step equals the coupled RK4 step
========== ===================================================================================

No code outside this module tests a scheme by its name or number: it reads
:attr:`Scheme.guideway_sees_vehicle`, :attr:`Scheme.partitioned` and :attr:`Scheme.iterate`.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import check_choice

__all__ = ["Scheme", "SCHEMES", "get_scheme", "register_scheme"]


@dataclass(frozen=True)
class Scheme:
    """A coupling scheme: how one RK4 step treats the vehicle-guideway interface.

    Attributes
    ----------
    name : str
    guideway_sees_vehicle : bool
        The guideway is loaded by the interface force computed from the vehicle's state
        (False: by the static magnet loads, a moving-constant-force model).
    partitioned : bool
        The step is split into a vehicle pass and a guideway pass (block Gauss-Seidel on the
        RK4 stage values) instead of one monolithic RK4 step.
    iterate : bool
        Partitioned passes are repeated until the stage interface forces converge
        (``SolverSettings.iter_tol``, at most ``max_iter`` passes); otherwise one pass.
    description : str
    """

    name: str
    guideway_sees_vehicle: bool
    partitioned: bool
    iterate: bool
    description: str

    def __post_init__(self) -> None:
        if self.iterate and not self.partitioned:
            raise ValueError(f"scheme {self.name!r}: only a partitioned step can iterate")
        if self.partitioned and not self.guideway_sees_vehicle:
            raise ValueError(f"scheme {self.name!r}: a partitioned step couples both ways")

    @property
    def rhs_per_pass(self) -> int:
        """Right-hand-side evaluations of one RK4 pass (four stages)."""
        return 4


SCHEMES: dict[str, Scheme] = {}


def register_scheme(scheme: Scheme) -> Scheme:
    """Add ``scheme`` to :data:`SCHEMES` (its name must be new)."""
    if scheme.name in SCHEMES:
        raise ValueError(f"scheme {scheme.name!r} is already registered")
    SCHEMES[scheme.name] = scheme
    return scheme


register_scheme(Scheme("coupled", True, False, False,
                       "vehicle and loaded units in one state vector (the reference)"))
register_scheme(Scheme("uncoupled", False, False, False,
                       "moving constant forces: the guideway carries the static loads"))
register_scheme(Scheme("staggered", True, True, False,
                       "one vehicle pass then one guideway pass per step (first order)"))
register_scheme(Scheme("iterated", True, True, True,
                       "passes repeated until the stage forces converge (= coupled RK4)"))


def get_scheme(name: str | Scheme) -> Scheme:
    """The registered scheme called ``name`` (raises ``ParameterError`` naming the choices)."""
    if isinstance(name, Scheme):
        return name
    return SCHEMES[check_choice("coupling", name, SCHEMES)]
