"""Episodic model-based RL on a gymnasium env: collect, fit, plan, run, add the data, refit.

:func:`learn_episodic` starts from ``n_random`` random-action steps and repeats:

1. fit the models to every logged transition and compute the planner's policy
   (:func:`~symid.mbrl.fit_and_plan`);
2. evaluate the policy on the env (``eval_episodes`` episodes from fixed initial states,
   not logged and not counted as training interaction -- the convention of PILCO, PETS and
   MBPO, whose curves plot the evaluation return against the training steps);
3. stop when the mean evaluation return reaches the task's solved score, or when the
   training budget ``max_steps`` is spent;
4. run training episodes with the policy plus exploration noise (each at most
   ``episode_steps`` steps) until the log has grown by ``min_new_steps`` or 10 % of it,
   within the budget, and add them to the log.  When the fitted models ignore the actions
   (a planner on them does nothing, so its data cannot show the actions' effect either),
   the training actions are random instead.

The learning curve (training steps against evaluation return) is kept in the result and
drawn by :func:`plot_learning_curve`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from symid._utils._optional import require
from symid._utils._random import check_random_state
from symid.control import SEED_HIGH, check_spaces, env_name, env_task, make_env
from symid.mbrl._dynamics import DEFAULT_DYNAMICS, check_dynamics
from symid.mbrl._gym import EnvPolicyResult, default_regressor, env_period, fit_and_plan
from symid.mbrl._planning import EnvPolicy, PlannerSettings, check_observer
from symid.mbrl._transitions import Transitions, random_episodes, run_episode

MAX_EPISODE = 1000
"""Longest evaluation episode of an env without a time limit of its own."""


@dataclass(frozen=True)
class CurvePoint:
    """One fit of the episodic loop.

    Attributes
    ----------
    steps : int
        Training transitions the models were fitted to.
    returns : ndarray
        Evaluation returns of the policy (one per evaluation episode).
    fit_seconds : float
        Fitting the models and planning.
    plan_ms : float
        Mean time of the policy per control step during the evaluation, each episode's
        first step excepted (milliseconds).
    dynamics : str
        The form of the fitted state model (see :func:`symid.mbrl.fit_dynamics`).
    first_ms : float
        Mean time of the policy's first step of an episode (milliseconds; iLQR's cold
        start, once per episode before the first action).
    """

    steps: int
    returns: np.ndarray
    fit_seconds: float
    plan_ms: float
    dynamics: str = "discrete"
    first_ms: float = 0.0

    @property
    def mean(self) -> float:
        return float(np.mean(self.returns))


@dataclass(frozen=True)
class EpisodicResult:
    """What :func:`learn_episodic` learned, with its learning curve.

    Attributes
    ----------
    env_id : str
    final : EnvPolicyResult
        The last fit (the one that solved the task, when it was solved).
    curve : list of CurvePoint
    log : Transitions
        Every training transition.
    solved : float or None
        The solved score used (``None``: run until the budget).
    seconds : float
        Wall time of the whole loop.
    """

    env_id: str
    final: EnvPolicyResult
    curve: list
    log: Transitions
    solved: float | None
    seconds: float = 0.0
    timings: dict = field(default_factory=dict)

    @property
    def steps_to_solve(self) -> int | None:
        """Training steps of the first fit whose evaluation reached ``solved``."""
        if self.solved is None:
            return None
        for point in self.curve:
            if point.mean >= self.solved:
                return point.steps
        return None

    @property
    def final_return(self) -> float:
        return self.curve[-1].mean

    @property
    def policy(self) -> EnvPolicy:
        return self.final.policy


class _Explorer:
    """``act(obs) -> (model action, env action)``: the policy plus exploration noise, or
    uniformly random actions with ``noise == 1``."""

    def __init__(self, policy: EnvPolicy, noise: float, rng):
        self.policy = policy
        self.noise = noise
        self.rng = rng

    def __call__(self, obs):
        actions = self.policy.actions
        if self.noise >= 1.0:
            u = (actions.values[self.rng.integers(len(actions.values))].copy()
                 if actions.values is not None else self.rng.uniform(actions.bounds[:, 0],
                                                           actions.bounds[:, 1]))
            self.policy.applied(u)
            return u, actions.to_env(u)
        u = self.policy.model_action(obs)
        if self.noise > 0:
            if actions.values is not None:   # discrete
                if self.rng.random() < self.noise:
                    u = actions.values[self.rng.integers(len(actions.values))].copy()
            else:
                span = actions.bounds[:, 1] - actions.bounds[:, 0]
                u = np.clip(u + self.noise * span * self.rng.standard_normal(u.shape),
                            actions.bounds[:, 0], actions.bounds[:, 1])
        self.policy.applied(u)
        return u, actions.to_env(u)


def _evaluate(env, policy: EnvPolicy, seeds, max_steps: int):
    """Evaluation returns, the policy's mean milliseconds per control step (an episode's
    first step excepted) and per first step."""
    times: list[float] = []

    def act(obs):
        t = time.perf_counter()
        u = policy.model_action(obs)
        times.append(time.perf_counter() - t)
        return u, policy.actions.to_env(u)

    returns, first, rest = [], [], []
    for s in seeds:
        policy.reset()
        times.clear()
        returns.append(run_episode(env, act, max_steps, s).total)
        first.append(times[0])
        rest.extend(times[1:])
    first_ms = 1e3 * float(np.mean(first))
    return np.array(returns), 1e3 * float(np.mean(rest)) if rest else first_ms, first_ms


REFIT_GROWTH = 0.1
"""The models are refitted once the log has grown by this fraction (or by ``min_new_steps``,
whichever is more): episodes that fail after a few steps (a double pendulum falls in 10)
would otherwise cost a fit each, and the number of fits grows only logarithmically with
the budget."""


def _new_steps(n_logged: int, min_new_steps: int) -> int:
    """Training steps to log before the next fit."""
    return max(int(min_new_steps), int(np.ceil(REFIT_GROWTH * n_logged)))


def _train(env, log: Transitions, explorer, rng, n_new: int, train_steps: int, stage) -> None:
    """Training episodes with ``explorer`` until ``n_new`` steps are logged (the last one
    cut short by the budget)."""
    target = log.n_steps + n_new
    while log.n_steps < target:
        stage(f"training episode ({log.n_steps} of {target} steps before the next fit)")
        explorer.policy.reset()
        log.episodes.append(run_episode(env, explorer, min(target - log.n_steps, train_steps),
                                        int(rng.integers(SEED_HIGH))))


def _check(max_steps: int, n_random: int, eval_episodes: int, exploration: float,
           min_new_steps: int) -> None:
    if not 10 <= n_random <= max_steps:
        raise ValueError(f"n_random must be >= 10 and <= max_steps ({max_steps}), got "
                         f"{n_random}")
    if eval_episodes < 1:
        raise ValueError(f"eval_episodes must be >= 1, got {eval_episodes}")
    if not 0 <= exploration <= 1:
        raise ValueError(f"exploration must be in [0, 1], got {exploration}")
    if min_new_steps < 1:
        raise ValueError(f"min_new_steps must be >= 1, got {min_new_steps}")


def learn_episodic(env, max_steps: int = 1000, n_random: int = 200, seed: int = 0,
                   planner="auto", episode_steps: int | None = None,
                   exploration: float = 0.1, eval_episodes: int = 1,
                   solved: float | None = None, min_new_steps: int = 50, regressor=None,
                   reward=None, terminal=None, on_stage=None,
                   dynamics: str = DEFAULT_DYNAMICS, observer: str = "none"
                   ) -> EpisodicResult:
    """Learn to control an env episode by episode with the planner in the loop.

    Parameters
    ----------
    env : gymnasium.Env or str
    max_steps : int, default=1000
        Budget of training transitions (random ones included).
    n_random : int, default=200
        Random-action transitions before the first fit.
    seed : int, default=0
    planner : str or PlannerSettings, default="auto"
        As for :func:`learn_env_policy`.
    episode_steps : int, optional
        Longest training episode (default: until the env ends it).
    exploration : float, default=0.1
        Gaussian action noise as a fraction of each Box input's range, or the probability
        of a uniformly random Discrete action.
    eval_episodes : int, default=1
        Evaluation episodes after every fit (not counted as training).
    solved : float, optional
        Stop when the mean evaluation return reaches it; default the registered task's
        solved score (none for an unregistered env: the whole budget is spent).
    min_new_steps : int, default=50
        Training steps logged between fits, at least (and at least :data:`REFIT_GROWTH`
        of the log): several training episodes when they end early.
    regressor, reward, terminal
        As for :func:`learn_env_policy`.
    on_stage : callable, optional
        ``on_stage(text)`` as each stage starts.
    dynamics : {"auto", "discrete", "continuous"}, default="auto"
        As for :func:`learn_env_policy`.
    observer : {"none", "ekf"}, default="none"
        As for :func:`learn_env_policy`: training and evaluation episodes act through it.

    Returns
    -------
    EpisodicResult
    """
    _check(max_steps, n_random, eval_episodes, exploration, min_new_steps)
    check_dynamics(dynamics)                  # an unknown form fails before any work
    check_observer(observer)
    env = make_env(env)
    check_spaces(env)
    settings = planner if isinstance(planner, PlannerSettings) else PlannerSettings(planner)
    regressor = regressor if regressor is not None else default_regressor(seed)
    stage = on_stage or (lambda text: None)
    task = env_task(env_name(env))
    solved = solved if solved is not None else (task.solved if task is not None else None)
    rng = check_random_state(seed)
    eval_seeds = [int(s) for s in rng.integers(SEED_HIGH, size=eval_episodes)]
    longest = getattr(env.spec, "max_episode_steps", None) or MAX_EPISODE
    train_steps = episode_steps or longest
    start = time.perf_counter()
    stage(f"collecting {n_random} random-action transitions")
    log = Transitions(random_episodes(env, n_random, int(rng.integers(SEED_HIGH))),
                      env_period(env))
    curve = []
    while True:
        t0 = time.perf_counter()
        stage(f"fitting on {log.n_steps} steps")
        result = fit_and_plan(env, log, settings, regressor, seed, reward=reward,
                              terminal=terminal, stage=stage, dynamics=dynamics,
                              observer=observer)
        fit_s = time.perf_counter() - t0
        stage(f"evaluating the policy fitted on {log.n_steps} steps")
        returns, plan_ms, first_ms = _evaluate(env, result.policy, eval_seeds, longest)
        curve.append(CurvePoint(log.n_steps, returns, fit_s, plan_ms, result.dynamics,
                                first_ms))
        left = max_steps - log.n_steps
        if (solved is not None and curve[-1].mean >= solved) or left <= 0:
            break
        noise = 1.0 if result.inputs_ignored else exploration      # random actions then
        _train(env, log, _Explorer(result.policy, noise, rng), rng,
               min(left, _new_steps(log.n_steps, min_new_steps)), train_steps, stage)
    return EpisodicResult(env_name(env), result, curve, log, solved,
                          time.perf_counter() - start)


def plot_learning_curve(result: EpisodicResult, ax=None, label: str | None = None):
    """Evaluation return against training steps, with the solved score; returns the axes."""
    if ax is None:
        plt = require("matplotlib.pyplot", "plotting a learning curve needs")
        _, ax = plt.subplots(figsize=(5, 3.2))
    steps = [p.steps for p in result.curve]
    ax.plot(steps, [p.mean for p in result.curve], marker="o", label=label or result.env_id)
    if result.solved is not None:
        ax.axhline(result.solved, color="0.5", linestyle="--", linewidth=1, label="solved")
    ax.set_xlabel("training steps")
    ax.set_ylabel("evaluation return")
    ax.set_title(result.env_id)
    ax.legend(frameon=False)
    return ax
