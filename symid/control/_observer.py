"""A state observer for control from noisy observations: an extended Kalman filter on the
learned transition model.

A planner that acts on raw noisy observations plans from a state that is off by the sensor
noise at every step, and a balancing task fails on that alone (``InvertedPendulum-v5`` with
Gaussian noise of standard deviation 0.01 on its observation: 113-386 of 1,000 with a model
that solves the clean env).  :class:`ModelObserver` is the discrete-time extended Kalman
filter of the model ``x' = f(x, u) + w``, ``z = x + v`` (every state is measured, through
the observation adapter): predict ``x^- = f(x, u)``, ``P^- = A P A' + Q`` with
``A = df/dx`` (the model's exact Jacobian), then update ``K = P^- (P^- + R)^-1``,
``x = x^- + K (z - x^-)`` (angle differences wrapped), ``P = (I - K) P^-``.

:func:`noise_from_residuals` estimates the two noise levels from the log the model was
fitted to.  With ``e_k = z_{k+1} - f(z_k, u_k) = w_k + v_{k+1} - A v_k``, the lag-1
autocovariance of the residuals is ``E[e_{k+1} e_k'] = -A R``, so each state's
measurement variance is ``R_jj = -C1_jj / A_jj`` (``A_jj`` the mean diagonal of the
Jacobian along the log), and its process variance what remains of the residual variance,
``Q_jj = C0_jj - R_jj - (A R A')_jj`` (an autocovariance least-squares estimate in the
manner of Odelson, Rajamani and Rawlings, 2006, kept to the diagonal).  Model errors that
persist from step to step make ``C1`` less negative: the estimate of ``R`` then errs low,
and the filter trusts the observations more (with ``R = 0`` it passes them through).

Written here: the filter is a few lines of linear algebra around the model's own
``predict_step`` and exact ``jacobian``; filterpy, the usual Python package for it, has
had no release since 2018.  The estimation layer's
:class:`~symid.estimation.ExtendedKalmanFilter` is the continuous-discrete filter of the
free-flight study (a vector field and partial measurements over a whole record), not a
one-step filter inside a control loop.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from symid.dynamics import Dataset, wrap_angle

SMOOTHED_WITHIN = 6.0
"""A sequence whose smoothed states leave the observations by more than this many
measurement standard deviations anywhere is kept as logged (the smoother followed a wrong
model away from the data; a Gaussian error exceeds six deviations once in 500 million)."""

VARIANCE_FLOOR = 1e-12
"""Smallest process variance (relative to the state's variance) the filter is given: a
model is never taken as exact."""


def _wrapped(d: np.ndarray, angles) -> np.ndarray:
    """A copy of ``d`` with its periodic components (``angles``, a mask of the last axis,
    or ``None``) wrapped to ``[-pi, pi)``."""
    d = np.array(d, dtype=float)
    if angles is not None and np.any(angles):
        d[..., angles] = wrap_angle(d[..., angles])
    return d


def _variances(value, n: int, name: str) -> np.ndarray:
    """Per-state variances from standard deviations (a scalar or one per state)."""
    std = np.asarray(value, dtype=float).reshape(-1)
    if std.size == 1:
        std = np.full(n, float(std[0]))
    if std.size != n or not np.all(np.isfinite(std)) or np.any(std < 0):
        raise ValueError(f"{name} must be a standard deviation >= 0, one or one per state "
                         f"({n}); got {value!r}")
    return std ** 2


@dataclass(frozen=True)
class NoiseEstimate:
    """Per-state noise levels estimated from a log (standard deviations)."""

    measurement_std: np.ndarray
    process_std: np.ndarray


def noise_from_residuals(model, data) -> NoiseEstimate:
    """Measurement and process noise of every state from the one-step residuals of a log.

    Parameters
    ----------
    model : fitted state-space model
        With ``predict_step(X, U)`` and ``jacobian(X, U) -> (A, B)``.
    data : Dataset
        The log (its states, inputs and angles); the residuals and their lag-1
        autocovariance are taken within each sequence and pooled.

    Returns
    -------
    NoiseEstimate
    """
    states, inputs = list(data.states), list(data.inputs)
    angles = np.array([s in set(data.angles) for s in states], dtype=bool)
    c0, c1, jac, n0, n1 = 0.0, 0.0, 0.0, 0, 0
    for S, V in zip(data.arrays(states), data.arrays(inputs), strict=True):
        if len(S) < 2:
            continue
        X, U = S[:-1], V[:-1]
        E = S[1:] - np.asarray(model.predict_step(X, U), dtype=float)
        E[:, angles] = wrap_angle(E[:, angles])
        c0 = c0 + np.sum(E * E, axis=0)
        c1 = c1 + np.sum(E[1:] * E[:-1], axis=0)
        jac = jac + np.sum(np.asarray(model.jacobian(X, U)[0], dtype=float), axis=0)
        n0, n1 = n0 + len(E), n1 + len(E) - 1
    if n1 < 2:
        raise ValueError(f"noise_from_residuals needs sequences of at least 3 samples; the "
                         f"log has {n0} transitions in sequences too short")
    c0, c1, A = c0 / n0, c1 / n1, np.asarray(jac / n0)
    diag = np.diag(A)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(np.abs(diag) > 1e-6, -c1 / diag, 0.0)
    r = np.clip(np.nan_to_num(r), 0.0, c0)
    q = c0 - r - np.diag(A @ np.diag(r) @ A.T)
    X = np.concatenate(data.arrays(states))
    floor = VARIANCE_FLOOR * np.maximum(np.var(X, axis=0), 1.0)
    return NoiseEstimate(np.sqrt(r), np.sqrt(np.maximum(q, floor)))


class ModelObserver:
    """Extended Kalman filter of a learned transition model: state estimates from noisy
    observations of every state, for a planner to act on.

    Parameters
    ----------
    transition : callable
        ``transition(X, U) -> X_next`` on rows (a fitted model's ``predict_step``).
    measurement_std, process_std : float or array-like of shape (n_states,)
        Standard deviations of the observation noise and of the model's one-step error
        (e.g. from :func:`noise_from_residuals`).
    jacobian : callable, optional
        ``jacobian(X, U) -> (A, B)``; default the model's own when ``transition`` is a
        model's ``predict_step``.
    angles : sequence of bool, optional
        Periodic states (innovations and estimates wrapped); default the model's angles.

    Attributes
    ----------
    x, P : ndarray or None
        The current estimate and its covariance (``None`` before the first observation).
    n_resets : int
        Steps at which the filter restarted from the observation (the model left the
        finite numbers, or no noise at all left nothing to weigh).

    Examples
    --------
    >>> import numpy as np
    >>> step = lambda X, U: X + 0.1 * U
    >>> jac = lambda X, U: (np.ones((len(X), 1, 1)), np.full((len(X), 1, 1), 0.1))
    >>> obs = ModelObserver(step, 0.5, 0.01, jacobian=jac)
    >>> rng = np.random.default_rng(0)
    >>> x, errors = np.zeros(1), []
    >>> for _ in range(200):
    ...     x = step(x[None], np.ones((1, 1)))[0]
    ...     errors.append(obs(x + 0.5 * rng.standard_normal(1), [1.0])[0] - x[0])
    >>> bool(np.std(errors[50:]) < 0.2)          # the raw observations are off by 0.5
    True
    """

    x: np.ndarray | None      # the estimate (None: the next observation starts one)
    P: np.ndarray | None      # its covariance

    def __init__(self, transition, measurement_std, process_std, jacobian=None,
                 angles=None):
        if not callable(transition):
            raise TypeError("ModelObserver needs a callable transition(X, U) -> X_next")
        owner = getattr(transition, "__self__", None)
        if jacobian is None and owner is not None and callable(getattr(owner, "jacobian", None)):
            jacobian = owner.jacobian
        if not callable(jacobian):
            raise TypeError("ModelObserver needs the model's jacobian(X, U) -> (A, B): give "
                            "jacobian= or a fitted model's predict_step")
        states = list(getattr(owner, "states_", []) or [])
        if angles is None and states:
            angles = [s in set(getattr(owner, "angles_", ())) for s in states]
        self.transition, self.jacobian = transition, jacobian
        for name, value in (("measurement_std", measurement_std), ("process_std", process_std)):
            _variances(value, np.size(value), name)          # named now, sizes at the call
        self.measurement_std, self.process_std = measurement_std, process_std
        self._covariances: tuple[int, np.ndarray, np.ndarray] | None = None
        self.angles = None if angles is None else np.asarray(angles, dtype=bool)
        self.n_resets = 0
        self.reset()

    def reset(self) -> None:
        """Forget the estimate (the next observation starts a new one)."""
        self.x = self.P = None

    def _noise(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """The covariances ``R`` and ``Q`` for ``n`` states (checked once per size)."""
        if self._covariances is None or self._covariances[0] != n:
            self._covariances = (n, np.diag(_variances(self.measurement_std, n,
                                                        "measurement_std")),
                                 np.diag(_variances(self.process_std, n, "process_std")))
        return self._covariances[1], self._covariances[2]

    def __call__(self, z, u_previous=None) -> np.ndarray:
        """The state estimate after observing ``z`` (shape ``(n_states,)``), given the
        action ``u_previous`` applied since the last call (ignored on the first)."""
        z = np.asarray(z, dtype=float).reshape(-1)
        n = z.size
        R, Q = self._noise(n)
        if self.x is None or u_previous is None:
            self.x, self.P = z.copy(), R.copy()
            return self.x.copy()
        u = np.asarray(u_previous, dtype=float).reshape(1, -1)
        with np.errstate(all="ignore"):
            prior = np.asarray(self.transition(self.x[None], u), dtype=float).reshape(-1)
            A = np.asarray(self.jacobian(self.x[None], u)[0], dtype=float).reshape(n, n)
            P = A @ self.P @ A.T + Q
            S = P + R
            try:
                K = np.linalg.solve(S.T, P.T).T if np.all(np.isfinite(S)) else None
            except np.linalg.LinAlgError:       # no noise at all: nothing to weigh
                K = None
        if K is None or not (np.all(np.isfinite(prior)) and np.all(np.isfinite(K))):
            self.n_resets += 1
            self.x, self.P = z.copy(), R.copy()
            return self.x.copy()
        self.x = _wrapped(prior + K @ _wrapped(z - prior, self.angles), self.angles)
        P = (np.eye(n) - K) @ P
        self.P = 0.5 * (P + P.T)
        return self.x.copy()


def smooth_states(model, data, noise: NoiseEstimate):
    """The log's states smoothed by the model: an extended Kalman filter forward and a
    Rauch-Tung-Striebel pass backward over each sequence (the model linearised at the
    observed states, one Jacobian call per sequence).

    Fitting a model to noisy states attenuates it (errors in the regressors pull the
    coefficients towards zero); refitting on the smoothed states removes most of that.

    Parameters
    ----------
    model : fitted state-space model
        With ``predict_step`` and ``jacobian``.
    data : Dataset
    noise : NoiseEstimate
        E.g. :func:`noise_from_residuals` of ``model`` on ``data``.

    Returns
    -------
    Dataset
        ``data`` with every state column replaced by its smoothed value (angles wrapped);
        a sequence the smoother moved off the observations by more than
        :data:`SMOOTHED_WITHIN` measurement deviations is kept as logged.
    """
    states, inputs = list(data.states), list(data.inputs)
    angles = np.array([s in set(data.angles) for s in states], dtype=bool)
    R = np.diag(_variances(noise.measurement_std, len(states), "measurement_std"))
    Q = np.diag(_variances(noise.process_std, len(states), "process_std"))
    smoothed = []
    for Z, V in zip(data.arrays(states), data.arrays(inputs), strict=True):
        try:
            smoothed.append(_rts(model, Z, V, R, Q, angles))
        except np.linalg.LinAlgError:
            smoothed.append(Z.copy())           # a singular covariance: keep the log
    frame = data.to_frame()
    frame[states] = np.concatenate(smoothed)
    return Dataset(frame, states=states, inputs=inputs, outputs=data.outputs, Ts=data.Ts,
                   angles=data.angles, time="t", sequence="sequence")


def _rts(model, Z, V, R, Q, angles) -> np.ndarray:
    """Smoothed states of one sequence ``Z`` (observed) under inputs ``V``."""
    n, d = Z.shape
    if n < 2:
        return Z.copy()

    def wrap(v):
        return _wrapped(v, angles)

    xf, Pf = np.empty((n, d)), np.empty((n, d, d))
    xp, Pp, F = np.empty((n, d)), np.empty((n, d, d)), np.empty((n, d, d))
    xf[0], Pf[0] = Z[0], R
    with np.errstate(all="ignore"):
        # linearised at the observed states, all rows in one call (the filtered state is
        # within the noise of them); the predictions are made from the filtered states
        F[1:] = np.asarray(model.jacobian(Z[:-1], V[:-1])[0], dtype=float).reshape(n - 1, d, d)
        for k in range(1, n):
            xp[k] = np.asarray(model.predict_step(xf[k - 1][None], V[k - 1][None]),
                               dtype=float).reshape(-1)
            Pp[k] = F[k] @ Pf[k - 1] @ F[k].T + Q
            K = np.linalg.solve((Pp[k] + R).T, Pp[k].T).T
            xf[k] = wrap(xp[k] + K @ wrap(Z[k] - xp[k]))
            Pf[k] = (np.eye(d) - K) @ Pp[k]
        xs = xf.copy()
        for k in range(n - 2, -1, -1):
            C = np.linalg.solve(Pp[k + 1].T, (Pf[k] @ F[k + 1].T).T).T
            xs[k] = wrap(xf[k] + C @ wrap(xs[k + 1] - xp[k + 1]))
    gap = wrap(xs - Z)
    bound = SMOOTHED_WITHIN * np.sqrt(np.diag(R)) + 1e-12 * (1.0 + np.abs(Z).max(axis=0))
    if not (np.all(np.isfinite(xs)) and np.all(np.abs(gap) <= bound)):
        return Z.copy()            # the model drove the estimate off the log: keep the log
    return xs
