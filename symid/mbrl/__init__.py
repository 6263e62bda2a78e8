"""Model-based reinforcement learning loops: learn a model from interaction, control with it.

:func:`learn_env_policy` learns a gymnasium environment's dynamics and reward from random
actions and computes a policy on them by value iteration; :class:`OnlineLearner` learns
while it controls (the online scheme of Derner et al.).  The control machinery they use
is :mod:`symid.control`; the learners are :mod:`symid.learners`.
"""

from symid.mbrl._gym import (
    EnvPolicy,
    EnvPolicyResult,
    collect_transitions,
    default_regressor,
    fit_reward,
    learn_env_policy,
)
from symid.mbrl._online import LEARNERS, OnlineLearner, OnlineResult

__all__ = ["LEARNERS", "EnvPolicy", "EnvPolicyResult", "OnlineLearner", "OnlineResult",
           "collect_transitions", "default_regressor", "fit_reward", "learn_env_policy"]
