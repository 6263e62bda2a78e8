"""Gradient model-predictive control: iLQR on the model's exact Jacobians.

Iterative LQR (Li and Todorov, 2004; Tassa et al., 2012) maximises the return
``sum_k r(x_k, u_k, x_{k+1})`` of an action sequence over ``horizon`` steps: the model is
linearised along the current plan (``A_k, B_k``), the reward expanded to second order, a
backward Riccati pass gives feedforward and feedback gains, and a forward pass on the model
with a line search keeps the first step size that improves the return.  At every control
step the plan is shifted by one step and a few iterations refine it (warm start); the
shifted plan is rolled out under the last iteration's feedback gains (``u_k + K_k (x -
x_k)``), since an open-loop plan of an unstable system diverges from any other start and a
learned model extrapolates the divergence without bound.

The model's Jacobians are exact for symbolic models
(:meth:`~symid.dynamics.StateSpaceModel.jacobian`: SymPy derivatives propagated through
the integrator); the reward's derivatives are central differences, all perturbations in one
vectorised call.  *Ours*: the line search tries every step size in one batched rollout (one
model call per step of the horizon), and actions are clipped to the box in the forward pass
(no box-constrained QP).  The stage cost's Hessian is projected onto the positive
semi-definite matrices before the backward pass (a reward that curves the wrong way away
from the goal, such as a tip height past the horizontal, would otherwise give the Riccati
recursion an indefinite value function and a step that climbs the cost), and the first call
after a reset refines the plan over growing horizons (:meth:`ILQR.cold_start`: from an
arbitrary plan an unstable system falls within the horizon, and iLQR settles around the
fall).  Termination is not modelled: iLQR suits smooth rewards
(a swing-up, a tip height); survival rewards have no gradient -- use :class:`MPPI`.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from symid._utils._random import check_random_state
from symid.control._compiled_rollout import compiled_step, compiled_transition
from symid.control._mppi import _bounds, _positive

STEPS = np.array([1.0, 0.5, 0.25, 0.1, 0.03])
"""Line-search step sizes, all rolled out at once."""

_NO_STEP = np.zeros(1)
"""The feedforward step of a plan replayed under its gains (no new step)."""

COLD_STAGES = 6
"""A cold start (the first call after a reset) refines the plan over this many growing
horizons, ``horizon / COLD_STAGES`` steps more at each stage."""

COLD_ITERATIONS = 10
"""Iterations at each stage of a cold start."""

FD_STEP = 1e-4
"""Relative step of the central differences of the reward."""


def _wrap(d: np.ndarray, angles: np.ndarray) -> np.ndarray:
    if angles.any():
        d = d.copy()
        d[..., angles] = (d[..., angles] + np.pi) % (2 * np.pi) - np.pi
    return d


def _convex(G: np.ndarray) -> np.ndarray:
    """The nearest positive semi-definite matrix of a symmetric ``G`` (negative
    eigenvalues set to zero); a stack ``(..., d, d)`` is projected matrix by matrix."""
    w, v = np.linalg.eigh(0.5 * (G + np.swapaxes(G, -1, -2)))
    return (v * np.maximum(w, 0.0)[..., None, :]) @ np.swapaxes(v, -1, -2)


@lru_cache(maxsize=8)
def _perturbations(d: int) -> np.ndarray:
    """Unit perturbations of the reward's central differences in ``d`` arguments: the four
    sign pairs ``(+-e_a +- e_b)`` of every pair ``a <= b`` (sign pair by sign pair), then
    ``+e_a`` and ``-e_a``; shape ``(4 T + 2 d, d)`` with ``T = d (d + 1) / 2``."""
    eye = np.eye(d)
    i, j = np.triu_indices(d)
    shifts = [eye[i] * sa + eye[j] * sb for sa, sb in ((1, 1), (1, -1), (-1, 1), (-1, -1))]
    pert = np.concatenate([*shifts, eye, -eye])
    pert.flags.writeable = False
    return pert


class ILQR:
    """Iterative LQR: a policy that refines a warm-started plan at every call.

    Parameters
    ----------
    transition : callable
        ``transition(X, U) -> X_next`` on rows (a fitted model's ``predict_step``).
    reward : callable
        ``reward(X, U, X_next) -> r`` on rows, smooth in its arguments.
    action_bounds : sequence of (low, high)
    jacobian : callable, optional
        ``jacobian(X, U) -> (A, B)`` of shapes ``(n, nx, nx)`` and ``(n, nx, nu)``;
        default the model's own ``jacobian`` when ``transition`` is a model's
        ``predict_step``, else central differences of ``transition``.
    horizon : int, default=30
    iterations : int, default=3
        Iterations per control step (the plan is warm-started from the last one; the first
        call after a reset refines it first by :meth:`cold_start`).
    regularization : float, default=1e-3
        Added to the action Hessian of the backward pass (relative to its scale).
    angles : sequence of bool, optional
        Periodic states (their differences are wrapped); default the model's angles.
    random_state : int, Generator or None
        Seeds the small random initial plan (a symmetric start has no gradient).
    compiled : bool, default=True
        Step a symbolic state-space model's ``predict_step`` in compiled code
        (:mod:`symid.control._compiled_rollout`; ``False``: through ``predict_step``).

    Examples
    --------
    >>> step = lambda X, U: X + 0.1 * U
    >>> reward = lambda X, U, Xn: -(Xn[:, 0] ** 2) - 0.01 * U[:, 0] ** 2
    >>> mpc = ILQR(step, reward, [(-1.0, 1.0)], horizon=10, random_state=0)
    >>> x = np.array([[1.0]])
    >>> for _ in range(30):
    ...     x = step(x, mpc(x))
    >>> bool(abs(x[0, 0]) < 0.05)
    True
    """

    def __init__(self, transition, reward, action_bounds, jacobian=None, horizon: int = 30,
                 iterations: int = 3, regularization: float = 1e-3, angles=None,
                 random_state=None, compiled: bool = True):
        if not callable(transition) or not callable(reward):
            raise TypeError("ILQR needs callables transition(X, U) and reward(X, U, X_next)")
        self.transition, self.reward = transition, reward
        self.low, self.high = _bounds(action_bounds)
        owner = getattr(transition, "__self__", None)
        if jacobian is None and owner is not None and callable(getattr(owner, "jacobian", None)):
            jacobian = owner.jacobian
        self.jacobian = jacobian if jacobian is not None else self._fd_jacobian
        self.compiled = compiled_transition(transition, compiled)
        states = list(getattr(owner, "states_", []) or [])
        if angles is None and states:
            angles = [s in set(getattr(owner, "angles_", ())) for s in states]
        self.angles = None if angles is None else np.asarray(angles, dtype=bool)
        self.horizon = int(_positive("horizon", horizon, integer=True))
        self.iterations = int(_positive("iterations", iterations, integer=True))
        self.regularization = float(_positive("regularization", regularization))
        self.rng = check_random_state(random_state)
        self.reset()

    def reset(self) -> None:
        """Forget the plan (the next call starts near the middle of the box)."""
        mid, span = (self.low + self.high) / 2, self.high - self.low
        self.plan = mid + 0.01 * span * self.rng.standard_normal((self.horizon, self.low.size))
        self.nominal = self.gains = None
        self.cold = True

    # ------------------------------------------------------------------ model pieces
    def _step(self, X, U) -> np.ndarray:
        """One model step from every row (compiled for a symbolic model)."""
        if self.compiled is not None:
            return compiled_step(self.compiled, X, U)
        return np.asarray(self.transition(X, U), dtype=float)

    def _fd_jacobian(self, X, U):
        n, nx = X.shape
        h = 1e-6 * (1 + np.abs(np.concatenate([X, U], axis=1)))
        cols = []
        for j in range(nx + U.shape[1]):
            Z_plus, Z_minus = np.concatenate([X, U], 1), np.concatenate([X, U], 1)
            Z_plus[:, j] += h[:, j]
            Z_minus[:, j] -= h[:, j]
            diff = _wrap(self._step(Z_plus[:, :nx], Z_plus[:, nx:])
                         - self._step(Z_minus[:, :nx], Z_minus[:, nx:]), self._angles(nx))
            cols.append(diff / (2 * h[:, j:j + 1]))
        J = np.stack(cols, axis=2)
        return J[:, :, :nx], J[:, :, nx:]

    def _angles(self, nx: int) -> np.ndarray:
        return self.angles if self.angles is not None else np.zeros(nx, dtype=bool)

    def _rollout(self, x0, U):
        """States along plans ``U`` of shape ``(P, H, m)`` from ``x0``: ``(P, H + 1, nx)``."""
        P = U.shape[0]
        X = np.empty((P, self.horizon + 1, x0.size))
        X[:, 0] = x0
        for k in range(self.horizon):
            X[:, k + 1] = self._step(X[:, k], U[:, k])
        return X

    def _returns(self, X, U) -> np.ndarray:
        P, H = U.shape[:2]
        r = self.reward(X[:, :-1].reshape(P * H, -1), U.reshape(P * H, -1),
                        X[:, 1:].reshape(P * H, -1))
        R = np.asarray(r, dtype=float).reshape(P, H).sum(axis=1)
        return np.where(np.isfinite(R), R, -np.inf)

    def _reward_derivatives(self, X, U):
        """Gradient ``(H, d)`` and Hessian ``(H, d, d)`` of the reward in ``(x, u, x')``."""
        Z = np.concatenate([X[:-1], U, X[1:]], axis=1)                    # (H, d)
        H, d = Z.shape
        nx, nu = X.shape[1], U.shape[1]
        h = FD_STEP * (1 + np.abs(Z))
        i, j = np.triu_indices(d)
        pert = _perturbations(d)
        rows = Z[:, None, :] + pert[None] * h[:, None, :]
        flat = rows.reshape(-1, d)
        r = np.asarray(self.reward(flat[:, :nx], flat[:, nx:nx + nu], flat[:, nx + nu:]),
                       dtype=float).reshape(H, -1)
        T = len(i)
        quad = r[:, :4 * T].reshape(H, 4, T)
        grad = (r[:, 4 * T:4 * T + d] - r[:, 4 * T + d:]) / (2 * h)
        hess_upper = (quad[:, 0] - quad[:, 1] - quad[:, 2] + quad[:, 3]) / (
            4 * h[:, i] * h[:, j])
        hess = np.zeros((H, d, d))
        hess[:, i, j] = hess_upper
        hess[:, j, i] = hess_upper
        return grad, hess

    # ------------------------------------------------------------------ one iteration
    def _backward(self, A, B, grad, hess, nx, nu):
        """Gains ``k (H, m)`` and ``K (H, m, nx)`` of the cost ``-r``."""
        H = A.shape[0]
        eye_u = np.eye(nu)
        # (x, u, x') = J (x, u) with J = [[I, 0], [0, I], [A, B]]: cost c = -r
        F = np.concatenate([A, B], axis=2)                                  # (H, nx, nx+nu)
        J = np.concatenate([np.broadcast_to(np.eye(nx + nu), (H, nx + nu, nx + nu)), F],
                           axis=1)
        Jt = np.swapaxes(J, 1, 2)
        g_all = -np.einsum("hij,hj->hi", Jt, grad)
        G_all = _convex(-Jt @ hess @ J)
        Vx, Vxx = np.zeros(nx), np.zeros((nx, nx))
        kff, K = np.zeros((H, nu)), np.zeros((H, nu, nx))
        for k in reversed(range(H)):
            g, G = g_all[k], G_all[k]
            Q = g + F[k].T @ Vx
            QQ = G + F[k].T @ Vxx @ F[k]
            Qx, Qu = Q[:nx], Q[nx:]
            Qxx, Quu, Qux = QQ[:nx, :nx], QQ[nx:, nx:], QQ[nx:, :nx]
            scale = max(float(np.max(np.abs(np.diag(Quu)))), 1e-8)
            Quu = Quu + self.regularization * scale * eye_u
            if nu == 1:
                inv = 1.0 / np.maximum(Quu, self.regularization * scale)
            else:
                w, v = np.linalg.eigh(0.5 * (Quu + Quu.T))
                w = np.maximum(w, self.regularization * scale)             # keep it convex
                inv = (v / w) @ v.T
            kff[k], K[k] = -inv @ Qu, -inv @ Qux
            Vx = Qx + K[k].T @ Quu @ kff[k] + K[k].T @ Qu + Qux.T @ kff[k]
            Vxx = Qxx + K[k].T @ Quu @ K[k] + K[k].T @ Qux + Qux.T @ K[k]
            Vxx = 0.5 * (Vxx + Vxx.T)
        return kff, K

    def _forward(self, x0, X, U, kff, K, steps=STEPS):
        """Plans for every step size of ``steps``, rolled out together: ``u_k = U_k +
        step * kff_k + K_k (x - X_k)`` (clipped to the box)."""
        P, H = len(steps), self.horizon
        angles = self._angles(x0.size)
        Xn = np.empty((P, H + 1, x0.size))
        Un = np.empty((P, H, U.shape[1]))
        Xn[:, 0] = x0
        for k in range(H):
            dx = _wrap(Xn[:, k] - X[k], angles)
            Un[:, k] = np.clip(U[k] + steps[:, None] * kff[k] + dx @ K[k].T, self.low,
                               self.high)
            Xn[:, k + 1] = self._step(Xn[:, k], Un[:, k])
        return Xn, Un

    def _closed_loop(self, x0):
        """The plan from ``x0`` under the last iteration's feedback gains, or ``None``.

        An open-loop plan of an unstable system diverges from any other start, and a learned
        model extrapolates the divergence without bound (angles of hundreds of radians,
        where the reward's derivatives mean nothing); the feedback keeps it near the
        trajectory it was planned around.
        """
        if self.gains is None or len(self.gains) != self.horizon:
            return None
        X, U = (a[0] for a in self._forward(x0, self.nominal, self.plan,
                                            np.zeros_like(self.plan), self.gains, _NO_STEP))
        if not np.all(np.isfinite(U)):            # the model blew up: keep the open-loop plan
            return None
        return X, U

    def improve(self, x0) -> float:
        """One iLQR iteration of the plan from ``x0``; returns the plan's return."""
        with np.errstate(all="ignore"):
            closed = self._closed_loop(x0)
            if closed is None:
                U = self.plan
                X = self._rollout(x0, U[None])[0]
            else:
                X, U = closed
                self.plan = U
            base = self._returns(X[None], U[None])[0]
            A, B = self.jacobian(X[:-1], U)
            grad, hess = self._reward_derivatives(X, U)
            if not (np.all(np.isfinite(A)) and np.all(np.isfinite(B))
                    and np.all(np.isfinite(grad)) and np.all(np.isfinite(hess))):
                return base
            kff, K = self._backward(A, B, grad, hess, x0.size, U.shape[1])
            Xn, Un = self._forward(x0, X, U, kff, K)
            R = self._returns(Xn, Un)
        best = int(np.argmax(R))
        if R[best] > base:
            self.plan, self.nominal, self.gains = Un[best], Xn[best], K
            return float(R[best])
        self.nominal, self.gains = X, K
        return float(base)

    def cold_start(self, x0) -> None:
        """Refine the plan from ``x0`` over growing horizons (continuation).

        From an arbitrary plan an unstable system falls within a long horizon, and iLQR
        then settles in a local optimum around the fall (the poles go over and stay down).
        Over the first ``horizon / COLD_STAGES`` steps nothing has fallen yet; each stage
        refines that prefix and hands it to a longer one.
        """
        full, horizon = self.plan.copy(), self.horizon
        try:
            for stage in range(1, COLD_STAGES + 1):
                self.horizon = max(1, -(-horizon * stage // COLD_STAGES))
                self.plan = full[:self.horizon].copy()
                self.nominal = self.gains = None
                for _ in range(COLD_ITERATIONS):
                    self.improve(x0)
                full[:self.horizon] = self.plan
        finally:
            self.horizon, self.plan = horizon, full
        self.cold = False

    def __call__(self, state) -> np.ndarray:
        """The action for ``state`` (shape ``(n,)`` or ``(1, n)``), shape ``(1, m)``."""
        x0 = np.asarray(state, dtype=float).reshape(-1)
        if self.cold:
            self.cold_start(x0)
        for _ in range(self.iterations):
            self.improve(x0)
        action = self.plan[0].copy()
        self.plan = np.vstack([self.plan[1:], self.plan[-1:]])            # warm start
        if self.gains is not None:
            self.nominal = np.vstack([self.nominal[1:], self.nominal[-1:]])
            self.gains = np.concatenate([self.gains[1:], self.gains[-1:]])
        return action.reshape(1, -1)
