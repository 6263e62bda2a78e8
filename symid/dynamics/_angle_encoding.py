"""Angles enter a model's search as their sine and cosine, so every model is periodic in them.

A model that uses a periodic state ``theta`` directly jumps where the log wraps it: a
term ``-1.45*theta`` in a cart-pole's angular acceleration changes by 9 rad/s between
``theta = pi`` and ``theta = -pi``, the upright state a swing-up must hold.  With
``angle_encoding="sincos"`` the regressor is fitted on the columns ``sin_theta`` and
``cos_theta`` in place of ``theta``; its expressions are then rewritten in ``theta``
(:func:`decode`), so the fitted model predicts, differentiates, compiles and prints in the
state's own name like any other.
"""

from __future__ import annotations

import numpy as np

from symid._utils._model_estimator import LinearModelEstimatorMixin
from symid.expr import Call, Expr, LinearModel, Var

ENCODINGS = ("raw", "sincos")


def check_symbolic(regressor) -> None:
    """TypeError unless ``regressor`` is a symid SR estimator (its fitted ``model_`` is a
    :class:`~symid.expr.LinearModel`, whose expressions can be rewritten in the angles)."""
    if not isinstance(regressor, LinearModelEstimatorMixin):
        raise TypeError(f"angle_encoding='sincos' needs a symbolic regressor (a symid SR "
                        f"estimator, whose expressions are rewritten in the angles); got "
                        f"{type(regressor).__name__}")


def encoding_names(angles, taken) -> dict[str, tuple[str, str]]:
    """``{angle: (sine column, cosine column)}``, names ``sin_<angle>``/``cos_<angle>``
    made unique against ``taken`` (underscores appended)."""
    used, out = set(taken), {}
    for a in angles:
        pair = []
        for function in ("sin", "cos"):
            name = f"{function}_{a}"
            while name in used:
                name += "_"
            used.add(name)
            pair.append(name)
        out[a] = (pair[0], pair[1])
    return out


def encoded_columns(columns, names: dict) -> list[str]:
    """``columns`` with each encoded angle replaced by its sine and cosine columns."""
    out: list[str] = []
    for c in columns:
        out.extend(names[c] if c in names else (c,))
    return out


def add_encoded(X, names: dict):
    """The regression frame ``X`` with the sine and cosine columns of every angle added."""
    if not names:
        return X
    extra = {}
    for a, (s, c) in names.items():
        values = X[a].to_numpy(dtype=float)
        extra[s], extra[c] = np.sin(values), np.cos(values)
    return X.assign(**extra)


def decode(linear: LinearModel, columns, names: dict) -> LinearModel:
    """``linear`` (over the encoded columns) rewritten over ``columns``: ``sin_theta``
    becomes ``sin(theta)`` and ``cos_theta`` becomes ``cos(theta)``."""
    mapping: dict[str, Expr] = {}
    for a, (s, c) in names.items():
        mapping[s] = Call("sin", (Var(a),))
        mapping[c] = Call("cos", (Var(a),))
    return linear.substituted(list(columns), mapping)
