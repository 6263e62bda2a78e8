"""The final domain check of a fitted model: no feature unsafe on the training box.

The searches already treat a node or gene that is unsafe on the training box as
invalid (:mod:`symid.expr._domain`), so a searched feature is safe; this check is the
last line for what reaches ``model_`` by another way (a prior feature, a refit, a model
assembled after the search).  An unsafe evolved feature is dropped and the coefficients
are refitted; an unsafe prior feature is kept (the user asked for it in every model)
with a warning.
"""

from __future__ import annotations

import warnings
from dataclasses import replace

import numpy as np

from symid.expr import DOMAIN_MARGIN as MARGIN
from symid.expr import Var, compile_trees, training_box, unsafe_trees
from symid.sr.core._final import lstsq_fit


def safe_result(result, X, y, variables, prior=(), margin: float | None = MARGIN):
    """``result`` (with ``features``, ``coefficients``, ``intercept``, ``rmse``,
    ``complexity``) without its features unsafe on ``training_box(X, margin)``.

    Parameters
    ----------
    result : SNGPResult or MGGPResult
    X : ndarray of shape (n_samples, n_variables)
        The training inputs, columns named by ``variables``.
    y : ndarray of shape (n_samples,)
    variables : sequence of str
    prior : collection of Expr
        Prior features: kept even when unsafe (with a warning).
    margin : float or None
        The box's margin; None skips the check.

    Returns
    -------
    The same result when every feature is safe, else a copy refitted without the
    unsafe evolved features.
    """
    if margin is None or not result.features:
        return result
    lower, upper = training_box(X, margin)
    bad = unsafe_trees(result.features, variables, lower, upper)
    priors = [result.features[j] for j in bad if result.features[j] in prior]
    if priors:
        warnings.warn(f"prior feature(s) {', '.join(map(str, priors))} may have a pole or a "
                      "protected-operator switch in the training box", UserWarning,
                      stacklevel=4)
    drop = {j for j in bad if result.features[j] not in prior}
    if not drop:
        return result
    keep = [t for j, t in enumerate(result.features) if j not in drop]
    columns = (compile_trees(keep, list(variables)).evaluate(X).T if keep
               else np.empty((X.shape[0], 0)))
    coef, b0, rmse = lstsq_fit(columns, np.asarray(y, dtype=np.float64))
    return replace(result, features=tuple(keep), coefficients=coef, intercept=b0, rmse=rmse,
                   complexity=int(sum(t.size for t in keep)))


def safe_candidates(candidates, X, variables, prior_names=(), margin: float | None = MARGIN):
    """The BOSNGP candidates whose evolved features are all safe on
    ``training_box(X, margin)`` (every candidate if none is).

    ``X`` holds the search's columns (prior-feature columns last), named by
    ``variables``; a feature that is one of the ``prior_names`` is never judged.
    """
    if margin is None:
        return list(candidates)
    lower, upper = training_box(X, margin)
    safe = []
    for c in candidates:
        evolved = [t for t in c.features if not (isinstance(t, Var) and t.name in prior_names)]
        if not unsafe_trees(evolved, variables, lower, upper):
            safe.append(c)
    return safe or list(candidates)
