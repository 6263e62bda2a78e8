"""``LWPRModel``: locally weighted projection regression with an analytic Jacobian.

LWPR (Vijayakumar, D'Souza & Schaal 2005) is the incremental regressor of the
free-flying-objects study (Kim & Billard 2012, Sec. 3.1.5, eqs. (11)-(13); Table 1,
eqs. (32)-(33) for the Jacobian).  No maintained LWPR package installs from the package
registries, so the algorithm is implemented here, from its published description.

For every output an independent set of receptive fields ``s`` is grown, each with

* a centre ``c_s``: the training point that created it, never moved;
* a distance metric ``D_s = M_s^T M_s``, ``M_s`` upper triangular with a positive
  diagonal (so ``D_s`` stays positive definite), initially ``D = init_D I`` (or a
  diagonal), and the activation ``w_s(x) = exp(-(x - c_s)^T D_s (x - c_s) / 2)``;
* a local linear model fitted by incremental partial least squares on the weighted,
  mean-centred inputs, with a forgetting factor.

A sample updates every field with ``w > 0.001`` (the others are left as they are); when
no field has ``w > w_gen`` a new field is created at the sample, with ``D = init_D`` (not
copied from a neighbour).  Fields are neither merged nor pruned.  The prediction is the
normalised weighted mean ``f(x) = sum_s w_s psi_s(x) / sum_s w_s`` over *all* fields (no
activation cut-off, so ``f`` is smooth and the Jacobian exact), with
``psi_s(x) = b_s + beta_s^T (x - c_s)``: after every :meth:`~LWPRModel.fit` or
:meth:`~LWPRModel.partial_fit` each field's PLS projections are collapsed into this one
linear map in input coordinates, which both :meth:`~LWPRModel.predict` and
:meth:`~LWPRModel.jacobian` use, so they agree exactly.  The Jacobian is eq. (33) with
``dw_s/dx = -w_s D_s (x - c_s)``.

Choices (ours where the published algorithm leaves room):

* **Forgetting factor**: per field, ``lambda <- tau lambda + (1 - tau) lambda_final``
  from ``init_lambda = 0.999`` towards ``final_lambda = 0.99999`` (``tau = 0.9999``), as
  in the reference formulation; a fixed factor is ``init_lambda == final_lambda``.
* **Projections**: a field starts with ``min(2, n_in)`` projections, the last one on
  trial; once the trial projection has a weighted count of 10 and its forgetting-weighted
  residual error is below ``add_threshold`` (0.5) times that of the projection before
  it, a new trial projection is added (up to ``n_in``).  All projections are used in the
  prediction.
* **Distance metric**: stochastic gradient descent on the penalised leave-one-out cost
  ``J = (1/W) sum_i w_i sum_r e_{r,i}^2 / (1 - h_{r,i})^2 + (penalty / n_in) sum D_jk^2``
  (``e_r`` the residual after projection ``r``, ``h_r = w s_r^2 / sum w s_r^2`` its
  leverage), the derivative ``dJ/dw`` of the current sample approximated from
  forgetting-weighted memory traces as in the published algorithm (with ``1 - h``
  clipped at 0.05), step ``-alpha_s dJ/dM`` on the upper triangle of ``M``.  A field
  starts its traces and adapts its metric once its weighted count reaches
  ``2 (n_in + 1)`` (earlier leverages near 1 would inflate the traces for a long time).
  Every field starts with ``alpha_s = learning_rate``; a step that would change an entry
  of ``M`` by more than 10 % of ``max |M|`` is shortened to that and halves ``alpha_s``
  for good (without this, fields on data that is easy to fit widen until they cover
  everything); ``M``'s diagonal is kept >= 1e-6.
* **Normalisation** (``normalize=True``): inputs are centred and divided by their
  standard deviation, outputs likewise, with the statistics of the first :meth:`fit`
  (or first :meth:`partial_fit`) batch; a constant column gets scale 1.  ``init_D``,
  ``learning_rate`` and ``penalty`` then refer to these units, and the fitted
  ``centers_`` / ``metrics_`` are reported in the original ones.  With
  ``normalize=False`` ``D = init_D I`` is in the units of the data (the study's Table 6
  does not say which units its "Initial D" refers to).  Predictions and Jacobians are
  always in the original units.

The sequential per-sample update, the collapse of the projections and the
prediction/Jacobian are numba-compiled (:mod:`symid.baselines._lwpr_kernels`); the fields
live in fixed-capacity arrays whose capacity doubles when full.
"""

