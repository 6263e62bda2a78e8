"""Gymnasium environments as control problems: Box-space checks and observation adapters.

An :class:`ObservationAdapter` turns an observation into the state of the value-function
grid.  Raw observations work for any env with a Box observation space, but an angle
observed as ``(cos, sin)`` spends two grid dimensions on a circle (most of their grid
points are off it): :data:`ADAPTERS` holds compact states for the classic-control envs
where it matters.

=============================  ===================================================
environment                    state used by ``symid control``
=============================  ===================================================
``Pendulum-v1``                ``theta = atan2(sin, cos)`` (periodic), ``theta_dot``
``MountainCarContinuous-v0``   ``position, velocity`` (the observation)
``CartPole-v1``                ``x, x_dot, theta, theta_dot`` (the observation)
``Acrobot-v1``                 ``theta1, theta2`` from their (cos, sin) pairs
                               (periodic), ``theta1_dot, theta2_dot``
``InvertedPendulum-v5``        ``x, theta, x_dot, theta_dot`` (the observation)
``InvertedDoublePendulum-v5``  ``x, theta1, theta2`` (angles from their sin and cos),
                               ``x_dot, theta1_dot, theta2_dot``; the constraint
                               force is dropped
``symid/CartPoleSwingUp-v0``   ``x, x_dot, theta, theta_dot`` (the observation)
=============================  ===================================================

Any other env's observation is used as it is, except that pairs of components that are
the cosine and sine of one angle in every logged observation become that angle
(:func:`recognised_angles`, :func:`angle_adapter`).

gymnasium is an optional dependency (``pip install "symid[gym]"``), needed when an
environment is made from its id or its spaces are checked.
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from symid._utils._optional import require

PLACEHOLDER_BOUND = 1e6
"""Observation bounds of larger magnitude stand for "unbounded" (some envs write the
float32 maximum); the grid then spans the data instead."""


@dataclass(frozen=True)
class ObservationAdapter:
    """How an environment's observations become the states of the value-function grid.

    Attributes
    ----------
    state_names : tuple of str
    periodic : tuple of bool
        Which states are angles (periodic grid dimensions, wrapped by the model).
    bounds : tuple of (float, float) or None
        Grid range of every state; ``None`` spans the data (with a margin), or
        ``[-pi, pi)`` for a periodic state.
    to_state : callable, optional
        ``to_state(obs) -> state`` for observations of shape ``(..., n_obs)``, giving
        ``(..., n_states)``; the flattened observation when ``None``.
    input_names : tuple of str, optional
        Names of the action components (default ``a0, a1, ...``).
    description : str

    Examples
    --------
    >>> adapter = ADAPTERS["Pendulum-v1"]
    >>> adapter([np.cos(3.0), np.sin(3.0), 0.5]).round(6).tolist()
    [3.0, 0.5]
    """

    state_names: tuple[str, ...]
    periodic: tuple[bool, ...]
    bounds: tuple
    to_state: Callable | None = None
    input_names: tuple[str, ...] = ()
    description: str = "raw observation"

    def __call__(self, obs) -> np.ndarray:
        """The state of an observation, shape ``(n_states,)`` (or ``(B, n_states)``)."""
        obs = np.asarray(obs, dtype=float)
        if self.to_state is None:
            return obs.reshape(-1) if obs.ndim <= 1 else obs.reshape(len(obs), -1)
        return np.asarray(self.to_state(obs), dtype=float)

    @property
    def angles(self) -> list[str]:
        """Names of the periodic states."""
        return [n for n, p in zip(self.state_names, self.periodic, strict=True) if p]

    def inputs(self, n_inputs: int) -> list[str]:
        """Names of ``n_inputs`` action components."""
        if len(self.input_names) == n_inputs:
            return list(self.input_names)
        return [f"a{j}" for j in range(n_inputs)]


def _pendulum_state(obs: np.ndarray) -> np.ndarray:
    """``(cos theta, sin theta, theta_dot)`` -> ``(theta, theta_dot)``, theta in [-pi, pi]."""
    return np.stack([np.arctan2(obs[..., 1], obs[..., 0]), obs[..., 2]], axis=-1)


def _acrobot_state(obs: np.ndarray) -> np.ndarray:
    """``(cos t1, sin t1, cos t2, sin t2, t1_dot, t2_dot)`` -> ``(t1, t2, t1_dot, t2_dot)``."""
    return np.stack([np.arctan2(obs[..., 1], obs[..., 0]), np.arctan2(obs[..., 3], obs[..., 2]),
                     obs[..., 4], obs[..., 5]], axis=-1)


def _double_pendulum_state(obs: np.ndarray) -> np.ndarray:
    """``(x, sin q1, sin q2, cos q1, cos q2, x_dot, q1_dot, q2_dot, force)`` ->
    ``(x, q1, q2, x_dot, q1_dot, q2_dot)``."""
    return np.stack([obs[..., 0], np.arctan2(obs[..., 1], obs[..., 3]),
                     np.arctan2(obs[..., 2], obs[..., 4]), obs[..., 5], obs[..., 6],
                     obs[..., 7]], axis=-1)


_RAW = None
"""``to_state`` of an adapter that keeps the observation as it is."""

ADAPTERS: dict[str, ObservationAdapter] = {
    # Pendulum-v1 clips theta_dot to [-8, 8] rad/s (gymnasium.envs.classic_control.pendulum)
    "Pendulum-v1": ObservationAdapter(
        ("theta", "theta_dot"), (True, False), ((-np.pi, np.pi), (-8.0, 8.0)),
        _pendulum_state, ("torque",),
        "theta = atan2(sin, cos) in [-pi, pi) (periodic), theta_dot in [-8, 8] rad/s"),
    "MountainCarContinuous-v0": ObservationAdapter(
        ("position", "velocity"), (False, False), ((-1.2, 0.6), (-0.07, 0.07)), _RAW,
        ("force",), "position in [-1.2, 0.6], velocity in [-0.07, 0.07] (the observation)"),
    "CartPole-v1": ObservationAdapter(
        ("x", "x_dot", "theta", "theta_dot"), (False,) * 4, (None,) * 4, _RAW, ("push",),
        "x, x_dot, theta, theta_dot (the observation); push 0 = left, 1 = right"),
    # Acrobot-v1 clips the velocities to [-4 pi, 4 pi] and [-9 pi, 9 pi]
    "Acrobot-v1": ObservationAdapter(
        ("theta1", "theta2", "theta1_dot", "theta2_dot"), (True, True, False, False),
        ((-np.pi, np.pi), (-np.pi, np.pi), (-4 * np.pi, 4 * np.pi), (-9 * np.pi, 9 * np.pi)),
        _acrobot_state, ("torque",),
        "theta1, theta2 = atan2(sin, cos) (periodic), theta1_dot, theta2_dot; torque "
        "0, 1, 2 = -1, 0, +1"),
    "InvertedPendulum-v5": ObservationAdapter(
        ("x", "theta", "x_dot", "theta_dot"), (False,) * 4, (None,) * 4, _RAW, ("force",),
        "x, theta, x_dot, theta_dot (the observation)"),
    "InvertedDoublePendulum-v5": ObservationAdapter(
        ("x", "theta1", "theta2", "x_dot", "theta1_dot", "theta2_dot"),
        (False, True, True, False, False, False), (None,) * 6, _double_pendulum_state,
        ("force",), "x, theta1, theta2 = atan2(sin, cos) (periodic), x_dot, theta1_dot, "
        "theta2_dot; the constraint force is dropped"),
    "symid/CartPoleSwingUp-v0": ObservationAdapter(
        ("x", "x_dot", "theta", "theta_dot"), (False, False, True, False),
        (None, None, (-np.pi, np.pi), None), _RAW, ("u",),
        "x, x_dot, theta (0 hanging, periodic), theta_dot (the observation)"),
}
"""Compact states of classic-control envs, by gymnasium id."""


def env_name(env) -> str:
    """The env's gymnasium id, else its class name."""
    spec = getattr(env, "spec", None)
    return spec.id if spec is not None else type(getattr(env, "unwrapped", env)).__name__


