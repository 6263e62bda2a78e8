"""Symptoms of a learned control problem that cannot work, reported as :class:`ControlWarning`.

The model-based scheme of :func:`~symid.control.learn_env_policy` fails silently on some
environments: the policy is computed and evaluated, but it is no better than doing
nothing.  The checks here turn the known causes into warnings that say what to do:

* the learned reward does not depend on the state over the visited states (the random
  actions never reached a rewarding state, e.g. the goal of ``MountainCarContinuous``):
  :func:`reward_state_spread`, :func:`warn_constant_reward`;
* the termination of an episode was learned from too few terminal transitions:
  :func:`warn_few_terminations`;
* the learned models do not depend on the actions (:func:`warn_inputs_ignored`);
* the value function is flat over the grid: :func:`is_flat`, :func:`warn_flat_value`;
* the policy scored worse than uniformly random actions from the same initial states:
  :func:`worse_than_random`, :func:`warn_worse_than_random`.
"""

from __future__ import annotations

import warnings

import numpy as np

REWARD_RTOL = 1e-3
"""The learned reward is taken as independent of the state when, at every action of the
action set, its range over the visited states is at most this fraction of the reward's
range (over the visited (state, action) pairs and the logged rewards): a state
dependence that small is outweighed by the action's own reward, so the policy only
minimises that."""

FLAT_RTOL = 1e-6
"""A value function whose range over the grid is at most this fraction of its largest
magnitude (or of the reward's) is flat: every state is as good as any other."""

WORSE_SE = 2.0
"""A policy is worse than random actions when its returns, paired episode by episode with
those of random actions from the same initial states, are lower in every episode, or lower
on average by more than this many standard errors of the paired differences."""


MAX_STATES = 2000
"""At most this many visited states (evenly spaced in the log) are checked, so that the
``states x actions`` evaluation stays small."""


class ControlWarning(UserWarning):
    """A learned control problem shows a symptom of a policy that cannot work."""


def _warn(message: str, stacklevel: int) -> None:
    warnings.warn(message, ControlWarning, stacklevel=stacklevel + 1)


