"""Control on the state of a NARX model: the lagged outputs and inputs as grid coordinates.

A system whose state is not measured -- the hopper, of which only the body height ``h``
is -- is modelled by a NARX model, and value iteration acts on the NARX state: the
lagged outputs and inputs (:class:`NARXLags`).  Its grid coordinates are the output,
its successive differences and the past inputs -- the regressor vector under an
invertible linear map, chosen because successive outputs of a sampled system differ
little: a grid over the raw lags would spend nearly all of its points on pairs that
never occur.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from symid.control._tasks import Task
from symid.dynamics import lag_names


@dataclass(frozen=True)
class NARXLags:
    """The state of a single-output, single-input NARX model, in grid coordinates.

    The NARX regressor ``(y_k .. y_{k-ny+1}, u_k .. u_{k-nu+1})`` minus the current
    input is the state; it is held as ``z = (y_k, y_k - y_{k-1}, ..,
    y_{k-ny+2} - y_{k-ny+1}, u_{k-1}, .., u_{k-nu+1})`` (``ny + nu - 1`` values), an
    invertible linear map of the lags.

    Parameters
    ----------
    ny, nu : int
        Output and input lags of the model (``ny >= 1``, ``nu >= 1``).
    output, input : str
        Names of the output and the input.

    Examples
    --------
    >>> lags = NARXLags(ny=2, nu=2)
    >>> lags.names, lags.regressor_names
    (('h', 'dh', 'u_1'), ('h', 'h_1', 'u', 'u_1'))
    >>> z = lags.from_history([0.31, 0.33], [100.0])
    >>> lags.regressor(z, [[-300.0]]).round(3).tolist()
    [[0.33, 0.31, -300.0, 100.0]]
    >>> lags.shift(z, [[-300.0]], 0.34).round(3).tolist()
    [[0.34, 0.01, -300.0]]
    """

    ny: int = 2
    nu: int = 2
    output: str = "h"
    input: str = "u"

    def __post_init__(self):
        for name, value in (("ny", self.ny), ("nu", self.nu)):
            if not (isinstance(value, int | np.integer) and value >= 1):
                raise ValueError(f"NARX state: {name} must be an integer >= 1 (an input lag "
                                 f"is what lets the action act), got {value!r}")

    @property
    def names(self) -> tuple[str, ...]:
        """Names of the state coordinates, e.g. ``("h", "dh", "u_1")``."""
        y = [self.output] + [f"d{self.output}" + (f"_{i}" if i else "")
                             for i in range(self.ny - 1)]
        return tuple(y + [f"{self.input}_{i}" for i in range(1, self.nu)])

    @property
    def regressor_names(self) -> tuple[str, ...]:
        """The NARX model's regressor columns (variable-major, as :func:`lag_names`)."""
        return tuple(lag_names([self.output], self.ny) + lag_names([self.input], self.nu))

    def check_model(self, model) -> None:
        """Refuse a model whose lags, output or input differ from these."""
        model._check_fitted()
        got = (getattr(model, "ny", None), getattr(model, "nu", None))
        if got != (self.ny, self.nu):
            raise ValueError(f"the task's NARX state needs a model with ny={self.ny}, "
                             f"nu={self.nu}; the model has ny={got[0]}, nu={got[1]}")
        if tuple(model.regressor_names_) != self.regressor_names:
            raise ValueError(f"the task's NARX state needs regressor columns "
                             f"{list(self.regressor_names)}; the model has "
                             f"{list(model.regressor_names_)}")

    def initial(self, y0: float, u0: float = 0.0) -> np.ndarray:
        """The state after a rest at output ``y0`` under input ``u0``."""
        return np.array([y0] + [0.0] * (self.ny - 1) + [u0] * (self.nu - 1))

    def from_history(self, y, u) -> np.ndarray:
        """The state at sample ``k`` from the outputs ``y_0 .. y_k`` and the inputs
        ``u_0 .. u_{k-1}`` (oldest first; at least ``ny`` and ``nu - 1`` of them)."""
        y = np.asarray(y, dtype=float).reshape(-1)
        u = np.asarray(u, dtype=float).reshape(-1)
        if len(y) < self.ny or len(u) < self.nu - 1:
            raise ValueError(f"a NARX state with ny={self.ny}, nu={self.nu} needs at least "
                             f"{self.ny} outputs and {self.nu - 1} past inputs, got "
                             f"{len(y)} and {len(u)}")
        recent = y[::-1][:self.ny]
        past = u[::-1][:self.nu - 1]
        return np.concatenate([recent[:1], recent[:-1] - recent[1:], past])

    def regressor(self, Z, U) -> np.ndarray:
        """Regressor rows ``(y_k .. y_{k-ny+1}, u_k .. u_{k-nu+1})`` of states ``Z`` and
        inputs ``U`` (shapes ``(M, ny + nu - 1)`` and ``(M, 1)``)."""
        Z, U = self._split(Z, U)
        ny = self.ny
        lags = Z[:, :1] - np.concatenate([np.zeros((len(Z), 1)),
                                          np.cumsum(Z[:, 1:ny], axis=1)], axis=1)
        return np.concatenate([lags, U, Z[:, ny:]], axis=1)

    def shift(self, Z, U, y_next) -> np.ndarray:
        """The next states: the new output ``y_next`` (shape ``(M,)``) and input ``U``
        enter, the oldest lags leave."""
        Z, U = self._split(Z, U)
        y_next = np.asarray(y_next, dtype=float).reshape(-1, 1)
        ny = self.ny
        diffs = np.concatenate([y_next - Z[:, :1], Z[:, 1:ny]], axis=1)[:, :ny - 1]
        inputs = np.concatenate([U, Z[:, ny:]], axis=1)[:, :self.nu - 1]
        return np.concatenate([y_next, diffs, inputs], axis=1)

    def _split(self, Z, U):
        Z = np.array(Z, dtype=float, ndmin=2)
        U = np.array(U, dtype=float, ndmin=2).reshape(-1, 1)
        width = self.ny + self.nu - 1
        if Z.shape[1] != width or len(U) != len(Z):
            raise ValueError(f"NARX states need {width} columns {list(self.names)} and one "
                             f"input per row; got {Z.shape} and {U.shape}")
        return Z, U


def narx_transition(model, lags: NARXLags):
    """``transition(Z, U) -> Z_next`` of a fitted NARX model on the state ``lags``.

    Builds the regressor rows, predicts the next output with ``model.predict_step``
    (one batch call) and shifts the lags.
    """
    lags.check_model(model)

    def transition(Z, U):
        y_next = model.predict_step(lags.regressor(Z, U))[:, 0]
        return lags.shift(Z, U, y_next)

    return transition




@dataclass(frozen=True)
class NARXTask(Task):
    """A :class:`Task` on a NARX state, with the true system's initial state.

    Attributes
    ----------
    lags : NARXLags
    system_start : ndarray
        The simulator's state at the start of an episode (``start`` is its NARX state).
    """

    lags: NARXLags | None = None
    system_start: np.ndarray | None = None
