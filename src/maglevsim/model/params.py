"""The table of parameters: every field of Vehicle, Guideway and SolverSettings, declared once.

Each field of :class:`~maglevsim.Vehicle`, :class:`~maglevsim.Guideway` and
:class:`~maglevsim.SolverSettings` has one :class:`Param` here: its name, its kind (type), the
values allowed, its units and what it means. Both layers of validation are generated from it:

* the model classes check their fields in ``__post_init__`` with :func:`check_fields`, so a
  value given through the Python API is refused with :attr:`Param.allowed` in the message;
* :mod:`maglevsim.config` builds the pydantic models of the case-file tables from the same
  entries (types only: strict ``float`` / ``int`` / ``bool`` / ``Literal`` / ``list[float]``,
  no unknown keys), then calls the same constructors, which check the ranges. A case file's
  message is therefore the API's message with the dotted path in front
  (``vehicle.car_body_mass=-1.0 is not allowed: expected a finite number > 0 (kg)``).

Checks that relate two fields (one magnet position per magnet, each within the car) stay in
the class that owns both fields.

To add a parameter: add the field (with its default) to the dataclass and its numpydoc entry,
add one :class:`Param` to the table of that class below, in the order the case files should
list it. The case-file key, its type check, its comment in written case files and the
API's range check follow; ``tests/test_params.py`` fails if a field has no entry.

This module imports neither pydantic nor click (the physics modules import it).

Examples
--------
>>> VEHICLE["car_body_mass"].allowed
'a finite number > 0 (kg)'
>>> VEHICLE["car_body_mass"].check(-1.0)
Traceback (most recent call last):
...
maglevsim.errors.ParameterError: car_body_mass=-1.0 is not allowed: expected a finite number \
> 0 (kg)
"""

from __future__ import annotations

import dataclasses
import numbers
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from ..errors import (
    ParameterError,
    check_bool,
    check_choice,
    check_int,
    check_range,
    choice_words,
    interval_words,
)

__all__ = ["Param", "KINDS", "VEHICLE", "GUIDEWAY", "SOLVER", "PRESET_OPTIONS", "TABLES",
           "SPAN_TYPES", "DAMPING_MODELS", "START_MODES", "TABLE1_READINGS",
           "KERNELS", "SUPPORT_RECORDS", "MAX_COUNT", "PER_MAGNET_FIELDS",
           "check_fields", "Plausible", "PLAUSIBLE", "check_plausible"]

#: the kinds of parameter: a real number, an integer, a flag, a string out of a list of
#: choices, a list of real numbers
KINDS = ("float", "int", "bool", "choice", "floats")

#: the span types of a guideway unit
SPAN_TYPES = ("single", "two-span")
#: the guideway damping models
DAMPING_MODELS = ("modal", "viscous", "rayleigh", "table")
#: the initial conditions of a run
START_MODES = ("equilibrium", "rest")
KERNELS = ("auto", "scalar", "vector")
#: what the histories record at a step start where a magnet is exactly on a support: the span
#: it is leaving (the left-hand limit, default) or the one it enters (the kernel's stage 1)
SUPPORT_RECORDS = ("leaving", "entering")
#: the readings of the paper's Table 1 (:func:`maglevsim.model.presets.cai_chen`, ``table1``)
TABLE1_READINGS = ("per-car", "per-magnet")
#: the largest number of cars, and of magnets per car
MAX_COUNT = 1000


