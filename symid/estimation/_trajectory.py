"""Trajectory prediction: integrate a learned second-order model from an initial state.

Kim & Billard 2012, Sec. 4.3 ("prediction of final position and orientation"): the
model is integrated without feedback from the measured trajectory.  Classical RK4 with
a fixed step; several initial states integrate at once (one ``predict`` call per RK4
stage for all of them), and a symbolic model runs in one compiled loop
(:mod:`symid.estimation._compiled`).
"""

from __future__ import annotations

import numpy as np

from symid.estimation._compiled import CompiledDynamics


def predict_trajectory(dynamics, z0, n_steps: int, dt: float, *, compiled: bool | None = None):
    """Predict states by integrating ``dynamics`` from ``z0``.

    Parameters
    ----------
    dynamics : RigidBodyDynamics or SecondOrderDynamics
    z0 : array-like of shape (n_state,) or (n_starts, n_state)
        Initial state(s).
    n_steps : int
        Steps of length ``dt`` (e.g. 120 for 1 s at 120 Hz).
    dt : float
        Step (s).
    compiled : bool, optional
        Use the compiled loop (only for symbolic models; one initial state at a time).
        Default: whenever the model is symbolic.

    Returns
    -------
    ndarray of shape (n_steps + 1, n_state) or (n_starts, n_steps + 1, n_state)
        The first row is ``z0``.

    Examples
    --------
    >>> import numpy as np
    >>> from symid.expr import LinearModel
    >>> from symid.estimation import SecondOrderDynamics, predict_trajectory
    >>> class Fall:  # xi_ddot = -9.81
    ...     models_ = [LinearModel(-9.81, [], [], ["z", "vz"])]
    ...     def predict(self, Z):
    ...         return np.full((len(Z), 1), -9.81)
    >>> path = predict_trajectory(SecondOrderDynamics(Fall(), 1), [0.0, 0.0], 100, 0.01)
    >>> round(float(path[-1, 0]), 4)
    -4.905
    """
    n_steps, dt = int(n_steps), float(dt)
    if n_steps < 0:
        raise ValueError(f"predict_trajectory: n_steps must be >= 0, got {n_steps}")
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"predict_trajectory: dt must be a positive number, got {dt!r}")
    Z0 = np.asarray(z0, dtype=float)
    single = Z0.ndim == 1
    Z0 = np.atleast_2d(Z0)
    if Z0.shape[1] != dynamics.n_state:
        raise ValueError(f"predict_trajectory: z0 must have {dynamics.n_state} values per "
                         f"state, got shape {np.shape(z0)}")
    if not np.all(np.isfinite(Z0)):
        raise ValueError("predict_trajectory: z0 has non-finite values")
    fast = CompiledDynamics.from_dynamics(dynamics) if compiled is not False else None
    if compiled and fast is None:
        raise ValueError("predict_trajectory: compiled=True needs symbolic models "
                         "(a MultiOutputSR regressor)")
    if fast is not None:
        paths = np.stack([fast.trajectory(z, dt, n_steps) for z in Z0])
    else:
        paths = _rk4(dynamics, Z0, dt, n_steps)
    return paths[0] if single else paths


def _rk4(dynamics, Z0, dt, n_steps):
    out = np.empty((len(Z0), n_steps + 1, Z0.shape[1]))
    out[:, 0] = Z0
    z = Z0
    f = dynamics.derivative
    for t in range(n_steps):
        k1 = f(z)
        k2 = f(z + 0.5 * dt * k1)
        k3 = f(z + 0.5 * dt * k2)
        k4 = f(z + dt * k3)
        z = dynamics.normalize(z + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4))
        out[:, t + 1] = z
    return out
