"""``n_features="auto"`` / ``max_genes="auto"``: the number of terms chosen on held-out data.

A model of many evolved features fits the noise of a small data set: with 24 noisy
transitions of the mobile robot, ten SNGP features give a test error several times that
of the two true ones, and no criterion on the training data alone (BIC, AIC) removes the
extra features afterwards, because the search shaped them on those very samples.  So
the choice is made on samples the search did not see (*ours*):

1. a quarter of the rows (at least two), drawn with the estimator's seed, are held out;
2. the engine runs on the rest once per size of the ladder ``AUTO_LADDER`` (capped so
   that a model keeps fewer terms than its samples);
3. the smallest size whose held-out RMSE is within ``AUTO_TOLERANCE`` of the best one
   is chosen (a noise-free data set: the smallest exact model), and
4. the engine runs once more on all the rows with that size; the model of the size
   chosen is also refitted on all the rows (its features kept, coefficients and the
   dropping of useless features as at the end of a search), and the better of the two
   by training RMSE (in quanta of the target's spread), then complexity, is kept --
   so a final search that misses what the held-out run found loses nothing.

A ``time_limit`` is the budget of the whole fit: each run gets an even share of what is
left of it when the run starts (the last one keeps a fifth of its share for the refit of
step 4), so time a run does not use passes on to the next.  The
result depends only on the data and the seed (each run is seeded alike), not on
``n_jobs``.
"""

from __future__ import annotations

import numpy as np
from sklearn.base import clone
from sklearn.utils import _safe_indexing

from symid._utils._random import check_random_state
from symid.expr import compile_trees, training_box, unsafe_trees
from symid.sr.core._budget import Deadline
from symid.sr.core._final import QUANTUM_REL, finalize
from symid.sr.core._prior_features import as_prior_features, prior_columns
from symid.sr.core._working_set import evaluate_blocks, refit_all_rows, working_rows

AUTO = "auto"
AUTO_LADDER = (1, 2, 3, 5, 10)
AUTO_HOLDOUT = 0.25
AUTO_TOLERANCE = 0.1
#: held-out RMSEs this close to 0 (relative to the target's spread) count as exact
EXACT_REL = 1e-9


def check_terms(value):
    """A parameter check: a positive int or ``"auto"``; None when fine, else the rule."""
    if value == AUTO or (isinstance(value, int | np.integer) and not isinstance(value, bool)
                         and value >= 1):
        return None
    return f"must be an int >= 1 or {AUTO!r}"


def holdout_split(n_samples: int, random_state) -> tuple[np.ndarray, np.ndarray]:
    """``(fit rows, held-out rows)``, sorted; the held-out share is ``AUTO_HOLDOUT``."""
    n_out = max(2, int(round(AUTO_HOLDOUT * n_samples)))
    order = check_random_state(random_state).permutation(n_samples)
    return np.sort(order[n_out:]), np.sort(order[:n_out])


def ladder(n_fit: int, n_prior: int) -> tuple[int, ...]:
    """The sizes tried: those of ``AUTO_LADDER`` that leave fewer terms than samples."""
    sizes = tuple(k for k in AUTO_LADDER if k + n_prior < n_fit)
    return sizes or (1,)


def choose(sizes, rmse, y_scale: float) -> int:
    """The smallest size whose held-out RMSE is within the tolerance of the best."""
    rmse = np.asarray(rmse, dtype=float)
    rmse = np.where(np.isfinite(rmse), rmse, np.inf)
    best = float(np.min(rmse))
    if not np.isfinite(best):
        return sizes[-1]
    bound = max(best * (1.0 + AUTO_TOLERANCE), EXACT_REL * y_scale)
    return next(k for k, r in zip(sizes, rmse, strict=True) if r <= bound)


