"""Value iteration on a state grid with a discrete action set, and the greedy policy.

``V(x) = max_u [rho(x, u, f(x, u)) + gamma V(f(x, u))]`` over every grid point ``x``
(Derner et al., RL slides).  The model is deterministic, so its transitions are
computed once, for all grid points and actions in one batch call, and located on
the grid (multilinear interpolation); each sweep is then a compiled loop over the
``N x A x 2^d`` (index, weight) table -- no model call, no Python loop per point.
Next states that leave the grid are clipped to its bounds and counted; non-finite
ones are replaced by a bound and counted; ``V`` is never NaN.  With a ``terminal(X_next)``
function, a transition into a terminal state (a goal reached, a fall) ends the episode:
its reward counts and nothing after it, ``Q = r`` instead of ``r + gamma V(x')``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from symid.control._diagnostics import is_flat, warn_flat_value
from symid.control._grid import Grid


@njit(cache=True, nogil=True)
def _sweep(V, R, index, weight, gamma, V_new, best):
    """One Bellman backup of every grid point; returns ``max |V_new - V|``."""
    n_points, n_actions = R.shape
    n_corners = index.shape[2]
    change = 0.0
    for p in range(n_points):
        top = -np.inf
        arg = 0
        for a in range(n_actions):
            acc = 0.0
            for c in range(n_corners):
                acc += weight[p, a, c] * V[index[p, a, c]]
            q = R[p, a] + gamma * acc
            if q > top:
                top = q
                arg = a
        V_new[p] = top
        best[p] = arg
        d = abs(top - V[p])
        if d > change:
            change = d
    return change


def _batch(grid: Grid, actions: np.ndarray):
    """Every (grid point, action) pair as two aligned arrays of ``N * A`` rows."""
    n, a = grid.n_total, len(actions)
    X = np.repeat(grid.points, a, axis=0)
    U = np.tile(actions, (n, 1))
    return X, U


def check_actions(actions) -> np.ndarray:
    """Actions as ``(A, m)``; an empty or non-finite set is an error."""
    A = np.asarray(actions, dtype=float)
    A = A.reshape(-1, 1) if A.ndim <= 1 else A
    if A.shape[0] == 0 or A.size == 0:
        raise ValueError("the action set is empty")
    if not np.all(np.isfinite(A)):
        raise ValueError("the action set has non-finite values")
    return A


@dataclass(frozen=True)
class ValueIterationResult:
    """What :func:`value_iteration` computed.

    Attributes
    ----------
    V : ndarray of shape (n_grid_points,)
    policy : ndarray of shape (n_grid_points,)
        Index of the greedy action at every grid point.
    grid : Grid
    actions : ndarray of shape (n_actions, n_inputs)
    gamma : float
    converged : bool
    history : ndarray
        ``max |Delta V|`` after each sweep.
    n_clipped, n_nonfinite : int
        Model transitions that left the grid or were not finite.
    timings : dict
        Seconds spent on the model's transitions, locating them, and sweeping.
    """

    V: np.ndarray
    policy: np.ndarray
    grid: Grid
    actions: np.ndarray
    gamma: float
    converged: bool
    history: np.ndarray
    n_clipped: int
    n_nonfinite: int
    timings: dict = field(default_factory=dict)

    @property
    def n_sweeps(self) -> int:
        return int(len(self.history))

    def value(self, X) -> np.ndarray:
        """``V`` interpolated at the rows of ``X``."""
        return self.grid.locate(X)(self.V)


def value_iteration(transition, reward, grid: Grid, actions, gamma: float = 0.95,
                    tol: float = 1e-6, max_sweeps: int = 5000, V0=None,
                    terminal=None) -> ValueIterationResult:
    """Solve the Bellman equation on ``grid`` for a deterministic model.

    Parameters
    ----------
    transition : callable
        ``transition(X, U) -> X_next`` for arrays of shape ``(M, n)`` and ``(M, m)``;
        called once with every grid point and action (e.g. a learned model's
        ``predict_step`` or a simulator's ``step``).
    reward : callable
        ``reward(X, U, X_next) -> r`` of shape ``(M,)``; it sees the next states as
        located on the grid (clipped, finite).
    grid : Grid
    actions : array-like of shape (A,) or (A, m)
    gamma : float, default=0.95
        Discount factor in ``[0, 1)``.
    tol : float, default=1e-6
        Convergence when ``max |Delta V|`` of a sweep falls below ``tol``.
    max_sweeps : int, default=5000
    V0 : ndarray, optional
        Initial V (zeros by default).
    terminal : callable, optional
        ``terminal(X_next) -> bool`` of shape ``(M,)``: transitions into a terminal state
        earn their reward and no value after it.

    Returns
    -------
    ValueIterationResult

    Warns
    -----
    ControlWarning
        When ``V`` ends flat over the grid (the reward does not depend on the state).
    """
    if not 0.0 <= gamma < 1.0:
        raise ValueError(f"gamma must be in [0, 1), got {gamma}")
    if not (tol > 0 and max_sweeps >= 1):
        raise ValueError(f"tol must be > 0 and max_sweeps >= 1, got {tol}, {max_sweeps}")
    actions = check_actions(actions)
    n, a = grid.n_total, len(actions)
    t0 = time.perf_counter()
    X, U = _batch(grid, actions)
    with np.errstate(all="ignore"):
        X_next = np.asarray(transition(X, U), dtype=float).reshape(n * a, grid.ndim)
    t1 = time.perf_counter()
    where = grid.locate(X_next)
    with np.errstate(all="ignore"):
        R = np.asarray(reward(X, U, grid.clip(X_next)), dtype=float).reshape(n, a)
    if not np.all(np.isfinite(R)):
        raise ValueError(f"the reward is not finite at {int(np.sum(~np.isfinite(R)))} "
                         "(state, action) pair(s)")
    index = where.index.reshape(n, a, -1)
    weight = where.weight.reshape(n, a, -1)
    if terminal is not None:
        ends = np.asarray(terminal(X_next), dtype=bool).reshape(n, a)
        weight = np.where(ends[:, :, None], 0.0, weight)
    t2 = time.perf_counter()
    V = np.zeros(n) if V0 is None else np.array(V0, dtype=float).reshape(n)
    V_new, best = np.empty(n), np.zeros(n, dtype=np.int64)
    history = []
    converged = False
    for _ in range(max_sweeps):
        change = _sweep(V, R, index, weight, gamma, V_new, best)
        V, V_new = V_new, V
        history.append(change)
        if change < tol:
            converged = True
            break
    t3 = time.perf_counter()
    if is_flat(V, R):
        warn_flat_value(V, len(history))
    return ValueIterationResult(V.copy(), best.copy(), grid, actions, float(gamma), converged,
                                np.asarray(history), where.n_clipped, where.n_nonfinite,
                                {"transitions": t1 - t0, "locate": t2 - t1, "sweeps": t3 - t2,
                                 "total": t3 - t0})


class GreedyPolicy:
    """``u = argmax_u' [rho(x, u', f(x, u')) + gamma V(f(x, u'))]`` with a model at run time.

    Parameters
    ----------
    result : ValueIterationResult
    transition, reward : callable
        As for :func:`value_iteration` (usually the same model and task).
    actions : array-like, optional
        Action set searched at run time (e.g. finer than the one of the value
        iteration); default the value iteration's.
    terminal : callable, optional
        As for :func:`value_iteration` (no value after a terminal next state).
    """

    def __init__(self, result: ValueIterationResult, transition, reward, actions=None,
                 terminal=None):
        self.result = result
        self.transition = transition
        self.reward = reward
        self.terminal = terminal
        self.actions = check_actions(actions) if actions is not None else result.actions

    def __call__(self, X) -> np.ndarray:
        """Actions for the states ``X`` (shape ``(B, n)`` or ``(n,)``), shape ``(B, m)``."""
        X = np.array(X, dtype=float, ndmin=2)
        b, a = len(X), len(self.actions)
        Xr = np.repeat(X, a, axis=0)
        Ur = np.tile(self.actions, (b, 1))
        grid = self.result.grid
        with np.errstate(all="ignore"):
            nxt = grid.clip(np.asarray(self.transition(Xr, Ur), dtype=float).reshape(b * a, -1))
            future = self.result.gamma * self.result.value(nxt)
            if self.terminal is not None:
                future = np.where(np.asarray(self.terminal(nxt), dtype=bool), 0.0, future)
            q = self.reward(Xr, Ur, nxt) + future
        q = np.where(np.isfinite(q), q, -np.inf).reshape(b, a)
        return self.actions[np.argmax(q, axis=1)]
