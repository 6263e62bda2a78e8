"""The settings, the final models and the result of one BOSNGP run."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from symid.expr import Expr
from symid.sr.core import _nsga as _nsga
from symid.sr.core._budget import Deadline
from symid.sr.core._space import SearchSpace, SpaceConfig


@dataclass(frozen=True)
class BOConfig(SpaceConfig):
    """Settings of one bi-objective SNGP run (see :class:`symid.sr.BOSNGPRegressor`); ``space``
    is the :class:`~symid.sr.core._space.SearchSpace`."""

    DEFAULT_DEPTH: ClassVar[int] = 7

    space: SearchSpace
    n_features: int = 10
    population_size: int = 400
    n_models: int = 50
    ancestor_limit: int = 5
    n_iterations: int = 50
    n_generations: int = 50
    n_mixing_generations: int = 50
    p_feature: float = 0.25
    p_cone: float = 0.8
    p_terminal: float = 0.5
    time_limit: float | None = None
    n_jobs: int = 1
    #: the end of the fit's budget (else ``time_limit`` from the run's start)
    deadline: Deadline | None = None


@dataclass(frozen=True)
class RawCandidate:
    """A final model of a run, in engine terms."""

    features: tuple[Expr, ...]
    coefficients: np.ndarray
    intercept: float
    c_t: float
    c_c: float
    phase: int
    ancestor: int


@dataclass(frozen=True)
class BOResult:
    """Every final model of a run and how the run went."""

    candidates: tuple[RawCandidate, ...]
    n_evaluations: int
    n_model_evaluations: int
    seconds: float
    phase_seconds: tuple[float, float]
    stopped_by: str = field(default="generations")
    history: tuple[float, ...] = ()
    n_search_rows: int = 0
    n_clock_checks: int = 0
