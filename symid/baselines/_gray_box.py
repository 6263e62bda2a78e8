"""``GrayBoxRegressor``: least squares on given physical features (a gray-box model).

The drone's Gray-box of Kubalik et al. (2021), Eqs. (5)-(6), is
``GrayBoxRegressor(features=["vx", "cos(psi)*tan(theta)/cos(phi) + sin(psi)*tan(phi)"],
fit_intercept=False)``: approximate physics, coefficients from the data.
"""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin

from symid._utils._model_estimator import LinearModelEstimatorMixin
from symid.expr import LinearModel, compile_trees, plan_printing, sanitize_names
from symid.prior import PriorFeature, evaluate_expression


class GrayBoxRegressor(LinearModelEstimatorMixin, RegressorMixin, BaseEstimator):
    """Linear least squares on features written as expressions of the inputs.

    Parameters
    ----------
    features : sequence of str, optional
        SymPy expressions over the input names (``"vf*cos(phi)"``); each is one
        feature.  Default: every input, i.e. ordinary linear regression.
    fit_intercept : bool, default=True

    Attributes
    ----------
    model_ : LinearModel
        ``b0 + sum_i b_i F_i``, with ``equation_``, ``sympy()``, ``latex()``, ``save()``.
    coef_ : ndarray of shape (n_features,)
    intercept_ : float

    Examples
    --------
    >>> import numpy as np, pandas as pd
    >>> X = pd.DataFrame({"x": [0.0, 1, 2, 3], "phi": [0.0, 1, 2, 3], "vf": [1.0, 2, 1, 2]})
    >>> y = X.x + 0.05 * X.vf * np.cos(X.phi)
    >>> est = GrayBoxRegressor(["x", "vf*cos(phi)"], fit_intercept=False).fit(X, y)
    >>> est.model_.to_string(3, lhs=False)
    '0.05*vf*cos(phi) + x'
    """

    def __init__(self, features=None, fit_intercept=True):
        self.features = features
        self.fit_intercept = fit_intercept

    def fit(self, X, y):
        """Least squares of ``y`` on the feature columns of ``X``."""
        X, y, names, target = self._fit_data(X, y)
        variables = sanitize_names(names or [f"x{i}" for i in range(X.shape[1])])
        texts = list(self.features) if self.features is not None else list(variables)
        trees = [t for text in texts for t in PriorFeature(str(text)).trees(variables)]
        for text in texts:  # as written (unprotected): sqrt of a negative is a modelling error
            values = evaluate_expression(str(text), X, variables, f"feature {text!r}")
            if not np.all(np.isfinite(values)):
                raise ValueError(f"feature {text!r} is not finite on "
                                 f"{int(np.sum(~np.isfinite(values)))} training row(s)")
        F = compile_trees(trees, variables).evaluate(X).T
        A = np.column_stack([np.ones(len(y)), F]) if self.fit_intercept else F
        coef, *_ = np.linalg.lstsq(A, y, rcond=None)
        self.intercept_ = float(coef[0]) if self.fit_intercept else 0.0
        self.coef_ = coef[1:] if self.fit_intercept else coef
        self.model_ = LinearModel(self.intercept_, self.coef_, trees, variables, target=target,
                                  metadata={"estimator": type(self).__name__,
                                            "features": texts})
        plan_printing(self.model_, X, y)
        self.equation_ = self.model_.to_string(precision=6)
        self.complexity_ = self.model_.complexity
        return self
