"""The settings and the result of one SNGP run."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from symid.expr import Expr
from symid.sr.core._budget import Deadline
from symid.sr.core._space import SearchSpace, SpaceConfig


@dataclass(frozen=True)
class SNGPConfig(SpaceConfig):
    """Settings of one SNGP run (never mutated by running).

    Parameters mirror :class:`symid.SNGPRegressor`; ``space`` is the
    :class:`~symid.sr.core._space.SearchSpace` (function set, constants, depth, prior
    columns, domain).
    """

    DEFAULT_DEPTH: ClassVar[int] = 7

    space: SearchSpace
    n_features: int = 10
    population_size: int = 400
    n_epochs: int = 30
    epoch_length: int = 1000
    p_feature: float = 0.25
    p_cone: float = 0.8
    p_terminal: float = 0.5
    stall_epochs: int = 3
    time_limit: float | None = None
    #: the end of the run's share of the fit's budget (else ``time_limit`` from its start)
    deadline: Deadline | None = None
    #: most nodes of the final population returned as further candidate features
    n_library: int = 0
    #: tune the constants inside the features of the run's elites when it ends
    tune_constants: bool = False


@dataclass(frozen=True)
class SNGPResult:
    """What one run found.

    Attributes
    ----------
    features : tuple of Expr
        The kept feature trees.
    coefficients : ndarray of shape (n_kept,)
    intercept : float
    rmse : float
        Training RMSE of the refitted model.
    complexity : int
        Total size of the feature trees.
    history : tuple of float
        Best training RMSE (as the search measured it) after each epoch.
    n_generations, n_evaluations : int
        Generations run and node-sample evaluations performed.
    seconds : float
        Wall-clock time of the run.
    stopped_by : str
        ``"epochs"``, ``"exact_fit"``, ``"time_limit"`` or ``"interrupted"``.
    n_search_rows : int
        Rows the search worked on (fewer than the training rows above
        ``max_search_samples``).
    n_clock_checks : int
        Times the run read the clock within its epochs (0 without a time limit).
    tuning : dict or None
        What tuning the elites' constants did (:func:`symid.sr.core._tuned_elites.tune_elites`),
        or None when the run did not tune.
    """

    features: tuple[Expr, ...]
    coefficients: np.ndarray
    intercept: float
    rmse: float
    complexity: int
    history: tuple[float, ...]
    n_generations: int
    n_evaluations: int
    seconds: float
    stopped_by: str = field(default="epochs")
    n_search_rows: int = 0
    n_clock_checks: int = 0
    #: further candidate features from the final population (:mod:`symid.sr.sngp._library`)
    library: tuple[Expr, ...] = ()
    tuning: dict | None = None
