"""The papers' control studies: models learned from little data, value iteration, rollouts.

The robots' tasks (mobile-robot goal reaching, hopper keep-hopping: ``_tasks``), the
robot studies over seeds (``_robots``) and the pendulum swing-up pipeline and study
(``_swing_up``).
"""

from symid.studies.control._robots import (
    HOPPER_REFERENCE_SEED,
    hopper_reference_model,
    hopper_study,
    mobile_robot_study,
    summarize_study,
)
from symid.studies.control._swing_up import (
    LEARNERS,
    PENDULUM_FUNCTIONS,
    REFINE_EXECUTIONS,
    default_regressor,
    execute,
    mggp_regressor,
    physics_regressor,
    plan,
    summarize,
    swing_up_run,
    swing_up_study,
    true_reference,
)
from symid.studies.control._tasks import (
    MOBILE_ROBOT_STARTS,
    hopper_keep_hopping,
    hopper_rollout,
    mobile_robot_goal,
    reached_and_stayed,
)

__all__ = [
    "HOPPER_REFERENCE_SEED", "LEARNERS", "MOBILE_ROBOT_STARTS", "PENDULUM_FUNCTIONS",
    "REFINE_EXECUTIONS", "default_regressor", "execute", "hopper_keep_hopping",
    "hopper_reference_model", "hopper_rollout", "hopper_study", "mggp_regressor",
    "mobile_robot_goal", "mobile_robot_study", "physics_regressor", "plan",
    "reached_and_stayed", "summarize", "summarize_study", "swing_up_run", "swing_up_study",
    "true_reference",
]