@dataclass(frozen=True)
class Param:
    """One parameter: its name, kind, allowed values, units and meaning.

    Parameters
    ----------
    name : str
        Field name (and case-file key).
    kind : {"float", "int", "bool", "choice", "floats"}
        Its type (:data:`KINDS`).
    doc : str
        What it is, in a few words (``"car-body mass m_s"``).
    units : str
        SI units (``"N/m"``); empty for a dimensionless quantity.
    lo, hi : float, optional
        Bounds of a number or an integer (``None``: unbounded).
    lo_open, hi_open : bool
        Whether the bound itself is excluded (numbers only).
    choices : tuple of str
        The allowed strings of a ``"choice"``.
    optional : bool
        ``None`` is allowed (and is the default: "automatic", "derived").
    per_magnet : bool
        The value is that of one magnet (it scales with 1 / n_magnets when the magnet count
        changes, :func:`maglevsim.config.case.apply_overrides`).
    rule : str
        Further words on the allowed values, after the kind (``"one per magnet"``).
    hint : str
        Words after the units in the parentheses (``"leave out for the automatic step"``).
    """

    name: str
    kind: str
    doc: str
    units: str = ""
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple[str, ...] = ()
    optional: bool = False
    per_magnet: bool = False
    rule: str = ""
    hint: str = ""

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"Param {self.name!r}: kind {self.kind!r} is not one of {KINDS}")
        if (self.kind == "choice") != bool(self.choices):
            raise ValueError(f"Param {self.name!r}: choices go with kind 'choice' only")

    @property
    def allowed(self) -> str:
        """What is allowed, in words, as every error message about this parameter says it."""
        if self.kind == "float":
            words = "a finite number"
            bounds = interval_words(self.lo, self.hi, lo_open=self.lo_open,
                                    hi_open=self.hi_open)
            words += f" {bounds}" if bounds else ""
        elif self.kind == "int":
            words = f"an integer >= {self.lo:g}" + ("" if self.hi is None
                                                     else f" and <= {self.hi:g}")
        elif self.kind == "bool":
            words = "true or false"
        elif self.kind == "choice":
            words = choice_words(self.choices)
        else:
            words = "a list of finite numbers"
        if self.rule:
            words += f", {self.rule}"
        paren = self.units + (", per magnet" if self.per_magnet else "")
        if self.hint:
            paren += ("; " if paren else "") + self.hint
        return words + (f" ({paren})" if paren else "")

    def check(self, value: Any, name: str | None = None) -> Any:
        """``value`` in its canonical type if it is allowed, else raise :class:`ParameterError`.

        Parameters
        ----------
        value : object
            The value to check. ``None`` passes if the parameter is optional. Numbers may be
            Python or numpy scalars (bools and strings are not numbers); an integral float is
            accepted as an integer.
        name : str, optional
            The name in the message (default: :attr:`name`).

        Returns
        -------
        object
            ``float`` / ``int`` / ``bool`` / ``str`` / ``tuple`` of ``float`` by kind
            (``None`` for an optional parameter not given).

        Raises
        ------
        ParameterError
            Naming the parameter, the value and :attr:`allowed`; for an element of a list,
            its index (``magnet_positions[1]``).
        """
        name = self.name if name is None else name
        if value is None and self.optional:
            return None
        allowed = self.allowed
        if self.kind == "float":
            checked = check_range(name, value, self.lo, self.hi, lo_open=self.lo_open,
                                  hi_open=self.hi_open, allowed=allowed)
            return check_plausible(self.name, checked, name)
        if self.kind == "int":
            lo = 0 if self.lo is None else int(self.lo)
            hi = None if self.hi is None else int(self.hi)
            return check_int(name, value, lo, hi, allowed=allowed)
        if self.kind == "bool":
            return check_bool(name, value, allowed=allowed)
        if self.kind == "choice":
            return check_choice(name, value, self.choices, allowed=allowed)
        return self._check_floats(name, value, allowed)

    def _check_floats(self, name: str, value: Any, allowed: str) -> tuple[float, ...]:
        if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, Iterable):
            raise ParameterError(name, value, allowed)
        items = list(value)
        for i, item in enumerate(items):
            if not isinstance(item, numbers.Real):
                raise ParameterError(f"{name}[{i}]", item, allowed)
            check_range(f"{name}[{i}]", item, allowed=allowed)
        return tuple(float(x) for x in items)


def _table(*params: Param) -> dict[str, Param]:
    return {p.name: p for p in params}


def _positive(name: str, units: str, doc: str, **kw: Any) -> Param:
    return Param(name, "float", doc, units, lo=0.0, lo_open=True, **kw)


def _nonnegative(name: str, units: str, doc: str, **kw: Any) -> Param:
    return Param(name, "float", doc, units, lo=0.0, **kw)


def _count(name: str, doc: str, lo: int = 1, hi: int = MAX_COUNT) -> Param:
    return Param(name, "int", doc, lo=lo, hi=hi)


def _flag(name: str, doc: str) -> Param:
    return Param(name, "bool", doc)


def _choice(name: str, choices: tuple[str, ...], doc: str) -> Param:
    return Param(name, "choice", doc, choices=choices)


