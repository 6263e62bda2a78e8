"""Model-based reinforcement learning loops: learn a model from interaction, control with it.

:func:`learn_env_policy` learns a gymnasium environment's dynamics and reward from random
actions and computes a policy on them by value iteration; :class:`OnlineLearner` learns
while it controls (the online scheme of Derner et al.).  The control machinery they use
is :mod:`symid.control`; the learners are :mod:`symid.learners`.
"""

from symid.mbrl._dynamics import (
    DEFAULT_DYNAMICS,
    DYNAMICS,
    PREFER_MARGIN,
    dynamic_model,
    fit_denoised,
    fit_dynamics,
    form_score,
)
from symid.mbrl._envs import SWING_UP_STEPS, cart_pole_swing_up, register_envs
from symid.mbrl._episodic import CurvePoint, EpisodicResult, learn_episodic, plot_learning_curve
from symid.mbrl._gym import (
    EnvPolicyResult,
    collect_transitions,
    default_regressor,
    fit_and_plan,
    learn_env_policy,
)
from symid.mbrl._online import LEARNERS, OnlineLearner, OnlineResult
from symid.mbrl._planning import OBSERVERS, PLANNERS, EnvPolicy, PlannerSettings
from symid.mbrl._rewards import RewardFunction, fit_reward, reward_expression
from symid.mbrl._termination import StateBounds, TerminationModel
from symid.mbrl._transitions import Episode, Transitions, random_episodes, run_episode

register_envs()

__all__ = [
    "DEFAULT_DYNAMICS", "DYNAMICS", "LEARNERS", "OBSERVERS", "PLANNERS", "PREFER_MARGIN",
    "SWING_UP_STEPS",
    "CurvePoint", "EnvPolicy", "EnvPolicyResult", "Episode", "EpisodicResult", "OnlineLearner",
    "OnlineResult", "PlannerSettings", "RewardFunction", "StateBounds", "TerminationModel",
    "Transitions",
    "cart_pole_swing_up", "collect_transitions", "default_regressor", "dynamic_model",
    "fit_and_plan", "fit_denoised", "fit_dynamics", "fit_reward", "form_score", "learn_env_policy",
    "learn_episodic", "plot_learning_curve", "random_episodes", "register_envs",
    "reward_expression", "run_episode",
]
