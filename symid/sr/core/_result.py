"""What one run of any engine returns: the refitted model and how the run went."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from symid.expr import Expr


@dataclass(frozen=True)
class RunResult:
    """What one run of an engine found (the engines' results add their own fields).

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
        Best training RMSE (as the search measured it) after each epoch or generation.
    n_generations, n_evaluations : int
        Generations run and node-sample evaluations performed.
    seconds : float
        Wall-clock time of the run.
    stopped_by : str
        ``"epochs"`` (SNGP) or ``"generations"`` (MGGP), ``"exact_fit"``, ``"stalled"``
        (:mod:`symid.sr.core._stopping`), ``"time_limit"``,
        ``"interrupted"``, ``"auto_refit"``, ``"constant_target"``.
    n_search_rows : int
        Rows the search worked on (fewer than the training rows above
        ``max_search_samples``).
    n_clock_checks : int
        Times the run read the clock (0 without a time limit).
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
    stopped_by: str = "epochs"
    n_search_rows: int = 0
    n_clock_checks: int = 0
    tuning: dict | None = None