#: the fields of :class:`maglevsim.Vehicle`, in case-file order
VEHICLE: dict[str, Param] = _table(
    _count("n_cars", "number of cars M"),
    _count("n_magnets", "number of magnets N per car"),
    _positive("car_length", "m", "car length l"),
    _positive("car_body_mass", "kg", "car-body mass m_s"),
    _positive("magnet_mass", "kg", "mass m_p of one magnet", per_magnet=True),
    _positive("primary_stiffness", "N/m", "magnetic (primary) suspension stiffness k_p",
              per_magnet=True),
    _nonnegative("primary_damping", "N s/m", "magnetic (primary) suspension damping c_p",
                 per_magnet=True),
    _positive("secondary_stiffness", "N/m", "secondary suspension stiffness k_s",
              per_magnet=True),
    _nonnegative("secondary_damping", "N s/m", "secondary suspension damping c_s",
                 per_magnet=True),
    _nonnegative("intercar_stiffness", "N/m", "stiffness k_v between adjacent cars"),
    _nonnegative("intercar_damping", "N s/m", "damping c_v between adjacent cars"),
    Param("magnet_positions", "floats", "distance of each magnet's centre behind its car's "
          "front (default: spread evenly)", "m", optional=True,
          rule="one per magnet, each in [0, car_length]"),
    _flag("pitch", "add the pitch of each car body"),
    _positive("pitch_inertia", "kg m^2", "car-body pitch inertia J_s (default: uniform body)",
              optional=True),
    _nonnegative("car_gap", "m", "distance between the rear of a car and the front of the "
                 "next"),
)

#: the fields of :class:`maglevsim.Guideway`, in case-file order
GUIDEWAY: dict[str, Param] = _table(
    _choice("span_type", SPAN_TYPES, "simply supported single span or two-span continuous "
            "beam"),
    _positive("span_length", "m", "span length L"),
    _positive("bending_stiffness", "N m^2", "bending stiffness EI"),
    _positive("mass_per_length", "kg/m", "mass per length m"),
    _count("n_modes", "number of retained modes per unit", 1, 200),
    Param("damping_ratio", "float", "modal damping ratio (of the first mode if viscous)",
          lo=0.0, hi=1.0, hi_open=True),
    _choice("damping_model", DAMPING_MODELS, "constant modal damping ratio, constant "
            "viscous damping, Rayleigh damping or a per-mode table"),
    Param("rayleigh_frequencies", "floats", "the two frequencies of Rayleigh damping "
          "(damping_model = 'rayleigh')", "Hz", optional=True, rule="two distinct values > 0"),
    Param("rayleigh_ratios", "floats", "the damping ratios at rayleigh_frequencies", "",
          optional=True, rule="two values in [0, 1)"),
    Param("damping_table", "floats", "damping ratio of each mode in frequency order "
          "(damping_model = 'table')", "", optional=True,
          rule="at least n_modes values, each in [0, 1)"),
)

#: the fields of :class:`maglevsim.SolverSettings`, in case-file order
SOLVER: dict[str, Param] = _table(
    _positive("dt", "s", "fixed RK4 step (default: chosen automatically)", optional=True,
              hint="leave out for the automatic step"),
    _flag("convective", "include the convective term v dw/dx in the primary damper"),
    _choice("start", START_MODES, "static equilibrium on a rigid approach, or rest"),
    Param("steady_tol", "float", "tolerance of the steady-state test", lo=0.0, hi=1.0,
          lo_open=True),
    _count("max_units", "cap on the number of units crossed", 2, 100000),
    _flag("accelerate", "extrapolate the entry states to their fixed point"),
    Param("iter_tol", "float", "interface-force tolerance of the iterated scheme, relative to "
          "the static load", lo=0.0, hi=1.0, lo_open=True),
    _count("max_iter", "cap on passes per step of the iterated scheme", 1, 10000),
    _flag("keep_history", "keep the vehicle's histories of the whole run"),
    _choice("kernel", KERNELS, "compiled core: auto (the 4-wide vector kernel for the passive "
            "model, else the scalar core), scalar, or vector"),
    _count("record_every", "keep every k-th step of the recorded histories in the result "
           "(1: every step)", 1, 1_000_000),
    _count("max_steps", "budget of RK4 steps: steps per unit x max_units (refused before the "
           "run beyond it)", 1, 10**15),
    _positive("max_memory", "bytes", "budget of memory for the run's set-up and recorded "
              "histories (refused before the run beyond it)"),
    _choice("support_record", SUPPORT_RECORDS, "recorded force, guideway input and "
            "accelerations at a magnet exactly on a support: the span it is leaving (left-hand "
            "limit) or the one it enters"),
)

