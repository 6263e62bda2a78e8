"""Fitting a model set: ``n_r`` seeded clones of one regressor, in parallel.

Like the experiment runner: local processes through joblib (``n_jobs``) or an existing
Dask ``Client`` (``client.map``).  Each clone's seed comes from a ``SeedSequence`` keyed
by (iteration, variable, instance), so the models do not depend on how many workers
fit them, nor in which order they finish.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass

import numpy as np
from sklearn.base import clone

FIT_STREAM, SELECT_STREAM = 0, 1
"""First spawn-key entry of the seeds of the model fits and of the selection methods."""


@dataclass(frozen=True)
class FittedModel:
    """One model of a set, with its test RMSE and fit time."""

    model: object
    test_rmse: float
    seconds: float


def seed_of(entropy: int, *key: int) -> int:
    """A 32-bit seed determined by ``entropy`` and the spawn key only."""
    return int(np.random.SeedSequence(entropy, spawn_key=key).generate_state(1)[0])


def fit_one(seed, regressor, X, y, X_test, y_test) -> FittedModel:
    """Fit a clone of ``regressor`` (``random_state=seed`` when it takes one), test it."""
    start = time.perf_counter()
    model = clone(regressor)
    if "random_state" in model.get_params(deep=False):
        model.set_params(random_state=seed)
    with warnings.catch_warnings():
        # a training set of 5 samples caps the number of SR features (SNGP) or genes
        # (MGGP): expected here
        warnings.filterwarnings("ignore", message=r"only \d+ samples for (n_features|max_genes)",
                                category=UserWarning)
        model.fit(X, y)
    with np.errstate(all="ignore"):
        pred = np.asarray(model.predict(X_test), dtype=float).reshape(-1)
        rmse = float(np.sqrt(np.mean((pred - np.asarray(y_test, dtype=float)) ** 2)))
    return FittedModel(model, rmse if np.isfinite(rmse) else np.inf,
                       time.perf_counter() - start)


def fit_model_set(regressor, seeds, X, y, X_test, y_test, parallel=None,
                  client=None) -> list[FittedModel]:
    """The fitted clones for ``seeds``, in the order of ``seeds``.

    Parameters
    ----------
    regressor : scikit-learn regressor
    seeds : sequence of int
    X, y : training inputs (n_train, n_features) and target (n_train,)
    X_test, y_test : test inputs and target
    parallel : joblib.Parallel, optional
        A running joblib pool (reused between calls); in-process when ``None``.
    client : dask.distributed.Client, optional
        Takes precedence over ``parallel``.
    """
    args = (regressor, X, y, X_test, y_test)
    if client is not None:
        futures = client.map(fit_one, list(seeds), regressor=regressor, X=X, y=y,
                             X_test=X_test, y_test=y_test, pure=False)
        return list(client.gather(futures))
    if parallel is None:
        return [fit_one(s, *args) for s in seeds]
    from joblib import delayed

    return list(parallel(delayed(fit_one)(s, *args) for s in seeds))
