"""How a dynamic model is fitted, selected on simulation and refined (both model kinds).

1. **Validation data.**  ``fit(data, validation)`` uses the given validation data.
   Without them, when the fit needs some -- the regressor keeps candidate models
   (``candidates_``/``use_candidate``) or ``refine="simulation"`` with a symbolic
   regressor -- it holds out the tail of the training record
   (``validation_fraction``, default 20 %; the rule is in ``symid.dynamics._holdout``)
   and the search fits on the rest.
2. **Selection on simulation.**  Each variable's candidates are judged by validation
   RMSE_sim (Algorithm 2, ``select_candidates``: diverging candidates and those
   whose RMSE_sim exceeds the variable's range are rejected; with
   ``selection_tolerance`` the smallest candidate within that share of the best
   RMSE_sim), then, for a coupled
   model, chosen coordinate-wise on the joint free run (``select_jointly``).
3. **Refinement.**  With ``refine="simulation"`` the linear constants are tuned on
   truncated free runs of the fitting data, kept only if the validation simulation
   score falls (``symid.dynamics._refine``).
4. **Final estimate on the whole record** (only when the tail was held out): the
   choices above are kept and the constants re-estimated on all the data by the
   criterion that won -- the simulation-error refinement, started from the refined
   constants, when it was accepted; least squares on the one-step targets otherwise
   -- as system identification re-estimates a structure chosen on validation data.
   A re-estimate whose free run of the training record diverges where the previous
   one did not is dropped.
"""

from __future__ import annotations

import numpy as np

from symid._utils._model_estimator import LinearModelEstimatorMixin
from symid.dynamics._base import (
    check_dataset,
    check_prior_use,
    offers_candidates,
    resolve_priors,
    takes_prior,
)
from symid.dynamics._holdout import split_tail
from symid.dynamics._refine import install, optimise, refine_constants, symbolic
from symid.dynamics._selection import check_validation, select_candidates, select_jointly
from symid.dynamics._simulation import sim_score
from symid.expr import plan_printing

REFINE = (None, "simulation")


def needs_validation(model, regressor) -> bool:
    """Whether fitting ``model`` with ``regressor`` uses validation data."""
    refines = model.refine == "simulation" and isinstance(regressor, LinearModelEstimatorMixin)
    return offers_candidates(regressor) or refines


def fit_model(model, data, validation=None):
    """The fit of every dynamic model (``StateSpaceModel.fit``, ``NARXModel.fit``).

    The model's ``_setup(data)`` checks its settings against the data, sets its fitted
    names and returns ``{variable: input columns}``; then the priors are resolved and
    checked, the validation data checked (``_data_columns()``), and
    :func:`fit_selected` fits, selects and refines.  Returns the model.
    """
    data = check_dataset(data)
    columns = model._setup(data)
    priors = resolve_priors(model.prior, list(columns), columns)
    base = model._base_regressor()
    check_prior_use(base, priors, validation, needs_validation(model, base))
    if validation is not None:
        validation = check_validation(validation, model._data_columns())
    params = ({v: {"prior": pk} for v, pk in priors.items()}
              if model.prior is not None and takes_prior(base) else None)
    fit_selected(model, data, validation, columns, params, priors)
    return model


def fit_selected(model, data, validation, columns, params, priors) -> None:
    """Fit ``model``'s regressors, select, refine and re-estimate (module docstring).

    Sets ``selection_``, ``refinement_`` and ``validation_source_`` (``"given"``,
    ``"tail"`` or ``None``).
    """
    fit_data, source = data, ("given" if validation is not None else None)
    if validation is None and needs_validation(model, model._base_regressor()):
        split = split_tail(data, model.validation_fraction, *model._tail_limits())
        if split is not None:
            (fit_data, validation), source = split, "tail"
    X, Y = model._regression_data(fit_data)
    if len(X) == 0:
        raise ValueError("the dataset has no transitions (every sequence has one sample)")
    model._fit_variables(X, Y, columns, params)
    model.selection_, model.refinement_ = {}, None
    if validation is not None:
        tol = float(model.selection_tolerance)
        sel = select_candidates(model, validation, priors, int(model.random_state), tol)
        model.selection_ = (select_jointly(model, validation, sel, tol)
                            if model.joint_selection else sel)
        if model.refine == "simulation" and symbolic(model):
            model.refinement_ = refine_constants(model, fit_data, validation,
                                                 model.refine_horizon)
    model.validation_source_ = source
    if source == "tail":
        _reestimate(model, data)


def _reestimate(model, data) -> None:
    """Step 4 of the module docstring: the constants from the whole record."""
    names = symbolic(model)
    if not names:
        return
    X, Y = model._regression_data(data)
    before, _ = sim_score(model, data)
    saved = dict(model.predictors_)
    refined = model.refinement_ is not None and model.refinement_.accepted
    if refined:
        optimise(model, data, model.refine_horizon)
    else:
        install(model, names, np.concatenate(
            [least_squares_constants(model.predictors_[v], X, Y[v].to_numpy()) for v in names]))
    after, _ = sim_score(model, data)
    if np.isfinite(before) and not np.isfinite(after):
        model.predictors_ = saved
        return
    for v in names:
        p = model.predictors_[v]
        plan_printing(p.model, X[list(p.columns)], Y[v].to_numpy(), lazy=True)


def least_squares_constants(predictor, X, y) -> np.ndarray:
    """``[intercept, coefficients]`` of the predictor's features by least squares on
    standardised columns; the current constants when the solve is not finite."""
    m = predictor.model
    current = np.r_[m.intercept, m.coefficients]
    with np.errstate(all="ignore"):
        F = m.feature_values(X[list(predictor.columns)])
    if F.shape[1] == 0 or not np.all(np.isfinite(F)):
        return current if F.shape[1] else np.array([float(np.mean(y))])
    mean, std = F.mean(axis=0), F.std(axis=0)
    std[std == 0] = 1.0
    A = np.column_stack([np.ones(len(F)), (F - mean) / std])
    sol = np.linalg.lstsq(A, y - np.mean(y), rcond=None)[0]
    coef = sol[1:] / std
    intercept = float(np.mean(y) + sol[0] - mean @ coef)
    out = np.r_[intercept, coef]
    return out if np.all(np.isfinite(out)) else current
