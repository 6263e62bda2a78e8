"""gymnasium interoperability: a symid system as an environment, any environment's rollouts as data.

:class:`SystemEnv` wraps a :class:`symid.systems.System` as a ``gymnasium.Env``;
:func:`collect` rolls out any gymnasium environment (a ``SystemEnv``, ``Pendulum-v1``, ...)
and returns the logged episodes as a :class:`symid.data.Dataset`.

Needs the optional extra ``gym`` (``pip install "symid[gym]"``).  gymnasium is imported
when this module is imported, so ``symid.systems`` imports this module only when
``SystemEnv`` or ``collect`` is first used.
"""

from __future__ import annotations

import copy
import warnings
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from symid._utils._optional import require
from symid._utils._random import check_random_state
from symid.data import Dataset
from symid.integrate import SimulationDiverged
from symid.systems._base import System
from symid.systems._registry import make

_NEEDS = "symid.systems.SystemEnv and symid.systems.collect need"
if TYPE_CHECKING:
    import gymnasium
    from gymnasium import spaces
else:
    gymnasium = require("gymnasium", _NEEDS)
    spaces = require("gymnasium.spaces", _NEEDS)

__all__ = ["SystemEnv", "collect"]

_SEED_HIGH = 2**31 - 1


def _bounds(bounds, n: int) -> tuple[np.ndarray, np.ndarray, list[int]]:
    """``(low, high, unusable)`` of ``n`` variables; unusable entries become ``(-inf, inf)``.

    An entry is unusable when the bounds do not have one ``(low, high)`` pair per
    variable, or the pair is not numbers with ``low <= high`` (NaN, reversed).
    """
    low, high = np.full(n, -np.inf), np.full(n, np.inf)
    try:
        b = np.asarray(bounds, dtype=float).reshape(n, 2)
    except (TypeError, ValueError):
        return low, high, list(range(n))
    ok = ~np.isnan(b).any(axis=1) & (b[:, 0] <= b[:, 1])
    low[ok], high[ok] = b[ok, 0], b[ok, 1]
    return low, high, [int(j) for j in np.flatnonzero(~ok)]


