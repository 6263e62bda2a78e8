"""Parameter checks the SR estimators share (their ``_parameter_constraints`` tables).

A check returns None when the value is fine, else what it must be (the table's helper,
:func:`symid._utils._params.check_params`, names the estimator and the parameter).
"""

from __future__ import annotations

import numpy as np

from symid.expr import resolve_functions


def check_functions(value):
    """A function set ``resolve_functions`` accepts."""
    try:
        resolve_functions(value)
    except ValueError as exc:
        return f"is invalid: {exc}"
    return None


def check_bool(value):
    """A bool (NumPy's too)."""
    return None if isinstance(value, (bool, np.bool_)) else "must be True or False"


def check_constants(value):
    """A sequence of finite numbers (the constants terminals draw from)."""
    try:
        arr = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        return "must be a sequence of numbers"
    return None if np.all(np.isfinite(arr)) else "must contain finite numbers only"
