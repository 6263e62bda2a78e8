"""Closed-loop rollouts of a policy on a simulator, a learned model or a gymnasium env."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Rollout:
    """One closed-loop episode.

    Attributes
    ----------
    X : ndarray of shape (T + 1, n)
        States (observations for an env).
    U : ndarray of shape (T, m)
    rewards : ndarray of shape (T,)
    discounted : float
        ``sum_k gamma^k r_k``.
    """

    X: np.ndarray
    U: np.ndarray
    rewards: np.ndarray
    discounted: float

    @property
    def total(self) -> float:
        return float(np.sum(self.rewards))


def rollout(step, policy, x0, n_steps: int, reward, gamma: float = 1.0) -> Rollout:
    """Run ``policy`` in closed loop on ``step(x, u) -> x_next`` from ``x0``.

    ``step`` is e.g. a :class:`symid.systems.System`'s ``step`` (the true system)
    or a learned model's ``predict_step``; ``reward(X, U, X_next)`` as in the task.
    """
    x = np.asarray(x0, dtype=float).reshape(-1)
    X = [x]
    U, R = [], []
    for _ in range(n_steps):
        u = np.asarray(policy(x[None, :]), dtype=float).reshape(-1)
        nxt = np.asarray(step(x[None, :], u[None, :]), dtype=float).reshape(-1)
        R.append(float(reward(x[None, :], u[None, :], nxt[None, :])[0]))
        U.append(u)
        X.append(nxt)
        x = nxt
    rewards = np.asarray(R)
    disc = float(np.sum(rewards * gamma ** np.arange(len(rewards))))
    return Rollout(np.asarray(X), np.asarray(U).reshape(n_steps, -1), rewards, disc)


def env_rollout(env, policy, n_steps: int | None = None, seed=None, gamma: float = 1.0,
                obs_to_state=None) -> Rollout:
    """An episode of ``policy`` on a gymnasium environment (until it ends or ``n_steps``).

    ``obs_to_state`` maps an observation to the policy's state (identity by default).
    A policy with a ``reset()`` method (a planner's) is reset first; a Discrete action
    space takes the policy's action rounded to an integer.
    """
    obs, _ = env.reset(seed=seed)
    if callable(getattr(policy, "reset", None)):
        policy.reset()
    to_state = obs_to_state or (lambda o: np.asarray(o, dtype=float))
    X, U, R = [to_state(obs)], [], []
    k = 0
    while n_steps is None or k < n_steps:
        u = np.asarray(policy(X[-1][None, :]), dtype=float)
        obs, r, terminated, truncated, _ = env.step(_env_action(env.action_space, u))
        X.append(to_state(obs))
        U.append(u.reshape(-1))
        R.append(float(r))
        k += 1
        if terminated or truncated:
            break
    rewards = np.asarray(R)
    disc = float(np.sum(rewards * gamma ** np.arange(len(rewards))))
    return Rollout(np.asarray(X), np.asarray(U).reshape(len(U), -1), rewards, disc)


def _env_action(space, u: np.ndarray):
    """``u`` as ``space`` takes it: an integer for a Discrete space, else reshaped."""
    if getattr(space, "n", None) is not None and not getattr(space, "shape", ()):
        return int(np.rint(u.reshape(-1)[0]))
    return u.reshape(space.shape)
