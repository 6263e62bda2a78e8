"""Control a gymnasium environment with a policy computed on models learned from its data.

:func:`learn_env_policy` runs the model-based RL scheme of Derner et al. on any
environment with Box observation and action spaces of small dimension:

1. ``n_samples`` transitions with uniformly random actions (episodes reset whenever
   the environment ends them), observations mapped to states by an
   :class:`~symid.control.ObservationAdapter`;
2. a :class:`~symid.dynamics.StateSpaceModel` of the state (one SR model per state
   variable) and an SR model of the reward ``r_k = g(x_k, u_k)`` fitted to the logged
   rewards -- the environment's reward function is not available as a function;
3. value iteration of the learned transition and reward on a grid over the state box,
   with ``n_actions`` evenly spaced values per action dimension over the action box;
4. the greedy policy, which maps a raw observation to an action in the action box.

The value iteration knows no terminal states: it suits envs that run until truncated
(``Pendulum-v1``) better than envs whose episodes end on success or failure, and it
needs data in which the reward depends on the state.  Both failures are reported as
:class:`~symid.control.ControlWarning` (see :mod:`symid.control._diagnostics`);
:func:`~symid.control.evaluate_env_policy` (in :mod:`symid.control._gym_evaluation`)
compares a policy with random actions on the real env.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from sklearn.base import clone

from symid.control import (
    SEED_HIGH,
    GreedyPolicy,
    Grid,
    ObservationAdapter,
    ValueIterationResult,
    action_sampler,
    check_box_spaces,
    env_name,
    make_env,
    observation_adapter,
    value_iteration,
    warn_constant_reward,
    warn_termination,
)
from symid.dynamics import Dataset, Predictor, StateSpaceModel
from symid.sr import SNGPRegressor
from symid.systems import sampling_period

DEFAULT_GAMMA = 0.98
"""Discount: a horizon of about 50 steps (2.5 s of Pendulum-v1), enough for a swing-up."""

MAX_TABLE_ENTRIES = 8_000_000
"""Largest ``grid points x actions x 2^d`` (index, weight) table value iteration may build
(about 130 MB); beyond it the state or action set is too large for a grid."""

MARGIN = 0.1
"""A grid dimension spanned by the data is widened by this fraction of its range per side."""

# ---------------------------------------------------------------------- data
def collect_transitions(env, adapter: ObservationAdapter, n_samples: int, seed: int,
                        return_terminated: bool = False):
    """``n_samples`` random-action transitions as a Dataset of states, and their rewards.

    Returns
    -------
    data : Dataset
        One sequence per episode; states and inputs named by ``adapter``.
    rewards : ndarray of shape (n_samples,)
        ``rewards[k]`` was received for the ``k``-th transition (in the order of
        ``data``'s sequences).
    terminated : ndarray of bool, shape (n_samples,)
        Only with ``return_terminated``: whether the env ended its episode by
        termination (not truncation) at the ``k``-th transition.
    """
    rng = np.random.default_rng(seed)
    sample = action_sampler(env.action_space, int(rng.integers(SEED_HIGH)))
    X, U, ids, rewards, ends = [], [], [], [], []
    episode, k = 0, 0
    while k < n_samples:
        obs, _ = env.reset(seed=int(rng.integers(SEED_HIGH)))
        states, actions = [adapter(obs)], []
        done = False
        while k < n_samples and not done:
            action = sample()
            obs, r, terminated, truncated, _ = env.step(action)
            states.append(adapter(obs))
            actions.append(np.asarray(action, dtype=float).reshape(-1))
            rewards.append(float(r))
            ends.append(bool(terminated))
            k += 1
            done = terminated or truncated
        X += states
        U += actions + actions[-1:]
        ids += [episode] * len(states)
        episode += 1
    inputs = adapter.inputs(len(U[0]))
    data = Dataset.from_arrays(np.array(X), np.array(U), Ts=_sampling_period(env),
                               states=adapter.state_names, inputs=inputs, sequence_ids=ids,
                               angles=adapter.angles)
    if return_terminated:
        return data, np.asarray(rewards), np.asarray(ends, dtype=bool)
    return data, np.asarray(rewards)


def _sampling_period(env) -> float:
    """The env's sampling period if it tells one, else 1 (a step is the time unit)."""
    try:
        return sampling_period(env)
    except ValueError:
        return 1.0


def _reward_rows(data: Dataset) -> np.ndarray:
    """``(x_k, u_k)`` of every transition, in the order of :func:`collect_transitions`."""
    names = list(data.states) + list(data.inputs)
    return np.concatenate([Z[:-1] for Z in data.arrays(names)])


def fit_reward(data: Dataset, rewards: np.ndarray, regressor) -> Predictor:
    """An SR model ``r = g(x, u)`` of the logged rewards over the states and inputs."""
    names = list(data.states) + list(data.inputs)
    est = clone(regressor).fit(pd.DataFrame(_reward_rows(data), columns=names), rewards)
    return Predictor.from_estimator(est, names)


# ---------------------------------------------------------------------- grid and actions
def state_grid(adapter: ObservationAdapter, data: Dataset, n_points) -> Grid:
    """A grid over the adapter's bounds; a dimension without bounds spans the data.

    A periodic dimension without bounds spans ``[-pi, pi)``; any other spans the
    data's range widened by :data:`MARGIN` of it on each side.
    """
    X = np.concatenate(data.arrays(list(data.states)))
    bounds = []
    for j, (given, wrap) in enumerate(zip(adapter.bounds, adapter.periodic, strict=True)):
        if given is not None:
            bounds.append(tuple(float(b) for b in given))
        elif wrap:
            bounds.append((-np.pi, np.pi))
        else:
            lo, hi = float(X[:, j].min()), float(X[:, j].max())
            pad = MARGIN * (hi - lo) if hi > lo else max(1.0, abs(lo))
            bounds.append((lo - pad, hi + pad))
    return Grid(bounds, n_points, periodic=adapter.periodic, names=adapter.state_names)


def action_set(space, n_actions: int, data: Dataset) -> np.ndarray:
    """``n_actions`` evenly spaced values per action dimension, all combinations.

    Over the Box bounds where they are finite; over the actions in ``data`` (random
    draws) where the Box is unbounded.

    Returns
    -------
    ndarray of shape (n_actions ** n_inputs, n_inputs)
    """
    if n_actions < 1:
        raise ValueError(f"n_actions must be >= 1, got {n_actions}")
    m = int(np.prod(space.shape))
    low, high = space.low.reshape(m).astype(float), space.high.reshape(m).astype(float)
    U = np.concatenate(data.arrays(list(data.inputs)))
    axes = []
    for j in range(m):
        lo = low[j] if np.isfinite(low[j]) else float(U[:, j].min())
        hi = high[j] if np.isfinite(high[j]) else float(U[:, j].max())
        axes.append(np.linspace(lo, hi, n_actions) if n_actions > 1 else
                    np.array([0.5 * (lo + hi)]))
    mesh = np.meshgrid(*axes, indexing="ij")
    return np.stack([a.ravel() for a in mesh], axis=1)


def check_table_size(grid: Grid, actions: np.ndarray) -> None:
    """Refuse a value-iteration table larger than :data:`MAX_TABLE_ENTRIES`."""
    entries = grid.n_total * len(actions) * 2 ** grid.ndim
    if entries > MAX_TABLE_ENTRIES:
        shape = " x ".join(str(k) for k in grid.shape)
        raise ValueError(f"value iteration on a {shape} grid ({grid.ndim} state dimensions) "
                         f"with {len(actions)} actions needs {entries:.3g} table entries, "
                         f"more than {MAX_TABLE_ENTRIES:.0e}: use fewer grid points or "
                         "actions, or an observation adapter with fewer states")


# ---------------------------------------------------------------------- policy
class EnvPolicy:
    """The greedy policy of a learned model, applied to raw observations.

    ``policy(obs)`` gives one action of shape ``action_shape`` for one observation of
    shape ``observation_shape``; observations stacked as ``(B, *observation_shape)``
    give actions of shape ``(B, n_inputs)``.

    Parameters
    ----------
    greedy : GreedyPolicy
        Acts on states.
    adapter : ObservationAdapter
        Maps an observation to the policy's state.
    observation_shape, action_shape : tuple of int
        Shapes of one observation and one action of the environment.
    """

    def __init__(self, greedy: GreedyPolicy, adapter: ObservationAdapter, observation_shape,
                 action_shape):
        self.greedy = greedy
        self.adapter = adapter
        self.observation_shape = tuple(observation_shape)
        self.action_shape = tuple(action_shape)

    def __call__(self, obs) -> np.ndarray:
        obs = np.asarray(obs, dtype=float)
        if obs.shape == self.observation_shape:
            return self.greedy(self.adapter(obs.reshape(-1))[None, :])[0].reshape(
                self.action_shape)
        return self.greedy(self.adapter(obs.reshape(len(obs), -1)))


@dataclass(frozen=True)
class EnvPolicyResult:
    """What :func:`learn_env_policy` learned and computed.

    Attributes
    ----------
    env_id : str
    policy : EnvPolicy
    model : StateSpaceModel
        The learned transition ``x_{k+1} = f(x_k, u_k)``.
    reward_model : Predictor
        The learned reward ``r_k = g(x_k, u_k)``.
    value_iteration : ValueIterationResult
    data : Dataset
        The random-action transitions.
    rewards : ndarray of shape (n_samples,)
    timings : dict
        Seconds spent collecting, fitting the models, and on value iteration.
    terminated : ndarray of bool, shape (n_samples,), optional
        Which transitions ended their episode by termination.
    """

    env_id: str
    policy: EnvPolicy
    model: StateSpaceModel
    reward_model: Predictor
    value_iteration: ValueIterationResult
    data: Dataset
    rewards: np.ndarray
    timings: dict = field(default_factory=dict)
    terminated: np.ndarray | None = None

    def equations(self, precision: int | None = 6) -> dict[str, str]:
        """The learned equations: every state's and ``"reward"``."""
        return {**self.model.equations(precision),
                "reward": self.reward_model.equation("reward", precision)}

    def reward_rmse(self) -> float:
        """Training RMSE of the reward model on the logged rewards."""
        pred = self.reward_model.predict(_reward_rows(self.data))
        return float(np.sqrt(np.mean((pred - self.rewards) ** 2)))


def default_regressor(seed: int):
    """The SR learner of both models: :class:`symid.SNGPRegressor` with its default settings."""
    return SNGPRegressor(random_state=seed)


def _reward_of(reward_model: Predictor):
    def reward(X, U, X_next):
        return reward_model.predict(np.concatenate([X, U], axis=1))
    return reward


def _fit_models(data, rewards, regressor, seed: int, stage):
    """The state-space model, the reward model and the seconds each took."""
    stage(f"learning the models of {', '.join(data.states)}")
    t0 = time.perf_counter()
    model = StateSpaceModel(regressor, random_state=seed).fit(data)
    t1 = time.perf_counter()
    stage("learning the reward model")
    reward_model = fit_reward(data, rewards, regressor)
    return model, reward_model, {"model": t1 - t0, "reward": time.perf_counter() - t1}


def learn_env_policy(env, n_samples: int = 200, seed: int = 0, grid_points=41,
                     n_actions: int = 11, regressor=None, gamma: float = DEFAULT_GAMMA,
                     adapter: ObservationAdapter | None = None,
                     on_stage=None) -> EnvPolicyResult:
    """Learn models of an environment from random actions and compute a policy on them.

    Parameters
    ----------
    env : gymnasium.Env or str
        An environment with Box observation and action spaces, or its id.
    n_samples : int, default=200
        Random-action transitions to learn from.
    seed : int, default=0
        Seeds the resets, the random actions and the default regressor.
    grid_points : int or sequence of int, default=41
        Grid points per state dimension.
    n_actions : int, default=11
        Evenly spaced values per action dimension.
    regressor : scikit-learn regressor, optional
        Cloned for every state and for the reward; :func:`default_regressor` if ``None``.
    gamma : float, default=0.98
    adapter : ObservationAdapter, optional
        Default :func:`observation_adapter` (a registered one, else raw observations).
    on_stage : callable, optional
        ``on_stage(text)`` is called as each stage starts (for progress displays).

    Returns
    -------
    EnvPolicyResult

    Warns
    -----
    ControlWarning
        When the env terminated episodes of the data (termination is not modelled),
        when the learned reward does not depend on the visited states (the data showed
        no reward signal), and when the value function is flat.

    Examples
    --------
    >>> from symid.sr import SNGPRegressor
    >>> sngp = SNGPRegressor(population_size=50, n_epochs=2, epoch_length=100, random_state=0)
    >>> result = learn_env_policy("Pendulum-v1", n_samples=60, grid_points=15, n_actions=5,
    ...                           regressor=sngp)
    >>> sorted(result.equations())
    ['reward', 'theta', 'theta_dot']
    >>> from symid.control import evaluate_env_policy
    >>> evaluation = evaluate_env_policy("Pendulum-v1", result.policy, episodes=2)
    >>> bool(evaluation.mean > evaluation.random_mean)
    True
    """
    if n_samples < 10:
        raise ValueError(f"n_samples must be >= 10 transitions, got {n_samples}")
    env = make_env(env)
    check_box_spaces(env)
    adapter = adapter if adapter is not None else observation_adapter(env)
    regressor = regressor if regressor is not None else default_regressor(seed)
    stage = on_stage or (lambda text: None)
    t0 = time.perf_counter()
    stage(f"collecting {n_samples} random-action transitions")
    data, rewards, terminated = collect_transitions(env, adapter, n_samples, seed,
                                                    return_terminated=True)
    t1 = time.perf_counter()
    warn_termination(env_name(env), terminated, len(data.sequence_ids))
    grid = state_grid(adapter, data, grid_points)
    actions = action_set(env.action_space, n_actions, data)
    check_table_size(grid, actions)
    model, reward_model, fit_timings = _fit_models(data, rewards, regressor, seed, stage)
    warn_constant_reward(env_name(env), reward_model, _reward_rows(data)[:, :len(data.states)],
                         actions, rewards)
    stage(f"value iteration on {grid.n_total} grid points x {len(actions)} actions")
    reward = _reward_of(reward_model)
    result = value_iteration(model.predict_step, reward, grid, actions, gamma)
    greedy = GreedyPolicy(result, model.predict_step, reward)
    policy = EnvPolicy(greedy, adapter, env.observation_space.shape,
                       env.action_space.shape)
    timings = {"collect": t1 - t0, **fit_timings, "value_iteration": result.timings["total"]}
    return EnvPolicyResult(env_name(env), policy, model, reward_model, result, data,
                           rewards, timings, terminated)