def fit_auto(estimator, X, y, param: str, n_prior: int, X_checked: np.ndarray,
             deadline: Deadline | None = None):
    """Fit ``estimator`` (whose ``param`` is ``"auto"``) as the module docstring says;
    ``X_checked`` is ``X`` as the estimator's own validation returned it, ``deadline``
    the end of the fit's time budget.

    Returns the estimator fitted on all rows with the chosen size; its
    ``auto_selection_`` holds the sizes, their held-out RMSEs and the choice.
    """
    y_arr = np.asarray(y, dtype=float).reshape(-1)
    n = y_arr.shape[0]
    if n < 4:
        raise ValueError(f"{type(estimator).__name__}: {param}='auto' holds out a quarter of "
                         f"the samples and needs at least 4 samples, got n_samples = {n}")
    fit_rows, out_rows = holdout_split(n, estimator.random_state)
    sizes = ladder(fit_rows.shape[0], n_prior)
    deadline = deadline or Deadline.after(estimator.time_limit)
    share = None if estimator.time_limit is None else estimator.time_limit / (len(sizes) + 1)
    if not hasattr(X, "iloc"):   # a DataFrame keeps its column names, anything else is an array
        X = np.asarray(X)
    X_fit, y_fit = _safe_indexing(X, fit_rows), y_arr[fit_rows]
    X_out, y_out = _safe_indexing(X, out_rows), y_arr[out_rows]
    scores, trials = [], []
    for i, k in enumerate(sizes):
        trial = clone(estimator).set_params(**{param: k, "time_limit": share,
                                               "validation_fraction": 0.0})
        trial._deadline = deadline.share(len(sizes) + 1 - i)
        trial.fit(X_fit, y_fit)
        trials.append(trial)
        scores.append(float(np.sqrt(np.mean((trial.predict(X_out) - y_out) ** 2))))
    chosen = choose(sizes, scores, max(float(np.std(y_arr)), 1e-300))
    final = clone(estimator).set_params(**{param: chosen, "time_limit": share,
                                           "validation_fraction": 0.0})
    final._deadline = deadline.share(1.25)
    final.fit(X, y)
    _keep_better(final, trials[sizes.index(chosen)], X_checked, y_arr)
    final.auto_selection_ = {"param": param, "sizes": list(sizes),
                             "holdout_rmse": scores, "chosen": chosen,
                             "n_holdout": int(out_rows.shape[0])}
    return final


def _keep_better(final, winner, X: np.ndarray, y: np.ndarray) -> None:
    """Give ``final`` the held-out winner's features refitted on all rows when that model
    ranks better than the one ``final`` found (training RMSE in quanta, complexity)."""
    variables = list(final.model_.variables)
    trees = list(winner.model_.features)
    p_trees = prior_columns(as_prior_features(final.prior_features), X, variables)[0]
    quantum = QUANTUM_REL * max(float(np.std(y)), 1e-300)
    rows = working_rows(len(y), final.max_search_samples,
                        check_random_state(final.random_state))
    if rows is None:
        columns = (compile_trees(trees, variables).evaluate(X).T if trees
                   else np.empty((len(y), 0)))
        trees, coef, b0, rmse = finalize(trees, columns, y, quantum, set(p_trees))
    else:   # on a large data set: drop features on the working rows, refit on all
        y_work = y[rows]
        quanta = (QUANTUM_REL * max(float(np.std(y_work)), 1e-300), quantum)
        trees, coef, b0, rmse = refit_all_rows(
            trees, evaluate_blocks(trees, variables, X[rows]), y_work, X, y, variables,
            quanta, set(p_trees))
    evolved = [t for t in trees if t not in p_trees]
    if unsafe_trees(evolved, variables, *training_box(X)):
        return   # searched on part of the rows, it may be unsafe on all of theirs
    complexity = int(sum(t.size for t in trees))
    if (np.floor(rmse / quantum), complexity) >= (np.floor(final.rmse_ / quantum),
                                                  final.complexity_):
        return
    result = final._result_type(
        features=tuple(trees), coefficients=coef, intercept=b0, rmse=rmse,
        complexity=complexity, history=tuple(winner.history_),
        n_generations=winner.n_generations_, n_evaluations=winner.n_evaluations_,
        seconds=0.0, stopped_by="auto_refit")
    final._set_model(result, variables, final.model_.target, X, y)
