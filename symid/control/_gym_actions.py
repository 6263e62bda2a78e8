"""A gymnasium action space as the models and planners see it: a box or a finite set.

A Box action space is a box of continuous inputs; a Discrete one (``CartPole-v1``,
``Acrobot-v1``) is one model input holding the action's integer, and the planners search
its finite set of values.  :func:`env_actions` builds the description, which also maps a
planner's action back to what ``env.step`` takes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class EnvActions:
    """The actions of an environment for the models and the planners.

    Attributes
    ----------
    bounds : ndarray of shape (m, 2)
        ``(low, high)`` of every input (for a Discrete space, of its integers).
    values : ndarray of shape (A, m) or None
        The finite action set of a Discrete space; ``None`` for a Box.
    shape : tuple of int
        Shape of one action as the env takes it (``()`` for Discrete).

    Examples
    --------
    >>> from gymnasium import spaces
    >>> actions = env_actions(spaces.Discrete(3))
    >>> actions.values.ravel().tolist(), actions.to_env(np.array([1.8]))
    ([0.0, 1.0, 2.0], 2)
    """

    bounds: np.ndarray
    values: np.ndarray | None
    shape: tuple

    @property
    def discrete(self) -> bool:
        return self.values is not None

    @property
    def n_inputs(self) -> int:
        return int(self.bounds.shape[0])

    def to_env(self, u):
        """One action for ``env.step``: the nearest integer of a Discrete space, else
        ``u`` clipped to the box and reshaped."""
        u = np.asarray(u, dtype=float).reshape(-1)
        if self.discrete:
            return int(np.clip(np.rint(u[0]), self.bounds[0, 0], self.bounds[0, 1]))
        return np.clip(u, self.bounds[:, 0], self.bounds[:, 1]).reshape(self.shape)

    def grid(self, n_per_input: int) -> np.ndarray:
        """The finite set of a Discrete space, else ``n_per_input`` evenly spaced values
        per input over the box, all combinations: shape ``(A, m)``."""
        if self.values is not None:   # discrete
            return self.values
        if n_per_input < 1:
            raise ValueError(f"n_actions must be >= 1, got {n_per_input}")
        axes = [np.linspace(lo, hi, n_per_input) if n_per_input > 1 else
                np.array([0.5 * (lo + hi)]) for lo, hi in self.bounds]
        mesh = np.meshgrid(*axes, indexing="ij")
        return np.stack([a.ravel() for a in mesh], axis=1)


def env_actions(space, observed=None) -> EnvActions:
    """The :class:`EnvActions` of a Box or Discrete gymnasium space.

    Parameters
    ----------
    space : gymnasium.spaces.Box or gymnasium.spaces.Discrete
    observed : ndarray of shape (K, m), optional
        Logged actions; a Box side that is not finite is taken from their range.

    Raises
    ------
    ValueError
        For another kind of space, or an unbounded Box side without logged actions.
    """
    from gymnasium import spaces

    if isinstance(space, spaces.Discrete):
        start, n = int(space.start), int(space.n)
        values = (start + np.arange(n, dtype=float)).reshape(-1, 1)
        return EnvActions(np.array([[start, start + n - 1]], dtype=float), values, ())
    if not isinstance(space, spaces.Box):
        raise ValueError(f"the action space is {space!r}; symid control takes Box or "
                         "Discrete action spaces")
    m = int(np.prod(space.shape))
    low = space.low.reshape(m).astype(float)
    high = space.high.reshape(m).astype(float)
    for j in range(m):
        if np.isfinite(low[j]) and np.isfinite(high[j]):
            continue
        if observed is None or len(observed) == 0:
            raise ValueError(f"action {j} of {space!r} is unbounded and no actions were "
                             "logged to take its range from")
        column = np.asarray(observed, dtype=float).reshape(len(observed), m)[:, j]
        low[j] = low[j] if np.isfinite(low[j]) else float(column.min())
        high[j] = high[j] if np.isfinite(high[j]) else float(column.max())
    return EnvActions(np.stack([low, high], axis=1), None, tuple(space.shape))
