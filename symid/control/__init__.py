"""Model-based reinforcement learning with learned analytic models.

State grids with periodic dimensions, value iteration vectorised over all grid points
and actions, the greedy policy, closed-loop rollouts, and the papers' control tasks
(Derner et al., "Model-Based RL Scheme" and swing-up slides).
"""

from symid.control._grid import Grid, Interpolation
from symid.control._rollout import Rollout, env_rollout, rollout
from symid.control._tasks import Task, pendulum_swing_up, upright_for
from symid.control._value_iteration import GreedyPolicy, ValueIterationResult, value_iteration

__all__ = ["GreedyPolicy", "Grid", "Interpolation", "Rollout", "Task", "ValueIterationResult",
           "env_rollout", "pendulum_swing_up", "rollout", "upright_for", "value_iteration"]
