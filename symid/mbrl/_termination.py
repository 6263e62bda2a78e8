"""Termination of an episode learned from the logged terminations, or given as state bounds.

A planner must know which states end an episode (the pole fell, the goal was reached).
When symid does not know the env's rule (:data:`~symid.control.ENV_TASKS`), it is learned:
a shallow decision tree (scikit-learn's :class:`~sklearn.tree.DecisionTreeClassifier`)
on the next states of the logged transitions, labelled by whether the env terminated
there.  Its thresholds are state bounds a reader can check (:meth:`TerminationModel.rules`).
A user who knows the bounds gives them instead (:class:`StateBounds`).
"""

from __future__ import annotations

import numpy as np
from sklearn.tree import DecisionTreeClassifier, export_text

MAX_DEPTH = 3
"""Depth of the termination tree: up to 8 boxes of the state space, enough for a box of
bounds on two states (a cart's position and a pole's angle) on either side."""


class TerminationModel:
    """``terminal(X_next) -> bool``: a decision tree fitted to the logged terminations.

    Parameters
    ----------
    states : sequence of str
        Names of the state columns.
    X_next : ndarray of shape (K, n)
        Next states of the logged transitions.
    terminated : ndarray of bool, shape (K,)
    random_state : int, default=0
    """

    def __init__(self, states, X_next, terminated, random_state: int = 0):
        X_next = np.asarray(X_next, dtype=float)
        y = np.asarray(terminated, dtype=bool)
        if X_next.ndim != 2 or len(X_next) != len(y):
            raise ValueError(f"X_next {X_next.shape} and terminated {y.shape} do not match")
        self.states = list(states)
        self.n_terminated = int(y.sum())
        finite = np.all(np.isfinite(X_next), axis=1)
        self.tree = DecisionTreeClassifier(max_depth=MAX_DEPTH, class_weight="balanced",
                                           random_state=random_state)
        self.tree.fit(X_next[finite], y[finite])

    def __call__(self, X_next) -> np.ndarray:
        X_next = np.asarray(X_next, dtype=float)
        finite = np.all(np.isfinite(X_next), axis=1)
        out = np.ones(len(X_next), dtype=bool)      # a non-finite state ends the rollout
        if finite.any():
            out[finite] = self.tree.predict(X_next[finite]).astype(bool)
        return out

    def rules(self) -> str:
        """The tree's boxes as text (``theta > 0.21 -> terminal``)."""
        return export_text(self.tree, feature_names=self.states, class_names=None
                           ).replace("class: True", "terminal").replace("class: False",
                                                                         "continues")


class StateBounds:
    """``terminal(X_next) -> bool``: a state leaves its ``(low, high)`` bounds.

    Parameters
    ----------
    states : sequence of str
    bounds : dict of str to (float, float)
        Bounds of some of the states (``None`` for an open side).

    Examples
    --------
    >>> ends = StateBounds(["x", "theta"], {"theta": (-0.2, 0.2)})
    >>> ends(np.array([[5.0, 0.1], [0.0, 0.3]])).tolist()
    [False, True]
    """

    def __init__(self, states, bounds: dict):
        self.states = list(states)
        unknown = sorted(set(bounds) - set(self.states))
        if unknown:
            raise ValueError(f"termination bounds name unknown state(s) {unknown}; the "
                             f"states are {self.states}")
        self.bounds = {}
        for name, (lo, hi) in bounds.items():
            lo = -np.inf if lo is None else float(lo)
            hi = np.inf if hi is None else float(hi)
            if not lo < hi:
                raise ValueError(f"termination bounds of {name!r}: low {lo} must be below "
                                 f"high {hi}")
            self.bounds[name] = (lo, hi)

    def __call__(self, X_next) -> np.ndarray:
        X_next = np.asarray(X_next, dtype=float)
        out = ~np.all(np.isfinite(X_next), axis=1)
        with np.errstate(invalid="ignore"):
            for name, (lo, hi) in self.bounds.items():
                j = self.states.index(name)
                out |= (X_next[:, j] < lo) | (X_next[:, j] > hi)
        return out

    def rules(self) -> str:
        return "; ".join(f"{name} outside [{lo:g}, {hi:g}] -> terminal"
                         for name, (lo, hi) in self.bounds.items())
