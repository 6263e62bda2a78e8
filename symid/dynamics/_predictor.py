"""One fitted per-variable model behind one interface: predict, Jacobian, equation, JSON.

A symid SR estimator's model is a :class:`~symid.expr.LinearModel`; it predicts on
arrays through the compiled evaluator, exports SymPy and differentiates exactly.  Any
other scikit-learn regressor is wrapped too: it predicts on a DataFrame with the
column names it was fitted on, and its Jacobian comes from central differences.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from symid.expr import LinearModel, get_mapping, get_strings


class Predictor:
    """A fitted model of one variable over the regressor columns ``columns``.

    Parameters
    ----------
    model : LinearModel or fitted scikit-learn regressor
    columns : sequence of str
        Names of the regressor columns, in the order of the arrays passed in.
    estimator : object, optional
        The fitted estimator that produced ``model`` (kept for the user).
    """

    def __init__(self, model, columns, estimator=None):
        self.model = model
        self.columns = tuple(columns)
        self.estimator = estimator

    @classmethod
    def from_estimator(cls, estimator, columns) -> Predictor:
        linear = getattr(estimator, "model_", None)
        if isinstance(linear, LinearModel) and len(linear.variables) == len(columns):
            return cls(linear, columns, estimator)
        return cls(estimator, columns, estimator)

    @property
    def is_symbolic(self) -> bool:
        return isinstance(self.model, LinearModel)

    def predict(self, Z: np.ndarray) -> np.ndarray:
        """Values at regressor rows ``Z`` of shape ``(n, len(columns))``."""
        Z = np.asarray(Z, dtype=float).reshape(-1, len(self.columns))
        if self.is_symbolic:
            return self.model.predict(Z)
        frame = pd.DataFrame(Z, columns=list(self.columns))
        return np.asarray(self.model.predict(frame), dtype=float).reshape(-1)

    def equation(self, target: str, precision: int | None = 6) -> str:
        if self.is_symbolic:
            return f"{target} = {self.model.to_string(precision=precision, lhs=False)}"
        return f"{target} = <{type(self.model).__name__}>"

    def latex(self, precision: int | None = 6) -> str:
        if not self.is_symbolic:
            raise TypeError(f"a {type(self.model).__name__} has no LaTeX form")
        return self.model.latex(precision)

    def gradient(self, Z: np.ndarray) -> np.ndarray:
        """Partial derivatives at ``Z``: shape ``(n, len(columns))``.

        Exact for symbolic models: the derivative trees of the features
        (:func:`symid.expr.derivative`) run in the compiled evaluator.  Central
        differences otherwise.
        """
        Z = np.asarray(Z, dtype=float).reshape(-1, len(self.columns))
        if not self.is_symbolic:
            return _central_differences(self.predict, Z)
        return self.model.gradient(Z)

    def to_dict(self) -> dict:
        if not self.is_symbolic:
            raise TypeError(f"cannot save a model built with {type(self.model).__name__}: "
                            "only symid's symbolic models are saved as JSON (no pickle)")
        return {"columns": list(self.columns), "model": self.model.to_dict()}

    @classmethod
    def from_dict(cls, data: dict, where: str = "") -> Predictor:
        """Inverse of :meth:`to_dict`, checked (``where``: the key path in a file)."""
        columns = get_strings(data, "columns", where)
        model = LinearModel.from_dict(get_mapping(data, "model", where), f"{where}model.")
        if len(model.variables) != len(columns):
            raise ValueError(f"{where}model.variables has {len(model.variables)} name(s) but "
                             f"{where}columns has {len(columns)}")
        return cls(model, columns)


def _central_differences(f, Z: np.ndarray) -> np.ndarray:
    out = np.empty_like(Z)
    for j in range(Z.shape[1]):
        h = 6e-6 * np.maximum(1.0, np.abs(Z[:, j]))
        plus, minus = Z.copy(), Z.copy()
        plus[:, j] += h
        minus[:, j] -= h
        out[:, j] = (f(plus) - f(minus)) / (2.0 * h)
    return out
