"""The continuous-discrete extended Kalman filter of Kim & Billard 2012, Sec. 3.2.

Pure functions :func:`ekf_predict` and :func:`ekf_update` carry the equations; the
thin :class:`ExtendedKalmanFilter` runs them over a measured sequence.

* Prediction (Eqs. (17)-(21)): the state integrates ``zeta_dot = f_AUG(zeta)`` over
  ``dt`` by RK4 (``n_substeps`` steps); the covariance propagates as
  ``P <- Phi P Phi^T + Q_d`` with ``Phi = I + F dt`` and the process noise of Eq. (20)
  with ``Phi(tau) = I + F tau`` integrated in closed form,
  ``Q_d = Q_s dt + (F Q_s + Q_s F^T) dt^2 / 2 + F Q_s F^T dt^3 / 3``
  (``F`` is the Jacobian at the start of the step).
* Update (Eqs. (22)-(25)): ``K = P H^T (H P H^T + R)^-1``, ``x = x + K (z - H x)`` and,
  ours, the Joseph form ``P = (I - K H) P (I - K H)^T + K R K^T`` (the same as Eq. (24)
  in exact arithmetic, and it stays symmetric positive definite).  A measured
  quaternion of the opposite sign is flipped before the residual, the state's
  quaternion renormalised after the update; a measurement with NaN (a dropped frame)
  is skipped, the filter only predicts.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from symid.estimation._dynamics import RigidBodyDynamics


def _rk4_step(dynamics, x, dt, n_substeps):
    h = dt / n_substeps
    f = dynamics.derivative
    for _ in range(n_substeps):
        k1 = f(x)
        k2 = f(x + 0.5 * h * k1)
        k3 = f(x + 0.5 * h * k2)
        k4 = f(x + h * k3)
        x = dynamics.normalize(x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4))
    return x


def discrete_process_noise(F, Qs, dt: float) -> np.ndarray:
    """``Q_d = int_0^dt Phi Q_s Phi^T dtau`` with ``Phi(tau) = I + F tau`` (Eqs. (20)-(21))."""
    FQ = F @ Qs
    return Qs * dt + (FQ + FQ.T) * dt ** 2 / 2.0 + FQ @ F.T * dt ** 3 / 3.0


def ekf_predict(dynamics, x, P, dt: float, Q, n_substeps: int = 1):
    """One prediction step: ``(x_pred, P_pred)`` after ``dt`` seconds.

    Parameters
    ----------
    dynamics : RigidBodyDynamics or SecondOrderDynamics
        Needs ``jacobian`` (a regressor with an analytic Jacobian).
    x : ndarray of shape (n_state,)
    P : ndarray of shape (n_state, n_state)
    dt : float
    Q : ndarray of shape (n_state, n_state)
        Process-noise intensity ``Q_s`` of Eq. (14).
    n_substeps : int, default=1
        RK4 steps for the state over ``dt``.
    """
    F = dynamics.jacobian(x)
    Phi = np.eye(len(x)) + F * dt
    P_pred = Phi @ P @ Phi.T + discrete_process_noise(F, Q, dt)
    return _rk4_step(dynamics, x, dt, n_substeps), 0.5 * (P_pred + P_pred.T)


def ekf_update(dynamics, x, P, z, H, R):
    """One measurement update: ``(x, P, residual)`` (Eqs. (22)-(25), Joseph form).

    Parameters
    ----------
    dynamics : RigidBodyDynamics or SecondOrderDynamics
        For the quaternion sign and renormalisation.
    x, P : the predicted state and covariance
    z : ndarray of shape (n_measured,)
    H : ndarray of shape (n_measured, n_state)
    R : ndarray of shape (n_measured, n_measured)
    """
    residual = dynamics.measurement_residual(z, H @ x)
    S = H @ P @ H.T + R
    K = np.linalg.solve(S, H @ P).T          # P H^T S^-1 (S, P symmetric)
    x_new = dynamics.normalize(x + K @ residual)
    A = np.eye(len(x)) - K @ H
    P_new = A @ P @ A.T + K @ R @ K.T
    return x_new, 0.5 * (P_new + P_new.T), residual


class FilterDiverged(RuntimeError):
    """The filtered state stopped being finite (a model that blows up between frames)."""

    def __init__(self, frame: int):
        super().__init__(f"the EKF diverged at frame {frame}: the model's prediction is not "
                         "finite (an unstable learned model?)")
        self.frame = frame


@dataclass(frozen=True)
class FilterResult:
    """What :meth:`ExtendedKalmanFilter.filter` returns.

    Attributes
    ----------
    states : ndarray of shape (n_frames, n_state)
        Filtered (a posteriori) states.
    covariances : ndarray of shape (n_frames, n_state, n_state)
    residuals : ndarray of shape (n_frames, n_measured)
        Measurement minus prediction (NaN where the frame was skipped).
    skipped : int
        Frames without a finite measurement (prediction only).
    step_seconds : float
        Mean wall time of one predict + update.
    """

    states: np.ndarray
    covariances: np.ndarray
    residuals: np.ndarray
    skipped: int
    step_seconds: float


def _matrix(value, n: int, name: str) -> np.ndarray:
    a = np.asarray(value, dtype=float)
    if a.ndim == 0:
        a = np.full(n, float(a))
    if a.ndim == 1:
        if len(a) != n:
            raise ValueError(f"ExtendedKalmanFilter: {name} needs {n} variances, got {len(a)}")
        a = np.diag(a)
    if a.shape != (n, n):
        raise ValueError(f"ExtendedKalmanFilter: {name} must be a scalar, {n} variances or "
                         f"a {n}x{n} matrix, got shape {a.shape}")
    if not np.all(np.isfinite(a)) or np.any(np.linalg.eigvalsh(0.5 * (a + a.T)) < -1e-12):
        raise ValueError(f"ExtendedKalmanFilter: {name} must be finite and positive "
                         "semi-definite")
    return a


class ExtendedKalmanFilter:
    """Track a measured trajectory with a learned model (Kim & Billard 2012, Sec. 3.2).

    Parameters
    ----------
    dynamics : RigidBodyDynamics or SecondOrderDynamics
        The learned model; its regressor must have an analytic ``jacobian``.
    process_noise : float, sequence or ndarray
        ``Q_s``: a variance for every state, one per state, or the matrix.
    measurement_noise : float, sequence or ndarray
        ``R_s``: the same for the measured components.
    n_measured : int, optional
        The first ``n_measured`` state components are measured (``H = [I 0]``, Eq. (25));
        default: the coordinates (7 for the rigid body: position and quaternion).
    n_substeps : int, default=1
        RK4 steps per prediction.

    Examples
    --------
    >>> import numpy as np
    >>> from symid.estimation import ExtendedKalmanFilter, SecondOrderDynamics
    >>> class Spring:  # x_ddot = -x
    ...     def predict(self, Z):
    ...         return -Z[:, :1]
    ...     def jacobian(self, Z):
    ...         return np.tile([[[-1.0, 0.0]]], (len(Z), 1, 1))
    >>> t = np.arange(200) * 0.05
    >>> z = np.sin(t)[:, None] + 0.05 * np.random.default_rng(0).standard_normal((200, 1))
    >>> ekf = ExtendedKalmanFilter(SecondOrderDynamics(Spring(), 1), 1e-4, 0.05 ** 2)
    >>> result = ekf.filter(z, 0.05, x0=[0.0, 1.0])
    >>> bool(np.sqrt(np.mean((result.states[100:, 0] - np.sin(t[100:])) ** 2)) < 0.03)
    True
    """

    def __init__(self, dynamics, process_noise, measurement_noise, n_measured=None,
                 n_substeps: int = 1):
        self.dynamics = dynamics
        n = dynamics.n_state
        default = 7 if isinstance(dynamics, RigidBodyDynamics) else n - dynamics.n_out
        self.n_measured = int(default if n_measured is None else n_measured)
        if not 1 <= self.n_measured <= n:
            raise ValueError(f"ExtendedKalmanFilter: n_measured must be in 1..{n}, got "
                             f"{n_measured!r}")
        if int(n_substeps) < 1:
            raise ValueError(f"ExtendedKalmanFilter: n_substeps must be >= 1, got "
                             f"{n_substeps!r}")
        self.n_substeps = int(n_substeps)
        self.Q = _matrix(process_noise, n, "process_noise")
        self.R = _matrix(measurement_noise, self.n_measured, "measurement_noise")
        self.H = np.eye(self.n_measured, n)
        dynamics.jacobian(np.zeros(n) + _neutral(dynamics))  # fails now if no Jacobian

    def initial_state(self, measurements, dt: float) -> np.ndarray:
        """A state from the first two measurements (velocities by differences)."""
        Z = np.asarray(measurements, dtype=float)
        if len(Z) < 2 or not np.all(np.isfinite(Z[:2])):
            raise ValueError("ExtendedKalmanFilter: the first two measurements must be finite "
                             "to start the filter without x0")
        if isinstance(self.dynamics, RigidBodyDynamics):
            p0, p1, q0, q1 = Z[0, :3], Z[1, :3], Z[0, 3:7], Z[1, 3:7]
            q0 = q0 / np.linalg.norm(q0)
            q1 = q1 if np.dot(q0, q1) >= 0 else -q1
            # q_dot = q (x) (0, w) / 2, so (0, w) = 2 q* (x) q_dot to first order
            conj = q0 * np.array([1.0, -1.0, -1.0, -1.0])
            w = 2.0 * _quat_product(conj, (q1 / np.linalg.norm(q1) - q0) / dt)[1:]
            return np.concatenate([p0, q0, (p1 - p0) / dt, w])
        D = self.n_measured
        return np.concatenate([Z[0, :D], (Z[1, :D] - Z[0, :D]) / dt,
                               np.zeros(self.dynamics.n_state - 2 * D)])

    def filter(self, measurements, dt: float, x0=None, P0=None) -> FilterResult:
        """Filter a sequence of measurements taken every ``dt`` seconds.

        Raises :class:`FilterDiverged` when the state or covariance stops being finite.

        Parameters
        ----------
        measurements : array-like of shape (n_frames, n_measured)
            NaN rows are dropped frames (predicted through).
        dt : float
        x0 : array-like of shape (n_state,), optional
            Default :meth:`initial_state` (needs the first two frames).
        P0 : array-like, optional
            Initial covariance (scalar, variances or matrix); default ``R`` on the measured
            components and 1 elsewhere.
        """
        Z = np.asarray(measurements, dtype=float)
        if Z.ndim != 2 or Z.shape[1] != self.n_measured:
            raise ValueError(f"ExtendedKalmanFilter.filter: measurements must have shape "
                             f"(n_frames, {self.n_measured}), got {Z.shape}")
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"ExtendedKalmanFilter.filter: dt must be > 0, got {dt!r}")
        n = self.dynamics.n_state
        x = self.initial_state(Z, dt) if x0 is None else np.asarray(x0, dtype=float)
        if x.shape != (n,):
            raise ValueError(f"ExtendedKalmanFilter.filter: x0 must have {n} values")
        if P0 is None:
            P = np.eye(n)
            P[:self.n_measured, :self.n_measured] = self.R
        else:
            P = _matrix(P0, n, "P0")
        states, covs = np.empty((len(Z), n)), np.empty((len(Z), n, n))
        residuals = np.full((len(Z), self.n_measured), np.nan)
        skipped = 0
        start = time.perf_counter()
        for k in range(len(Z)):
            if k > 0:
                with np.errstate(over="ignore", invalid="ignore"):
                    x, P = ekf_predict(self.dynamics, x, P, dt, self.Q, self.n_substeps)
                if not (np.all(np.isfinite(x)) and np.all(np.isfinite(P))):
                    raise FilterDiverged(k)
            if np.all(np.isfinite(Z[k])):
                x, P, residuals[k] = ekf_update(self.dynamics, x, P, Z[k], self.H, self.R)
            else:
                skipped += 1
            states[k], covs[k] = x, P
        seconds = (time.perf_counter() - start) / max(len(Z), 1)
        return FilterResult(states, covs, residuals, skipped, seconds)


def _neutral(dynamics) -> np.ndarray:
    z = np.zeros(dynamics.n_state)
    if isinstance(dynamics, RigidBodyDynamics):
        z[3] = 1.0
    return z


def _quat_product(a, b):
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.array([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw])