from __future__ import annotations

import numbers

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.utils.validation import check_is_fitted, validate_data

from symid._utils._params import Interval, check_params
from symid._utils._random import check_random_state
from symid.baselines import _lwpr_kernels as kern

_INITIAL_CAPACITY = 16


def _check_flag(value):
    return None if isinstance(value, bool | np.bool_) else "must be True or False"


_PARAMS = {
    "w_gen": Interval(float, 0.0, 1.0, closed="neither"),
    "learning_rate": Interval(float, 0.0),
    "penalty": Interval(float, 0.0),
    "init_lambda": Interval(float, 0.0, 1.0, closed="right"),
    "final_lambda": Interval(float, 0.0, 1.0, closed="right"),
    "tau_lambda": Interval(float, 0.0, 1.0),
    "add_threshold": Interval(float, 0.0, 1.0, closed="right"),
    "n_passes": Interval(int, 1),
    "update_D": _check_flag,
    "normalize": _check_flag,
}


class _Fields:
    """The receptive fields of one output, in the kernels' fixed-capacity layout."""

    def __init__(self, d: int, capacity: int = _INITIAL_CAPACITY):
        self.n = np.zeros(1, dtype=np.int64)
        self.S = np.zeros((capacity, kern.N_SCALARS))
        self.C = np.zeros((capacity, d))
        self.V = np.zeros((capacity, kern.N_VECTORS, d))
        self.M = np.zeros((capacity, d, d))
        self.D = np.zeros((capacity, d, d))
        self.Pr = np.zeros((capacity, kern.N_PROJ_VECTORS, d, d))
        self.Q = np.zeros((capacity, kern.N_PROJ_SCALARS, d))
        self.nreg = np.zeros(capacity, dtype=np.int64)

    def _grow(self) -> None:
        for name in ("S", "C", "V", "M", "D", "Pr", "Q", "nreg"):
            old = getattr(self, name)
            new = np.zeros((2 * old.shape[0],) + old.shape[1:], dtype=old.dtype)
            new[:old.shape[0]] = old
            setattr(self, name, new)

    def learn(self, X, y, order, init_m, par) -> None:
        i = 0
        while True:
            i = kern.update(X, y, order, i, self.n, init_m, par, self.S, self.C, self.V,
                            self.M, self.D, self.Pr, self.Q, self.nreg)
            if i == len(order):
                break
            self._grow()
        kern.finalise(int(self.n[0]), self.S, self.C, self.V, self.Pr, self.Q, self.nreg)

    def evaluate(self, X, want_jacobian: bool):
        out = np.empty(len(X))
        J = np.empty((len(X), X.shape[1]) if want_jacobian else (0, X.shape[1]))
        kern.predict(X, int(self.n[0]), self.S, self.C, self.V, self.M, want_jacobian, out, J)
        return out, J


