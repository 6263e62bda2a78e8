"""A fitted dynamic model as a ``gymnasium.Env``, so other RL libraries can train on it.

gymnasium is an optional dependency (``pip install "symid[gym]"``); it is imported
when an environment is built.
"""

from __future__ import annotations

import numpy as np

from symid._utils._optional import require
from symid.dynamics._narx import NARXModel


def _gymnasium():
    return require("gymnasium", "a model environment needs")


def model_env(model, reward=None, *, action_bounds, initial_state=None, observation_bounds=None,
              terminate=None, max_episode_steps: int | None = 200):
    """Wrap a fitted :class:`StateSpaceModel` or :class:`NARXModel` as a gymnasium Env.

    Parameters
    ----------
    model : StateSpaceModel or NARXModel
        Fitted.  For a NARX model the observation is the regressor vector without
        the current input: ``(y_k .. y_{k-ny+1}, u_{k-1} .. u_{k-nu+1})``.
    reward : callable, optional
        ``reward(obs, action, next_obs) -> float``; 0 when omitted.
    action_bounds : sequence of (low, high)
        One pair per input; actions are clipped to them.
    initial_state : callable or array_like, optional
        ``initial_state(rng) -> obs`` or a fixed observation (default: zeros).
    observation_bounds : sequence of (low, high), optional
        Bounds of the observation space (default unbounded).
    terminate : callable, optional
        ``terminate(obs) -> bool``.
    max_episode_steps : int or None, default=200
        Episodes are truncated after this many steps.

    Returns
    -------
    gymnasium.Env
    """
    gym = _gymnasium()
    model._check_fitted()
    narx = isinstance(model, NARXModel)
    n_in = len(model.inputs_)
    n_obs = (len(model.outputs_) * model.ny + n_in * (model.nu - 1)) if narx else len(
        model.states_)
    act = np.asarray(action_bounds, dtype=float).reshape(n_in, 2)
    obs_b = (np.asarray(observation_bounds, dtype=float).reshape(n_obs, 2)
             if observation_bounds is not None else np.tile([-np.inf, np.inf], (n_obs, 1)))

    class ModelEnv(gym.Env):  # type: ignore[name-defined]  # gymnasium is loaded at call time
        metadata = {"render_modes": [], "render_fps": int(round(1.0 / model.Ts_))}

        def __init__(self):
            self.action_space = gym.spaces.Box(act[:, 0], act[:, 1], dtype=np.float64)
            self.observation_space = gym.spaces.Box(obs_b[:, 0], obs_b[:, 1],
                                                    dtype=np.float64)
            self.dt = model.Ts_
            self.model = model
            self._obs = np.zeros(n_obs)
            self._steps = 0

        def reset(self, *, seed=None, options=None):
            super().reset(seed=seed)
            if options and "state" in options:
                start = options["state"]
            elif callable(initial_state):
                start = initial_state(self.np_random)
            else:
                start = np.zeros(n_obs) if initial_state is None else initial_state
            self._obs = np.asarray(start, dtype=np.float64).reshape(n_obs).copy()
            self._steps = 0
            return self._obs.copy(), {}

        def step(self, action):
            u = np.clip(np.asarray(action, dtype=float).reshape(n_in), act[:, 0], act[:, 1])
            nxt = _narx_step(model, self._obs, u) if narx else model.predict_step(
                self._obs, u)
            nxt = np.asarray(nxt, dtype=np.float64).reshape(n_obs)
            r = 0.0 if reward is None else float(reward(self._obs, u, nxt))
            self._obs = nxt
            self._steps += 1
            done = bool(terminate(nxt)) if terminate is not None else False
            done = done or not np.all(np.isfinite(nxt))
            truncated = max_episode_steps is not None and self._steps >= max_episode_steps
            return nxt.copy(), r, done, bool(truncated), {}

    return ModelEnv()


def _narx_step(model, obs: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Advance the NARX observation ``(outputs' lags, past inputs)`` by one step."""
    n_out, ny, nu = len(model.outputs_), model.ny, model.nu
    ylags = obs[:n_out * ny].reshape(n_out, ny)
    ulags = obs[n_out * ny:].reshape(len(model.inputs_), nu - 1)
    full_u = np.concatenate([u[:, None], ulags], axis=1)
    row = np.concatenate([ylags.ravel(), full_u.ravel()])
    y_next = model.predict_step(row[None])[0]
    new_y = np.concatenate([y_next[:, None], ylags[:, :-1]], axis=1)
    new_u = full_u[:, :-1]
    return np.concatenate([new_y.ravel(), new_u.ravel()])
