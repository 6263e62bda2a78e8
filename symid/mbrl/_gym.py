"""Control a gymnasium environment with a policy computed on models learned from its data.

:func:`learn_env_policy` runs the model-based RL scheme of Derner et al. on any
environment with a Box observation space and a Box or Discrete action space:

1. ``n_samples`` transitions with uniformly random actions (episodes reset whenever
   the environment ends them), observations mapped to states by an
   :class:`~symid.control.ObservationAdapter` (registered, or the observation with its
   (cos, sin) pairs recognised as angles);
2. a :class:`~symid.dynamics.StateSpaceModel` of the state (one SR model per state
   variable);
3. the reward (a user's expression, the registered task's, or an SR model of the logged
   rewards, :mod:`symid.mbrl._rewards`) and the termination (given bounds, the registered
   task's, or a classifier of the logged terminations, :mod:`symid.mbrl._termination`);
4. a planner on the models (:mod:`symid.mbrl._planning`): value iteration on a state grid
   for up to two states, MPPI beyond, and the policy that maps a raw observation to an
   env action.

A learned reward that does not depend on the state (the data never showed a reward
signal) is reported as :class:`~symid.control.ControlWarning` (see
:mod:`symid.control._diagnostics`); :func:`~symid.control.evaluate_env_policy` compares a
policy with random actions on the real env.  :func:`~symid.mbrl.learn_episodic` repeats
collect-fit-plan with the planner in the loop.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from symid.control import (
    ADAPTERS,
    EnvTask,
    ObservationAdapter,
    ValueIterationResult,
    angle_adapter,
    check_spaces,
    env_actions,
    env_name,
    env_task,
    make_env,
    observation_adapter,
    recognised_angles,
    warn_constant_reward,
    warn_few_terminations,
    warn_inputs_ignored,
)
from symid.dynamics import Dataset, StateSpaceModel
from symid.mbrl._dynamics import DEFAULT_DYNAMICS, check_dynamics, fit_denoised, fit_dynamics
from symid.mbrl._planning import (
    EnvPolicy,
    PlannerSettings,
    build_observer,
    build_planner,
    check_observer,
    check_table_size,
    default_horizon,
    grid_shape,
    state_grid,
)
from symid.mbrl._rewards import (
    RewardFunction,
    fit_reward,
    learned_reward,
    reward_expression,
    reward_rows,
)
from symid.mbrl._termination import StateBounds, TerminationModel
from symid.mbrl._transitions import Transitions, random_episodes
from symid.sr import SNGPRegressor
from symid.systems import sampling_period

LEARN = "learn"
"""``reward=LEARN`` learns the reward from the logged rewards even for a registered task."""

DEFAULT_GAMMA = 0.98
"""Discount: a horizon of about 50 steps (2.5 s of Pendulum-v1), enough for a swing-up."""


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
    log = Transitions(random_episodes(env, n_samples, seed), env_period(env))
    data = log.dataset(adapter)
    if return_terminated:
        return data, log.rewards, log.terminated
    return data, log.rewards


def env_period(env) -> float:
    """The env's sampling period if it tells one, else 1 (a step is the time unit)."""
    try:
        return sampling_period(env)
    except ValueError:
        return 1.0


def env_adapter(env, log: Transitions, adapter: ObservationAdapter | None = None
                ) -> ObservationAdapter:
    """``adapter``, else the registered one, else the observation with the (cos, sin)
    pairs recognised in the log made angles."""
    if adapter is not None:
        return adapter
    spec = getattr(env, "spec", None)
    if spec is not None and spec.id in ADAPTERS:
        return ADAPTERS[spec.id]
    return angle_adapter(observation_adapter(env), recognised_angles(log.observations))


# ---------------------------------------------------------------------- reward, termination
def resolve_reward(reward, task: EnvTask | None, data: Dataset, rewards, regressor
                   ) -> RewardFunction:
    """The user's expression, else the registered task's reward, else a learned model
    (always learned with ``reward == "learn"``)."""
    if isinstance(reward, str) and reward.strip() != LEARN:
        return reward_expression(reward, data.states, data.inputs)
    if reward is not None and not isinstance(reward, str):
        raise TypeError(f"reward must be an expression (str), 'learn' or None, got "
                        f"{reward!r}")
    if task is not None and reward is None:
        return RewardFunction(task.objective, "registered", f"{task.env_id}'s reward")
    return learned_reward(fit_reward(data, rewards, regressor))


