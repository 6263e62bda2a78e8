"""Searches of a transformed target: ``g(y)`` linear in features, ``y`` a function of them.

An SR model of symid is linear in its features, so ``y = sqrt(a**2 + b**2)``,
``y = m / sqrt(1 - v**2/c**2)``, ``y = exp(-x**2/2)/s`` or ``y = 1/(1/a + 1/b)`` each
needs one deep feature that no single mutation leads to.  But ``y**2``, ``1/y**2``,
``log y`` and ``1/y`` of them are sums of small terms, which the search finds at once.
With ``target_transforms`` a fit that is not exact also searches ``g(y)`` for each
transform ``g`` (on the fit rows, with an even share of the time left), and the model
found, ``g(y) = b0 + sum c_i f_i``, joins the front's candidates as one feature
``g^-1(b0 + sum c_i f_i)`` whose coefficient least squares fits on ``y``:

=================  ==================  ==========================
transform          searched target     feature
=================  ==================  ==========================
``square``         ``y**2``            ``sqrt(S)``
``inverse``        ``1/y``             ``1/S``
``inverse_square`` ``1/y**2``          ``1/sqrt(S)``
``log``            ``log|y|``          ``exp(S)``
=================  ==================  ==========================

A transform is searched only when ``y`` keeps one sign and stays away from 0 (the
target is then ``g(|y|)`` and the sign goes into the coefficient).  The front judges
the transformed models by their error on ``y`` like every other candidate, so a
transform that does not help costs only its time.  Interval arithmetic cannot bound
``1/S`` over the input box when the terms of ``S`` nearly cancel (it does not know
they are correlated), so the feature is checked by sampling instead: ``S`` must keep
one sign, at least ``SIGN_MARGIN`` of its largest magnitude away from 0, on the
training rows and on ``BOX_SAMPLES`` points drawn in the box of the domain check
(``exp(S)`` must stay finite there).  This is the idea of AI Feynman's target
transformations (Udrescu and Tegmark, 2020), written for symid's linear models.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from symid.expr import Call, Const, Expr
from symid.sr.core._final import QUANTUM_REL, lstsq_fit, search_box
from symid.sr.core._working_set import evaluate_blocks

TRANSFORMS = ("square", "inverse", "inverse_square", "log")
"""The transforms ``target_transforms`` may name."""
MIN_RATIO = 1e-6
"""A target is transformed only when ``min|y| >= MIN_RATIO * max|y|`` (and one sign)."""
SIGN_MARGIN = 1e-6
"""The inner sum of a transformed feature stays this fraction of its largest magnitude
away from 0."""
BOX_SAMPLES = 4096
"""Points of the box on which a transformed feature is checked."""


def as_transforms(value) -> tuple[str, ...]:
    """``value`` (a name or a sequence of names) as a tuple of names, in order, once each."""
    return tuple(dict.fromkeys((value,) if isinstance(value, str) else tuple(value)))


def check_transforms(value):
    """None if ``value`` names transforms of :data:`TRANSFORMS` only, else what is wrong
    (a parameter check of :func:`symid._utils._params.check_params`)."""
    try:
        names = as_transforms(value)
    except TypeError:
        return f"must be a sequence of {TRANSFORMS}"
    for name in names:
        if name not in TRANSFORMS:
            return f"has the unknown transform {name!r}; choose from {TRANSFORMS}"
    return None


def transformed_target(name: str, y: np.ndarray) -> np.ndarray | None:
    """``g(|y|)`` for transform ``name``, or None when ``y`` changes sign or comes near 0."""
    a = np.abs(np.asarray(y, dtype=float))
    if not (np.all(y > 0) or np.all(y < 0)) or a.min() < MIN_RATIO * a.max():
        return None
    with np.errstate(all="ignore"):
        out = {"square": a**2, "inverse": 1.0 / a, "inverse_square": a**-2.0,
               "log": np.log(a)}[name]
    return out if np.all(np.isfinite(out)) and np.ptp(out) > 0 else None


def inner_sum(result) -> Expr:
    """``b0 + sum c_i f_i`` of a search result, as one tree."""
    terms: list[Expr] = [Call("*", (Const(float(c)), f))
                         for c, f in zip(result.coefficients, result.features, strict=True)]
    tree: Expr = Const(float(result.intercept))
    for t in terms:
        tree = Call("+", (tree, t))
    return tree


def outer(name: str, inner: Expr) -> Expr:
    """The feature ``g^-1(inner)`` of transform ``name`` (up to sign and scale)."""
    if name == "square":
        return Call("sqrt", (inner,))
    if name == "inverse":
        return Call("/", (Const(1.0), inner))
    if name == "inverse_square":
        return Call("/", (Const(1.0), Call("sqrt", (inner,))))
    return Call("exp", (inner,))


def sampled_safe(name: str, inner: Expr, variables, X: np.ndarray, box, rng) -> bool:
    """Whether the feature of ``inner`` is safe on the rows ``X`` and on samples of
    ``box`` (``(lower, upper)`` or None): see the module."""
    points = [np.asarray(X, dtype=float)]
    if box is not None:
        lower, upper = (np.asarray(b, dtype=float) for b in box)
        points.append(rng.uniform(lower, upper, size=(BOX_SAMPLES, lower.shape[0])))
    with np.errstate(all="ignore"):
        s = np.concatenate([evaluate_blocks([inner], variables, p)[:, 0] for p in points])
        if not np.all(np.isfinite(s)):
            return False
        if name == "log":
            return bool(np.all(np.isfinite(np.exp(s))))
    scale = float(np.max(np.abs(s)))
    return bool(scale > 0 and (np.all(s > SIGN_MARGIN * scale)
                               or np.all(s < -SIGN_MARGIN * scale)))


def transformed_searches(estimator, X, y, variables, config, rng, deadline,
                         transforms) -> list:
    """The results of the searches of the transformed targets (see the module), each
    as a one-feature result on ``y``; ``deadline`` is shared evenly among them (under a
    time limit each search starts with one restart, and more follow while it stalls),
    and the searches end at the first whose feature fits ``y`` exactly."""
    quantum = QUANTUM_REL * max(float(np.std(y)), 1e-300)
    box = search_box(X, config)
    valid = [(name, t) for name in transforms
             if (t := transformed_target(name, y)) is not None]
    out = []
    for i, (name, target) in enumerate(valid):
        found, best = estimator._search_all(X, target, variables, config, rng,
                                            deadline.share(len(valid) - i),
                                            1 if deadline.limited else None)
        result = found[best]
        interrupted = any(r.stopped_by == "interrupted" for r in found)
        inner = inner_sum(result)
        if not result.features or not sampled_safe(name, inner, variables, X, box, rng):
            if interrupted:
                break
            continue
        feature = outer(name, inner)
        with np.errstate(all="ignore"):
            column = evaluate_blocks([feature], variables, X)
        coef, b0, rmse = lstsq_fit(column, y)
        if not np.isfinite(rmse):
            continue
        fields = {"features": (feature,), "coefficients": coef, "intercept": b0,
                  "rmse": rmse, "complexity": feature.size}
        if hasattr(result, "library"):
            fields["library"] = ()
        out.append(dataclasses.replace(result, **fields))
        if rmse < quantum or interrupted:     # exact, or Ctrl-C: no further search
            break
    return out
