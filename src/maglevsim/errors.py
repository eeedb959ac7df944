"""Exceptions and the boundary checks that raise them.

Every user mistake ends in a :class:`ParameterError` (a ``ValueError``) whose message names the
parameter, the value given and what is allowed; the CLI prints that message on one line and
exits with code 2. Numerical failure that is not the user's fault in an obvious way (a run that
diverges) raises :class:`SimulationDiverged`.

The ``check_*`` helpers are the checks themselves. The fields of the model classes are checked
through the table of parameters in :mod:`maglevsim.model.params`, which calls these helpers with its
own words for ``allowed``; function arguments (a speed, a window length) call them directly.
"""

from __future__ import annotations

import math
import numbers
import os
from collections.abc import Callable, Iterable, Mapping

import numpy as np

__all__ = [
    "MaglevsimError",
    "ParameterError",
    "SimulationDiverged",
    "BudgetExceeded",
    "check_positive",
    "check_nonnegative",
    "check_range",
    "check_choice",
    "check_int",
    "check_bool",
    "check_instance",
    "check_callable",
    "check_keywords",
    "check_numbers",
    "check_path",
    "brief",
    "interval_words",
    "choice_words",
    "Shown",
    "MISSING",
]

_KEEP = object()


class Shown:
    """A stand-in value whose text is shown verbatim in an error message."""

    def __init__(self, text: str):
        self.text = text

    def __str__(self) -> str:
        return self.text

    __repr__ = __str__

    def __reduce__(self):
        return (type(self), (self.text,))


#: the value shown in an error about an entry or option that was not given
MISSING = Shown("<missing>")


class MaglevsimError(Exception):
    """Base class of every error maglevsim raises on purpose."""


class ParameterError(MaglevsimError, ValueError):
    """A parameter has a value that is not allowed.

    The message reads ``<name>=<value> is not allowed: expected <allowed>``, preceded by
    ``<file>: `` when the value came from a case file. ``name`` says where the value came from:
    the library's parameter (``primary_stiffness``), a case file's dotted path
    (``vehicle.primary_stiffness``) or a command-line option (``--speed``). The error moves
    from one to the other in one call (:meth:`at`, :meth:`within`, :meth:`in_file`,
    :meth:`renamed`), each returning a new error with the same value and ``allowed``.

    Parameters
    ----------
    name : str
        Where the value came from, as the user wrote it (``primary_stiffness``, ``--speed``).
    value : object
        The offending value.
    allowed : str
        What would have been accepted, in words (``"a finite number > 0"``).
    param : str, optional
        The library's name of the parameter (default: ``name``); kept when the error is renamed.
    file : str or path-like, optional
        The case file the value was read from.

    Examples
    --------
    >>> err = ParameterError("speed", -3.0, "a finite number > 0")
    >>> str(err.at("--speed"))
    '--speed=-3.0 is not allowed: expected a finite number > 0'
    >>> moved = ParameterError("magnet_mass", 0.0, "a finite number > 0").within("vehicle")
    >>> str(moved.in_file("case.toml")), moved.param
    ('case.toml: vehicle.magnet_mass=0.0 is not allowed: expected a finite number > 0', \
'magnet_mass')
    """

    def __init__(self, name: str, value: object, allowed: str, param: str | None = None,
                 file: str | os.PathLike | None = None):
        self.name = name
        self.value = value
        self.allowed = allowed
        self.param = name if param is None else param
        self.file = None if file is None else os.fspath(file)
        text = f"{name}={_fmt(value)} is not allowed: expected {allowed}"
        super().__init__(text if self.file is None else f"{self.file}: {text}")

    def __reduce__(self):
        # picklable (errors raised in worker processes reach the parent intact)
        return (type(self), (self.name, self.value, self.allowed, self.param, self.file))

    def at(self, name: str, value: object = _KEEP) -> ParameterError:
        """The same error, located at ``name`` (a case-file path, a command-line option).

        Parameters
        ----------
        name : str
            The new location (``"--speed"``, ``"solver.dt"``).
        value : object, optional
            The value as the user gave it there (default: unchanged).
        """
        value = self.value if value is _KEEP else value
        return type(self)(name, value, self.allowed, self.param, self.file)

    def within(self, table: str, values: Mapping[str, object] | None = None) -> ParameterError:
        """The same error under a case-file table: ``n_modes`` -> ``guideway.n_modes``.

        Parameters
        ----------
        table : str
            The table's dotted path (``"vehicle"``).
        values : mapping of str to object, optional
            The table's entries as written; the entry of this error's name is shown instead
            of the value the library saw (``0`` as written, not ``0.0``).
        """
        value = (values or {}).get(self.name, self.value)
        return self.at(f"{table}.{self.name}", value)

    def in_file(self, path: str | os.PathLike) -> ParameterError:
        """The same error, read from the case file ``path`` (the message starts with it)."""
        return type(self)(self.name, self.value, self.allowed, self.param, path)

    def renamed(self, names: Mapping[str, str],
                values: Mapping[str, object] | None = None) -> ParameterError:
        """The error located at ``names[self.name]`` if there is one, else ``self``.

        The command line's one call: ``raise exc.renamed({"n_modes": "--modes"})``.

        Parameters
        ----------
        names : mapping of str to str
            Current location -> new location (``{"speed": "--speed"}``).
        values : mapping of str to object, optional
            Current location -> the value as the user wrote it, shown instead of the value the
            library saw (``{"address": "tcp://host:8786"}``).
        """
        if self.name not in names:
            return self
        values = values or {}
        return self.at(names[self.name], values.get(self.name, self.value))


