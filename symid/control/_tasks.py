"""Control tasks: reward, action set, grid, discount, horizon, start and success test.

``pendulum_swing_up`` is the authors' set-up for the lab pendulum (Derner et al.):
``gamma = 0.95``, ``Ts = 0.05`` s, ``u in {-2, -1.9, ..., 2}`` V, goal ``[pi, 0]``,
``rho = -(0.5 |pi - |alpha|| + 0.01 |omega|) - 0.05 |u|`` on the next state with the
angle wrapped (or a quadratic reward), ``omega in [-30, 30]`` rad/s; success means
staying within 0.1 rad of upright for 1 s.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from symid.control._grid import Grid
from symid.dynamics import wrap_angle


@dataclass(frozen=True)
class Task:
    """What the controller must achieve, and on which grid its V-function lives.

    Attributes
    ----------
    name : str
    reward : callable
        ``reward(X, U, X_next) -> r``, vectorised over rows.
    actions : ndarray of shape (A, m)
    grid : Grid
    gamma : float
    horizon : int
        Steps of an evaluation episode.
    start : ndarray of shape (n,)
        Initial state of an evaluation episode.
    success : callable or None
        ``success(X) -> bool`` for a state trajectory ``X`` of shape ``(T + 1, n)``.
    """

    name: str
    reward: Callable
    actions: np.ndarray
    grid: Grid
    gamma: float
    horizon: int
    start: np.ndarray
    success: Callable | None = None


def _pendulum_reward_abs(X, U, Xn):
    alpha = wrap_angle(Xn[:, 0])
    return -(0.5 * np.abs(np.pi - np.abs(alpha)) + 0.01 * np.abs(Xn[:, 1])) \
        - 0.05 * np.abs(U[:, 0])


def _pendulum_reward_quadratic(X, U, Xn):
    err = np.pi - np.abs(wrap_angle(Xn[:, 0]))
    return -(err ** 2 + 0.01 * Xn[:, 1] ** 2) - 0.01 * U[:, 0] ** 2


def upright_for(X, tolerance: float = 0.1, steps: int = 20) -> bool:
    """Whether the angle stays within ``tolerance`` of upright for ``steps`` samples running."""
    near = np.abs(np.pi - np.abs(wrap_angle(np.asarray(X)[:, 0]))) <= tolerance
    run = 0
    for ok in near:
        run = run + 1 if ok else 0
        if run >= steps:
            return True
    return False


def pendulum_swing_up(reward: str = "abs", n_points=(101, 101), n_actions: int = 41,
                      omega_max: float = 30.0, duration: float = 10.0,
                      Ts: float = 0.05) -> Task:
    """The swing-up of the lab pendulum from hanging down at rest.

    Parameters
    ----------
    reward : {"abs", "quadratic"}
    n_points : int or (int, int)
        Grid points in ``alpha`` (periodic) and ``omega``.
    n_actions : int
        Evenly spaced voltages in ``[-2, 2]`` (41: steps of 0.1 V).
    omega_max : float
        The grid spans ``omega in [-omega_max, omega_max]``.
    duration : float
        Length of an evaluation episode in seconds.
    """
    rewards = {"abs": _pendulum_reward_abs, "quadratic": _pendulum_reward_quadratic}
    if reward not in rewards:
        raise ValueError(f"unknown pendulum reward {reward!r}; known: {sorted(rewards)}")
    if n_actions < 1:
        raise ValueError(f"n_actions must be >= 1, got {n_actions}")
    grid = Grid([(-np.pi, np.pi), (-omega_max, omega_max)], n_points, periodic=(True, False),
                names=("alpha", "omega"))
    steps = int(round(1.0 / Ts))
    return Task(name=f"pendulum-swing-up/{reward}", reward=rewards[reward],
                actions=np.linspace(-2.0, 2.0, n_actions).reshape(-1, 1), grid=grid,
                gamma=0.95, horizon=int(round(duration / Ts)), start=np.zeros(2),
                success=functools.partial(upright_for, tolerance=0.1, steps=steps))
