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
from symid.data._derivatives import DERIVATIVES


def is_int(value, low: int) -> bool:
    """An integer (not a bool) of at least ``low``."""
    return isinstance(value, int | np.integer) and not isinstance(value, bool) and value >= low


def _names(value) -> bool:
    """A sequence of strings (a list in a file; any sequence or array in Python)."""
    return (isinstance(value, Sequence | np.ndarray) and not isinstance(value, str)
            and all(isinstance(v, str) for v in value))


def _positive(value) -> bool:
    return (isinstance(value, Real) and not isinstance(value, bool) and math.isfinite(value)
            and value > 0)


def _fail(where: str, name: str, what: str, value) -> None:
    raise ValueError(f"{where}{name} must be {what}, got {value!r}")


def check_choice(where: str, name: str, value, choices) -> None:
    """``value`` is one of ``choices`` (hashable strings)."""
    if not (isinstance(value, str) and value in choices):
        _fail(where, name, f"one of {list(choices)}", value)


def check_int(where: str, name: str, value, low: int) -> None:
    if not is_int(value, low):
        _fail(where, name, f"an integer >= {low}", value)


def check_optional_names(where: str, name: str, value) -> None:
    """``None`` or a list of names."""
    if value is not None and not _names(value):
        _fail(where, name, "a list of names", value)


def check_state_space(model, where: str = "") -> None:
    """The settings of a :class:`StateSpaceModel` that need no data."""
    check_choice(where, "target", model.target, ("next", "delta", "derivative"))
    if not (isinstance(model.integrator, str) and model.integrator in integrate.SCHEMES):
        _fail(where, "integrator", f"a known integrator, one of {sorted(integrate.SCHEMES)}",
              model.integrator)
    check_int(where, "substeps", model.substeps, 1)
    check_choice(where, "derivative", model.derivative, DERIVATIVES)
    cutoff = model.filter_cutoff
    if cutoff is not None and not _positive(cutoff):
        _fail(where, "filter_cutoff", "a positive number of Hz or None", cutoff)
    check_optional_names(where, "states", model.states)
    inputs = model.model_inputs
    if inputs is not None and not (isinstance(inputs, dict)
                                   and all(_names(v) for v in inputs.values())):
        _fail(where, "model_inputs", "a mapping of a state to a list of column names", inputs)
    check_int(where, "random_state", model.random_state, 0)
    check_fitting(model, where)


def check_fitting(model, where: str = "") -> None:
    """The selection and refinement settings both dynamic models share."""
    fraction = model.validation_fraction
    if not (isinstance(fraction, Real) and not isinstance(fraction, bool)
            and 0 <= fraction < 1):
        _fail(where, "validation_fraction", "a number in [0, 1)", fraction)
    if model.refine not in (None, "simulation"):
        _fail(where, "refine", "'simulation' or None", model.refine)
    check_int(where, "refine_horizon", model.refine_horizon, 1)
    if not isinstance(model.joint_selection, bool | np.bool_):
        _fail(where, "joint_selection", "True or False", model.joint_selection)
    tol = model.selection_tolerance
    if not (isinstance(tol, Real) and not isinstance(tol, bool) and 0 <= tol <= 1):
        _fail(where, "selection_tolerance", "a number in [0, 1]", tol)


def check_narx(model, where: str = "") -> None:
    """The settings of a :class:`NARXModel` that need no data."""
    check_int(where, "ny", model.ny, 1)
    check_int(where, "nu", model.nu, 0)
    check_choice(where, "target", model.target, ("next", "delta"))
    check_optional_names(where, "outputs", model.outputs)
    check_int(where, "random_state", model.random_state, 0)
    check_fitting(model, where)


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