def resolve_termination(terminal, task: EnvTask | None, log: Transitions,
                        adapter: ObservationAdapter, seed: int, env_id: str = "env"):
    """The termination test and where it came from.

    ``terminal`` may be a dict of state bounds, a callable ``terminal(X_next)``, or
    ``None`` (the registered task's, else learned when the log holds terminations).
    """
    if isinstance(terminal, dict):
        return StateBounds(adapter.state_names, terminal), "given bounds"
    if callable(terminal):
        return terminal, "given"
    if terminal is not None:
        raise TypeError(f"terminal must be a dict of state bounds, a callable or None, "
                        f"got {terminal!r}")
    if task is not None:
        return task.terminal, "registered" if task.terminal is not None else "none"
    ended = log.terminated
    if not ended.any():
        return None, "none (no logged episode terminated)"
    _, _, X_next = log.step_rows(adapter)
    model = TerminationModel(adapter.state_names, X_next, ended, random_state=seed)
    warn_few_terminations(env_id, model.n_terminated, log.n_steps, stacklevel=3)
    return model, f"learned from {model.n_terminated} terminations"


@dataclass(frozen=True)
class EnvPolicyResult:
    """What :func:`learn_env_policy` learned and computed.

    Attributes
    ----------
    env_id : str
    policy : EnvPolicy
    model : StateSpaceModel
        The learned transition (``x_{k+1} = f(x_k, u_k)``, or a vector field integrated
        over the step: ``dynamics``).
    reward : RewardFunction
        What the planner maximises, and where it came from.
    planner : str
        ``"value-iteration"`` or ``"mppi"``.
    data : Dataset
        The logged transitions as states.
    rewards : ndarray of shape (n_samples,)
    timings : dict
        Seconds spent collecting, fitting the models, and planning.
    terminated : ndarray of bool, shape (n_samples,), optional
        Which transitions ended their episode by termination.
    value_iteration : ValueIterationResult, optional
        With the value-iteration planner.
    termination : callable, optional
        ``terminal(X_next)`` the planner used.
    termination_source : str
    inputs_ignored : bool
        Whether the learned models do not depend on the actions (see
        :func:`~symid.control.warn_inputs_ignored`).
    dynamics : str
        The form of ``model`` (a key of :data:`symid.mbrl.DYNAMICS`).
    form_scores : dict of str to float
        :func:`symid.mbrl.form_score` of every form fitted (both with ``"auto"``).
    """

    env_id: str
    policy: EnvPolicy
    model: StateSpaceModel
    reward: RewardFunction
    planner: str
    data: Dataset
    rewards: np.ndarray
    timings: dict = field(default_factory=dict)
    terminated: np.ndarray | None = None
    value_iteration: ValueIterationResult | None = None
    termination: object = None
    termination_source: str = "none"
    inputs_ignored: bool = False
    dynamics: str = "discrete"
    form_scores: dict = field(default_factory=dict)

    @property
    def reward_model(self):
        """The learned reward model (``None`` when the reward is known)."""
        return self.reward.model

    def equations(self, precision: int | None = 6) -> dict[str, str]:
        """The learned equations: every state's, and ``"reward"`` when it was learned."""
        eqs = self.model.equations(precision)
        if self.reward.model is not None:
            eqs["reward"] = self.reward.model.equation("reward", precision)
        return eqs

    def reward_rmse(self) -> float:
        """RMSE of the reward function on the logged rewards (training RMSE when learned)."""
        data = self.data
        rows = reward_rows(data)
        n = len(data.states)
        X_next = np.concatenate([Z[1:] for Z in data.arrays(list(data.states))])
        pred = self.reward(rows[:, :n], rows[:, n:], X_next)
        return float(np.sqrt(np.mean((pred - self.rewards) ** 2)))


def default_regressor(seed: int):
    """The SR learner of the models: :class:`symid.SNGPRegressor` with its default settings."""
    return SNGPRegressor(random_state=seed)