@dataclass(frozen=True)
class Plausible:
    """A range of physically plausible values, with the reason for each bound.

    A value outside it is refused like an out-of-range one (a :class:`ParameterError`
    naming the parameter), on every path: the model classes (:func:`check_fields`), the
    case files (the same constructors) and :func:`maglevsim.simulate` (speed, speed_ratio).
    """

    lo: float | None
    hi: float | None
    units: str
    reason: str

    @property
    def words(self) -> str:
        """The allowed values in words, with the reason."""
        bounds = interval_words(self.lo, self.hi)
        return f"a plausible value {bounds} ({self.units}; {self.reason})"


#: Plausibility ranges: the one table. Each bound has its reason; "judgement" marks a bound
#: that is a choice of ours rather than a physical limit. Costs that depend on several
#: parameters at once (a tiny step from a stiff suspension, an EI typed 1000x too small, too
#: many modes, cars x magnets) are bounded by the run's budget instead
#: (:mod:`maglevsim.solver.budget`, ``max_steps`` / ``max_memory``), which names the parameter.
PLAUSIBLE: dict[str, Plausible] = {
    "speed": Plausible(
        0.1, 1000.0, "m/s",
        "judgement: 1000 m/s is 3x the speed of sound and 6x the fastest maglev run "
        "(603 km/h); below 0.1 m/s a 25 m unit takes over 4 minutes and the response is "
        "the static one"),
    "magnet_mass": Plausible(
        1e-3, 1e7, "kg",
        "judgement: a gram is orders of magnitude below any levitation magnet (and sqrt(k_p / "
        "m_p), hence the step count, explodes); 1e7 kg is 10,000 t, 100x a whole maglev car"),
    "car_body_mass": Plausible(
        None, 1e7, "kg",
        "judgement: 1e7 kg is 10,000 t per car, about 100x the heaviest rail vehicles; beyond "
        "it the static load and the deflection scale y_m lose their meaning"),
}


def check_plausible(param: str, value: Any, name: str | None = None) -> Any:
    """``value`` if it lies in :data:`PLAUSIBLE` ``[param]`` (or there is no entry), else
    raise :class:`ParameterError` naming ``name`` (default ``param``) and the reason.

    >>> check_plausible("speed", 200.0)
    200.0
    >>> try:
    ...     check_plausible("speed", 1e9)
    ... except ParameterError as exc:
    ...     print(str(exc)[:70])
    speed=1000000000.0 is not allowed: expected a plausible value >= 0.1 a
    """
    rng = PLAUSIBLE.get(param)
    if rng is None or value is None:
        return value
    v = float(value)
    if (rng.lo is not None and v < rng.lo) or (rng.hi is not None and v > rng.hi):
        raise ParameterError(param if name is None else name, value, rng.words, param=param)
    return value


#: the ``[preset_options]`` of a case file: the shape arguments of a preset function
PRESET_OPTIONS: dict[str, Param] = _table(
    VEHICLE["n_cars"],
    VEHICLE["n_magnets"],
    dataclasses.replace(GUIDEWAY["span_type"], name="guideway", doc="guideway unit"),
    Param("table1", "choice", "reading of Table 1: values of the car (divided among its N "
          "magnets) or of each magnet", choices=TABLE1_READINGS, optional=True),
)

#: case-file table -> its parameters
TABLES: dict[str, dict[str, Param]] = {"vehicle": VEHICLE, "guideway": GUIDEWAY,
                                       "solver": SOLVER}

#: the fields of Vehicle whose values are per magnet and scale with 1 / n_magnets
PER_MAGNET_FIELDS: tuple[str, ...] = tuple(p.name for p in VEHICLE.values() if p.per_magnet)

# kinds whose checked value is stored back in its canonical type (an integral float count
# becomes an int, a list of positions a tuple of floats); numbers are kept as given
_CANONICAL = ("int", "bool", "floats")


def check_fields(obj: Any, table: Mapping[str, Param]) -> None:
    """Check every field of the frozen dataclass ``obj`` against its entry in ``table``.

    Counts, flags and lists are stored back in their canonical type (``int``, ``bool``,
    ``tuple`` of ``float``); numbers are kept as given.

    Raises
    ------
    ParameterError
        For the first field, in table order, that is not allowed.
    """
    for p in table.values():
        value = getattr(obj, p.name)
        checked = p.check(value)
        if p.kind in _CANONICAL and checked is not value:
            object.__setattr__(obj, p.name, checked)
