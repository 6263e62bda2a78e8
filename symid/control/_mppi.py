"""Sampling model-predictive control (MPPI) on any vectorised transition and reward.

Model predictive path integral control (Williams et al., "Information theoretic MPC for
model-based reinforcement learning", ICRA 2017): at every control step, ``n_samples``
action sequences of ``horizon`` steps are drawn around the current plan, rolled out on the
model all at once (one batched ``transition`` call per step of the horizon), and the plan
becomes their average weighted by ``exp((R - max R) / (temperature * spread(R)))`` of the
returns ``R``; the first action is applied and the plan is shifted by one step for the next
call (warm start).

*Ours*: the temperature is relative to the spread of the sampled returns (their standard
deviation), so one setting works whatever the reward's scale; the current plan itself is
always one of the candidates (sample 0, no noise), so the update can never lose it; actions
are clipped to the box before they are rolled out, and the plan is kept inside it.
When ``transition`` is the ``predict_step`` of a symbolic
:class:`~symid.dynamics.StateSpaceModel`, the rollouts of the whole horizon run in one
compiled call (:mod:`symid.control._compiled_rollout`); any other callable
``transition(X, U) -> X_next`` is called once per step of the horizon, and
``reward(X, U, X_next) -> r`` (vectorised over rows) once per control step.
An optional ``terminal(X_next) -> bool`` ends a candidate's rollout (the pole fell, the
goal was reached): the rewards after its terminal step count nothing.

:class:`DiscreteMPPI` plans over a finite action set (gymnasium's Discrete spaces): the
plan is one action index per step, candidates resample each step's index with a given
probability, and every step of the plan becomes the index with the largest total weight
among the candidates (a weighted vote, the categorical form of the weighted average).
"""

from __future__ import annotations

import numpy as np

from symid._utils._random import check_random_state
from symid.control._compiled_rollout import compiled_rollout, compiled_transition

SPREAD_FLOOR = 1e-12
"""Below this spread of the sampled returns every candidate weighs the same."""


def _bounds(action_bounds) -> tuple[np.ndarray, np.ndarray]:
    box = np.asarray(action_bounds, dtype=float)
    if box.ndim != 2 or box.shape[1] != 2 or not np.all(np.isfinite(box)):
        raise ValueError("action_bounds must be finite (low, high) pairs, one per action, "
                         f"e.g. [(-2.0, 2.0)]; got {action_bounds!r}")
    if np.any(box[:, 1] <= box[:, 0]):
        raise ValueError(f"action_bounds: every high must exceed its low; got {box.tolist()}")
    return box[:, 0], box[:, 1]


def _positive(name: str, value, integer: bool = False):
    ok = (isinstance(value, int | np.integer) if integer
          else isinstance(value, int | float | np.number)) and value > 0
    if not ok or not np.isfinite(value):
        kind = "an integer" if integer else "a number"
        raise ValueError(f"{name} must be {kind} > 0, got {value!r}")
    return value