class SimulationDiverged(MaglevsimError, RuntimeError):
    """The time integration produced non-finite or runaway values."""


def _fmt(value: object) -> str:
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else str(value)
    if isinstance(value, str):
        return repr(value)
    return str(value)


def _as_float(name: str, value: object, allowed: str | None) -> float:
    """``float(value)`` if ``value`` is a finite real number.

    Python and numpy real scalars (``numbers.Real``) are numbers; bools, strings (even
    numeric ones: ``"45700"``), ``Decimal``, complex numbers and arrays are not.
    """
    allowed = "a finite number" if allowed is None else allowed
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise ParameterError(name, brief(value), allowed)
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, value, allowed) from None
    if not math.isfinite(x):
        raise ParameterError(name, value, allowed)
    return x


def interval_words(lo: float | None = None, hi: float | None = None, *, lo_open: bool = False,
                   hi_open: bool = False) -> str:
    """``">= 0 and < 1"``: the interval of :func:`check_range` in words (empty if unbounded)."""
    left = "" if lo is None else f"{'>' if lo_open else '>='} {lo:g}"
    right = "" if hi is None else f"{'<' if hi_open else '<='} {hi:g}"
    return " and ".join(s for s in (left, right) if s)


def check_positive(name: str, value: object, *, allowed: str | None = None) -> float:
    """Return ``value`` as float if it is finite and > 0, else raise :class:`ParameterError`."""
    return check_range(name, value, 0.0, lo_open=True, allowed=allowed)


def check_nonnegative(name: str, value: object, *, allowed: str | None = None) -> float:
    """Return ``value`` as float if it is finite and >= 0, else raise :class:`ParameterError`."""
    return check_range(name, value, 0.0, allowed=allowed)


def check_range(
    name: str,
    value: object,
    lo: float | None = None,
    hi: float | None = None,
    *,
    lo_open: bool = False,
    hi_open: bool = False,
    allowed: str | None = None,
) -> float:
    """Return ``value`` as float if it is a finite number in the stated interval.

    Parameters
    ----------
    name : str
        Parameter name for the error message.
    value : object
        The value to check (bools and strings are refused).
    lo, hi : float, optional
        Bounds (``None``: unbounded on that side).
    lo_open, hi_open : bool
        Exclude the bound itself.
    allowed : str, optional
        The words of every error message (default: ``"a finite number"`` and the interval).

    Raises
    ------
    ParameterError
    """
    if allowed is None:  # the same words for a value of the wrong type and one out of range
        allowed = " ".join(s for s in ("a finite number", interval_words(
            lo, hi, lo_open=lo_open, hi_open=hi_open)) if s)
    x = _as_float(name, value, allowed)
    bad = (
        (lo is not None and (x < lo or (lo_open and x == lo)))
        or (hi is not None and (x > hi or (hi_open and x == hi)))
    )
    if bad:
        raise ParameterError(name, value, allowed)
    return x


def check_int(name: str, value: object, lo: int = 1, hi: int | None = None, *,
              allowed: str | None = None) -> int:
    """Return ``value`` as int if it is an integer in ``[lo, hi]`` (integral floats accepted)."""
    if allowed is None:
        allowed = f"an integer >= {lo}" + ("" if hi is None else f" and <= {hi}")
    integral = isinstance(value, (int, np.integer)) or (
        isinstance(value, (float, np.floating)) and float(value).is_integer())
    if isinstance(value, (bool, np.bool_)) or not integral:
        raise ParameterError(name, brief(value), allowed)
    n = int(value)  # type: ignore[call-overload]  # an int or integral float: checked above
    if n < lo or (hi is not None and n > hi):
        raise ParameterError(name, value, allowed)
    return n


