"""Control with learned analytic models: grids, value iteration, tasks, policies, rollouts.

State grids with periodic dimensions, value iteration vectorised over all grid points
and actions, the greedy policy, sampling model-predictive control (:class:`MPPI`),
closed-loop rollouts, control on a NARX model's lagged state, the swing-up task (Derner et
al., "Model-Based RL Scheme" and swing-up slides), and gymnasium observation adapters and
evaluation.  Nothing here learns a model: the loops that learn and control are in
:mod:`symid.mbrl`, the papers' control studies in :mod:`symid.studies.control`.
"""

from symid.control._diagnostics import (
    ControlWarning,
    warn_constant_reward,
    warn_termination,
    warn_worse_than_random,
    worse_than_random,
)
from symid.control._grid import Grid, Interpolation
from symid.control._gym_adapters import (
    ADAPTERS,
    SEED_HIGH,
    ObservationAdapter,
    action_sampler,
    check_box_spaces,
    env_name,
    make_env,
    observation_adapter,
)
from symid.control._gym_evaluation import EnvEvaluation, evaluate_env_policy
from symid.control._mppi import MPPI
from symid.control._narx import NARXLags, NARXTask, narx_transition
from symid.control._rollout import Rollout, env_rollout, rollout
from symid.control._tasks import Task, pendulum_swing_up, upright_for
from symid.control._value_iteration import GreedyPolicy, ValueIterationResult, value_iteration

__all__ = [
    "ADAPTERS", "SEED_HIGH", "ControlWarning", "EnvEvaluation", "GreedyPolicy", "Grid",
    "Interpolation", "MPPI", "NARXLags", "NARXTask", "ObservationAdapter", "Rollout", "Task",
    "ValueIterationResult", "action_sampler", "check_box_spaces", "env_name", "env_rollout",
    "evaluate_env_policy", "make_env", "narx_transition", "observation_adapter",
    "pendulum_swing_up", "rollout", "upright_for", "value_iteration", "warn_constant_reward",
    "warn_termination", "warn_worse_than_random", "worse_than_random",
]
