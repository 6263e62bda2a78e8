"""Control with learned analytic models: grids, value iteration, MPC, tasks, rollouts.

State grids with periodic dimensions, value iteration vectorised over all grid points
and actions (with terminal states), the greedy policy, sampling model-predictive control
(:class:`MPPI`, :class:`DiscreteMPPI` for finite action sets, rollouts compiled from a
symbolic model's expressions), gradient MPC (:class:`ILQR` on the models' exact
Jacobians), a state observer for noisy observations (:class:`ModelObserver`, an extended
Kalman filter on the model), closed-loop rollouts, control on a NARX model's lagged
state, the swing-up task (Derner et al., "Model-Based RL Scheme" and swing-up slides), and gymnasium
observation adapters, action spaces, registered tasks (reward, termination, solved score)
and evaluation.  Nothing here learns a model: the loops that learn and control are in
:mod:`symid.mbrl`, the papers' control studies in :mod:`symid.studies.control`.
"""

from symid.control._diagnostics import (
    ControlWarning,
    warn_constant_reward,
    warn_few_terminations,
    warn_inputs_ignored,
    warn_worse_than_random,
    worse_than_random,
)
from symid.control._grid import Grid, Interpolation
from symid.control._gym_actions import EnvActions, env_actions
from symid.control._gym_adapters import (
    ADAPTERS,
    SEED_HIGH,
    ObservationAdapter,
    action_sampler,
    check_spaces,
    env_name,
    make_env,
    observation_adapter,
)
from symid.control._gym_angles import angle_adapter, recognised_angles
from symid.control._gym_evaluation import EnvEvaluation, evaluate_env_policy
from symid.control._gym_tasks import ENV_TASKS, SWING_UP_ID, EnvTask, env_task
from symid.control._ilqr import ILQR
from symid.control._mppi import MPPI, DiscreteMPPI
from symid.control._narx import NARXLags, NARXTask, narx_transition
from symid.control._observer import (
    ModelObserver,
    NoiseEstimate,
    noise_from_residuals,
    smooth_states,
)
from symid.control._rollout import Rollout, env_rollout, rollout
from symid.control._tasks import Task, pendulum_swing_up, upright_for
from symid.control._value_iteration import GreedyPolicy, ValueIterationResult, value_iteration

__all__ = [
    "ADAPTERS", "ENV_TASKS", "ILQR", "MPPI", "SEED_HIGH", "SWING_UP_ID", "ControlWarning",
    "DiscreteMPPI", "EnvActions", "EnvEvaluation", "EnvTask", "GreedyPolicy", "Grid",
    "Interpolation", "ModelObserver", "NARXLags", "NARXTask", "NoiseEstimate",
    "ObservationAdapter", "Rollout", "Task",
    "ValueIterationResult", "action_sampler", "angle_adapter", "check_spaces", "env_actions",
    "env_name", "env_rollout", "env_task", "evaluate_env_policy", "make_env", "narx_transition",
    "noise_from_residuals", "smooth_states",
    "observation_adapter", "pendulum_swing_up", "recognised_angles", "rollout", "upright_for",
    "value_iteration", "warn_constant_reward", "warn_few_terminations", "warn_inputs_ignored",
    "warn_worse_than_random", "worse_than_random",
]