def check_spaces(env) -> None:
    """Raise ``ValueError`` naming the space unless the observations are a Box and the
    actions a Box or a Discrete set."""
    from gymnasium import spaces

    for what, space, kinds, told in (
            ("observation", env.observation_space, (spaces.Box,), "a Box"),
            ("action", env.action_space, (spaces.Box, spaces.Discrete), "a Box or Discrete")):
        if not isinstance(space, kinds):
            kind = type(space).__name__
            shown = repr(space) if repr(space).startswith(kind) else f"{space!r} ({kind})"
            raise ValueError(f"{env_name(env)}: the {what} space is {shown}, not {told}; "
                             "symid control needs a Box observation space and a Box or "
                             "Discrete action space")


def observation_adapter(env) -> ObservationAdapter:
    """The registered adapter of ``env``'s id (:data:`ADAPTERS`), else raw observations.

    Raw observations are named ``o0, o1, ...``; a grid dimension spans the observation
    space's bounds where they are finite (below :data:`PLACEHOLDER_BOUND`), else the data.
    """
    check_spaces(env)
    spec = getattr(env, "spec", None)
    if spec is not None and spec.id in ADAPTERS:
        return ADAPTERS[spec.id]
    space = env.observation_space
    n = int(np.prod(space.shape))
    low = space.low.reshape(n).astype(float)
    high = space.high.reshape(n).astype(float)
    declared = (np.isfinite(low) & np.isfinite(high) & (high > low)
                & (np.abs(low) < PLACEHOLDER_BOUND) & (np.abs(high) < PLACEHOLDER_BOUND))
    bounds = tuple((float(lo), float(hi)) if ok else None
                   for lo, hi, ok in zip(low, high, declared, strict=True))
    return ObservationAdapter(tuple(f"o{j}" for j in range(n)), (False,) * n, bounds)


