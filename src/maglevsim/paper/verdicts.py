"""Verdicts on the paper's claims from stated rules on the numbers (no prose decides).

Every claim of :func:`maglevsim.paper.reproduce.check_claims` names one rule of :data:`RULES` and
the numbers it is applied to (:attr:`maglevsim.paper.reproduce.Claim.numbers`); :func:`judge` gives
the verdict, so a test can recompute every verdict from the report's own numbers.

The tolerances are stated with each rule and are judgements where the paper gives no number:

* A number the paper prints with one decimal ("about 1.7 at 0.6", "1.5 at 0.4") is matched
  within half a unit of that decimal, :data:`PRINTED_DIGIT_TOL` = 0.05, for the value and the
  location alike (the paper's figures cannot be read more finely than their printed digit).
* "Good agreement" (coupled vs uncoupled): relative difference at most
  :data:`AGREEMENT_TOL` = 5 %.
* "Almost the same" (4 vs 8 magnets): relative difference at most :data:`SAME_TOL` = 10 %.
* "Remains the same" (maximum deflection vs number of cars): spread at most 5 %
  (:data:`AGREEMENT_TOL`).
* "Decreases" (a PSD line as cars are added): each step lower by more than
  :data:`DECREASE_TOL` = 1 % (a change below that is called flat).
* An explanation ("because of the intercar restraints") is confirmed when the
  counter-experiment without the cause removes at least :data:`CAUSE_SHARE` = half of the
  effect.

This module is physics-side: numpy only.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

__all__ = ["CONFIRMED", "NOT_CONFIRMED", "NOT_CHECKABLE", "VERDICTS", "RULES", "judge",
           "PRINTED_DIGIT_TOL", "AGREEMENT_TOL", "SAME_TOL", "DECREASE_TOL", "CAUSE_SHARE",
           "peak_at", "at_most", "at_least", "all_below", "decreasing", "increasing",
           "not_all_decreasing", "all_true", "not_checkable", "rule_text"]

CONFIRMED = "confirmed"
NOT_CONFIRMED = "not confirmed"
NOT_CHECKABLE = "not checkable"
VERDICTS = (CONFIRMED, NOT_CONFIRMED, NOT_CHECKABLE)

#: half a unit of a number printed with one decimal (judgement: the printed digit)
PRINTED_DIGIT_TOL = 0.05
#: "good agreement", "remains the same" (judgement: the paper gives no number)
AGREEMENT_TOL = 0.05
#: "almost the same order" (judgement)
SAME_TOL = 0.10
#: a step smaller than this (relative) is flat, not a decrease (judgement)
DECREASE_TOL = 0.01
#: share of an effect the counter-experiment must remove for the cause to be confirmed
CAUSE_SHARE = 0.5


def _v(ok: bool) -> str:
    return CONFIRMED if bool(ok) else NOT_CONFIRMED


def peak_at(value: float, location: float, paper_value: float, paper_location: float,
            value_tol: float = PRINTED_DIGIT_TOL,
            location_tol: float = PRINTED_DIGIT_TOL) -> str:
    """Confirmed iff ``|value - paper_value| <= value_tol`` and
    ``|location - paper_location| <= location_tol``."""
    return _v(abs(value - paper_value) <= value_tol + 1e-12
              and abs(location - paper_location) <= location_tol + 1e-12)


def at_most(value: float, limit: float) -> str:
    """Confirmed iff ``value <= limit``."""
    return _v(value <= limit)


def at_least(value: float, limit: float) -> str:
    """Confirmed iff ``value >= limit``."""
    return _v(value >= limit)


def all_below(values: Sequence[float], references: Sequence[float]) -> str:
    """Confirmed iff every ``values[i] < references[i]``."""
    a, b = np.asarray(values, float), np.asarray(references, float)
    return _v(a.size > 0 and bool(np.all(a < b)))


def decreasing(values: Sequence[float], tol: float = DECREASE_TOL) -> str:
    """Confirmed iff each value is below the one before by more than ``tol`` (relative)."""
    a = np.asarray(values, float)
    return _v(a.size > 1 and bool(np.all(a[1:] < (1.0 - tol) * a[:-1])))


def increasing(values: Sequence[float], tol: float = DECREASE_TOL) -> str:
    """Confirmed iff each value is above the one before by more than ``tol`` (relative)."""
    a = np.asarray(values, float)
    return _v(a.size > 1 and bool(np.all(a[1:] > (1.0 + tol) * a[:-1])))


def not_all_decreasing(series: Sequence[Sequence[float]], tol: float = DECREASE_TOL) -> str:
    """Confirmed ("the trend is less clear") iff at least one of the series is not
    :func:`decreasing`."""
    return _v(any(decreasing(s, tol) == NOT_CONFIRMED for s in series))


def all_true(flags: Sequence[bool]) -> str:
    """Confirmed iff every flag is true (and there is at least one)."""
    return _v(len(flags) > 0 and all(bool(f) for f in flags))


def not_checkable(**_: object) -> str:
    """Always "not checkable" (the reference the claim needs is not available)."""
    return NOT_CHECKABLE


#: rule name -> (function, the rule in words)
RULES: dict[str, tuple[Callable[..., str], str]] = {
    "peak_at": (peak_at, "|value - paper| <= {value_tol:g} and |location - paper| <= "
                         "{location_tol:g}"),
    "at_most": (at_most, "value <= {limit:g}"),
    "at_least": (at_least, "value >= {limit:g}"),
    "all_below": (all_below, "every value below its reference"),
    "decreasing": (decreasing, "each step lower by more than {tol:.0%}"),
    "increasing": (increasing, "each step higher by more than {tol:.0%}"),
    "not_all_decreasing": (not_all_decreasing,
                           "at least one series does not fall by more than {tol:.0%} a step"),
    "all_true": (all_true, "every condition holds"),
    "not_checkable": (not_checkable, "no reference available"),
}

_DEFAULTS = {"value_tol": PRINTED_DIGIT_TOL, "location_tol": PRINTED_DIGIT_TOL,
             "tol": DECREASE_TOL}


def judge(rule: str, numbers: dict) -> str:
    """The verdict of rule ``rule`` (a key of :data:`RULES`) on ``numbers`` (its keywords)."""
    fn, _ = RULES[rule]
    return fn(**numbers)


def rule_text(rule: str, numbers: dict) -> str:
    """The rule in words, with its tolerances filled in."""
    _, text = RULES[rule]
    return text.format(**{**_DEFAULTS, **numbers})