def _settings(planner, grid_points, n_actions, gamma, horizon) -> PlannerSettings:
    if isinstance(planner, PlannerSettings):
        return planner
    return PlannerSettings(planner, grid_points, n_actions, gamma, horizon)


INPUT_RTOL = 1e-10
"""The models ignore the inputs when every input derivative is at most this fraction of the
largest state derivative (central differences of a non-symbolic model leave rounding)."""

MAX_CHECKED = 200
"""At most this many logged transitions (evenly spaced) are checked for the input Jacobian."""


def ignores_inputs(model: StateSpaceModel, data: Dataset) -> bool:
    """Whether every state's model has a zero derivative in every input (to
    :data:`INPUT_RTOL`) at the logged transitions (at most :data:`MAX_CHECKED` of them)."""
    Z = reward_rows(data)
    Z = Z[::-(-len(Z) // MAX_CHECKED)]
    n = len(data.states)
    with np.errstate(all="ignore"):
        A, B = model.jacobian(Z[:, :n], Z[:, n:])
    scale = max(1.0, float(np.max(np.abs(np.nan_to_num(A)))))
    return bool(np.all(np.abs(np.nan_to_num(B)) <= INPUT_RTOL * scale))


def fit_and_plan(env, log: Transitions, settings: PlannerSettings, regressor, seed: int,
                 adapter: ObservationAdapter | None = None, reward=None, terminal=None,
                 stage=None, dynamics: str = DEFAULT_DYNAMICS, observer: str = "none"
                 ) -> EnvPolicyResult:
    """Fit the models (of form ``dynamics``, see :func:`symid.mbrl.fit_dynamics`) to
    ``log`` and compute the planner's policy on them (acting through ``observer``, one of
    :data:`~symid.mbrl.OBSERVERS`)."""
    stage = stage or (lambda text: None)
    adapter = env_adapter(env, log, adapter)
    data = log.dataset(adapter)
    actions = env_actions(env.action_space, log.actions)
    task = env_task(env_name(env)) if adapter is ADAPTERS.get(env_name(env)) else None
    stage(f"learning the models of {', '.join(data.states)}")
    t0 = time.perf_counter()
    model, form, form_scores = fit_dynamics(dynamics, regressor, seed, data)
    noise = None
    if check_observer(observer) != "none":
        stage("estimating the log's noise; refitting on the smoothed log if it is noisy")
        model, form, form_scores, noise = fit_denoised(
            dynamics, regressor, seed, data, (model, form, form_scores))
    blind = ignores_inputs(model, data)
    if blind:
        warn_inputs_ignored(env_name(env), log.n_steps, stacklevel=3)
    t1 = time.perf_counter()
    if reward == LEARN or (reward is None and task is None):
        stage("learning the reward model")
    objective = resolve_reward(reward, task, data, log.rewards, regressor)
    if objective.source == "learned":
        warn_constant_reward(env_name(env), objective.model, reward_rows(data)[
            :, :len(data.states)], actions.grid(settings.n_actions), log.rewards)
    ends, ends_source = resolve_termination(terminal, task, log, adapter, seed,
                                            env_name(env))
    t2 = time.perf_counter()
    kind = settings.resolved(len(data.states), task.planner if task is not None else None)
    if kind == "value-iteration":
        check_table_size(grid_shape(settings.grid_points, len(data.states)),
                         len(actions.grid(settings.n_actions)))

    def grid():
        return state_grid(adapter, data, settings.grid_points)

    stage(f"planning ({kind})")
    horizon = settings.horizon or (task.horizon if task is not None
                                   else default_horizon(log.Ts))
    planner, vi = build_planner(kind, settings, model.predict_step, objective, ends, actions,
                                grid, horizon, seed)
    policy = EnvPolicy(planner, adapter, actions, env.observation_space.shape,
                       build_observer(observer, model, noise))
    timings = {"model": t1 - t0, "reward": t2 - t1, "planning": time.perf_counter() - t2}
    return EnvPolicyResult(env_name(env), policy, model, objective, kind, data, log.rewards,
                           timings, log.terminated, vi, ends, ends_source, blind, form,
                           form_scores)


def learn_env_policy(env, n_samples: int = 200, seed: int = 0, planner="auto",
                     grid_points=41, n_actions: int = 11, gamma: float = DEFAULT_GAMMA,
                     horizon: int | None = None, regressor=None,
                     adapter: ObservationAdapter | None = None, reward: str | None = None,
                     terminal=None, on_stage=None,
                     dynamics: str = DEFAULT_DYNAMICS, observer: str = "none"
                     ) -> EnvPolicyResult:
    """Learn models of an environment from random actions and compute a policy on them.

    Parameters
    ----------
    env : gymnasium.Env or str
        An environment with a Box observation space and a Box or Discrete action space,
        or its id.
    n_samples : int, default=200
        Random-action transitions to learn from.
    seed : int, default=0
        Seeds the resets, the random actions, the planner and the default regressor.
    planner : {"auto", "value-iteration", "mppi", "ilqr"} or PlannerSettings, default="auto"
        ``"auto"``: the registered task's planner, else value iteration up to two states,
        MPPI beyond.
    grid_points : int or sequence of int, default=41
        Value iteration: grid points per state dimension.
    n_actions : int, default=11
        Value iteration: evenly spaced values per Box action dimension.
    gamma : float, default=0.98
        Value iteration's discount.
    horizon : int, optional
        MPPI: planning horizon in steps (default: the registered task's, else 1.5 s).
    regressor : scikit-learn regressor, optional
        Cloned for every state (and a learned reward); :func:`default_regressor` if ``None``.
    adapter : ObservationAdapter, optional
        Default: the registered one, else the observation with recognised angles.
    reward : str, optional
        The reward as an expression over the states, the inputs and ``<state>_next``, or
        ``"learn"`` for a model learned from the logged rewards; default the registered
        task's reward, else a learned model.
    terminal : dict or callable, optional
        State bounds ``{"theta": (-0.2, 0.2)}`` outside which an episode ends, or
        ``terminal(X_next) -> bool``; default the registered task's, else a classifier of
        the logged terminations (none when no episode terminated).
    on_stage : callable, optional
        ``on_stage(text)`` is called as each stage starts (for progress displays).
    dynamics : {"auto", "discrete", "continuous"}, default="auto"
        The form of the state model (:data:`symid.mbrl.DYNAMICS`); ``"auto"`` fits both
        and keeps the one that predicts the log's next states better.
    observer : {"none", "ekf"}, default="none"
        What the planner acts on (:data:`symid.mbrl.OBSERVERS`): the observed state, or
        the estimate of an extended Kalman filter on the learned models (for noisy
        observations).

    Returns
    -------
    EnvPolicyResult

    Warns
    -----
    ControlWarning
        When a learned reward does not depend on the visited states (the data showed no
        reward signal), and when the value function is flat.

    Examples
    --------
    >>> from symid.sr import SNGPRegressor
    >>> sngp = SNGPRegressor(population_size=50, n_epochs=2, epoch_length=100, random_state=0)
    >>> result = learn_env_policy("Pendulum-v1", n_samples=60, grid_points=15, n_actions=5,
    ...                           regressor=sngp)
    >>> result.planner, result.reward.source, sorted(result.equations())
    ('value-iteration', 'registered', ['theta', 'theta_dot'])
    >>> from symid.control import evaluate_env_policy
    >>> evaluation = evaluate_env_policy("Pendulum-v1", result.policy, episodes=2)
    >>> bool(evaluation.mean > evaluation.random_mean)
    True
    """
    if n_samples < 10:
        raise ValueError(f"n_samples must be >= 10 transitions, got {n_samples}")
    check_dynamics(dynamics)                  # an unknown form fails before any work
    check_observer(observer)
    settings = _settings(planner, grid_points, n_actions, gamma, horizon)
    env = make_env(env)
    check_spaces(env)
    regressor = regressor if regressor is not None else default_regressor(seed)
    stage = on_stage or (lambda text: None)
    t0 = time.perf_counter()
    stage(f"collecting {n_samples} random-action transitions")
    log = Transitions(random_episodes(env, n_samples, seed), env_period(env))
    collect = time.perf_counter() - t0
    result = fit_and_plan(env, log, settings, regressor, seed, adapter, reward, terminal, stage,
                          dynamics, observer)
    result.timings["collect"] = collect
    return result
