"""``GMRModel``: Gaussian mixture regression with an analytic Jacobian.

A Gaussian mixture (scikit-learn's :class:`~sklearn.mixture.GaussianMixture`, full
covariances) is fitted to the joint samples ``[x, y]``; the prediction is the
conditional mean (Kim & Billard 2012, Sec. 3.2; Table 1 for the Jacobian):

``f(x) = sum_k w_k(x) m_k(x)``, ``m_k(x) = mu_yk + A_k (x - mu_xk)``,
``A_k = S_yxk S_xxk^-1``, ``w_k(x) ~ pi_k N(x; mu_xk, S_xxk)``, so

``df/dx = sum_k [w_k A_k + m_k(x) dw_k/dx^T]`` with
``dw_k/dx = w_k (g_k - sum_j w_j g_j)`` and ``g_k = -S_xxk^-1 (x - mu_xk)``.

Responsibilities are computed in log space (no underflow far from the data).
"""

from __future__ import annotations

import numpy as np
from scipy.special import logsumexp
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.mixture import GaussianMixture
from sklearn.utils.validation import check_is_fitted, validate_data


class GMRModel(RegressorMixin, BaseEstimator):
    """Gaussian mixture regression (multi-output) with :meth:`jacobian`.

    Parameters
    ----------
    n_components : int, default=5
    reg_covar : float, default=1e-6
        Added to the covariances' diagonals (as in scikit-learn).
    random_state : int or None, default=None

    Attributes
    ----------
    mixture_ : GaussianMixture
        The joint mixture over ``[x, y]``.

    Examples
    --------
    >>> import numpy as np
    >>> X = np.random.default_rng(0).uniform(-1, 1, (200, 1))
    >>> est = GMRModel(n_components=4, random_state=0).fit(X, np.sin(3 * X[:, 0]))
    >>> est.jacobian(X[:2]).shape
    (2, 1, 1)
    """

    def __init__(self, n_components=5, reg_covar=1e-6, random_state=None):
        self.n_components = n_components
        self.reg_covar = reg_covar
        self.random_state = random_state

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.target_tags.multi_output = True
        return tags

    def fit(self, X, y):
        """Fit the joint mixture of ``X`` (n, d) and ``y`` (n,) or (n, m)."""
        if not (isinstance(self.n_components, int | np.integer) and self.n_components >= 1):
            raise ValueError(f"GMRModel: n_components must be an integer >= 1, "
                             f"got {self.n_components!r}")
        X, y = validate_data(self, X, y, multi_output=True, y_numeric=True, dtype=np.float64)
        Y = y.reshape(len(y), -1)
        self._single = y.ndim == 1
        d = X.shape[1]
        n_components = min(int(self.n_components), len(X))
        self.mixture_ = GaussianMixture(n_components, covariance_type="full",
                                        reg_covar=self.reg_covar,
                                        random_state=self.random_state).fit(np.hstack([X, Y]))
        mu, S = self.mixture_.means_, self.mixture_.covariances_
        self.mu_x_, self.mu_y_ = mu[:, :d], mu[:, d:]
        Sxx, Syx = S[:, :d, :d], S[:, d:, :d]
        self.Sxx_inv_ = np.linalg.inv(Sxx)
        self.A_ = Syx @ self.Sxx_inv_
        _, logdet = np.linalg.slogdet(Sxx)
        self.log_norm_ = np.log(self.mixture_.weights_) - 0.5 * (logdet + d * np.log(2 * np.pi))
        return self

    def _parts(self, X):
        diff = X[:, None, :] - self.mu_x_[None]                       # (n, K, d)
        g = -np.einsum("kde,nke->nkd", self.Sxx_inv_, diff)           # (n, K, d)
        log_w = self.log_norm_[None] + 0.5 * np.einsum("nkd,nkd->nk", diff, g)
        w = np.exp(log_w - logsumexp(log_w, axis=1, keepdims=True))   # (n, K)
        m = self.mu_y_[None] + np.einsum("kmd,nkd->nkm", self.A_, diff)  # (n, K, m)
        return w, m, g

    def predict(self, X):
        """Conditional means, shape ``(n,)`` (one output) or ``(n, m)``."""
        check_is_fitted(self, "mixture_")
        X = validate_data(self, X, reset=False, dtype=np.float64)
        w, m, _ = self._parts(X)
        out = np.einsum("nk,nkm->nm", w, m)
        return out[:, 0] if self._single else out

    def jacobian(self, X) -> np.ndarray:
        """``df_j/dx_k`` at every row of ``X``: shape ``(n, n_outputs, n_features)``."""
        check_is_fitted(self, "mixture_")
        X = validate_data(self, X, reset=False, dtype=np.float64)
        w, m, g = self._parts(X)
        dw = w[:, :, None] * (g - np.einsum("nk,nkd->nd", w, g)[:, None, :])   # (n, K, d)
        return (np.einsum("nk,kmd->nmd", w, self.A_)
                + np.einsum("nkm,nkd->nmd", m, dw))
