"""Logged episodes of a gymnasium env: raw observations, actions, rewards, terminations.

The log keeps what the env returned; an :class:`~symid.control.ObservationAdapter` turns it
into a :class:`~symid.dynamics.Dataset` of states when the models are fitted, so an adapter
recognised from the data (:func:`~symid.control.recognised_angles`) or changed later
applies to all of it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from symid.control import SEED_HIGH, ObservationAdapter, action_sampler
from symid.dynamics import Dataset


@dataclass(frozen=True)
class Episode:
    """One logged episode (possibly cut short by a step budget).

    Attributes
    ----------
    observations : ndarray of shape (T + 1, n_obs)
    actions : ndarray of shape (T, m)
        As the models see them (a Discrete action as its integer).
    rewards : ndarray of shape (T,)
    terminated : ndarray of bool, shape (T,)
        Whether the env terminated (not truncated) the episode at each step.
    """

    observations: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    terminated: np.ndarray

    @property
    def n_steps(self) -> int:
        return len(self.rewards)

    @property
    def total(self) -> float:
        return float(np.sum(self.rewards))


def run_episode(env, act, max_steps: int, seed: int) -> Episode:
    """An episode of ``act(obs) -> (model action, env action)`` on ``env`` from
    ``env.reset(seed=seed)``, until the env ends it or ``max_steps`` steps."""
    obs, _ = env.reset(seed=int(seed))
    seen, U = [np.asarray(obs, dtype=float).reshape(-1)], []
    R: list[float] = []
    T: list[bool] = []
    done = False
    while len(R) < max_steps and not done:
        u, a = act(obs)
        obs, r, terminated, truncated, _ = env.step(a)
        seen.append(np.asarray(obs, dtype=float).reshape(-1))
        U.append(np.asarray(u, dtype=float).reshape(-1))
        R.append(float(r))
        T.append(bool(terminated))
        done = terminated or truncated
    m = int(np.prod(env.action_space.shape)) or 1
    return Episode(np.array(seen), np.array(U).reshape(len(U), m), np.array(R),
                   np.array(T, dtype=bool))


def random_episodes(env, n_steps: int, seed: int) -> list[Episode]:
    """Episodes of uniformly random actions, ``n_steps`` transitions in all (the last one
    cut short by the budget)."""
    rng = np.random.default_rng(seed)
    sample = action_sampler(env.action_space, int(rng.integers(SEED_HIGH)))

    def act(_obs):
        a = sample()
        return np.asarray(a, dtype=float), a

    episodes = []
    left = n_steps
    while left > 0:
        episodes.append(run_episode(env, act, left, int(rng.integers(SEED_HIGH))))
        left -= episodes[-1].n_steps
    return episodes


@dataclass
class Transitions:
    """All logged episodes of one env, in the order they were run.

    Attributes
    ----------
    episodes : list of Episode
    Ts : float
        The env's sampling period (1 when it tells none).
    """

    episodes: list[Episode] = field(default_factory=list)
    Ts: float = 1.0

    @property
    def n_steps(self) -> int:
        return sum(e.n_steps for e in self.episodes)

    @property
    def rewards(self) -> np.ndarray:
        return np.concatenate([e.rewards for e in self.episodes])

    @property
    def terminated(self) -> np.ndarray:
        return np.concatenate([e.terminated for e in self.episodes])

    @property
    def observations(self) -> np.ndarray:
        """Every logged observation, shape ``(K, n_obs)``."""
        return np.concatenate([e.observations for e in self.episodes])

    @property
    def actions(self) -> np.ndarray:
        return np.concatenate([e.actions for e in self.episodes])

    def dataset(self, adapter: ObservationAdapter) -> Dataset:
        """The episodes as a Dataset of ``adapter``'s states (one sequence per episode
        with at least one step; the last action of each is repeated on its last row)."""
        kept = [e for e in self.episodes if e.n_steps > 0]
        if not kept:
            raise ValueError("no logged transitions to learn from")
        X = np.concatenate([adapter(e.observations) for e in kept])
        U = np.concatenate([np.vstack([e.actions, e.actions[-1:]]) for e in kept])
        ids = np.concatenate([np.full(e.n_steps + 1, k) for k, e in enumerate(kept)])
        return Dataset.from_arrays(X, U, Ts=self.Ts, states=adapter.state_names,
                                   inputs=adapter.inputs(U.shape[1]), sequence_ids=ids,
                                   angles=adapter.angles)

    def step_rows(self, adapter: ObservationAdapter):
        """``(X, U, X_next)`` of every transition, in log order."""
        kept = [e for e in self.episodes if e.n_steps > 0]
        X = np.concatenate([adapter(e.observations[:-1]) for e in kept])
        Xn = np.concatenate([adapter(e.observations[1:]) for e in kept])
        return X, np.concatenate([e.actions for e in kept]), Xn