class SystemEnv(gymnasium.Env):
    """A symid system as a gymnasium environment (continuous actions, state observations).

    The observation is the system's whole state.  The action is its input, clipped
    to ``input_bounds`` and held over one sampling period (``system.step``).

    Parameters
    ----------
    system : System or str
        A system, or the name of a registered one (``symid.systems.make(name)``).
    reward : callable, optional
        ``reward(x, u, x_next) -> float`` with ``x, x_next`` of shape ``(n_states,)``
        and the applied (clipped) input ``u`` of shape ``(n_inputs,)``; 0.0 when omitted.
    terminate : callable, optional
        ``terminate(x_next) -> bool``: the episode ends (``terminated``) when true.
    max_episode_steps : int, optional
        Steps after which an episode is ``truncated``.
    observation_bounds : sequence of (float, float), optional
        Bounds of the observation space, one pair per state (``None`` for a default
        pair).  By default angles are in ``[-pi, pi]`` and every other state is
        unbounded: ``state_bounds`` are where initial states are drawn, not limits
        the state keeps to (a robot drives out of them, a pendulum speeds up).
    dtype : numpy dtype, default=float64
        dtype of observations and actions (float64 keeps the simulator's precision;
        ``np.float32`` for libraries that expect it).
    render_mode : None
        Nothing is rendered.

    Notes
    -----
    ``reset(seed=..., options=None)`` draws the initial state with
    ``system.initial_state(env.np_random)``, or takes ``options={"state": x0}``.  When a
    system keeps the base ``initial_state`` but its ``state_bounds`` are unusable
    (missing, NaN, infinite or reversed), those states start at 0 (or uniformly in
    their finite pair); unusable ``input_bounds`` give an unbounded action component.
    Either case is reported once by a warning at construction.  A state that stops
    being finite raises :class:`symid.integrate.SimulationDiverged` (no made-up reward
    for a blown-up simulation): end such episodes earlier with ``terminate``.

    Examples
    --------
    >>> from symid.systems import MobileRobot
    >>> env = SystemEnv(MobileRobot(), reward=lambda x, u, xn: -float(xn[0] ** 2))
    >>> obs, info = env.reset(seed=0, options={"state": [0.0, 0.0, 0.0]})
    >>> obs, reward, terminated, truncated, info = env.step([5.0, 0.0])   # vf clipped to 1
    >>> obs.round(3).tolist(), round(reward, 4), terminated, truncated
    ([0.05, 0.0, 0.0], -0.0025, False, False)
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(self, system: System | str, *, reward: Callable | None = None,
                 terminate: Callable | None = None, max_episode_steps: int | None = None,
                 observation_bounds=None, dtype=np.float64, render_mode=None):
        if render_mode is not None:
            raise ValueError(f"SystemEnv renders nothing; render_mode must be None, got "
                             f"{render_mode!r}")
        if isinstance(system, str):
            system = make(system)
        if not isinstance(system, System):
            raise TypeError(f"SystemEnv needs a symid System (or its name), got "
                            f"{type(system).__name__}")
        if max_episode_steps is not None and max_episode_steps < 1:
            raise ValueError(f"max_episode_steps must be >= 1, got {max_episode_steps}")
        self.system = system
        self.reward_fn, self.terminate_fn = reward, terminate
        self.max_episode_steps = max_episode_steps
        self.render_mode = None
        self.dtype = np.dtype(dtype)
        n, m = system.n_states, system.n_inputs
        self._init_low, self._init_high, _ = _bounds(system.state_bounds, n)
        self._u_low, self._u_high, bad_u = _bounds(system.input_bounds, m)
        self._own_initial = type(system).initial_state is not System.initial_state
        finite = np.isfinite(self._init_low) & np.isfinite(self._init_high)
        self._warn_unusable([] if self._own_initial else list(np.flatnonzero(~finite)), bad_u)
        self.action_space = spaces.Box(self._cast(self._u_low), self._cast(self._u_high),
                                       dtype=self.dtype)
        low, high = self._observation_bounds(observation_bounds)
        self.observation_space = spaces.Box(self._cast(low), self._cast(high), dtype=self.dtype)
        self._x: np.ndarray | None = None
        self._steps = 0

    @property
    def dt(self) -> float:
        """Sampling period (s) of one ``step``."""
        return self.system.Ts

    @property
    def state(self) -> np.ndarray | None:
        """A copy of the current state (float64), ``None`` before ``reset``."""
        return None if self._x is None else self._x.copy()

    def _cast(self, a: np.ndarray) -> np.ndarray:
        return np.asarray(a, dtype=self.dtype)

    def _warn_unusable(self, bad_x, bad_u) -> None:
        sys = type(self.system).__name__
        if bad_x:
            names = [self.system.state_names[j] for j in bad_x]
            warnings.warn(f"{sys}: state_bounds unusable (missing, NaN, infinite or reversed) "
                          f"for {names}; those initial states are 0", UserWarning, stacklevel=3)
        if bad_u:
            names = [self.system.input_names[j] for j in bad_u]
            warnings.warn(f"{sys}: input_bounds unusable (missing, NaN or reversed) for "
                          f"{names}; those actions are unbounded (not clipped)", UserWarning,
                          stacklevel=3)

    def _observation_bounds(self, given) -> tuple[np.ndarray, np.ndarray]:
        names = self.system.state_names
        low, high = np.full(len(names), -np.inf), np.full(len(names), np.inf)
        for j, name in enumerate(names):
            if name in self.system.angles:
                low[j], high[j] = -np.pi, np.pi
        if given is not None:
            given = list(given)
            if len(given) != len(names):
                raise ValueError(f"observation_bounds has {len(given)} pair(s) but "
                                 f"{type(self.system).__name__} has {len(names)} states {names}")
            for j, pair in enumerate(given):
                if pair is not None:
                    low[j], high[j] = float(pair[0]), float(pair[1])
            if np.any(~(low < high)):
                raise ValueError(f"observation_bounds need low < high, got {given}")
        return low, high

    def _initial_state(self, rng: np.random.Generator) -> np.ndarray:
        if self._own_initial:
            return self.system.initial_state(rng)
        finite = np.isfinite(self._init_low) & np.isfinite(self._init_high)
        low = np.where(finite, self._init_low, 0.0)
        high = np.where(finite, self._init_high, 0.0)
        return rng.uniform(low, high)

    def _checked_state(self, x, what: str) -> np.ndarray:
        n = self.system.n_states
        x = np.asarray(x, dtype=float)
        if x.shape != (n,) or not np.all(np.isfinite(x)):
            raise ValueError(f"{what} must be {n} finite numbers {list(self.system.state_names)},"
                             f" got {x.tolist()!r}")
        return self.system.wrap(x)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start an episode; returns ``(observation, info)``."""
        super().reset(seed=seed)
        options = options or {}
        if options.get("state") is not None:
            self._x = self._checked_state(options["state"], 'options["state"]')
        else:
            x0 = self._initial_state(self.np_random)
            self._x = self._checked_state(x0, f"{type(self.system).__name__}.initial_state()")
        self._steps = 0
        return self._cast(self._x).copy(), {}

    def step(self, action):
        """Advance one sampling period; returns ``(obs, reward, terminated, truncated, info)``."""
        if self._x is None:
            raise RuntimeError("call reset() before step()")
        m = self.system.n_inputs
        u = np.asarray(action, dtype=float)
        if u.size != m:
            raise ValueError(f"action must have {m} value(s) {list(self.system.input_names)}, "
                             f"got shape {u.shape}")
        u = u.reshape(m)
        if not np.all(np.isfinite(u)):
            raise ValueError(f"action must be finite, got {u.tolist()}")
        u = np.clip(u, self._u_low, self._u_high)
        x = self._x
        x_next = np.asarray(self.system.step(x, u), dtype=float).reshape(x.shape)
        if not np.all(np.isfinite(x_next)):
            j = int(np.flatnonzero(~np.isfinite(x_next))[0])
            raise SimulationDiverged(self._steps + 1, self.system.state_names[j],
                                     "end the episode earlier with terminate=")
        self._x = x_next
        self._steps += 1
        reward = (0.0 if self.reward_fn is None
                  else float(self.reward_fn(x.copy(), u.copy(), x_next.copy())))
        terminated = bool(self.terminate_fn(x_next.copy())) if self.terminate_fn else False
        truncated = self.max_episode_steps is not None and self._steps >= self.max_episode_steps
        return self._cast(x_next).copy(), reward, terminated, bool(truncated), {}


