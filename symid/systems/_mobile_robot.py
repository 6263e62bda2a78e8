"""The unicycle mobile robot of Derner et al. in discrete time."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class MobileRobotParams:
    """Constants of the unicycle model.

    =======  ======  =====================================================
    field    unit    meaning (source)
    =======  ======  =====================================================
    Ts       s       sampling period, 0.05 (Derner et al., mobile robot)
    =======  ======  =====================================================
    """

    Ts: float = 0.05


def dynamics(state: np.ndarray, u: np.ndarray, params: MobileRobotParams) -> np.ndarray:
    """One explicit-Euler step of the unicycle kinematics.

    ``x' = x + Ts vf cos(phi)``, ``y' = y + Ts vf sin(phi)``, ``phi' = phi + Ts va``.

    Parameters
    ----------
    state : ndarray of shape (..., 3)
        ``(x, y, phi)``.
    u : ndarray of shape (..., 2)
        ``(vf, va)``.
    params : MobileRobotParams

    Returns
    -------
    ndarray of shape (..., 3)
        The next state.
    """
    state = np.asarray(state, dtype=float)
    u = np.asarray(u, dtype=float)
    x, y, phi = state[..., 0], state[..., 1], state[..., 2]
    vf, va = u[..., 0], u[..., 1]
    ts = params.Ts
    return np.stack([x + ts * vf * np.cos(phi), y + ts * vf * np.sin(phi), phi + ts * va],
                    axis=-1)


class MobileRobot:
    """Unicycle mobile robot (differential drive), discrete time, Euler, ``Ts = 0.05`` s.

    ======  ======  ==============  =====================================
    name    unit    sampling range  meaning
    ======  ======  ==============  =====================================
    x       m       [-1, 1]         position
    y       m       [-1, 1]         position
    phi     rad     [-pi, pi]       heading (periodic)
    vf      m/s     [-1, 1]         forward velocity (input)
    va      rad/s   [-pi/2, pi/2]   angular velocity (input)
    ======  ======  ==============  =====================================

    Parameters
    ----------
    params : MobileRobotParams, optional

    Examples
    --------
    >>> robot = MobileRobot()
    >>> robot.step([0.0, 0.0, 0.0], [1.0, 0.0]).round(3).tolist()
    [0.05, 0.0, 0.0]
    """

    state_names = ("x", "y", "phi")
    input_names = ("vf", "va")
    state_bounds = ((-1.0, 1.0), (-1.0, 1.0), (-np.pi, np.pi))
    input_bounds = ((-1.0, 1.0), (-np.pi / 2, np.pi / 2))
    angles = ("phi",)

    def __init__(self, params: MobileRobotParams | None = None):
        self.params = params

    @property
    def _params(self) -> MobileRobotParams:
        return self.params if self.params is not None else MobileRobotParams()

    def step(self, state, u) -> np.ndarray:
        """The next state; ``state`` of shape (..., 3), ``u`` of shape (..., 2)."""
        return dynamics(state, u, self._params)

    def true_equations(self) -> dict[str, str]:
        """The next-state equations as text, with ``Ts`` filled in."""
        ts = self._params.Ts
        return {"x": f"x + {ts:g}*vf*cos(phi)", "y": f"y + {ts:g}*vf*sin(phi)",
                "phi": f"phi + {ts:g}*va"}

    def sample_transitions(self, n: int, rng: np.random.Generator):
        """``n`` transitions from states and inputs drawn uniformly in the ranges above.

        Returns
        -------
        X : ndarray of shape (n, 5)
            Columns ``x, y, phi, vf, va``.
        X_next : ndarray of shape (n, 3)
            Columns ``x, y, phi`` at the next step.
        """
        bounds = np.asarray(self.state_bounds + self.input_bounds)
        X = rng.uniform(bounds[:, 0], bounds[:, 1], size=(n, bounds.shape[0]))
        return X, self.step(X[:, :3], X[:, 3:])
