"""What symid knows of registered gymnasium tasks: reward, termination and solved score.

A model-based controller needs the reward and the termination as functions of the state
to plan with.  For the environments below they are written here from gymnasium's source
(``gymnasium.envs.classic_control`` and ``gymnasium.envs.mujoco``, version 1.x), on the
states of their :data:`~symid.control.ADAPTERS`; any other env's reward is learned from
its logged rewards and its termination from the logged terminations (:mod:`symid.mbrl`).

``solved`` is gymnasium's ``reward_threshold`` where the env declares one; ``Pendulum-v1``
declares none, and -150 (a mean return reached by the papers' swing-up controllers) is
used.  The cart-pole swing-up (``symid/CartPoleSwingUp-v0``, PILCO's benchmark on
:class:`symid.systems.CartPole`) rewards ``1 - cost`` of PILCO's saturating cost per step
over a 4-s episode; it counts as solved at :data:`SWING_UP_SOLVED`.

``planning_reward`` is *ours*: an objective the planner maximises instead of the
env's reward where that reward is too sparse to plan with over a short horizon (Acrobot's
-1 per step until the tip is high: the planner raises the tip) or blind to a limit the
data never show (InvertedPendulum's slider ends at ``|x| = 1``: the planner also keeps the
cart near the middle).

``planner`` is *ours* too: the double pendulum is planned by iLQR (:class:`~symid.control.ILQR`
on the models' exact Jacobians).  On MuJoCo's own dynamics as the model, MPPI with 256
samples kept both poles up for only 30-75 steps (returns 270-690), while iLQR balanced
1,000 steps (9,360, the most an episode gives).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from symid.dynamics import wrap_angle


@dataclass(frozen=True)
class EnvTask:
    """A gymnasium task's reward and termination on its adapter's states.

    Attributes
    ----------
    env_id : str
    reward : callable
        ``reward(X, U, X_next) -> r`` on rows of states and actions, the env's own.
    terminal : callable or None
        ``terminal(X_next) -> bool``: whether the env terminates on reaching the state.
    solved : float
        The episode return that counts as solved.
    horizon : int
        Planning horizon (steps) of the sampling planner: about 1.5 s of the env, longer
        where a failure must be seen coming from further (the cart-pole's track end).
    planning_reward : callable or None
        What the planner maximises instead of ``reward`` (see the module notes).
    planner : str or None
        The planner ``planner="auto"`` takes for this task instead of the one the state
        dimension gives (see the module notes).
    """

    env_id: str
    reward: Callable
    terminal: Callable | None
    solved: float
    horizon: int = 30
    planning_reward: Callable | None = None
    planner: str | None = None

    @property
    def objective(self) -> Callable:
        """The reward the planner maximises."""
        return self.planning_reward if self.planning_reward is not None else self.reward


def _pendulum_reward(X, U, Xn):
    u = np.clip(U[:, 0], -2.0, 2.0)
    return -(wrap_angle(X[:, 0]) ** 2 + 0.1 * X[:, 1] ** 2 + 0.001 * u ** 2)


def _car_goal(Xn):
    return (Xn[:, 0] >= 0.45) & (Xn[:, 1] >= 0.0)


def _car_reward(X, U, Xn):
    return 100.0 * _car_goal(Xn) - 0.1 * U[:, 0] ** 2


CART_POLE_THETA = 12 * 2 * np.pi / 360
"""CartPole-v1 fails beyond this pole angle (rad), or beyond 2.4 of cart position."""


def _cart_pole_fell(Xn):
    with np.errstate(invalid="ignore"):
        return ~((np.abs(Xn[:, 0]) <= 2.4) & (np.abs(Xn[:, 2]) <= CART_POLE_THETA))


def _cart_pole_reward(X, U, Xn):
    return np.ones(len(X))             # also on the step that fails


def _acrobot_height(Xn):
    return -np.cos(Xn[:, 0]) - np.cos(Xn[:, 0] + Xn[:, 1])


def _acrobot_up(Xn):
    return _acrobot_height(Xn) > 1.0


def _acrobot_reward(X, U, Xn):
    return np.where(_acrobot_up(Xn), 0.0, -1.0)


def _acrobot_planning(X, U, Xn):
    return _acrobot_height(Xn) + 2.0 * _acrobot_up(Xn)


def _pendulum_fell(Xn):
    with np.errstate(invalid="ignore"):
        return ~(np.all(np.isfinite(Xn), axis=1) & (np.abs(Xn[:, 1]) <= 0.2))


def _alive_reward(fell):
    def reward(X, U, Xn):
        return (~fell(Xn)).astype(float)
    return reward


RAIL = 1.0
"""InvertedPendulum-v5's slider ends at ``|x| = 1`` (a joint limit the env does not
report): random actions never reach it, so a model cannot know it."""


def _centred_alive(X, U, Xn):
    return (~_pendulum_fell(Xn)).astype(float) - 0.5 * (Xn[:, 0] / RAIL) ** 2


LINK = 0.6
"""Length of each link of InvertedDoublePendulum-v5 (the tip is 1.2 above the cart
when upright)."""


def _tip(Xn):
    q1, q12 = Xn[:, 1], Xn[:, 1] + Xn[:, 2]
    return (Xn[:, 0] + LINK * (np.sin(q1) + np.sin(q12)),
            LINK * (np.cos(q1) + np.cos(q12)))


def _double_fell(Xn):
    with np.errstate(invalid="ignore"):
        return ~(_tip(Xn)[1] > 1.0)


def _double_reward(X, U, Xn):
    x, y = _tip(Xn)
    v1, v2 = np.clip(Xn[:, 4], -10, 10), np.clip(Xn[:, 5], -10, 10)
    alive = 10.0 * ~_double_fell(Xn)
    return alive - (0.01 * x ** 2 + (y - 2.0) ** 2) - (1e-3 * v1 ** 2 + 5e-3 * v2 ** 2)


POLE = 0.5
"""Pole length of the cart-pole swing-up (:class:`symid.systems.CartPole`'s default)."""

SWING_UP_WIDTH = 0.25
"""Width (m) of PILCO's saturating cost ``1 - exp(-d^2 / (2 * 0.25^2))`` of the distance
``d`` between the pole's tip and its upright position over the origin."""


def _swing_up_reward(X, U, Xn):
    tip_x = Xn[:, 0] + POLE * np.sin(Xn[:, 2])
    tip_gap = POLE * (1.0 + np.cos(Xn[:, 2]))      # 0 when upright (theta = +-pi)
    return np.exp(-(tip_x ** 2 + tip_gap ** 2) / (2 * SWING_UP_WIDTH ** 2))


SWING_UP_SOLVED = 20.0
"""Return of a 40-step swing-up episode that counts as solved: the tip near its target for
about half of the 4 s (MPPI with a 2-s horizon on the true model scores 22-27)."""

SWING_UP_ID = "symid/CartPoleSwingUp-v0"
"""gymnasium id of the cart-pole swing-up (registered by :mod:`symid.mbrl`)."""

ENV_TASKS: dict[str, EnvTask] = {
    "Pendulum-v1": EnvTask("Pendulum-v1", _pendulum_reward, None, -150.0),
    "MountainCarContinuous-v0": EnvTask("MountainCarContinuous-v0", _car_reward, _car_goal,
                                        90.0),
    "CartPole-v1": EnvTask("CartPole-v1", _cart_pole_reward, _cart_pole_fell, 475.0,
                           horizon=80),
    "Acrobot-v1": EnvTask("Acrobot-v1", _acrobot_reward, _acrobot_up, -100.0, horizon=20,
                          planning_reward=_acrobot_planning),
    "InvertedPendulum-v5": EnvTask("InvertedPendulum-v5", _alive_reward(_pendulum_fell),
                                   _pendulum_fell, 950.0, horizon=40,
                                   planning_reward=_centred_alive),
    "InvertedDoublePendulum-v5": EnvTask("InvertedDoublePendulum-v5", _double_reward,
                                         _double_fell, 9100.0, planner="ilqr"),
    SWING_UP_ID: EnvTask(SWING_UP_ID, _swing_up_reward, None, SWING_UP_SOLVED, horizon=20),
}
"""The registered tasks, by gymnasium id."""


def env_task(env_id: str) -> EnvTask | None:
    """The registered :class:`EnvTask` of ``env_id``, or ``None``."""
    return ENV_TASKS.get(env_id)