# ---------------------------------------------------------------------- rollouts
def _flat(space, value) -> np.ndarray:
    """An observation or action as a flat float vector (one-hot inside Dict/Tuple spaces)."""
    if isinstance(space, (spaces.Box, spaces.Discrete, spaces.MultiDiscrete, spaces.MultiBinary)):
        return np.asarray(value, dtype=float).reshape(-1)
    return np.asarray(spaces.flatten(space, value), dtype=float).reshape(-1)


def _applied(space, action):
    """The action as it is applied: clipped to a Box action space, else unchanged."""
    if isinstance(space, spaces.Box):
        a = np.asarray(action, dtype=space.dtype).reshape(space.shape)
        return np.clip(a, space.low, space.high)
    return action


def sampling_period(env, Ts: float | None = None) -> float:
    """``Ts`` if given, else the environment's ``dt`` (through wrappers), ``metadata["dt"]``
    or ``unwrapped.dt``; an error asks for ``Ts`` when there is none.

    ``metadata["render_fps"]`` is not used: it is the display rate (``Pendulum-v1``
    renders at 30 fps but steps every 0.05 s).
    """
    if Ts is None:
        getter = getattr(env, "get_wrapper_attr", lambda name: getattr(env, name))
        candidates = []
        try:
            candidates.append(getter("dt"))
        except AttributeError:
            pass
        candidates += [(getattr(env, "metadata", None) or {}).get("dt"),
                       getattr(getattr(env, "unwrapped", env), "dt", None)]
        Ts = next((c for c in candidates if c is not None), None)
        if Ts is None:
            raise ValueError(f"cannot tell the sampling period of {env}: it has no 'dt' "
                             "attribute or metadata['dt']; pass Ts= (seconds per step)")
    Ts = float(Ts)
    if not (np.isfinite(Ts) and Ts > 0):
        raise ValueError(f"Ts must be a positive number of seconds, got {Ts!r}")
    return Ts