def make_env(env):
    """``env``, or ``gymnasium.make(env)`` for an id, with a Dict observation flattened.

    Errors of ``gymnasium.make`` become ``ValueError``.  An id ``dm_control/...`` needs
    shimmy, the bridge that registers the dm_control suite with gymnasium (``pip install
    "symid[dm-control]"``); it is imported on demand.  A Dict observation space of Boxes
    (dm_control's ``position``, ``velocity``, ...) is flattened into one Box in the
    space's key order (:class:`gymnasium.wrappers.FlattenObservation`).
    """
    gymnasium = require("gymnasium", "controlling a gymnasium env needs")
    if isinstance(env, str):
        env = _make(gymnasium, env)
    return _flattened(gymnasium, env)


def _make(gymnasium, env_id: str):
    if env_id.startswith("dm_control/"):
        try:
            import shimmy  # noqa: F401 -- registers the dm_control suite
        except ImportError:
            raise ValueError(f"cannot make {env_id!r}: the dm_control suite needs shimmy: "
                             'pip install "symid[dm-control]"') from None
    try:
        return gymnasium.make(env_id)
    except gymnasium.error.DependencyNotInstalled as exc:
        raise ValueError(f"cannot make gymnasium environment {env_id!r}: {exc}; for the "
                         'MuJoCo environments: pip install "symid[mujoco]"') from None
    except gymnasium.error.Error as exc:
        raise ValueError(f"cannot make gymnasium environment {env_id!r}: {exc}") from None


def _flattened(gymnasium, env):
    space = getattr(env, "observation_space", None)
    if isinstance(space, gymnasium.spaces.Dict) and all(
            isinstance(s, gymnasium.spaces.Box) for s in space.spaces.values()):
        return gymnasium.wrappers.FlattenObservation(env)
    return env


SEED_HIGH = 2**31 - 1
"""Exclusive upper bound of the seeds drawn for episodes and action samplers."""


def action_sampler(space, seed: int):
    """``sample()`` of a copy of ``space`` seeded with ``seed`` (the env's own is untouched)."""
    space = copy.deepcopy(space)
    space.seed(seed)
    return space.sample
