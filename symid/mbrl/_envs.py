"""symid's own gymnasium environments, registered when :mod:`symid.mbrl` is imported.

``symid/CartPoleSwingUp-v0``: PILCO's cart-pole swing-up on :class:`symid.systems.CartPole`
(4-s episodes of 40 steps from hanging at rest, the reward of
:data:`symid.control.ENV_TASKS`, no termination), for ``symid control`` and
``benchmarks/control_gym.py``.  Registered only when gymnasium is installed.
"""

from __future__ import annotations

import importlib.util

import numpy as np

from symid.control import ENV_TASKS, SWING_UP_ID
from symid.systems import CartPole

SWING_UP_STEPS = 40
"""Steps of a swing-up episode (4 s at ``Ts = 0.1`` s, PILCO's horizon)."""


def _swing_up_reward(x, u, x_next) -> float:
    task = ENV_TASKS[SWING_UP_ID]
    return float(task.reward(np.asarray(x)[None], np.asarray(u)[None],
                             np.asarray(x_next)[None])[0])


def cart_pole_swing_up(**params):
    """The swing-up env: :class:`symid.systems.SystemEnv` of a :class:`CartPole`."""
    # imported here: SystemEnv needs gymnasium, an optional extra that symid.systems loads
    # only on first use (importing symid.mbrl must not require it)
    from symid.systems import SystemEnv

    return SystemEnv(CartPole(**params), reward=_swing_up_reward)


def register_envs() -> None:
    """Register symid's envs with gymnasium (once; nothing without gymnasium)."""
    if importlib.util.find_spec("gymnasium") is None:
        return
    import gymnasium

    if SWING_UP_ID not in gymnasium.registry:
        gymnasium.register(SWING_UP_ID, entry_point=cart_pole_swing_up,
                           max_episode_steps=SWING_UP_STEPS)