class MPPI:
    """Model predictive path integral control: a policy that plans at every call.

    Parameters
    ----------
    transition : callable
        ``transition(X, U) -> X_next`` on rows (e.g. a fitted
        :class:`~symid.dynamics.StateSpaceModel`'s ``predict_step``).
    reward : callable
        ``reward(X, U, X_next) -> r`` on rows (a :class:`~symid.control.Task`'s).
    action_bounds : sequence of (low, high)
        The action box, one pair per input.
    horizon : int, default=30
        Steps each candidate sequence looks ahead.
    n_samples : int, default=256
        Candidate sequences per control step.
    noise_std : float, default=0.3
        Standard deviation of the sampled perturbations, as a fraction of each input's range.
    temperature : float, default=0.1
        Softness of the weighting, relative to the spread of the sampled returns (small:
        nearly the best candidate; large: nearly the plain average).
    gamma : float, default=1.0
        Discount of the rewards along the horizon.
    terminal : callable, optional
        ``terminal(X_next) -> bool`` on rows: a candidate earns nothing after the step
        whose next state is terminal.
    random_state : int, Generator or None, default=None
    compiled : bool, default=True
        Roll a symbolic state-space model's ``predict_step`` out in compiled code
        (``False``: through ``predict_step``, e.g. to compare).

    Examples
    --------
    >>> import numpy as np
    >>> step = lambda X, U: X + 0.1 * U                         # an integrator
    >>> reward = lambda X, U, Xn: -(Xn[:, 0] ** 2) - 0.01 * U[:, 0] ** 2
    >>> mpc = MPPI(step, reward, [(-1.0, 1.0)], horizon=10, random_state=0)
    >>> x = np.array([[1.0]])
    >>> for _ in range(30):
    ...     x = step(x, mpc(x))
    >>> bool(abs(x[0, 0]) < 0.05)
    True
    """

    def __init__(self, transition, reward, action_bounds, horizon: int = 30,
                 n_samples: int = 256, noise_std: float = 0.3, temperature: float = 0.1,
                 gamma: float = 1.0, terminal=None, random_state=None,
                 compiled: bool = True):
        if not callable(transition) or not callable(reward):
            raise TypeError("MPPI needs callables transition(X, U) and reward(X, U, X_next)")
        if terminal is not None and not callable(terminal):
            raise TypeError("terminal must be a callable terminal(X_next) -> bool, or None")
        self.transition = transition
        self.reward = reward
        self.terminal = terminal
        self.low, self.high = _bounds(action_bounds)
        self.horizon = int(_positive("horizon", horizon, integer=True))
        self.n_samples = int(_positive("n_samples", n_samples, integer=True))
        self.noise_std = float(_positive("noise_std", noise_std))
        self.temperature = float(_positive("temperature", temperature))
        if not 0 < gamma <= 1:
            raise ValueError(f"gamma must be in (0, 1], got {gamma!r}")
        self.gamma = float(gamma)
        self.rng = check_random_state(random_state)
        self.compiled = compiled_transition(transition, compiled)
        self.reset()

    @property
    def n_inputs(self) -> int:
        return self.low.size

    def reset(self) -> None:
        """Forget the plan (the next call starts from the middle of the action box)."""
        self.plan = np.tile((self.low + self.high) / 2.0, (self.horizon, 1))

    def returns(self, x, sequences) -> np.ndarray:
        """Discounted returns of ``sequences`` ``(N, horizon, m)`` from state ``x``; a
        candidate whose rollout leaves the finite numbers scores ``-inf``.

        The model is called once per step of the horizon (all candidates at once); the
        reward and the termination once for the whole rollout.
        """
        n, h = len(sequences), self.horizon
        U = np.ascontiguousarray(np.swapaxes(sequences, 0, 1))          # (h, N, m)
        with np.errstate(all="ignore"):
            X = (compiled_rollout(self.compiled, x, U) if self.compiled is not None
                 else self._rollout(x, U))
            rows = X[:-1].reshape(h * n, -1), U.reshape(h * n, -1), X[1:].reshape(h * n, -1)
            r = np.asarray(self.reward(*rows), dtype=float).reshape(h, n)
            ends = (np.asarray(self.terminal(rows[2]), dtype=bool).reshape(h, n)
                    if self.terminal is not None else None)
        total = np.zeros(n)
        alive = np.ones(n, dtype=bool)
        for k in range(h):
            total += np.where(alive, self.gamma ** k * r[k], 0.0)
            if ends is not None:
                alive &= ~ends[k]
        total[~np.isfinite(total)] = -np.inf
        return total

    def _rollout(self, x, U) -> np.ndarray:
        """States along ``U`` ``(h, N, m)`` through ``transition``: ``(h + 1, N, n)``."""
        h, n = U.shape[:2]
        X = np.empty((h + 1, n, np.size(x)))
        X[0] = np.asarray(x, dtype=float).reshape(1, -1)
        for k in range(h):
            X[k + 1] = np.asarray(self.transition(X[k], U[k]), dtype=float).reshape(n, -1)
        return X

    def _candidates(self) -> np.ndarray:
        scale = self.noise_std * (self.high - self.low)
        noise = self.rng.standard_normal((self.n_samples, self.horizon, self.n_inputs))
        noise[0] = 0.0                          # the current plan is always a candidate
        return np.clip(self.plan[None] + noise * scale, self.low, self.high)

    def _weights(self, R: np.ndarray) -> np.ndarray:
        """Softmax weights of the returns; by rank when their spread overflows (a model
        that blows up along some candidates gives finite but astronomical returns)."""
        finite = np.isfinite(R)
        if not finite.any():
            return np.full(R.shape, 1.0 / R.size)
        with np.errstate(over="ignore", invalid="ignore"):
            spread = float(np.std(R[finite]))
        if not np.isfinite(spread):
            rank = np.empty(R.size)
            rank[np.argsort(-np.where(finite, R, -np.inf), kind="stable")] = np.arange(R.size)
            w = np.where(finite, np.exp(-rank / (self.temperature * R.size)), 0.0)
        elif spread < SPREAD_FLOOR:
            w = finite.astype(float)
        else:
            gap = np.where(finite, R - R[finite].max(), -np.inf)
            w = np.exp(gap / (self.temperature * spread))
        return w / w.sum()

    def __call__(self, state) -> np.ndarray:
        """The action for ``state`` (shape ``(n,)`` or ``(1, n)``), shape ``(1, m)``."""
        x = np.asarray(state, dtype=float).reshape(-1)
        V = self._candidates()
        w = self._weights(self.returns(x, V))
        self.plan = np.clip(np.tensordot(w, V, axes=1), self.low, self.high)
        action = self.plan[0].copy()
        self.plan = np.vstack([self.plan[1:], self.plan[-1:]])   # warm start, shifted
        return action.reshape(1, -1)