def check_bool(name: str, value: object, *, allowed: str | None = None) -> bool:
    """Return ``value`` if it is a bool (numpy bools accepted), else raise."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise ParameterError(name, brief(value), "true or false" if allowed is None else allowed)


def choice_words(choices: Iterable[str]) -> str:
    """``"one of 'a', 'b'"``."""
    return "one of " + ", ".join(repr(c) for c in choices)


def check_choice(name: str, value: object, choices: Iterable[str], *,
                 allowed: str | None = None) -> str:
    """Return ``value`` if it is one of ``choices`` (suggesting the nearest one otherwise)."""
    import difflib

    choices = list(choices)
    if isinstance(value, str) and value in choices:
        return value
    hint = ""
    if isinstance(value, str):
        close = difflib.get_close_matches(value, choices, n=1)
        if close:
            hint = f" (did you mean {close[0]!r}?)"
    raise ParameterError(name, brief(value), (choice_words(choices) if allowed is None
                                              else allowed) + hint)


# ------------------------------------------------------------------ arguments of the API
_PLAIN = (str, bytes, bool, int, float, complex, type(None), np.generic)


def brief(value: object) -> object:
    """``value`` itself if it is short and plain, else a :class:`Shown` of its type.

    What an error message shows of a value: a number or a string as it is (``'45700'``), an
    object by its type (``<Guideway>``, ``<function <lambda>>``), not its whole repr.
    """
    if isinstance(value, (*_PLAIN, numbers.Number, Shown)):
        text = repr(value) if isinstance(value, (str, bytes)) else str(value)
        return value if len(text) <= 80 else Shown(text[:77] + "...")
    if isinstance(value, (list, tuple)) and len(value) <= 8 and all(
            isinstance(v, _PLAIN) for v in value) and len(str(value)) <= 80:
        return value
    if callable(value) and hasattr(value, "__qualname__") and not isinstance(value, type):
        return Shown(f"<function {value.__qualname__}>")
    if isinstance(value, np.ndarray):
        return Shown(f"<array of shape {value.shape}, dtype {value.dtype}>")
    return Shown(f"<{type(value).__name__}>")


def check_instance(name: str, value: object, cls: type | tuple[type, ...], allowed: str,
                   *, optional: bool = False) -> object:
    """Return ``value`` if it is an instance of ``cls`` (or ``None`` if ``optional``)."""
    if (value is None and optional) or isinstance(value, cls):
        return value
    raise ParameterError(name, brief(value), allowed)


def check_callable(name: str, value: object, allowed: str, *,
                   optional: bool = True) -> Callable | None:
    """Return ``value`` if it is callable (or ``None`` if ``optional``), else raise."""
    if (value is None and optional) or callable(value):
        return value
    raise ParameterError(name, brief(value), allowed)


def check_keywords(where: str, given: Iterable[str], known: Iterable[str]) -> None:
    """Refuse the first keyword of ``given`` that is not in ``known`` (with a did-you-mean).

    The error names the keyword; its value is shown as ``<unknown keyword>``.
    """
    import difflib

    known = list(known)
    for key in given:
        if key not in known:
            close = difflib.get_close_matches(str(key), known, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ParameterError(str(key), Shown("<unknown keyword>"),
                                 f"a keyword of {where}: {', '.join(known)}{hint}")


def check_numbers(name: str, value: object, lo: float | None = None, hi: float | None = None,
                  *, lo_open: bool = False, hi_open: bool = False, allowed: str,
                  scalar: bool = False) -> list[float]:
    """A non-empty list (tuple, 1-D array) of finite numbers in an interval, as floats.

    Each element is checked as :func:`check_range` checks a number (no strings, no bools).
    The error names the list (so that it can be renamed: ``speed`` -> ``--speed``) and shows
    the list or the offending element (``speed=nan``). ``scalar=True`` also accepts one
    number (a list of one).
    """
    if isinstance(value, np.ndarray) and value.ndim <= 1:
        items = value.reshape(-1).tolist()
    elif scalar and isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_)):
        items = [value]
    elif isinstance(value, (list, tuple, range)) or (
            isinstance(value, Iterable) and not isinstance(value, (str, bytes, Mapping, set,
                                                                   frozenset, np.ndarray))):
        items = list(value)
    else:
        raise ParameterError(name, brief(value), allowed)
    if not items:
        raise ParameterError(name, brief(value), allowed)
    for x in items:
        check_range(name, x, lo, hi, lo_open=lo_open, hi_open=hi_open, allowed=allowed)
    return [float(x) for x in items]


def check_path(name: str, value: object, allowed: str) -> object:
    """Return ``value`` if it is a ``str`` or ``os.PathLike`` (not empty), else raise."""
    if isinstance(value, os.PathLike) or (isinstance(value, str) and value):
        return value
    raise ParameterError(name, brief(value), allowed)


class BudgetExceeded(ParameterError):
    """A run would exceed its budget of steps or memory (:mod:`maglevsim.solver.budget`); raised
    before the run, naming the parameter that drives the cost."""
