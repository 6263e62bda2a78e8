"""The reward a planner maximises: the env's own when known, a user's expression, or learned.

In order of preference:

1. an expression the user gives (``reward="-(theta**2) - 0.1*theta_dot**2"``), over the
   state names, the input names and ``<state>_next`` for the next state -- parsed by
   :func:`symid.expr.parse` (never evaluated as Python);
2. the registered task's reward (:data:`~symid.control.ENV_TASKS`);
3. an SR model ``r_k = g(x_k, u_k)`` of the logged rewards (:func:`fit_reward`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pandas as pd
from sklearn.base import clone

from symid.dynamics import Dataset, Predictor
from symid.expr import compile_trees, parse


@dataclass(frozen=True)
class RewardFunction:
    """``reward(X, U, X_next) -> r`` with where it came from.

    Attributes
    ----------
    fn : callable
    source : str
        ``"registered"``, ``"expression"`` or ``"learned"``.
    equation : str
        The expression, the learned model's equation, or the task's name.
    model : Predictor or None
        The learned model (``source == "learned"``).
    """

    fn: Callable
    source: str
    equation: str
    model: Predictor | None = None

    def __call__(self, X, U, X_next) -> np.ndarray:
        return self.fn(X, U, X_next)


def reward_rows(data: Dataset) -> np.ndarray:
    """``(x_k, u_k)`` of every transition of ``data``, in sequence order."""
    names = list(data.states) + list(data.inputs)
    return np.concatenate([Z[:-1] for Z in data.arrays(names)])


def fit_reward(data: Dataset, rewards: np.ndarray, regressor) -> Predictor:
    """An SR model ``r = g(x, u)`` of the logged rewards over the states and inputs."""
    names = list(data.states) + list(data.inputs)
    est = clone(regressor).fit(pd.DataFrame(reward_rows(data), columns=names), rewards)
    return Predictor.from_estimator(est, names)


def learned_reward(model: Predictor) -> RewardFunction:
    def reward(X, U, X_next):
        return model.predict(np.concatenate([X, U], axis=1))
    return RewardFunction(reward, "learned", model.equation("reward", 4), model)


def reward_expression(text: str, states, inputs) -> RewardFunction:
    """A reward written as an expression over ``states``, ``inputs`` and ``<state>_next``.

    Raises
    ------
    ValueError
        When the text is not an expression over those names (the message quotes it and
        names the offending part).

    Examples
    --------
    >>> r = reward_expression("-(theta_next**2) - 0.1*u**2", ["theta"], ["u"])
    >>> r(np.array([[0.0]]), np.array([[1.0]]), np.array([[2.0]])).tolist()
    [-4.1]
    """
    names = list(states) + list(inputs) + [f"{s}_next" for s in states]
    tree = parse(text, names, what="reward expression")
    program = compile_trees([tree], names)

    def reward(X, U, X_next):
        Z = np.concatenate([X, U, X_next], axis=1)
        return program.evaluate(Z)[0]

    return RewardFunction(reward, "expression", text.strip())
