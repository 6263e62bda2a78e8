"""The settings and the result of one MGGP run."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from symid.sr.core._budget import Deadline
from symid.sr.core._result import RunResult
from symid.sr.core._space import SearchSpace, SpaceConfig
from symid.sr.core._stopping import MGGP_PATIENCE


@dataclass(frozen=True)
class MGGPConfig(SpaceConfig):
    """Settings of one MGGP run (never mutated by running).

    Parameters mirror :class:`symid.sr.MGGPRegressor`; ``space`` is the
    :class:`~symid.sr.core._space.SearchSpace` (function set, constants, depth, prior
    columns, domain).  The fields below ``p_high_level`` are
    internal (*ours*): ``p_subtree``, the share of subtree (vs point) mutations;
    ``p_constant``, the chance that a new terminal is a constant; ``p_leaf``, the
    chance that a grown node below the root is a terminal; ``p_internal``, the
    chance that crossover cuts at a function node (Koza's 90/10 rule);
    ``exact_generations``, the generations run after an exact fit, in which only
    simpler exact models can win; ``stall_generations``, the generations without a
    5 % better RMSE after which the population restarts from random genes (the
    best model so far is kept apart).
    """

    DEFAULT_DEPTH: ClassVar[int] = 4

    space: SearchSpace
    max_genes: int = 4
    population_size: int = 500
    n_generations: int = 100
    tournament_size: int = 3
    p_pareto: float = 0.0
    elite_fraction: float = 0.02
    p_crossover: float = 0.84
    p_high_level: float = 0.2
    p_subtree: float = 0.6
    p_constant: float = 0.1
    p_leaf: float = 0.3
    p_internal: float = 0.9
    exact_generations: int = 10
    stall_generations: int = 25
    #: generations without a gain of the front that end the run (None: run them all)
    patience: int | None = MGGP_PATIENCE
    time_limit: float | None = None
    #: the end of the run's share of the fit's budget (else ``time_limit`` from its start)
    deadline: Deadline | None = None
    #: tune the constants inside the genes of the run's elites when it ends
    tune_constants: bool = False


@dataclass(frozen=True)
class MGGPResult(RunResult):
    """What one MGGP run found (:class:`~symid.sr.core._result.RunResult`), and the column
    cache's hits and misses.

    ``n_evaluations`` counts node-sample evaluations: function nodes computed
    (a single-terminal gene counts one copied node) times the number of samples.
    """

    stopped_by: str = "generations"
    n_cache_hits: int = 0
    n_cache_misses: int = 0