class LWPRModel(RegressorMixin, BaseEstimator):
    """Locally weighted projection regression (multi-output) with :meth:`jacobian`.

    Parameters
    ----------
    init_D : float or array-like of shape (n_features,), default=1.0
        Initial distance metric of a new receptive field: ``D = init_D I`` for a scalar
        ``r`` (the study's "Initial D", ``D = r I``), ``diag(init_D)`` for a vector.  In
        normalised units when ``normalize=True``.  Smaller values give wider fields and
        fewer of them.
    w_gen : float, default=0.1
        A sample creates a new field when no field is activated above ``w_gen``; in (0, 1).
    learning_rate : float, default=5.0
        Initial step size of every field's distance-metric gradient descent (``alpha``);
        >= 0.  A field halves its own rate whenever a step has to be limited.
    penalty : float, default=1e-6
        Weight ``gamma`` of the smoothness penalty ``(gamma / n_in) sum D_jk^2``; >= 0.
    update_D : bool, default=True
        Adapt the distance metrics (False keeps ``D = init_D``).
    init_lambda, final_lambda : float, default=0.999, 0.99999
        Forgetting factor of a new field and its limit, in (0, 1].
    tau_lambda : float, default=0.9999
        Rate of the forgetting factor's approach to ``final_lambda``, in [0, 1].
    add_threshold : float, default=0.5
        A projection is added when the trial projection's residual error is below this
        fraction of the previous one's; in (0, 1].
    n_passes : int, default=3
        Passes of :meth:`fit` over the (shuffled) training data; >= 1.
    normalize : bool, default=True
        Centre and scale inputs and outputs by the first batch's mean and standard
        deviation (see the module notes).
    random_state : int, Generator or None, default=None
        Seeds the shuffling of :meth:`fit`.

    Attributes
    ----------
    n_outputs_ : int
    n_receptive_fields_ : ndarray of shape (n_outputs,)
        Receptive fields per output.
    centers_ : list of ndarray of shape (n_fields, n_features)
        Field centres per output, in input units.
    metrics_ : list of ndarray of shape (n_fields, n_features, n_features)
        Distance metrics ``D_s`` per output, in input units.
    n_projections_ : list of ndarray of shape (n_fields,)
        PLS projections of every field, per output.

    Examples
    --------
    >>> import numpy as np
    >>> X = np.random.default_rng(0).uniform(-1, 1, (300, 2))
    >>> est = LWPRModel(init_D=4.0, random_state=0).fit(X, np.sin(2 * X[:, 0]) * X[:, 1])
    >>> est.jacobian(X[:3]).shape
    (3, 1, 2)
    """

    def __init__(self, init_D=1.0, w_gen=0.1, learning_rate=5.0, penalty=1e-6,
                 update_D=True, init_lambda=0.999, final_lambda=0.99999, tau_lambda=0.9999,
                 add_threshold=0.5, n_passes=3, normalize=True, random_state=None):
        self.init_D = init_D
        self.w_gen = w_gen
        self.learning_rate = learning_rate
        self.penalty = penalty
        self.update_D = update_D
        self.init_lambda = init_lambda
        self.final_lambda = final_lambda
        self.tau_lambda = tau_lambda
        self.add_threshold = add_threshold
        self.n_passes = n_passes
        self.normalize = normalize
        self.random_state = random_state

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.target_tags.multi_output = True
        return tags

    # ------------------------------------------------------------------ parameters
    def _check_params(self) -> None:
        check_params("LWPRModel", self.get_params(), _PARAMS)

    def _init_m(self, d: int) -> np.ndarray:
        """``sqrt(diag(init_D))`` in internal units, after checking ``init_D``."""
        value = self.init_D
        if isinstance(value, numbers.Real) and not isinstance(value, bool):
            diag = np.full(d, float(value))
        else:
            try:
                diag = np.asarray(value, dtype=np.float64)
            except (TypeError, ValueError):
                diag = np.full(d, np.nan)
            if diag.shape != (d,):
                raise ValueError(f"LWPRModel: parameter 'init_D' must be a number or have "
                                 f"one entry per feature ({d}), got {value!r}")
        if not np.all(np.isfinite(diag) & (diag > 0)):
            raise ValueError(f"LWPRModel: parameter 'init_D' must be > 0 and finite, "
                             f"got {value!r}")
        return np.sqrt(diag)

    def _par(self) -> np.ndarray:
        par = np.empty(kern.N_PARAMS)
        par[kern.P_WGEN] = self.w_gen
        par[kern.P_ALPHA] = self.learning_rate
        par[kern.P_PENALTY] = self.penalty
        par[kern.P_LAM0] = self.init_lambda
        par[kern.P_LAMF] = self.final_lambda
        par[kern.P_TAU] = self.tau_lambda
        par[kern.P_ADD] = self.add_threshold
        par[kern.P_UPDATE_D] = 1.0 if self.update_D else 0.0
        return par

    # ------------------------------------------------------------------ learning
    def _start(self, X, Y) -> None:
        """Fresh state: scaling from this batch, no fields."""
        d = X.shape[1]
        self._init_diag = self._init_m(d)
        self.n_outputs_ = Y.shape[1]
        if self.normalize:
            sx, sy = X.std(axis=0), Y.std(axis=0)
            self._x_mean, self._x_scale = X.mean(axis=0), np.where(sx > 0, sx, 1.0)
            self._y_mean, self._y_scale = Y.mean(axis=0), np.where(sy > 0, sy, 1.0)
        else:
            self._x_mean, self._x_scale = np.zeros(d), np.ones(d)
            self._y_mean, self._y_scale = np.zeros(Y.shape[1]), np.ones(Y.shape[1])
        self._fields = [_Fields(d) for _ in range(self.n_outputs_)]

    def _learn(self, X, Y, orders) -> None:
        Xn = np.ascontiguousarray((X - self._x_mean) / self._x_scale)
        Yn = (Y - self._y_mean) / self._y_scale
        par = self._par()
        for j, fields in enumerate(self._fields):
            yj = np.ascontiguousarray(Yn[:, j])
            for order in orders:
                fields.learn(Xn, yj, order, self._init_diag, par)
        self._publish()

    def _publish(self) -> None:
        """Fitted attributes in the original input units."""
        sx = self._x_scale
        self.n_receptive_fields_ = np.array([int(f.n[0]) for f in self._fields])
        self.centers_, self.metrics_, self.n_projections_ = [], [], []
        for f in self._fields:
            n = int(f.n[0])
            self.centers_.append(f.C[:n] * sx + self._x_mean)
            self.metrics_.append(f.D[:n] / np.outer(sx, sx))
            self.n_projections_.append(f.nreg[:n].copy())

    def fit(self, X, y):
        """Learn from scratch: ``n_passes`` shuffled passes over ``X`` (n, d) and ``y``.

        ``y`` has shape ``(n,)`` or ``(n, m)``; the fields of earlier fits are discarded.
        """
        self._check_params()
        X, y = validate_data(self, X, y, multi_output=True, y_numeric=True, dtype=np.float64)
        Y = y.reshape(len(y), -1)
        self._single = y.ndim == 1
        self._start(X, Y)
        rng = check_random_state(self.random_state)
        self._learn(X, Y, [rng.permutation(len(X)) for _ in range(self.n_passes)])
        return self

    def partial_fit(self, X, y):
        """Online update: one pass over ``X``, ``y`` in the given order.

        The first call (on an unfitted model) fixes the normalisation, ``init_D``, the
        number of features and of outputs; later calls continue from the current fields.
        """
        first = not hasattr(self, "_fields")
        self._check_params()
        X, y = validate_data(self, X, y, reset=first, multi_output=True, y_numeric=True,
                             dtype=np.float64)
        Y = y.reshape(len(y), -1)
        if first:
            self._single = y.ndim == 1
            self._start(X, Y)
        elif Y.shape[1] != self.n_outputs_:
            raise ValueError(f"LWPRModel.partial_fit: y has {Y.shape[1]} output(s), the "
                             f"model was started with {self.n_outputs_}")
        self._learn(X, Y, [np.arange(len(X))])
        return self

    # ------------------------------------------------------------------ queries
    def _evaluate(self, X, want_jacobian: bool):
        check_is_fitted(self, "n_receptive_fields_")
        X = validate_data(self, X, reset=False, dtype=np.float64)
        Xn = np.ascontiguousarray((X - self._x_mean) / self._x_scale)
        parts = [f.evaluate(Xn, want_jacobian) for f in self._fields]
        F = np.column_stack([p[0] for p in parts]) * self._y_scale + self._y_mean
        if not want_jacobian:
            return F, None
        J = np.stack([p[1] for p in parts], axis=1)                  # (n, m, d)
        return F, J * (self._y_scale[:, None] / self._x_scale[None, :])

    def predict(self, X):
        """Predictions of shape ``(n,)`` (one output) or ``(n, m)``."""
        F, _ = self._evaluate(X, False)
        return F[:, 0] if self._single else F

    def jacobian(self, X) -> np.ndarray:
        """``df_j/dx_k`` at every row of ``X``: shape ``(n, n_outputs, n_features)``."""
        return self._evaluate(X, True)[1]