class DiscreteMPPI(MPPI):
    """:class:`MPPI` over a finite action set: a plan of action indices, updated by vote.

    Parameters
    ----------
    transition, reward : callable
        As for :class:`MPPI`.
    actions : array-like of shape (A,) or (A, m)
        The finite action set (e.g. ``[[0.0], [1.0]]`` for ``CartPole-v1``).
    horizon, n_samples, temperature, gamma, terminal, random_state, compiled
        As for :class:`MPPI`.
    switch_prob : float, default=0.2
        Probability that a candidate replaces the plan's action at a step by one drawn
        uniformly from the set.

    Examples
    --------
    >>> step = lambda X, U: X + 0.1 * (2.0 * U - 1.0)           # left or right
    >>> reward = lambda X, U, Xn: -np.abs(Xn[:, 0])
    >>> mpc = DiscreteMPPI(step, reward, [0.0, 1.0], horizon=10, random_state=0)
    >>> x = np.array([[1.0]])
    >>> for _ in range(30):
    ...     x = step(x, mpc(x))
    >>> bool(abs(x[0, 0]) <= 0.1 + 1e-9)
    True
    """

    def __init__(self, transition, reward, actions, horizon: int = 30, n_samples: int = 256,
                 temperature: float = 0.1, gamma: float = 1.0, terminal=None,
                 switch_prob: float = 0.2, random_state=None, compiled: bool = True):
        values = np.asarray(actions, dtype=float)
        values = values.reshape(-1, 1) if values.ndim <= 1 else values
        if values.ndim != 2 or len(values) < 1 or not np.all(np.isfinite(values)):
            raise ValueError(f"actions must be a non-empty finite set of shape (A, m), got "
                             f"{actions!r}")
        if not 0 < switch_prob <= 1:
            raise ValueError(f"switch_prob must be in (0, 1], got {switch_prob!r}")
        self.values = values
        self.switch_prob = float(switch_prob)
        box = np.stack([values.min(axis=0), values.max(axis=0) + 1.0], axis=1)
        super().__init__(transition, reward, box, horizon, n_samples, 1.0, temperature,
                         gamma, terminal, random_state, compiled)

    def reset(self) -> None:
        """Forget the plan (the next call starts from the first action of the set)."""
        self.index_plan = np.zeros(self.horizon, dtype=np.int64)

    def __call__(self, state) -> np.ndarray:
        """The action for ``state`` (a row of the set), shape ``(1, m)``."""
        x = np.asarray(state, dtype=float).reshape(-1)
        a = len(self.values)
        idx = np.tile(self.index_plan, (self.n_samples, 1))
        switch = self.rng.random(idx.shape) < self.switch_prob
        switch[0] = False                        # the current plan is always a candidate
        idx[switch] = self.rng.integers(a, size=int(switch.sum()))
        w = self._weights(self.returns(x, self.values[idx]))
        votes = np.zeros((self.horizon, a))
        for choice in range(a):
            votes[:, choice] = w @ (idx == choice)
        plan = np.argmax(votes, axis=1)
        action = self.values[plan[0]].copy()
        self.index_plan = np.concatenate([plan[1:], plan[-1:]])
        return action.reshape(1, -1)
