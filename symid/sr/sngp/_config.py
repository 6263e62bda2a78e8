"""The settings and the result of one SNGP run."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from symid.expr import Expr
from symid.sr.core._budget import Deadline
from symid.sr.core._result import RunResult
from symid.sr.core._space import SearchSpace, SpaceConfig
from symid.sr.core._stopping import PATIENCE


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
    #: epochs without a gain of the front that end the run (None: run every epoch)
    patience: int | None = PATIENCE
    time_limit: float | None = None
    #: the end of the run's share of the fit's budget (else ``time_limit`` from its start)
    deadline: Deadline | None = None
    #: most nodes of the final population returned as further candidate features
    n_library: int = 0
    #: tune the constants inside the features of the run's elites when it ends
    tune_constants: bool = False


@dataclass(frozen=True)
class SNGPResult(RunResult):
    """What one SNGP run found (:class:`~symid.sr.core._result.RunResult`), and ``library``:
    further candidate features from the final population (:mod:`symid.sr.sngp._library`)."""

    stopped_by: str = "epochs"
    library: tuple[Expr, ...] = ()