# ---------------------------------------------------------------------- reward
def reward_state_spread(reward_model, states: np.ndarray, actions: np.ndarray,
                        rewards: np.ndarray) -> tuple[float, float]:
    """How much the learned reward varies with the state, and the reward's own range.

    Parameters
    ----------
    reward_model : Predictor
        ``predict(Z)`` of rows ``(x, u)``.
    states : ndarray of shape (K, n)
        The visited states (at most :data:`MAX_STATES` of them, evenly spaced, are used).
    actions : ndarray of shape (A, m)
        The action set of the value iteration.
    rewards : ndarray of shape (K,)
        The logged rewards.

    Returns
    -------
    state_spread : float
        The largest, over the actions, range of the reward over the visited states.
    scale : float
        The range of the reward over all visited (state, action) pairs and the logged
        rewards.
    """
    states = np.asarray(states, dtype=float)
    states = states[::-(-len(states) // MAX_STATES)] if len(states) > MAX_STATES else states
    k, a = len(states), len(actions)
    rows = np.concatenate([np.repeat(states, a, axis=0), np.tile(actions, (k, 1))], axis=1)
    with np.errstate(all="ignore"):
        R = np.asarray(reward_model.predict(rows), dtype=float).reshape(k, a)
    R = np.where(np.isfinite(R), R, np.nan)
    if np.all(np.isnan(R)):
        return 0.0, 0.0
    state_spread = float(np.nanmax(np.nanmax(R, axis=0) - np.nanmin(R, axis=0)))
    logged = np.asarray(rewards, dtype=float)
    scale = max(float(np.nanmax(R) - np.nanmin(R)), float(np.ptp(logged)) if len(logged) else 0)
    return state_spread, scale


def warn_constant_reward(env_id: str, reward_model, states, actions, rewards,
                         stacklevel: int = 2) -> bool:
    """Warn when the learned reward does not depend on the visited states; True if so."""
    spread, scale = reward_state_spread(reward_model, states, actions, rewards)
    if spread > REWARD_RTOL * scale or not np.isfinite(spread):
        return False
    logged = np.asarray(rewards, dtype=float)
    seen = (f"all {len(logged)} logged rewards equal {logged[0]:.4g}" if np.ptp(logged) == 0
            else f"the {len(logged)} logged rewards span [{logged.min():.4g}, "
                 f"{logged.max():.4g}]")
    _warn(f"{env_id}: the learned reward model is constant over the {len(states)} visited "
          f"states (at every action its range is {spread:.3g}, against {scale:.3g} for the "
          f"reward): the data never showed a reward signal ({seen}); the policy can only "
          "avoid the action cost (e.g. do nothing). Collect more transitions (n_samples, "
          "--samples) so that random actions reach the rewarding states, or explore "
          "differently", stacklevel + 1)
    return True


# ---------------------------------------------------------------------- termination
MIN_TERMINATIONS = 5
"""A termination classifier learned from fewer terminal transitions than this is reported:
a box of the state space needs a few examples on its sides."""


def warn_few_terminations(env_id: str, n_terminated: int, n_steps: int,
                          stacklevel: int = 2) -> bool:
    """Warn when the termination was learned from fewer than :data:`MIN_TERMINATIONS`
    terminal transitions; True if it was."""
    if n_terminated >= MIN_TERMINATIONS:
        return False
    _warn(f"{env_id}: the termination of an episode was learned from only {n_terminated} "
          f"terminal transition(s) among {n_steps}: the learned bounds may be far from the "
          "env's. Give them (terminal={'state': (low, high)}, --bound STATE=LOW:HIGH) or "
          "collect more transitions", stacklevel + 1)
    return True


# ---------------------------------------------------------------------- inputs
def warn_inputs_ignored(env_id: str, n_steps: int, stacklevel: int = 2) -> None:
    """Warn that the learned models do not depend on the actions at the logged states."""
    _warn(f"{env_id}: the learned models do not depend on the actions at any of the "
          f"{n_steps} logged transitions (their input Jacobian is zero): no planner can "
          "control with them. The logged actions did not vary enough to show their effect "
          "(e.g. a planner that already did nothing); collect random-action transitions",
          stacklevel + 1)


# ---------------------------------------------------------------------- value function
def is_flat(V: np.ndarray, R: np.ndarray | None = None) -> bool:
    """Whether ``V`` is the same at every grid point (relative to :data:`FLAT_RTOL`)."""
    V = np.asarray(V, dtype=float)
    if V.size < 2:
        return False
    scale = float(np.max(np.abs(V)))
    if R is not None and np.size(R):
        scale = max(scale, float(np.max(np.abs(R))))
    return bool(np.ptp(V) <= FLAT_RTOL * scale)


def warn_flat_value(V: np.ndarray, n_sweeps: int, stacklevel: int = 2) -> None:
    """Warn that value iteration ended with a flat value function."""
    sweeps = f"{n_sweeps} sweep" + ("" if n_sweeps == 1 else "s")
    _warn(f"value iteration ended after {sweeps} with a flat value function (V = "
          f"{float(np.mean(V)):.4g} at all {np.size(V)} grid points): the reward does not "
          "depend on the state over the grid, so no state is better than another and the "
          "greedy policy only maximises the immediate reward of an action; check the reward",
          stacklevel + 1)


# ---------------------------------------------------------------------- evaluation
def worse_than_random(returns, random_returns) -> bool:
    """Whether ``returns`` fall short of ``random_returns`` (paired by initial state): in
    every episode, or on average by more than :data:`WORSE_SE` standard errors."""
    d = np.asarray(returns, dtype=float) - np.asarray(random_returns, dtype=float)
    if np.all(d < 0):
        return True
    se = float(np.std(d, ddof=1) / np.sqrt(len(d))) if len(d) > 1 else 0.0
    return float(np.mean(d)) < -WORSE_SE * se


def warn_worse_than_random(env_id: str, evaluation, stacklevel: int = 2) -> bool:
    """Warn when an :class:`~symid.control.EnvEvaluation` is worse than random actions."""
    if not worse_than_random(evaluation.returns, evaluation.random_returns):
        return False
    n = len(evaluation.returns)
    _warn(f"{env_id}: the policy's mean return {evaluation.mean:.4g} is worse than "
          f"{evaluation.random_mean:.4g} for uniformly random actions over {n} episode(s) "
          "from the same initial states: the learned models or the value iteration miss the "
          "task (see the other warnings); try more transitions (n_samples, --samples), a "
          "finer grid or more actions", stacklevel + 1)
    return True
