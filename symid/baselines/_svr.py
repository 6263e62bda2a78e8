"""``SVRModel``: support vector regression per output with an analytic Jacobian.

The free-flying-objects study (Kim & Billard 2012, Table 1) needs every model's
Jacobian ``df/dx`` for the EKF.  scikit-learn's :class:`~sklearn.svm.SVR` is fitted per
output; the Jacobian follows from its dual form ``f(x) = sum_i a_i k(s_i, x) + b``:

* RBF, ``k = exp(-g |x - s|^2)``: ``df/dx = -2 g sum_i a_i k_i (x - s_i)``;
* polynomial, ``k = (g s.x + c)^p``: ``df/dx = p g sum_i a_i (g s_i.x + c)^(p-1) s_i``.

``gamma`` is resolved to a number at fit time (``"scale"``: ``1 / (n_features var(X))``,
as scikit-learn does) so the Jacobian uses exactly the fitted kernel.
"""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.svm import SVR
from sklearn.utils.validation import check_is_fitted, validate_data

KERNELS = ("rbf", "poly")
_CHUNK = 2048
_DIRECT = 2_000_000   # rows x support vectors x features below which distances are direct


class SVRModel(RegressorMixin, BaseEstimator):
    """Support vector regression, one SVR per output, with :meth:`jacobian`.

    Parameters
    ----------
    kernel : {"rbf", "poly"}, default="rbf"
    C, epsilon : float
        As for :class:`sklearn.svm.SVR`.
    gamma : {"scale", "auto"} or float, default="scale"
    degree : int, default=3
        Degree of the polynomial kernel.
    coef0 : float, default=1.0
        Constant of the polynomial kernel.
    max_iter : int, default=-1
        Cap on libsvm's iterations per output (``-1``: until converged); a capped fit
        warns (``ConvergenceWarning``) and is still deterministic.

    Attributes
    ----------
    estimators_ : list of SVR
        One per output.
    gamma_ : float
        The kernel width used.
    n_iter_ : ndarray of shape (n_outputs,)
        libsvm's iterations per output.

    Examples
    --------
    >>> import numpy as np
    >>> X = np.random.default_rng(0).uniform(-1, 1, (60, 2))
    >>> est = SVRModel(C=10.0, epsilon=0.01).fit(X, np.sin(X[:, 0]) + X[:, 1] ** 2)
    >>> est.jacobian(X[:3]).shape
    (3, 1, 2)
    """

    def __init__(self, kernel="rbf", C=1.0, epsilon=0.1, gamma="scale", degree=3, coef0=1.0,
                 max_iter=-1):
        self.kernel = kernel
        self.C = C
        self.epsilon = epsilon
        self.gamma = gamma
        self.degree = degree
        self.coef0 = coef0
        self.max_iter = max_iter

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.target_tags.multi_output = True
        return tags

    def _gamma(self, X) -> float:
        if self.gamma == "scale":
            var = float(X.var())
            return 1.0 / (X.shape[1] * var) if var > 0 else 1.0
        if self.gamma == "auto":
            return 1.0 / X.shape[1]
        value = float(self.gamma)
        if not value > 0:
            raise ValueError(f"SVRModel: gamma must be 'scale', 'auto' or > 0, got {self.gamma!r}")
        return value

    def fit(self, X, y):
        """Fit one SVR per column of ``y`` (shape ``(n,)`` or ``(n, m)``)."""
        if self.kernel not in KERNELS:
            raise ValueError(f"SVRModel: kernel must be one of {list(KERNELS)}, "
                             f"got {self.kernel!r}")
        X, y = validate_data(self, X, y, multi_output=True, y_numeric=True, dtype=np.float64)
        Y = y.reshape(len(y), -1)
        self.n_outputs_ = Y.shape[1]
        self._single = y.ndim == 1
        self.gamma_ = self._gamma(X)
        self.estimators_ = [SVR(kernel=self.kernel, C=self.C, epsilon=self.epsilon,
                                gamma=self.gamma_, degree=self.degree, coef0=self.coef0,
                                max_iter=self.max_iter)
                            .fit(X, Y[:, j]) for j in range(self.n_outputs_)]
        # every output's support vectors are training rows: one union and one dual matrix
        support = np.unique(np.concatenate([e.support_ for e in self.estimators_]))
        self.support_vectors_ = X[support]
        self.dual_coef_ = np.zeros((len(support), self.n_outputs_))
        for j, e in enumerate(self.estimators_):
            self.dual_coef_[np.searchsorted(support, e.support_), j] = e.dual_coef_[0]
        self.intercept_ = np.array([e.intercept_[0] for e in self.estimators_])
        self.n_iter_ = np.array([int(np.max(e.n_iter_)) for e in self.estimators_])
        self._sv_sq = np.sum(self.support_vectors_ ** 2, axis=1)
        return self

    def predict(self, X):
        """Predictions of shape ``(n,)`` (one output) or ``(n, m)``.

        Evaluated from the dual form, all outputs at once over the union of their support
        vectors (dense BLAS kernels, in row chunks): the function of
        :meth:`sklearn.svm.SVR.predict` without its per-call and per-output overhead,
        which dominates when a trajectory or a filter asks for one state at a time.
        """
        check_is_fitted(self, "estimators_")
        X = validate_data(self, X, reset=False, dtype=np.float64)
        out = np.empty((len(X), self.n_outputs_))
        for lo in range(0, len(X), _CHUNK):
            rows = X[lo:lo + _CHUNK]
            out[lo:lo + _CHUNK] = self._kernel(rows)[0] @ self.dual_coef_ + self.intercept_
        return out[:, 0] if self._single else out

    def _kernel(self, X):
        """Kernel matrix ``(n, n_sv)`` and, for the polynomial kernel, its base."""
        S = self.support_vectors_
        if self.kernel == "rbf":
            if X.size * len(S) <= _DIRECT:    # few rows: exact squared distances
                d2 = np.einsum("nsd,nsd->ns", diff := X[:, None, :] - S[None], diff)
            else:                             # many rows: BLAS, |x|^2 + |s|^2 - 2 x.s
                d2 = np.sum(X ** 2, axis=1)[:, None] + self._sv_sq[None, :] - 2.0 * X @ S.T
            return np.exp(-self.gamma_ * np.maximum(d2, 0.0)), None
        base = self.gamma_ * X @ S.T + self.coef0
        return base ** self.degree, base

    def jacobian(self, X) -> np.ndarray:
        """``df_j/dx_k`` at every row of ``X``: shape ``(n, n_outputs, n_features)``."""
        check_is_fitted(self, "estimators_")
        X = validate_data(self, X, reset=False, dtype=np.float64)
        g, S, A = self.gamma_, self.support_vectors_, self.dual_coef_
        J = np.empty((len(X), self.n_outputs_, X.shape[1]))
        for lo in range(0, len(X), _CHUNK):
            rows = X[lo:lo + _CHUNK]
            K, base = self._kernel(rows)
            for j in range(self.n_outputs_):
                if self.kernel == "rbf":   # -2 g sum_i a_i k_i (x - s_i)
                    ka = K * A[:, j]
                    J[lo:lo + _CHUNK, j] = -2.0 * g * (ka.sum(axis=1)[:, None] * rows - ka @ S)
                else:                      # p g sum_i a_i base_i^(p-1) s_i
                    J[lo:lo + _CHUNK, j] = (self.degree * g * A[:, j]
                                            * base ** (self.degree - 1)) @ S
        return J
