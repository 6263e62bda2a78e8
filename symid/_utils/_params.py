"""Declarative parameter checks: one table per estimator, one helper that explains."""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass


@dataclass(frozen=True)
class Interval:
    """A numeric range of finite numbers; ``None`` leaves a side unbounded."""

    kind: type
    low: float | None = None
    high: float | None = None
    closed: str = "both"
    allow_none: bool = False

    def accepts(self, value) -> bool:
        if value is None:
            return self.allow_none
        if self.kind is int:
            if isinstance(value, bool) or not isinstance(value, numbers.Integral):
                return False
        elif (isinstance(value, bool) or not isinstance(value, numbers.Real)
              or not math.isfinite(value)):
            return False
        lo_ok = self.low is None or (value >= self.low if self.closed in ("both", "left")
                                     else value > self.low)
        hi_ok = self.high is None or (value <= self.high if self.closed in ("both", "right")
                                      else value < self.high)
        return bool(lo_ok and hi_ok)

    def describe(self) -> str:
        name = "an int" if self.kind is int else "a real number"
        left = "[" if self.closed in ("both", "left") and self.low is not None else "("
        right = "]" if self.closed in ("both", "right") and self.high is not None else ")"
        lo = "-inf" if self.low is None else self.low
        hi = "inf" if self.high is None else self.high
        extra = " or None" if self.allow_none else ""
        return f"{name} in {left}{lo}, {hi}{right}{extra}"


def check_params(owner: str, params: dict, table: dict) -> None:
    """Raise ``ValueError`` naming the first parameter that is out of its range.

    Parameters
    ----------
    owner : str
        Name of the estimator, for the message.
    params : dict
        Parameter values (``estimator.get_params()``).
    table : dict of str to Interval or callable
        A callable returns an error text, or ``None`` when the value is fine.
    """
    for name, rule in table.items():
        value = params[name]
        if isinstance(rule, Interval):
            if not rule.accepts(value):
                raise ValueError(
                    f"{owner}: parameter {name!r} must be {rule.describe()}, got {value!r}"
                )
        else:
            problem = rule(value)
            if problem:
                raise ValueError(f"{owner}: parameter {name!r} {problem}, got {value!r}")


def check_n_jobs(value):
    """A parameter check of ``n_jobs``: None when it is None or a non-zero int (-1: all
    cores), else what it must be."""
    if value is None or (isinstance(value, int) and not isinstance(value, bool) and value != 0):
        return None
    return "must be None or a non-zero int (-1: all cores)"
