"""The free-flight study's learners: Table 6's optima, standardised non-SR methods."""

from __future__ import annotations

import numpy as np
import pandas as pd

from symid import baselines
from symid.data import Normalizer
from symid.prior import PriorFeature
from symid.sr import MGGPRegressor, MultiOutputSR, SNGPRegressor
from symid.studies.free_flight._protocol import (
    ESN_FIXED,
    ESN_HISTORY,
    MGGP_BUDGET,
    SR_BUDGET,
    SR_METHODS,
    TABLE6,
    throw_lengths,
)


class Standardized:
    """A regressor on standardised inputs and ``[-0.5, 0.5]`` outputs, in physical units.

    ``predict`` and ``jacobian`` undo both maps (the Jacobian by the chain rule), so the
    estimation layer sees physical accelerations and their exact derivatives.
    """

    def __init__(self, regressor):
        self.regressor = regressor

    def fit(self, X, Y, **fit_params):
        X, Y = np.asarray(X, float), np.asarray(Y, float)
        self.mean_, std = X.mean(axis=0), X.std(axis=0)
        self.std_ = np.where(std > 0, std, 1.0)
        self.normalizer_ = Normalizer().fit(Y)
        scale, centre, middle = self.normalizer_._scale()
        self.y_scale_ = scale
        self.regressor.fit((X - self.mean_) / self.std_, self.normalizer_.transform(Y),
                           **fit_params)
        return self

    def _x(self, X):
        return (np.asarray(X, float) - self.mean_) / self.std_

    def predict(self, X, **kwargs):
        Z = np.asarray(self.regressor.predict(self._x(X), **kwargs), float)
        return self.normalizer_.inverse_transform(Z.reshape(len(Z), -1))

    def jacobian(self, X, **kwargs):
        J = np.asarray(self.regressor.jacobian(self._x(X), **kwargs), float)
        return J / self.y_scale_[None, :, None] / self.std_[None, None, :]


def method_params(method: str, obj: str, overrides: dict | None = None) -> dict:
    """Table-6 parameters of ``method`` for ``obj`` (the ball takes the bottle's)."""
    if method not in TABLE6:
        raise ValueError(f"unknown free-flight method {method!r}; known: {sorted(TABLE6)}")
    table = TABLE6[method]
    return {**table.get(obj, table["bottle"]), **(overrides or {})}


def make_method(method: str, obj: str, seed: int, overrides: dict | None = None):
    """The learner of ``method`` for ``obj`` (physical units in and out)."""
    params = method_params(method, obj, overrides)
    if method in SR_METHODS:
        speed = "sqrt(gvx*gvx + gvy*gvy + gvz*gvz)"
        prior = {f"ga{a}": [PriorFeature(f"{speed} * gv{a}")] for a in "xyz"}
        if method == "sr":
            base = SNGPRegressor(**{**SR_BUDGET, **params}, random_state=seed)
        else:   # the same function set as "sr": both engines' default
            base = MGGPRegressor(**{**MGGP_BUDGET, **params}, random_state=seed)
        return MultiOutputSR(base, prior_features=prior)
    if method in ("svr-rbf", "svr-poly"):
        kernel = "rbf" if method == "svr-rbf" else "poly"
        # ours: libsvm needs minutes per output on the degree-6 kernel and the capped fit
        # is no worse on held-out throws (0.42 vs 0.48 normalised RMSE, racket, fold 0)
        cap = {"max_iter": 20_000} if kernel == "poly" else {}
        return Standardized(baselines.SVRModel(kernel=kernel, epsilon=0.01,
                                               **{**cap, **params}))
    if method == "gmr":
        return Standardized(baselines.GMRModel(random_state=seed, **params))
    if method == "esn":
        return Standardized(baselines.ESNModel(**{**ESN_FIXED, **params},
                                               random_state=seed, washout=ESN_HISTORY))
    if method == "lwpr":
        return Standardized(baselines.LWPRModel(random_state=seed, **params))
    raise AssertionError(method)  # every TABLE6 method is built above



def fit_method(learner, method: str, X: pd.DataFrame, Y: pd.DataFrame):
    """Fit a :func:`make_method` learner on training throws: SR on the named columns (its
    prior features use them), the ESN with one sequence per throw, the others on arrays."""
    if method == "esn":
        return learner.fit(X.to_numpy(), Y.to_numpy(), sequence_lengths=throw_lengths(X.index))
    if method in SR_METHODS:
        return learner.fit(X, Y)
    return learner.fit(X.to_numpy(), Y.to_numpy())
