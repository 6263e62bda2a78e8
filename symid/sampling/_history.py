"""The record of an iterative sample selection: one step per (iteration, state variable)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import pandas as pd

STOP_REASONS = ("n_i", "target", "buffer")
"""Why a selection stopped: ``n_i`` iterations done, the model-quality target met, or no
admissible buffer sample left."""


@dataclass(frozen=True)
class SelectionStep:
    """One state variable in one iteration of Algorithm "Model Learning with Sample
    Selection".

    Attributes
    ----------
    iteration : int
        1-based iteration ``i``.
    variable : str
        The modelled variable.
    n_train : int
        Training-set size the ``n_r`` models of this step were fitted on.
    test_rmse : float
        Test RMSE of the best of them, ``f*`` (``inf`` when it gave non-finite output).
    median_test_rmse : float
        Median test RMSE over the ``n_r`` models.
    chosen : tuple of int
        Buffer positions the method moved to the training set after fitting.
    refused : tuple of int
        Buffer positions the method refused in this step (outlier-aware methods).
    fit_seconds, select_seconds : float
        Wall time of fitting the ``n_r`` models and of the selection.
    equation : str or None
        ``f*`` as text when the regressor has an ``equation_``.
    """

    iteration: int
    variable: str
    n_train: int
    test_rmse: float
    median_test_rmse: float
    chosen: tuple[int, ...]
    refused: tuple[int, ...]
    fit_seconds: float
    select_seconds: float
    equation: str | None = None


@dataclass(frozen=True)
class SelectionHistory:
    """What :class:`~symid.sampling.IterativeSelection` did (a frozen result).

    Attributes
    ----------
    steps : tuple of SelectionStep
        In order: iteration by iteration, the variables in the order of ``buffer_Y``.
    variables : tuple of str
        Modelled variables.
    initial : tuple of int
        Buffer positions of the first ``n0`` usable samples.
    nan_rows : tuple of int
        Buffer positions skipped because they hold NaN or infinity (never selected).
    n_buffer : int
        Rows of the buffer, skipped ones included.
    stopped_by : str
        One of :data:`STOP_REASONS`.
    seconds : float
        Wall time of the whole selection.
    """

    steps: tuple[SelectionStep, ...]
    variables: tuple[str, ...]
    initial: tuple[int, ...]
    nan_rows: tuple[int, ...]
    n_buffer: int
    stopped_by: str
    seconds: float

    @property
    def n_nan(self) -> int:
        """Number of buffer rows skipped for NaN or infinity."""
        return len(self.nan_rows)

    @property
    def n_iterations(self) -> int:
        return max((s.iteration for s in self.steps), default=0)

    @property
    def training_indices(self) -> tuple[int, ...]:
        """Buffer positions in the training set at the end, in the order they were added."""
        out = list(self.initial)
        for step in self.steps:
            out += step.chosen
        return tuple(out)

    def final_rmse(self) -> dict[str, float]:
        """Test RMSE of each variable's best model in the last iteration."""
        return {s.variable: s.test_rmse for s in self.steps if s.iteration == self.n_iterations}

    def to_frame(self) -> pd.DataFrame:
        """One row per step; columns are the fields of :class:`SelectionStep`."""
        columns = list(SelectionStep.__dataclass_fields__)
        return pd.DataFrame([asdict(s) for s in self.steps], columns=columns)

    def to_dict(self) -> dict:
        """A JSON-safe dict (non-finite numbers become ``None``; tuples become lists)."""
        return _json_safe(asdict(self))

    @classmethod
    def from_dict(cls, data: dict) -> SelectionHistory:
        """Inverse of :meth:`to_dict` (``None`` RMSEs come back as ``inf``)."""
        steps = tuple(SelectionStep(**{
            **s, "chosen": tuple(s["chosen"]), "refused": tuple(s["refused"]),
            "test_rmse": _number(s["test_rmse"]),
            "median_test_rmse": _number(s["median_test_rmse"])}) for s in data["steps"])
        return cls(steps, tuple(data["variables"]), tuple(data["initial"]),
                   tuple(data["nan_rows"]), int(data["n_buffer"]), data["stopped_by"],
                   float(data["seconds"]))


def _number(x) -> float:
    return math.inf if x is None else float(x)


def _json_safe(value):
    if isinstance(value, dict):
        return {str(k): _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if hasattr(value, "item"):          # numpy scalars
        return _json_safe(value.item())
    return value