def _names(given, default, n: int, what: str) -> list[str]:
    names = list(given) if given is not None else list(default)
    if len(names) != n:
        raise ValueError(f"{what} has {len(names)} name(s) {names} but the environment "
                         f"gives {n} value(s)")
    return names


def collect(env, policy, n_steps: int, seed=None, *, n_episodes: int = 1, state_names=None,
            input_names=None, Ts: float | None = None, angles=None) -> Dataset:
    """Roll out a gymnasium environment; one sequence per episode.

    Parameters
    ----------
    env : gymnasium.Env
        Any environment (wrapped or not).
    policy : callable or None
        ``policy(obs, rng) -> action`` with ``rng`` a numpy Generator seeded from
        ``seed``; ``None`` for uniformly random actions (``env.action_space.sample()``
        on a copy of the space seeded from ``seed``).
    n_steps : int
        Maximum number of steps per episode; an episode that terminates or is
        truncated earlier (e.g. by ``TimeLimit``) gives a shorter sequence.
    seed : int or numpy Generator, optional
        Seeds every ``env.reset``, the random actions and the policy's ``rng``: the
        same seed gives the same data.
    n_episodes : int, default=1
    state_names, input_names : sequence of str, optional
        Names of the flattened observation and action components (default ``o0, o1,
        ...`` and ``a0, a1, ...``, or the system's names for a :class:`SystemEnv`).
    Ts : float, optional
        Sampling period (s), else found by :func:`sampling_period`.
    angles : sequence of str, optional
        Observation columns that are angles (default: a ``SystemEnv``'s angles).

    Returns
    -------
    Dataset
        ``T + 1`` observations per episode of ``T`` steps (the first from ``reset``);
        row ``k`` holds the action applied from ``k`` to ``k + 1`` (clipped to a Box
        action space), the last row repeats the last action.

    Examples
    --------
    >>> from symid.systems import MobileRobot
    >>> data = collect(SystemEnv(MobileRobot()), None, n_steps=20, seed=0, n_episodes=2)
    >>> data.n_samples, data.states, data.inputs, data.Ts
    (42, ('x', 'y', 'phi'), ('vf', 'va'), 0.05)
    """
    if n_steps < 1 or n_episodes < 1:
        raise ValueError(f"n_steps and n_episodes must be >= 1, got n_steps={n_steps}, "
                         f"n_episodes={n_episodes}")
    Ts = sampling_period(env, Ts)
    rng = check_random_state(seed)
    reset_seeds = rng.integers(0, _SEED_HIGH, size=n_episodes)
    if policy is None:
        space = copy.deepcopy(env.action_space)
        space.seed(int(rng.integers(0, _SEED_HIGH)))
        policy = lambda obs, rng: space.sample()  # noqa: E731
    obs_space, act_space = env.observation_space, env.action_space
    observations, actions, ids = [], [], []
    for episode in range(n_episodes):
        obs, _ = env.reset(seed=int(reset_seeds[episode]))
        obs_rows, act_rows = [_flat(obs_space, obs)], []
        for _ in range(n_steps):
            action = _applied(act_space, policy(obs, rng))
            obs, _, terminated, truncated, _ = env.step(action)
            obs_rows.append(_flat(obs_space, obs))
            act_rows.append(_flat(act_space, action))
            if terminated or truncated:
                break
        observations += obs_rows
        actions += act_rows + act_rows[-1:]
        ids += [episode] * len(obs_rows)
    system = getattr(getattr(env, "unwrapped", env), "system", None)
    system = system if isinstance(system, System) else None
    X, U = np.array(observations), np.array(actions)
    states = _names(state_names, system.state_names if system else
                    [f"o{j}" for j in range(X.shape[1])], X.shape[1], "state_names")
    inputs = _names(input_names, system.input_names if system else
                    [f"a{j}" for j in range(U.shape[1])], U.shape[1], "input_names")
    if angles is None:
        angles = [a for a in (system.angles if system else ()) if a in states]
    return Dataset.from_arrays(X, U, Ts=Ts, states=states, inputs=inputs, sequence_ids=ids,
                               angles=list(angles))
