"""Model-based reinforcement learning with learned analytic models.

State grids with periodic dimensions, value iteration vectorised over all grid points
and actions, the greedy policy, closed-loop rollouts, and the papers' control tasks
(Derner et al., "Model-Based RL Scheme" and swing-up slides).
"""

from symid.control._diagnostics import ControlWarning
from symid.control._grid import Grid, Interpolation
from symid.control._gym_adapters import ADAPTERS, ObservationAdapter, make_env, observation_adapter
from symid.control._gym_control import (
    EnvPolicy,
    EnvPolicyResult,
    default_regressor,
    learn_env_policy,
)
from symid.control._gym_evaluation import EnvEvaluation, evaluate_env_policy
from symid.control._online import OnlineLearner, OnlineResult
from symid.control._robot_studies import (
    hopper_reference_model,
    hopper_study,
    mobile_robot_study,
    summarize_study,
)
from symid.control._robot_tasks import (
    NARXLags,
    NARXTask,
    hopper_keep_hopping,
    hopper_rollout,
    mobile_robot_goal,
    narx_transition,
    reached_and_stayed,
)
from symid.control._rollout import Rollout, env_rollout, rollout
from symid.control._tasks import Task, pendulum_swing_up, upright_for
from symid.control._value_iteration import GreedyPolicy, ValueIterationResult, value_iteration

__all__ = ["ADAPTERS", "ControlWarning", "EnvEvaluation", "EnvPolicy", "EnvPolicyResult",
           "GreedyPolicy", "Grid", "Interpolation", "NARXLags", "NARXTask", "OnlineLearner",
           "default_regressor", "make_env",
           "ObservationAdapter", "OnlineResult", "Rollout", "Task", "ValueIterationResult",
           "env_rollout", "evaluate_env_policy", "hopper_keep_hopping", "hopper_reference_model",
           "hopper_rollout", "hopper_study", "learn_env_policy", "mobile_robot_goal",
           "observation_adapter", "mobile_robot_study", "narx_transition", "pendulum_swing_up",
           "reached_and_stayed", "rollout", "summarize_study", "upright_for", "value_iteration"]
