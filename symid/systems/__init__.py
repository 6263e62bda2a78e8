"""Simulators of the papers' benchmark robots (nothing here learns)."""

from symid.systems._mobile_robot import MobileRobot, MobileRobotParams

__all__ = ["MobileRobot", "MobileRobotParams"]
