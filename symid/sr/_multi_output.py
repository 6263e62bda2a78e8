"""``MultiOutputSR``: one symbolic model per output column, with the exact Jacobian.

The free-flight study's "GP" column (Kim & Billard 2012, Sec. 3.1.4) learns each
acceleration component with its own symbolic model; the EKF then needs the Jacobian
of all of them.  Each output gets a clone of an SR estimator (``SNGPRegressor`` by
default), optionally with its own prior features, and the Jacobian is the exact
derivative of the fitted :class:`~symid.expr.LinearModel` (compiled, like its
prediction).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from sklearn.base import BaseEstimator, RegressorMixin, clone
from sklearn.utils.validation import check_is_fitted, validate_data

from symid.expr import LinearModel
from symid.sr.sngp._estimator import SNGPRegressor


class MultiOutputSR(RegressorMixin, BaseEstimator):
    """An SR estimator fitted per output column; exact :meth:`jacobian`.

    Parameters
    ----------
    estimator : estimator, optional
        A symid SR estimator (its ``model_`` must be a ``LinearModel`` over the input
        columns); default ``SNGPRegressor()``.  Each output is fitted by a clone with the
        same parameters (so the same ``random_state``).
    prior_features : dict or sequence, optional
        Prior features (``PriorFeature`` or text) of every output (a sequence), or per
        output (a dict keyed by output name or index; outputs not listed get none).
        They replace the estimator's own ``prior_features``.
    n_jobs : int or None, default=None
        Threads fitting outputs in parallel (joblib); the result does not depend on it.

    Attributes
    ----------
    estimators_ : list
        The fitted clone of each output.
    models_ : list of LinearModel
        Their models.
    equations_ : list of str
        Their equations, ``output = ...``.
    output_names_ : list of str
        Column names of ``y`` (``y0, y1, ...`` for arrays).

    Examples
    --------
    >>> import numpy as np
    >>> from symid.sr import SNGPRegressor
    >>> X = np.random.default_rng(0).uniform(-1, 1, (40, 2))
    >>> Y = np.column_stack([2 * X[:, 0], X[:, 0] * X[:, 1]])
    >>> est = MultiOutputSR(SNGPRegressor(population_size=60, n_epochs=3, random_state=0))
    >>> est.fit(X, Y).jacobian(X[:2]).shape
    (2, 2, 2)
    """

    def __init__(self, estimator=None, prior_features=None, n_jobs=None):
        self.estimator = estimator
        self.prior_features = prior_features
        self.n_jobs = n_jobs

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.target_tags.multi_output = True
        tags.target_tags.single_output = True
        return tags

    def _base(self):
        if self.estimator is not None:
            return self.estimator
        return SNGPRegressor()

    def _priors_of(self, j: int, name: str):
        spec = self.prior_features
        if spec is None:
            return None
        if isinstance(spec, dict):
            unknown = [k for k in spec if k not in (*range(self.n_outputs_),
                                                      *self.output_names_)]
            if unknown:
                raise ValueError(f"MultiOutputSR: prior_features names unknown output(s) "
                                 f"{unknown}; the outputs are {self.output_names_}")
            return spec.get(name, spec.get(j))
        return spec

    def fit(self, X, y):
        """Fit one clone of ``estimator`` per column of ``y`` (shape ``(n,)`` or ``(n, m)``).

        DataFrame columns of ``X`` become the models' variable names, those of ``y`` the
        output names.
        """
        names = list(map(str, X.columns)) if isinstance(X, pd.DataFrame) else None
        outputs = (list(map(str, y.columns)) if isinstance(y, pd.DataFrame) else None)
        X, y = validate_data(self, X, y, multi_output=True, y_numeric=True, dtype=np.float64)
        Y = y.reshape(len(y), -1)
        self._single = y.ndim == 1
        self.n_outputs_ = Y.shape[1]
        self.output_names_ = outputs or [f"y{j}" for j in range(self.n_outputs_)]
        frame = pd.DataFrame(X, columns=names) if names else X
        jobs = []
        for j, name in enumerate(self.output_names_):
            est = clone(self._base())
            priors = self._priors_of(j, name)
            if priors is not None or self.prior_features is not None:
                est.set_params(prior_features=priors)
            jobs.append((est, Y[:, j]))
        from joblib import Parallel, delayed

        self.estimators_ = Parallel(n_jobs=self.n_jobs, prefer="threads")(
            delayed(_fit_one)(est, frame, target) for est, target in jobs)
        self.models_ = [_model_of(e, X.shape[1]) for e in self.estimators_]
        self.equations_ = [f"{n} = {m.to_string(lhs=False)}"
                           for n, m in zip(self.output_names_, self.models_, strict=True)]
        return self

    def predict(self, X):
        """Predictions of shape ``(n,)`` (one output) or ``(n, m)``."""
        check_is_fitted(self, "models_")
        X = validate_data(self, X, reset=False, dtype=np.float64)
        out = np.column_stack([m.predict(X) for m in self.models_])
        return out[:, 0] if self._single else out

    def jacobian(self, X) -> np.ndarray:
        """Exact ``df_j/dx_k`` at every row of ``X``: shape ``(n, n_outputs, n_features)``."""
        check_is_fitted(self, "models_")
        X = validate_data(self, X, reset=False, dtype=np.float64)
        return np.stack([m.gradient(X) for m in self.models_], axis=1)


def _fit_one(est, X, y):
    return est.fit(X, y)


def _model_of(est, n_inputs: int) -> LinearModel:
    model = getattr(est, "model_", None)
    if not isinstance(model, LinearModel) or len(model.variables) != n_inputs:
        raise TypeError(f"MultiOutputSR: {type(est).__name__} did not produce a symbolic "
                        f"LinearModel over the {n_inputs} input columns (model_); use a symid "
                        "SR estimator")
    return model
