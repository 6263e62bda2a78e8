"""Simulators of the papers' benchmark robots and their data-collection protocols.

Nothing here learns.  ``make(name, **params)`` builds a registered system;
``list_systems()`` names them.
"""

from symid.systems._base import System, describe_params, wrap_angle
from symid.systems._cart_pole import CartPole, CartPoleParams
from symid.systems._drone import Drone, DroneParams, TrackingGains, gray_box_features, track
from symid.systems._free_flying import FreeFlyingObject
from symid.systems._free_flying_data import euler_angles, second_order_data
from symid.systems._free_flying_params import FreeFlyingParams
from symid.systems._hopper import Hopper, HopperParams
from symid.systems._magman import Magman, MagmanParams
from symid.systems._mobile_robot import MobileRobot, MobileRobotParams
from symid.systems._pendulum import Pendulum, PendulumParams
from symid.systems._registry import list_systems, make, register, system_class


def __getattr__(name):
    # the gymnasium adapters import gymnasium (an optional extra) only when asked for
    if name in ("SystemEnv", "collect", "sampling_period"):
        from symid.systems import _gym

        return getattr(_gym, name)
    raise AttributeError(f"module 'symid.systems' has no attribute {name!r}")


__all__ = [
    "CartPole", "CartPoleParams", "Drone", "DroneParams", "FreeFlyingObject", "FreeFlyingParams",
    "Hopper", "HopperParams", "Magman", "MagmanParams", "MobileRobot", "MobileRobotParams",
    "Pendulum", "PendulumParams", "System", "SystemEnv", "TrackingGains", "collect",
    "describe_params", "euler_angles", "gray_box_features", "list_systems", "make", "register",
    "sampling_period", "second_order_data", "system_class", "track", "wrap_angle",
]
