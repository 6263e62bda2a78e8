"""Simulation-error refinement of a dynamic model's constants.

The regressors fit each variable's coefficients by least squares on one-step
targets; a model used in free run is better judged, and fitted, on its simulation
error.  ``refine_constants`` tunes the linear constants (intercept and coefficients)
of every symbolic per-variable model *jointly* by ``scipy.optimize.least_squares``
on truncated free runs: windows of ``horizon`` steps, each started from measured
values (multiple shooting without continuity constraints), every modelled variable
fed back.  The features themselves are kept.  The refined constants are kept only
when they lower the simulation score on the validation data (``sim_score``), so the
refinement never increases the validation simulation error.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from symid.dynamics._predictor import Predictor
from symid.dynamics._simulation import Windows, sim_score

DEFAULT_HORIZON = 50
MAX_EVALUATIONS = 60


@dataclass(frozen=True)
class Refinement:
    """What a simulation-error refinement did (``refinement_`` of a fitted model)."""

    accepted: bool
    validation_before: float
    validation_after: float
    n_constants: int
    horizon: int
    n_evaluations: int = 0

    def to_dict(self) -> dict:
        return {k: (float(v) if isinstance(v, float) else v)
                for k, v in self.__dict__.items()}


def symbolic(model) -> list[str]:
    """The modelled variables whose predictor is a symbolic ``LinearModel``."""
    return [v for v, p in model.predictors_.items() if p.is_symbolic]


def constants(model, names) -> np.ndarray:
    """The linear constants of the named variables' models, concatenated."""
    parts = []
    for v in names:
        m = model.predictors_[v].model
        parts.append(np.r_[m.intercept, m.coefficients])
    return np.concatenate(parts) if parts else np.zeros(0)


def install(model, names, theta: np.ndarray) -> None:
    """Put the constants ``theta`` into fresh copies of the named variables' models.

    The copy shares the compiled features; its gradient program and printing plan
    (which depend on the coefficients) are reset.
    """
    at = 0
    for v in names:
        p = model.predictors_[v]
        m = copy.copy(p.model)
        n = m.n_features
        m.intercept = float(theta[at])
        m.coefficients = np.array(theta[at + 1:at + 1 + n], dtype=float)
        m._gradient = None
        m._printing, m._plan_rows = None, None
        at += 1 + n
        model.predictors_[v] = Predictor(m, p.columns, p.estimator)


def _set_constants(model, names, theta: np.ndarray) -> None:
    """Overwrite the constants in place (the models installed by :func:`install`)."""
    at = 0
    for v in names:
        m = model.predictors_[v].model
        n = m.n_features
        m.intercept = float(theta[at])
        m.coefficients[:] = theta[at + 1:at + 1 + n]
        at += 1 + n


def optimise(model, data, horizon: int, max_nfev: int = MAX_EVALUATIONS):
    """Minimise the windowed simulation error over the linear constants, in place.

    Returns the number of residual evaluations (0 when there is nothing to tune).
    """
    names = symbolic(model)
    theta0 = constants(model, names)
    windows = Windows(model, data, horizon)
    if theta0.size == 0 or len(windows) <= theta0.size:
        return 0
    install(model, names, theta0)

    def residuals(theta):
        _set_constants(model, names, theta)
        return windows.residuals(model)

    start = residuals(theta0)
    result = least_squares(residuals, theta0, method="trf", x_scale="jac", max_nfev=max_nfev)
    best = result.x if result.cost <= 0.5 * float(start @ start) else theta0
    _set_constants(model, names, best)
    return int(result.nfev)


def refine_constants(model, data, validation, horizon: int = DEFAULT_HORIZON) -> Refinement:
    """Refine ``model``'s linear constants on ``data``; keep them if ``validation`` agrees.

    Parameters
    ----------
    model : StateSpaceModel or NARXModel
        Fitted; changed in place only when the refinement is accepted.
    data : symid.data.Dataset
        The data the constants are fitted on (windows of ``horizon`` steps).
    validation : symid.data.Dataset
        Judge of the result: the refined constants are kept only when they lower
        :func:`sim_score` there (and it is finite).
    """
    names = symbolic(model)
    before, _ = sim_score(model, validation)
    saved = dict(model.predictors_)
    n_eval = optimise(model, data, horizon)
    after, _ = sim_score(model, validation) if n_eval else (before, None)
    accepted = bool(n_eval and np.isfinite(after) and after < before)
    if not accepted:
        model.predictors_ = saved
    return Refinement(accepted, float(before), float(after),
                      int(constants(model, names).size), int(horizon), n_eval)
