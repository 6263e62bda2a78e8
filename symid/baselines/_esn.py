"""``ESNModel``: an echo state network regressor with an analytic input Jacobian.

The free-flying-objects study (Kim & Billard 2012, Sec. 3.1.3) uses an echo state
network: a fixed random recurrent reservoir of ``R`` leaky tanh units driven by the
input ``u`` (there ``zeta``, position and velocity), read out linearly.  Its state
equation (8) is ``x' = (1/c) (-a x + g(W_in u + W x + W_fb y))``; we take its Euler
step with decay ``a = 1`` and leak rate ``lambda = Ts / c``, without output feedback
(``W_fb = 0``) and with a bias ``b``:

``x_k = (1 - lambda) x_{k-1} + lambda tanh(p_k)``,  ``p_k = W_in u_k + W x_{k-1} + b``,

from rest (``x = 0``) at the start of every sequence.  The readout is eq. (9) with the
identity output function: ``y_k = W_outx x_k + W_outu u_k + c_out``, fitted by ridge
regression on ``[x_k, u_k, 1]``.  ``W_in`` and ``b`` are uniform in
``[-input_scaling, input_scaling]`` (on standardised inputs), ``W`` is dense ("fully
connected", Sec. 3.1.3) and rescaled to the spectral radius ``rho``; the paper's grid is
``R`` in 20..80 and ``rho`` in 0.1..0.8 (Table 6).

The EKF needs ``dy/du`` (Table 1, eq. (31): ``W_outx dx/du + W_outu``).  With ``dx/du``
the instantaneous sensitivity of the state to the current input, the past state
``x_{k-1}`` held fixed, this is

``dy_k/du_k = W_outx diag(lambda tanh'(p_k)) W_in + W_outu``.

An ESN needs a short history to settle its reservoir: the paper gives it 0.05 s of data
(6 samples at 120 Hz, Sec. 4.3) before predicting; here ``washout`` drops such samples
from the readout fit and :meth:`ESNModel.initial_state` warms a state up on them.

Written here rather than taken from a package: we found no maintained ESN package that
follows the scikit-learn estimator contract and exposes an analytic input Jacobian.
"""

from __future__ import annotations

import numpy as np
from scipy import linalg
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.utils import check_random_state
from sklearn.utils.validation import check_is_fitted, validate_data

from symid._utils._params import Interval, check_params


def _ridge(A, B, ridge: float) -> np.ndarray:
    """``argmin |A w - B|^2 + ridge |w|^2`` (closed form; minimum norm if ``ridge = 0``)."""
    if ridge > 0:
        try:
            return linalg.solve(A.T @ A + ridge * np.eye(A.shape[1]), A.T @ B, assume_a="pos")
        except linalg.LinAlgError:
            pass
    return np.linalg.lstsq(A, B, rcond=None)[0]


_PARAMS = {
    "n_reservoir": Interval(int, 1),
    "spectral_radius": Interval(float, 0.0, closed="neither"),
    "leak_rate": Interval(float, 0.0, 1.0, closed="right"),
    "input_scaling": Interval(float, 0.0, closed="neither"),
    "ridge": Interval(float, 0.0),
    "washout": Interval(int, 0),
}
"""The parameters' ranges (checked at ``fit``)."""


