"""Checks of a dynamic model's settings and saved attributes, before fitting or loading.

Each check names the setting, prefixed by ``where`` (the key path in a model file,
e.g. ``"params."``), so a bad value in a file is reported by its key.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from numbers import Real

import numpy as np

from symid import integrate
from symid.data import DERIVATIVES
from symid.dynamics._angle_encoding import ENCODINGS


def is_int(value, low: int) -> bool:
    """An integer (not a bool) of at least ``low``."""
    return isinstance(value, int | np.integer) and not isinstance(value, bool) and bool(
        value >= low)


def _names(value) -> bool:
    """A sequence of strings (a list in a file; any sequence or array in Python)."""
    return (isinstance(value, Sequence | np.ndarray) and not isinstance(value, str)
            and all(isinstance(v, str) for v in value))


def _positive(value) -> bool:
    return (isinstance(value, Real) and not isinstance(value, bool) and math.isfinite(value)
            and value > 0)  # type: ignore[operator]  # the stubs' Real compares with Real


def _fail(where: str, name: str, what: str, value) -> None:
    raise ValueError(f"{where}{name} must be {what}, got {value!r}")


# ------------------------------------------------------------ rules of the tables
# A rule returns None for a good value, else what the value must be.
def one_of(choices):
    def rule(value):
        ok = (value is None and None in choices) or (isinstance(value, str) and value in choices)
        return None if ok else f"one of {list(choices)}"
    return rule


def integer(low: int):
    return lambda value: None if is_int(value, low) else f"an integer >= {low}"


def number(test, text: str):
    def rule(value):
        ok = isinstance(value, Real) and not isinstance(value, bool) and test(value)
        return None if ok else text
    return rule


def _flag(value):
    return None if isinstance(value, bool | np.bool_) else "True or False"


def _optional_names(value):
    return None if value is None or _names(value) else "a list of names"


def _positive_or_none(value):
    return None if value is None or _positive(value) else "a positive number of Hz or None"


def _model_inputs(value):
    ok = value is None or (isinstance(value, dict) and all(_names(v) for v in value.values()))
    return None if ok else "a mapping of a state to a list of column names"


def _integrator(value):
    ok = isinstance(value, str) and value in integrate.SCHEMES
    return None if ok else f"a known integrator, one of {sorted(integrate.SCHEMES)}"


FITTING = {
    "validation_fraction": number(lambda v: 0 <= v < 1, "a number in [0, 1)"),
    "refine": lambda v: (None if v is None or (isinstance(v, str) and v == "simulation")
                         else "'simulation' or None"),
    "refine_horizon": integer(1),
    "joint_selection": _flag,
    "selection_tolerance": number(lambda v: 0 <= v <= 1, "a number in [0, 1]"),
}
"""The selection and refinement settings both dynamic models share."""

STATE_SPACE = {
    "target": one_of(("next", "delta", "derivative")),
    "integrator": _integrator,
    "substeps": integer(1),
    "derivative": one_of(DERIVATIVES),
    "filter_cutoff": _positive_or_none,
    "states": _optional_names,
    "model_inputs": _model_inputs,
    "random_state": integer(0),
    "angle_encoding": one_of(ENCODINGS),
    **FITTING,
}
"""The settings of a :class:`StateSpaceModel` that need no data."""

NARX = {
    "ny": integer(1),
    "nu": integer(0),
    "target": one_of(("next", "delta")),
    "outputs": _optional_names,
    "random_state": integer(0),
    **FITTING,
}
"""The settings of a :class:`NARXModel` that need no data."""


def check_table(model, table: dict, where: str = "") -> None:
    """Every setting of ``table`` (name -> rule) on ``model``; ValueError naming the
    first bad one (prefixed by ``where``)."""
    for name, rule in table.items():
        value = getattr(model, name)
        what = rule(value)
        if what:
            _fail(where, name, what, value)


def check_state_space(model, where: str = "") -> None:
    """The settings of a :class:`StateSpaceModel` that need no data."""
    check_table(model, STATE_SPACE, where)
    if model.angle_encoding == "sincos" and model.target == "next":
        raise ValueError(f"{where}angle_encoding='sincos' needs target='delta' or "
                         "'derivative': an angle's next value needs the angle itself, which "
                         "the encoded models see only as its sine and cosine")


def check_narx(model, where: str = "") -> None:
    """The settings of a :class:`NARXModel` that need no data."""
    check_table(model, NARX, where)


def check_meta(meta: dict, names: tuple[str, ...], where: str = "meta.") -> None:
    """The saved fitted attributes: known keys only, lists of names, a positive ``Ts_``."""
    known = {*names, "Ts_", "selection_"}
    unknown = sorted(set(meta) - known)
    if unknown:
        raise ValueError(f"{where.rstrip('.')} has unknown key(s) {unknown}; known: "
                         f"{sorted(known)}")
    for key in names:
        if key not in meta:
            raise ValueError(f"{where}{key} is missing")
        if not _names(meta[key]):
            _fail(where, key, "a list of names", meta[key])
    if not _positive(meta.get("Ts_")):
        _fail(where, "Ts_", "a positive number of seconds", meta.get("Ts_"))
    if not isinstance(meta.get("selection_", {}), dict):
        _fail(where, "selection_", "a mapping", meta["selection_"])
