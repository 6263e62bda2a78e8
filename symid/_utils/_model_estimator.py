"""What every estimator whose fitted state is one ``model_`` (a LinearModel) offers."""

from __future__ import annotations

from typing import Any

import numpy as np
from sklearn.utils.validation import check_is_fitted, validate_data

from symid._utils._validation import check_finite, check_numeric_columns, column_names


class LinearModelEstimatorMixin:
    """``predict``, ``sympy``, ``latex``, ``to_numpy``, ``to_source`` and ``save`` delegated
    to the fitted ``model_``, and the input checks at the door of ``fit``."""

    model_: Any
    """The fitted ``symid.expr.LinearModel`` (``_utils`` sits below ``expr`` and cannot name
    it, not even for the type checker)."""

    def _fit_data(self, X, y):
        """Checked ``(X, y, column names or None, target name)``; errors name the columns."""
        names = column_names(X)
        check_numeric_columns(X)
        check_finite(X, names)
        check_finite(y, what="y")
        target = str(getattr(y, "name", None) or "y")
        X, y = validate_data(self, X, y, y_numeric=True, dtype=np.float64)
        return X, y, names, target

    def predict(self, X):
        """Predict ``y`` for ``X`` of shape (n_samples, n_variables).

        Returns
        -------
        ndarray of shape (n_samples,)
        """
        check_is_fitted(self, "model_")
        check_finite(X, column_names(X))
        X = validate_data(self, X, reset=False, dtype=np.float64)
        return self.model_.predict(X)

    def sympy(self):
        """The fitted model as a SymPy expression."""
        check_is_fitted(self, "model_")
        return self.model_.sympy()

    def latex(self, precision: int | None = 6) -> str:
        """LaTeX of the fitted model."""
        check_is_fitted(self, "model_")
        return self.model_.latex(precision)

    def to_numpy(self):
        """The fitted model as a plain NumPy callable ``f(X) -> y``."""
        check_is_fitted(self, "model_")
        return self.model_.to_numpy()

    def to_source(self, language: str = "python", name: str | None = None) -> str:
        """Self-contained source (``"python"`` or ``"c"``) of a function computing
        ``predict`` (see :func:`symid.expr.model_source`)."""
        check_is_fitted(self, "model_")
        return self.model_.to_source(language, name)

    def to_casadi(self, name: str | None = None):
        """The fitted model as a ``casadi.Function`` ``NAME(z) -> y``."""
        check_is_fitted(self, "model_")
        return self.model_.to_casadi(name)

    def to_jax(self):
        """The fitted model as a JAX function ``f(z) -> y`` (jit-able, differentiable)."""
        check_is_fitted(self, "model_")
        return self.model_.to_jax()

    def save(self, path) -> None:
        """Save the fitted model as JSON (load it with :func:`symid.load`)."""
        check_is_fitted(self, "model_")
        self.model_.save(path)
