"""Final-model bookkeeping shared by the engines: ties, refits, dropped and snapped terms.

Every engine ends a run the same way: the kept features' columns are refitted by
SVD-based least squares (:func:`lstsq_fit`), identical features merged and features
whose removal keeps the objective in the same quantum dropped (:func:`finalize`), and an
intercept of 0 or coefficients of +-1 snapped when that costs nothing.
"""

from __future__ import annotations

import numpy as np

from symid.expr import Expr, training_box

QUANTUM_REL = 1e-10
"""RMSE differences below this fraction of the target's spread count as ties."""
STALL_REL = 0.05
"""An epoch that improves the RMSE by less than this fraction counts as stalled."""
POST_SECONDS = 0.1
"""Seconds a fit keeps for what it does after its searches (the model's equation)."""

def search_box(X, config):
    """The box a run's features must be safe on: ``config.space.domain_box``, else the box of
    ``X`` with ``config.space.domain_margin`` (None: no check)."""
    if config.space.domain_margin is None:
        return None
    if config.space.domain_box is not None:
        return config.space.domain_box
    return training_box(X, config.space.domain_margin)


def search_data(X, y, config, rows=None):
    """``(box, X, y)`` of a run: the box its features must be safe on (:func:`search_box`,
    of all the rows) and the rows it works on (``rows``, else all)."""
    box = search_box(X, config)
    if rows is not None:
        X, y = np.asarray(X)[rows], np.asarray(y, dtype=np.float64)[rows]
    return box, X, y


def lstsq_fit(columns: np.ndarray, y: np.ndarray):
    """Least squares with intercept on centred, equilibrated columns (SVD).

    Returns ``(coef, b0, rmse)``.
    """
    if columns.shape[1] == 0:
        b0 = float(np.mean(y))
        return np.zeros(0), b0, float(np.sqrt(np.mean((y - b0) ** 2)))
    means = columns.mean(axis=0)
    centred = columns - means
    # equilibrate, so that the SVD cut-off judges directions, not column scales
    scale = np.sqrt(np.mean(centred**2, axis=0))
    scale[~(scale > 0)] = 1.0
    coef, *_ = np.linalg.lstsq(centred / scale, y - y.mean(), rcond=None)
    coef = coef / scale
    b0 = float(y.mean() - means @ coef)
    rmse = float(np.sqrt(np.mean((y - b0 - columns @ coef) ** 2)))
    return coef, b0, rmse


def finalize(trees, columns, y, quantum, fixed=frozenset()):
    """Merge identical features, refit, and drop features whose removal does not hurt.

    Features are tried for removal from the most complex down; one is dropped
    when the refitted RMSE stays in the same quantum of the objective.  Trees in
    ``fixed`` (prior features) are never dropped.
    """
    unique: dict[Expr, int] = {}
    for j, t in enumerate(trees):
        unique.setdefault(t, j)
    order = sorted(unique.values(), key=lambda j: -trees[j].size)
    keep = list(order)
    _, _, best = lstsq_fit(columns[:, keep], y)
    for j in order:
        if trees[j] in fixed:
            continue
        trial = [k for k in keep if k != j]
        _, _, rmse = lstsq_fit(columns[:, trial], y)
        if np.floor(rmse / quantum) <= np.floor(best / quantum):
            keep, best = trial, min(best, rmse)
    keep.sort()
    coef, b0, rmse = lstsq_fit(columns[:, keep], y)
    coef, b0, rmse = snap_coefficients(columns[:, keep], y, coef, b0, rmse, quantum)
    return [trees[k] for k in keep], coef, b0, rmse


def snap_coefficients(columns, y, coef, b0, rmse, quantum):
    """Round an intercept to 0 and coefficients to +-1 where that costs no accuracy.

    A noise-free fit then reads ``x + 0.05*vf*cos(phi)`` rather than
    ``1.0*x + 0.05*vf*cos(phi) + 2.8e-17``.
    """
    key = np.floor(rmse / quantum)
    candidates = [("b0", 0.0)] + [(j, float(np.sign(c))) for j, c in enumerate(coef)
                                  if abs(abs(c) - 1.0) < 1e-9]
    for which, value in candidates:
        trial_coef, trial_b0 = coef.copy(), b0
        if which == "b0":
            trial_b0 = value
        else:
            trial_coef[which] = value
        trial = float(np.sqrt(np.mean((y - trial_b0 - columns @ trial_coef) ** 2)))
        if np.floor(trial / quantum) <= key:
            coef, b0, rmse = trial_coef, trial_b0, trial
    return coef, b0, rmse
