"""A viaduct as built and a speed profile: the data of a single passage (issue 11).

A :class:`Viaduct` is a sequence of guideway units, each a :class:`~maglevsim.Guideway` with
its own span type, span length, EI, mass per length, modes and damping, laid end to end from
``x = 0`` (the first unit's first support), between a rigid ``approach`` and a rigid ``exit``.
Positions are those of the **front magnet**, m; ``t = 0`` is the start of the passage, with the
front magnet at ``x = -approach``.

A :class:`SpeedProfile` is the front magnet's speed v along the passage (extension point 4 of
the kernel contract, ``docs/architecture.md``): constant; constant acceleration (or braking,
``accel < 0``) from ``speed``; or a table of (x, v) or (t, v) points. Between table points the
acceleration is constant, so the motion is exact in closed form on each piece::

    (t, v) table:  a_k = (v_{k+1} - v_k) / (t_{k+1} - t_k)
    (x, v) table:  a_k = (v_{k+1}^2 - v_k^2) / (2 (x_{k+1} - x_k)),   (v^2 linear in x)
                   duration 2 (x_{k+1} - x_k) / (v_k + v_{k+1})
    on a piece:    x(tau) = x_k + v_k tau + a_k tau^2 / 2,   v(tau) = v_k + a_k tau

Before the first table point and after the last, the speed is held at the end value.

Both classes check their fields with the table pattern of :mod:`maglevsim.model.params`
(:data:`VIADUCT`, :data:`PROFILE`); relations between fields (units that connect, a table
increasing in x or t, a speed that stays positive until the train has left) are checked in the
class or by :meth:`SpeedProfile.segments`, each as one :class:`ParameterError` naming the
parameter and what is allowed. Numpy only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ParameterError, check_instance
from .guideway import Guideway
from .params import Param, _table, check_fields

__all__ = ["Viaduct", "SpeedProfile", "Segment", "VIADUCT", "PROFILE", "PROFILE_KINDS",
           "UNIT_ENTRY"]

#: the kinds of speed profile
PROFILE_KINDS = ("constant", "accelerating", "x-table", "t-table")

#: the scalar fields of :class:`Viaduct`, in case-file order (``units`` is checked apart)
VIADUCT: dict[str, Param] = _table(
    Param("approach", "float", "rigid track before the first unit (the front magnet starts "
          "at its start)", "m", lo=0.0),
    Param("exit", "float", "rigid track after the last unit (the run ends when the front "
          "magnet reaches its end, and not before the whole train has left the viaduct)",
          "m", lo=0.0),
    Param("starts", "floats", "position of each unit's first support (default: end to end "
          "from 0)", "m", optional=True,
          rule="one per unit, each at the end of the one before (units must connect)"),
)

#: the keys of a case file's ``[[passage.units]]`` entry besides the ``[guideway]`` ones
UNIT_ENTRY: dict[str, Param] = _table(
    Param("count", "int", "how many identical consecutive units this entry stands for",
          lo=1, hi=100_000),
    Param("start", "float", "position of the entry's first support (checked to connect with "
          "the entry before)", "m", optional=True),
)

#: the fields of :class:`SpeedProfile`, in case-file order
PROFILE: dict[str, Param] = _table(
    Param("kind", "choice", "constant speed, constant acceleration, or a table of (x, v) or "
          "(t, v) points", choices=PROFILE_KINDS),
    Param("speed", "float", "speed (constant) or initial speed (accelerating)", "m/s",
          lo=0.0, lo_open=True, optional=True),
    Param("accel", "float", "acceleration, negative when braking (accelerating)", "m/s^2"),
    Param("x", "floats", "table positions of the front magnet (x-table)", "m", optional=True,
          rule="increasing"),
    Param("t", "floats", "table times (t-table)", "s", optional=True,
          rule="increasing, from >= 0"),
    Param("v", "floats", "table speeds (x-table, t-table)", "m/s", optional=True,
          rule="one per table point, > 0 until the train has left"),
)


@dataclass(frozen=True)
class Viaduct:
    """A viaduct as built: units end to end between a rigid approach and exit.

    Parameters
    ----------
    units : sequence of Guideway
        The units in the order the train crosses them; each unit's own span type, span length,
        EI, mass per length, number of modes and damping. Stored as a tuple.
    approach : float
        Rigid track before the first unit, m (default 0: the front magnet starts on the first
        support). The train starts there in static equilibrium.
    exit : float
        Rigid track after the last unit, m (default 0). The run ends when the front magnet
        reaches its end, or when the rear magnet has left the last unit if that is later.
    starts : sequence of float, optional
        Position of each unit's first support, m: checked to connect (each at the end of the
        one before, to 1e-9 of its length). Default: end to end from 0.

    Examples
    --------
    >>> import maglevsim as ms
    >>> g = ms.presets.cai_chen(n_modes=2).guideway
    >>> Viaduct((g, g)).bounds
    array([ 0., 25., 50.])
    """

    units: tuple
    approach: float = 0.0
    exit: float = 0.0
    starts: tuple | None = None

    def __post_init__(self) -> None:
        units = self.units
        if isinstance(units, Guideway) or not hasattr(units, "__iter__"):
            raise ParameterError("units", units, "a non-empty sequence of Guideway units")
        units = tuple(units)
        if not units:
            raise ParameterError("units", self.units, "a non-empty sequence of Guideway units")
        for i, g in enumerate(units):
            check_instance(f"units[{i}]", g, Guideway, "a Guideway (one unit of the viaduct)")
        object.__setattr__(self, "units", units)
        check_fields(self, VIADUCT)
        if self.starts is not None:
            if len(self.starts) != len(units):
                raise ParameterError("starts", self.starts,
                                     f"one start per unit ({len(units)} units), m")
            end = self.starts[0]
            for i, (s, g) in enumerate(zip(self.starts, units, strict=True)):
                if i and abs(s - end) > 1e-9 * g.unit_length:
                    raise ParameterError(
                        f"starts[{i}]", s,
                        f"{end:g} (m, the end of units[{i - 1}]): units must connect, with "
                        "no gap or overlap")
                end = s + g.unit_length

    @property
    def n_units(self) -> int:
        return len(self.units)

    @property
    def bounds(self) -> np.ndarray:
        """Unit boundaries, m, shape (n_units + 1,): unit u spans ``[bounds[u], bounds[u+1])``."""
        x0 = 0.0 if self.starts is None else float(self.starts[0])
        return x0 + np.concatenate([[0.0], np.cumsum([g.unit_length for g in self.units])])

    @property
    def length(self) -> float:
        """Length of the flexible units, m."""
        return float(sum(g.unit_length for g in self.units))

    @classmethod
    def series(cls, guideway: Guideway, n_units: int, **kw: Any) -> Viaduct:
        """``n_units`` identical units of ``guideway`` (keywords: as the class)."""
        return cls(tuple([guideway] * int(n_units)), **kw)


@dataclass(frozen=True)
class Segment:
    """One piece of constant acceleration: from time ``t0`` (s) at ``x0`` (m) with speed
    ``v0`` (m/s), acceleration ``a`` (m/s^2), for ``duration`` s (``inf``: to the end)."""

    t0: float
    x0: float
    v0: float
    a: float
    duration: float

    def position(self, tau: float) -> float:
        """x at ``tau`` s into the piece, m."""
        return self.x0 + self.v0 * tau + 0.5 * self.a * tau * tau

    def speed(self, tau: float) -> float:
        return self.v0 + self.a * tau

    def time_to(self, x: float) -> float:
        """Time into the piece at which position ``x`` is reached (``inf``: never)."""
        d = x - self.x0
        if d <= 0.0:
            return 0.0
        if self.a == 0.0:
            return d / self.v0
        disc = self.v0 * self.v0 + 2.0 * self.a * d
        if disc < 0.0:
            return math.inf
        return 2.0 * d / (self.v0 + math.sqrt(disc))  # the root without cancellation


@dataclass(frozen=True)
class SpeedProfile:
    """The front magnet's speed along a single passage (extension point 4).

    Parameters
    ----------
    kind : {"constant", "accelerating", "x-table", "t-table"}
    speed : float, optional
        m/s: the speed (``constant``) or the initial speed (``accelerating``).
    accel : float
        m/s^2 (``accelerating``; negative when braking).
    x, t : sequence of float, optional
        Table positions of the front magnet (m, ``x-table``) or times (s, ``t-table``),
        increasing.
    v : sequence of float, optional
        The table's speeds, m/s, one per point.

    Examples
    --------
    >>> p = SpeedProfile.table(x=[0.0, 100.0], v=[50.0, 70.0])
    >>> [round(s.a, 6) for s in p.segments(0.0, 200.0)]
    [12.0, 0.0]
    """

    kind: str = "constant"
    speed: float | None = None
    accel: float = 0.0
    x: tuple | None = None
    t: tuple | None = None
    v: tuple | None = None

    def __post_init__(self) -> None:
        check_fields(self, PROFILE)
        if self.kind in ("constant", "accelerating"):
            if self.speed is None:
                raise ParameterError("speed", None, f"a finite number > 0 (m/s) for a "
                                     f"{self.kind} profile")
            for key in ("x", "t", "v"):
                if getattr(self, key) is not None:
                    raise ParameterError(key, getattr(self, key),
                                         f"no table for a {self.kind} profile (kind "
                                         "'x-table' or 't-table' takes x or t, and v)")
            if self.kind == "constant" and self.accel != 0.0:
                raise ParameterError("accel", self.accel, "0 for a constant profile (kind "
                                     "'accelerating' takes an acceleration)")
            return
        key = "x" if self.kind == "x-table" else "t"
        other = "t" if key == "x" else "x"
        pts, v = getattr(self, key), self.v
        if getattr(self, other) is not None:
            raise ParameterError(other, getattr(self, other),
                                 f"no {other} for an {self.kind} (its points are {key}, v)")
        if pts is None or len(pts) < 2:
            raise ParameterError(key, pts, f"at least 2 points for an {self.kind}")
        if v is None or len(v) != len(pts):
            raise ParameterError("v", v, f"one speed per {key} point ({len(pts)})")
        for i in range(1, len(pts)):
            if not pts[i] > pts[i - 1]:
                units = "m" if key == "x" else "s"
                raise ParameterError(f"{key}[{i}]", pts[i],
                                     f"a value > {key}[{i - 1}] = {pts[i - 1]:g} ({units}): "
                                     f"the table must be increasing in {key}")
        if key == "t" and pts[0] < 0.0:
            raise ParameterError("t[0]", pts[0], "a time >= 0 s (t = 0: the passage starts)")
        for i, vi in enumerate(v):
            if vi < 0.0:
                raise ParameterError(f"v[{i}]", vi, "a speed >= 0 m/s (the train moves "
                                     "forward; > 0 until it has left the viaduct)")
        if self.accel != 0.0:
            raise ParameterError("accel", self.accel, f"0 for an {self.kind} (the table "
                                 "sets the acceleration)")

    # ------------------------------------------------------------------ constructors
    @classmethod
    def constant(cls, speed: float) -> SpeedProfile:
        return cls("constant", speed=speed)

    @classmethod
    def accelerating(cls, speed: float, accel: float) -> SpeedProfile:
        """From ``speed`` (m/s) at a constant ``accel`` (m/s^2; negative: braking)."""
        return cls("accelerating", speed=speed, accel=accel)

    @classmethod
    def table(cls, *, v, x=None, t=None) -> SpeedProfile:
        """A table of (x, v) (give ``x``) or (t, v) (give ``t``) points."""
        if (x is None) == (t is None):
            raise ParameterError("x", x, "either x (an x-table) or t (a t-table), not both "
                                 "or neither")
        if x is not None:
            return cls("x-table", x=tuple(x), v=tuple(v))
        return cls("t-table", t=tuple(t), v=tuple(v))

    # ------------------------------------------------------------------ the motion
    @property
    def varies(self) -> bool:
        """Whether the speed may change (anything but a constant profile)."""
        if self.kind == "constant":
            return False
        if self.kind == "accelerating":
            return self.accel != 0.0
        return len(set(self.v or ())) > 1

    def _pieces(self, x_start: float) -> list[Segment]:
        """The pieces of constant acceleration from ``t = 0`` at ``x_start``, the last
        open-ended (before the check of positive speed)."""
        inf = math.inf
        if not self.varies:  # one speed throughout: the constant-speed path, bit for bit
            v1 = float(self.speed if self.speed is not None else self.v[0])  # type: ignore[index]
            return [Segment(0.0, x_start, v1, 0.0, inf)]
        if self.kind == "accelerating":
            return [Segment(0.0, x_start, float(self.speed), float(self.accel), inf)]  # type: ignore[arg-type]
        v = [float(a) for a in self.v]  # type: ignore[union-attr]
        out: list[Segment] = []
        t, x = 0.0, x_start
        if self.kind == "t-table":
            ts = [float(a) for a in self.t]  # type: ignore[union-attr]
            if ts[0] > 0.0:
                out.append(Segment(0.0, x, v[0], 0.0, ts[0]))
                x += v[0] * ts[0]
                t = ts[0]
            for k in range(len(ts) - 1):
                dur = ts[k + 1] - ts[k]
                a = (v[k + 1] - v[k]) / dur
                seg = Segment(t, x, v[k], a, dur)
                out.append(seg)
                x, t = seg.position(dur), ts[k + 1]
            out.append(Segment(t, x, v[-1], 0.0, inf))
            return out
        xs = [float(a) for a in self.x]  # type: ignore[union-attr]
        k0 = 0
        if x < xs[0]:
            if v[0] > 0.0:
                dur = (xs[0] - x) / v[0]
                out.append(Segment(0.0, x, v[0], 0.0, dur))
                t += dur
            x = xs[0]
        else:
            while k0 < len(xs) - 1 and xs[k0 + 1] <= x:
                k0 += 1
        for k in range(k0, len(xs) - 1):
            dx = xs[k + 1] - xs[k]
            a = (v[k + 1] ** 2 - v[k] ** 2) / (2.0 * dx)
            if x > xs[k]:  # the start lies inside this piece
                vx = math.sqrt(max(v[k] ** 2 + 2.0 * a * (x - xs[k]), 0.0))
                dx = xs[k + 1] - x
            else:
                vx = v[k]
            if vx + v[k + 1] == 0.0:
                out.append(Segment(t, x, 0.0, 0.0, inf))
                return out
            dur = 2.0 * dx / (vx + v[k + 1])
            out.append(Segment(t, x, vx, a, dur))
            t += dur
            x = xs[k + 1]
        out.append(Segment(t, x, v[-1], 0.0, inf))
        return out

    def segments(self, x_start: float, x_end: float) -> list[Segment]:
        """The pieces of constant acceleration from ``t = 0`` at ``x_start`` (m) until the
        front magnet reaches ``x_end`` (m); the last one ends there.

        Raises
        ------
        ParameterError
            When the speed reaches zero or less before ``x_end``: naming the profile's
            parameter that sets it (``accel``, ``v[k]``).
        """
        out: list[Segment] = []
        for seg in self._pieces(x_start):
            tau = seg.time_to(x_end)
            end = min(tau, seg.duration)
            if not math.isfinite(end) or seg.v0 <= 0.0 or seg.speed(end) <= 0.0:
                self._refuse(seg, x_end)
            if tau <= seg.duration:
                if tau > 0.0 or not out:
                    out.append(Segment(seg.t0, seg.x0, seg.v0, seg.a, tau))
                return out
            if seg.duration > 0.0:
                out.append(seg)
        raise AssertionError("unreachable: the last piece is open-ended")  # pragma: no cover

    def _refuse(self, seg: Segment, x_end: float) -> None:
        where = (f"the speed falls to 0 m/s before the front magnet reaches x = {x_end:g} m "
                 "(the train must leave the viaduct and its exit)")
        if self.kind == "accelerating":
            v0 = float(self.speed)  # type: ignore[arg-type]
            need = -v0 * v0 / (2.0 * (x_end - seg.x0))
            raise ParameterError("accel", self.accel,
                                 f"an acceleration > {need:.4g} m/s^2 from {v0:g} m/s: {where}")
        k = next((i for i, vi in enumerate(self.v) if vi <= 0.0), len(self.v) - 1)  # type: ignore[arg-type]
        raise ParameterError(f"v[{k}]", self.v[k],  # type: ignore[index]
                             f"a speed > 0 m/s: {where}")

    def max_speed(self, x_start: float, x_end: float) -> float:
        """Highest speed between ``x_start`` and ``x_end``, m/s (sets the step)."""
        return max(max(s.v0, s.speed(s.duration)) for s in self.segments(x_start, x_end))
