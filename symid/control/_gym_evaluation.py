"""A policy's episode returns on a real gymnasium env, next to those of random actions.

:func:`evaluate_env_policy` runs a policy (e.g. the :class:`~symid.control.EnvPolicy` of
:func:`~symid.control.learn_env_policy`) and uniformly random actions from the same
initial states, and warns (:class:`~symid.control.ControlWarning`) when the policy does
worse than the random actions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from symid.control._diagnostics import warn_worse_than_random, worse_than_random
from symid.control._gym_adapters import (
    SEED_HIGH,
    action_sampler,
    check_spaces,
    env_name,
    make_env,
)
from symid.control._rollout import env_rollout


@dataclass(frozen=True)
class EnvEvaluation:
    """Episode returns of a policy and of uniformly random actions on the real env.

    Both run from the same initial states (the same reset seeds).

    Attributes
    ----------
    returns, random_returns : ndarray of shape (episodes,)
    """

    returns: np.ndarray
    random_returns: np.ndarray

    @property
    def mean(self) -> float:
        return float(np.mean(self.returns))

    @property
    def std(self) -> float:
        return float(np.std(self.returns))

    @property
    def random_mean(self) -> float:
        return float(np.mean(self.random_returns))

    @property
    def random_std(self) -> float:
        return float(np.std(self.random_returns))

    @property
    def worse_than_random(self) -> bool:
        """Whether the policy did worse than random actions: in every episode, or on
        average by more than two standard errors of the paired differences."""
        return worse_than_random(self.returns, self.random_returns)


def evaluate_env_policy(env, policy, episodes: int = 10, seed: int = 0,
                        max_steps: int | None = None) -> EnvEvaluation:
    """Mean episode return of ``policy`` on the real env, and of random actions.

    Parameters
    ----------
    env : gymnasium.Env or str
    policy : callable
        ``policy(obs) -> action`` (e.g. an :class:`EnvPolicy`).
    episodes : int, default=10
    seed : int, default=0
        Seeds the resets (shared by both policies) and the random actions.
    max_steps : int, optional
        Cut episodes after this many steps (default: until the env ends them).

    Returns
    -------
    EnvEvaluation

    Warns
    -----
    ControlWarning
        When the policy did worse than the random actions.
    """
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    env = make_env(env)
    check_spaces(env)
    rng = np.random.default_rng(seed)
    resets = [int(s) for s in rng.integers(SEED_HIGH, size=episodes)]
    sample = action_sampler(env.action_space, int(rng.integers(SEED_HIGH)))

    def random_policy(_obs):
        return sample()

    def run(act):
        return np.array([env_rollout(env, act, max_steps, seed=s).total for s in resets])

    evaluation = EnvEvaluation(run(policy), run(random_policy))
    warn_worse_than_random(env_name(env), evaluation)
    return evaluation