class ESNModel(RegressorMixin, BaseEstimator):
    """Echo state network regressor (multi-output) with :meth:`jacobian`.

    Rows of ``X`` are consecutive time samples of the input ``u``; ``sequence_lengths``
    splits them into independent sequences (e.g. one per throw), and the reservoir
    starts from rest at the start of each.

    Parameters
    ----------
    n_reservoir : int, default=50
        Number of reservoir units ``R``.
    spectral_radius : float, default=0.5
        Largest absolute eigenvalue ``rho`` of the reservoir matrix ``W``; must be > 0
        (the paper uses ``rho < 1``).
    leak_rate : float, default=1.0
        Leak rate ``lambda`` in (0, 1] of the leaky-integrator units, the Euler step
        ``Ts / c`` of eq. (8) with decay ``a = 1``; 1 gives a plain tanh reservoir.
    input_scaling : float, default=1.0
        Half-width of the uniform input weights ``W_in`` and biases ``b``; the inputs
        are standardised (training mean and standard deviation) before ``W_in``.
    ridge : float, default=1e-6
        Ridge penalty on the readout weights (as ``alpha`` of
        :class:`sklearn.linear_model.Ridge`; the intercept is not penalised).  The
        input columns are standardised for the fit, so the penalty is unit-free.
    washout : int, default=0
        Samples at the start of each sequence left out of the readout fit while the
        reservoir settles; the paper's 0.05 s at 120 Hz is 6.
    random_state : int, RandomState instance or None, default=None
        Seed of ``W_in``, ``b`` and ``W``.

    Attributes
    ----------
    W_in_ : ndarray of shape (n_reservoir, n_features)
        Input weights, with the input standardisation folded in (they act on raw ``u``).
    bias_ : ndarray of shape (n_reservoir,)
        Reservoir biases, likewise on raw ``u``.
    W_ : ndarray of shape (n_reservoir, n_reservoir)
        Reservoir matrix, of spectral radius ``spectral_radius``.
    W_outx_ : ndarray of shape (n_outputs, n_reservoir)
        Readout from the reservoir state.
    W_outu_ : ndarray of shape (n_outputs, n_features)
        Readout from the raw input.
    intercept_ : ndarray of shape (n_outputs,)
        Readout constant.
    n_outputs_ : int
        Number of outputs.
    n_reservoir_ : int
        Length of the reservoir state.
    input_mean_, input_scale_ : ndarray of shape (n_features,)
        The training inputs' mean and standard deviation (1 for a constant column).

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(200) * 0.05
    >>> X = np.sin(t)[:, None]
    >>> est = ESNModel(n_reservoir=20, washout=5, random_state=0).fit(X, np.cos(t))
    >>> est.jacobian(X[:3]).shape
    (3, 1, 1)
    >>> state, y = est.step(est.initial_state(X[:6]), X[6])
    >>> state.shape, y.shape
    ((20,), ())
    """

    def __init__(self, n_reservoir=50, spectral_radius=0.5, leak_rate=1.0, input_scaling=1.0,
                 ridge=1e-6, washout=0, random_state=None):
        self.n_reservoir = n_reservoir
        self.spectral_radius = spectral_radius
        self.leak_rate = leak_rate
        self.input_scaling = input_scaling
        self.ridge = ridge
        self.washout = washout
        self.random_state = random_state

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.target_tags.multi_output = True
        return tags

    # ------------------------------------------------------------------ checks
    def _check_params(self) -> None:
        check_params(type(self).__name__, self.get_params(), _PARAMS)

    def _lengths(self, sequence_lengths, n_samples: int) -> np.ndarray:
        name = type(self).__name__
        if sequence_lengths is None:
            return np.array([n_samples])
        lengths = np.asarray(sequence_lengths)
        if (lengths.ndim != 1 or lengths.size == 0
                or not np.issubdtype(lengths.dtype, np.integer) or np.any(lengths < 1)):
            raise ValueError(f"{name}: sequence_lengths must be a non-empty 1-D sequence of "
                             f"integers >= 1, got {sequence_lengths!r}")
        if int(lengths.sum()) != n_samples:
            raise ValueError(f"{name}: sequence_lengths must sum to the number of samples "
                             f"({n_samples}), but {sequence_lengths!r} sums to "
                             f"{int(lengths.sum())}")
        return lengths.astype(np.intp)

    def _check_state(self, state) -> np.ndarray:
        state = np.asarray(state, dtype=np.float64)
        if state.ndim < 1 or state.shape[-1] != self.n_reservoir_:
            raise ValueError(f"{type(self).__name__}: state must have a last axis of length "
                             f"n_reservoir={self.n_reservoir_}, got shape {state.shape}")
        return state

    def _check_input(self, u) -> np.ndarray:
        u = np.asarray(u, dtype=np.float64)
        if u.ndim < 1 or u.shape[-1] != self.n_features_in_:
            raise ValueError(f"{type(self).__name__}: u must have a last axis of length "
                             f"n_features_in_={self.n_features_in_}, got shape {u.shape}")
        return u

    # ------------------------------------------------------------------ reservoir
    def _init_reservoir(self, X) -> np.ndarray:
        """Draw ``W_in``, ``b``, ``W``; return the standardised inputs."""
        rng = check_random_state(self.random_state)
        R, d, s = int(self.n_reservoir), X.shape[1], float(self.input_scaling)
        W_in = s * rng.uniform(-1.0, 1.0, size=(R, d))
        bias = s * rng.uniform(-1.0, 1.0, size=R)
        W = rng.uniform(-1.0, 1.0, size=(R, R))
        radius = float(np.max(np.abs(np.linalg.eigvals(W))))
        self.W_ = W * (self.spectral_radius / radius) if radius > 0 else W
        mean, scale = X.mean(axis=0), X.std(axis=0)
        scale = np.where(scale > 1e-12 * (1.0 + np.abs(mean)), scale, 1.0)
        self.input_mean_, self.input_scale_ = mean, scale
        self.W_in_ = W_in / scale
        self.bias_ = bias - self.W_in_ @ mean
        self.n_reservoir_ = R
        return (X - mean) / scale

    def _run(self, X, lengths):
        """Pre-activations ``p_k`` and states ``x_k`` at every row, from rest per sequence.

        The loop runs over time only; the sequences advance together (longest first).
        """
        drive = X @ self.W_in_.T + self.bias_
        pre, states = np.empty_like(drive), np.empty_like(drive)
        order = np.argsort(-lengths, kind="stable")
        lens, starts = lengths[order], (np.cumsum(lengths) - lengths)[order]
        active = len(lens) - np.searchsorted(np.sort(lengths), np.arange(lens[0]), side="right")
        a, W_T = float(self.leak_rate), self.W_.T
        x = np.zeros((len(lens), self.n_reservoir_))
        for t, m in enumerate(active):
            rows = starts[:m] + t
            p = drive[rows] + x[:m] @ W_T
            x[:m] = (1.0 - a) * x[:m] + a * np.tanh(p)
            pre[rows], states[rows] = p, x[:m]
        return pre, states

    def _readout(self, states, u) -> np.ndarray:
        return states @ self.W_outx_.T + u @ self.W_outu_.T + self.intercept_

    def _input_jacobian(self, pre) -> np.ndarray:
        sens = self.leak_rate * (1.0 - np.tanh(pre) ** 2)                 # (..., R)
        return (self.W_outx_ * sens[..., None, :]) @ self.W_in_ + self.W_outu_

    # ------------------------------------------------------------------ API
    def fit(self, X, y, sequence_lengths=None):
        """Fit the readout on ``X`` (n, d) and ``y`` (n,) or (n, m).

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
            Inputs, consecutive in time within each sequence.
        y : array-like of shape (n_samples,) or (n_samples, n_outputs)
        sequence_lengths : array-like of int, default=None
            Lengths of the consecutive sequences in ``X`` (summing to ``n_samples``); the
            reservoir is reset at each start.  ``None``: one sequence.

        Returns
        -------
        self : ESNModel
        """
        self._check_params()
        X, y = validate_data(self, X, y, multi_output=True, y_numeric=True, dtype=np.float64)
        lengths = self._lengths(sequence_lengths, len(X))
        if self.washout and np.any(lengths <= self.washout):
            i = int(np.argmax(lengths <= self.washout))
            raise ValueError(f"{type(self).__name__}: washout={self.washout} must be smaller "
                             f"than every sequence's length, but sequence {i} has "
                             f"{lengths[i]} sample{'s' if lengths[i] != 1 else ''}")
        Y = y.reshape(len(y), -1)
        self._single = y.ndim == 1
        self.n_outputs_ = Y.shape[1]
        U = self._init_reservoir(X)
        _, states = self._run(X, lengths)
        keep = np.ones(len(X), dtype=bool)
        for start in np.cumsum(lengths) - lengths:
            keep[start:start + self.washout] = False
        Z, Y = np.hstack([states, U])[keep], Y[keep]
        z_mean, y_mean = Z.mean(axis=0), Y.mean(axis=0)
        coef = _ridge(Z - z_mean, Y - y_mean, float(self.ridge))          # (R + d, m)
        R = self.n_reservoir_
        self.W_outx_ = coef[:R].T
        # back from standardised to raw inputs: W_outu (u - mean) / scale
        self.W_outu_ = coef[R:].T / self.input_scale_
        self.intercept_ = y_mean - z_mean @ coef - self.W_outu_ @ self.input_mean_
        return self

    def predict(self, X, sequence_lengths=None):
        """Outputs at every row, the reservoir run from rest over each sequence.

        Returns shape ``(n,)`` (one output) or ``(n, m)``.
        """
        check_is_fitted(self, "W_outx_")
        X = validate_data(self, X, reset=False, dtype=np.float64)
        _, states = self._run(X, self._lengths(sequence_lengths, len(X)))
        out = self._readout(states, X)
        return out[:, 0] if self._single else out

    def jacobian(self, X, sequence_lengths=None) -> np.ndarray:
        """``dy_j/du_k`` at every row of ``X``: shape ``(n, n_outputs, n_features)``.

        The derivative of the output at row ``k`` with respect to that row's input
        ``u_k``, the previous reservoir state ``x_{k-1}`` (from running the reservoir
        over the sequence, as :meth:`predict`) held fixed:
        ``W_outx diag(leak_rate tanh'(p_k)) W_in + W_outu``.  This is eq. (31) of the
        paper with ``dx/du`` the instantaneous sensitivity of the state to the input;
        the dependence of ``x_{k-1}`` on earlier inputs is not included.
        """
        check_is_fitted(self, "W_outx_")
        X = validate_data(self, X, reset=False, dtype=np.float64)
        pre, _ = self._run(X, self._lengths(sequence_lengths, len(X)))
        return self._input_jacobian(pre)

    def reset(self) -> np.ndarray:
        """The reservoir at rest, ``zeros(n_reservoir)``: the state before a sequence."""
        check_is_fitted(self, "W_outx_")
        return np.zeros(self.n_reservoir_)

    def initial_state(self, X=None) -> np.ndarray:
        """The reservoir state after running from rest over the history ``X``.

        Parameters
        ----------
        X : array-like of shape (n_history, n_features), default=None
            The samples that precede the first :meth:`step` (the paper gives 0.05 s,
            Sec. 4.3).  ``None``: the state at rest, as :meth:`reset`.

        Returns
        -------
        state : ndarray of shape (n_reservoir,)
        """
        if X is None:
            return self.reset()
        check_is_fitted(self, "W_outx_")
        X = validate_data(self, X, reset=False, dtype=np.float64)
        return self._run(X, np.array([len(X)]))[1][-1].copy()

    def step(self, state, u):
        """Advance the reservoir by one sample: ``(new_state, y)``, without side effects.

        Parameters
        ----------
        state : array-like of shape (..., n_reservoir)
            Reservoir state before the sample (from :meth:`initial_state` or a
            previous :meth:`step`).
        u : array-like of shape (..., n_features)
            The input sample(s); leading axes broadcast against those of ``state``.

        Returns
        -------
        new_state : ndarray of shape (..., n_reservoir)
        y : ndarray of shape (..., n_outputs), or (...) for a model fitted on 1-D ``y``
        """
        check_is_fitted(self, "W_outx_")
        state, u = self._check_state(state), self._check_input(u)
        a = float(self.leak_rate)
        p = u @ self.W_in_.T + self.bias_ + state @ self.W_.T
        new_state = (1.0 - a) * state + a * np.tanh(p)
        y = self._readout(new_state, u)
        return new_state, (y[..., 0] if self._single else y)

    def step_jacobian(self, state, u) -> np.ndarray:
        """``dy/du`` of :meth:`step` at fixed ``state``: shape ``(..., n_outputs, n_features)``.

        ``W_outx diag(leak_rate tanh'(p)) W_in + W_outu`` with
        ``p = W_in u + W state + b`` (eq. (31), see :meth:`jacobian`).
        """
        check_is_fitted(self, "W_outx_")
        state, u = self._check_state(state), self._check_input(u)
        p = u @ self.W_in_.T + self.bias_ + state @ self.W_.T
        return self._input_jacobian(p)
