"""The main job, ``symid demo``: the mobile robot, the pendulum, the swing-up."""

from symid.studies.demos._robot import (
    DemoResult,
    DemoRow,
    PendulumDemoResult,
    PendulumRow,
    run_demo,
    run_pendulum_demo,
)
from symid.studies.demos._swing_up import (
    SwingUpDemoResult,
    run_swing_up_demo,
)

__all__ = [
    "DemoResult", "DemoRow", "PendulumDemoResult", "PendulumRow", "SwingUpDemoResult",
    "run_demo", "run_pendulum_demo", "run_swing_up_demo",
]
