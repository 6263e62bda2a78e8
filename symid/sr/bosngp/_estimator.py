"""``BOSNGPRegressor``: bi-objective SNGP with prior knowledge (BOSNGP-1p / BOSNGP-2p)."""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.utils.validation import check_is_fitted

from symid._utils._model_estimator import LinearModelEstimatorMixin
from symid._utils._params import Interval, check_params
from symid._utils._random import check_random_state, spawn
from symid._utils._threads import single_blas
from symid.expr import (
    DEFAULT_FUNCTIONS,
    LinearModel,
    compile_trees,
    plan_printing,
    sanitize_names,
    training_box,
)
from symid.prior import ConstraintSamples, PriorKnowledge, data_bounds
from symid.sr.bosngp._config import BOConfig, BOResult, RawCandidate
from symid.sr.bosngp._search import run_bosngp
from symid.sr.core import _nsga as _nsga
from symid.sr.core._budget import Deadline
from symid.sr.core._checks import check_constants, check_functions
from symid.sr.core._domain_check import safe_candidates
from symid.sr.core._front import front_row
from symid.sr.core._interrupt import FitInterrupted
from symid.sr.core._memory import check_memory
from symid.sr.core._prior_features import (
    as_prior_features,
    check_prior_features,
    prior_columns,
    substitute,
)
from symid.sr.core._progress import epoch_progress
from symid.sr.core._restart_fit import plain as _plain
from symid.sr.core._space import search_space
from symid.sr.core._working_set import BO_SEARCH_SAMPLES, check_search_samples, working_rows

PAPER_GENERATIONS = {1: (100, 0), 2: (50, 50)}
"""``(G_I, G_II)`` of BOSNGP-1p and -2p (Kubalik, Derner & Babuska 2021, Sec. 5.4)."""


@dataclass(frozen=True)
class Candidate:
    """One final model of a bi-objective run.

    Attributes
    ----------
    model : LinearModel
    c_t : float
        Training RMSE.
    c_c : float
        Constraint violation on the training constraint samples.
    phase : int
        1 (mutation-based) or 2 (feature mixing).
    ancestor : int
        Index of the initial model it descends from.
    """

    model: LinearModel
    c_t: float
    c_c: float
    phase: int
    ancestor: int


def _check_prior(value):
    if value is None or isinstance(value, PriorKnowledge):
        return None
    return "must be None or a symid.prior.PriorKnowledge"


def choose_index(c_t, c_c) -> int:
    """Algorithm 2 with ``c_t`` as the error: best ``c_t`` among ``c_c <= median``."""
    c_t, c_c = np.asarray(c_t, dtype=float), np.asarray(c_c, dtype=float)
    median = np.median(c_c)
    for i in np.argsort(c_t, kind="stable"):
        if c_c[i] <= median:
            return int(i)
    return int(np.argmin(c_t))


class BOSNGPRegressor(LinearModelEstimatorMixin, RegressorMixin, BaseEstimator):
    """Bi-objective SNGP: models accurate on the data and consistent with prior knowledge.

    Minimises the training RMSE ``C_t`` and the constraint violation ``C_c`` of a
    :class:`symid.prior.PriorKnowledge` (Algorithm 1 of Kubalik, Derner & Babuska
    2021).  ``phases=1`` is BOSNGP-1p (mutation-based phase only), ``phases=2`` is
    BOSNGP-2p (plus the feature-mixing phase).  A run returns a set of models; the
    estimator keeps all of them (``candidates_``) and predicts with one
    (``model_``), chosen as in Algorithm 2 with the training RMSE in place of the
    validation RMSE_sim.  :class:`symid.dynamics.StateSpaceModel` chooses with
    Algorithm 2 proper when given validation data.

    Parameters
    ----------
    prior : PriorKnowledge or None, default=None
        Constraints over the columns of ``X`` (DataFrame names, else ``x0, x1, ...``).
        Constraint samples are drawn in the training data's bounds unless the prior
        gives a domain.  Without a prior every model has ``C_c = 0``.
    phases : {1, 2}, default=2
    functions, n_features, max_depth, population_size, constants
        As for :class:`symid.SNGPRegressor` (each model's SNGP population).
    n_models : int, default=50
        ``M``, models in the population.
    ancestor_limit : int, default=5
        ``A``, most models in the population that descend from one initial model.
    n_iterations : int, default=50
        ``I``, mutations tried to turn a parent into its child.
    n_generations, n_mixing_generations : int or None, default=None
        ``G_I`` and ``G_II``; ``None`` takes the paper's (100, 0) for one phase and
        (50, 50) for two.
    prior_features : sequence of PriorFeature or str, optional
        Expressions held in every model (as in ``SNGPRegressor``).
    n_jobs : int, default=1
        Threads growing the children of a generation.  The result does not depend on it.
    time_limit : float or None, default=None
        Wall-time budget in seconds of the whole ``fit``: phase I makes its initial
        models and grows children while its share ``G_I / (G_I + G_II / 4)`` lasts (a
        generation cut short merges the children grown), phase II runs while time is
        left.
    max_search_samples : int or None, default=5000
        Most training rows the run works on: a larger data set is searched on that
        many rows drawn at random (with ``random_state``), and each candidate's
        ``c_t`` is its RMSE on those rows (*ours*: a run holds ``2 * n_models`` SNGP
        populations, about ``8 * 2 * n_models * (population_size + 10)`` bytes per
        row, so 5000 rows keep the defaults near 1.6 GiB).  ``None``: all rows.
        Before it allocates, the fit checks that its estimated memory is available
        and raises ``MemoryError`` naming the numbers otherwise.
    random_state : int, Generator or None, default=None
    verbose : int, default=0
    domain_margin : float or None, default=0.1
        Every feature of every candidate is safe on the box spanned by the training
        inputs plus this fraction of each input's range on each side (an input of one
        sign keeps it; constraint points may lie outside): no pole, overflow or
        protected-operator switch there.  The search treats an unsafe feature as
        invalid, by interval arithmetic (:mod:`symid.expr._domain`).  ``None``: no
        check.

    Attributes
    ----------
    candidates_ : list of Candidate
        Every final model of both phases.
    pareto_front_ : list of Candidate
        The candidates not dominated in ``(c_t, c_c)``.
    model_ : LinearModel
        The model used by ``predict``.
    c_t_, c_c_ : float
        Objectives of ``model_``.
    constraint_samples_ : ConstraintSamples or None
        The training constraint samples.
    result_ : BOResult
        Run statistics (evaluations, times, why it stopped).

    References
    ----------
    .. [1] J. Kubalik, E. Derner, R. Babuska, "Multi-objective symbolic regression for
       physics-aware dynamic modeling", Expert Systems with Applications, 2021.

    Examples
    --------
    >>> import numpy as np
    >>> import pandas as pd
    >>> from symid.prior import Invariant, PriorKnowledge
    >>> rng = np.random.default_rng(0)
    >>> X = pd.DataFrame({"x": rng.uniform(-1, 1, 40), "v": rng.uniform(0.5, 1, 40)})
    >>> y = X.x + 0.1 * X.v
    >>> pk = PriorKnowledge([Invariant("x", pinned={"v": 0.0})])
    >>> est = BOSNGPRegressor(prior=pk, n_models=8, population_size=40, n_iterations=10,
    ...                       n_generations=5, n_mixing_generations=3, random_state=0)
    >>> bool(est.fit(X, y).c_c_ < 1e-6 and est.score(X, y) > 0.999)
    True
    """

    _parameter_constraints = {
        "prior": _check_prior,
        "phases": lambda v: None if v in (1, 2) and not isinstance(v, bool) else "must be 1 or 2",
        "functions": check_functions,
        "n_features": Interval(int, 1, None),
        "max_depth": Interval(int, 1, 64),
        "population_size": Interval(int, 1, None),
        "n_models": Interval(int, 2, None),
        "ancestor_limit": Interval(int, 1, None),
        "n_iterations": Interval(int, 1, None),
        "n_generations": Interval(int, 0, None, allow_none=True),
        "n_mixing_generations": Interval(int, 0, None, allow_none=True),
        "constants": check_constants,
        "prior_features": check_prior_features,
        "n_jobs": Interval(int, 1, None),
        "time_limit": Interval(float, 0, None, closed="neither", allow_none=True),
        "max_search_samples": check_search_samples,
        "domain_margin": Interval(float, 0, None, allow_none=True),
        "verbose": Interval(int, 0, None),
    }

    def __init__(self, prior=None, phases=2, functions=DEFAULT_FUNCTIONS, n_features=10,
                 max_depth=7, population_size=400, n_models=50, ancestor_limit=5,
                 n_iterations=50, n_generations=None, n_mixing_generations=None,
                 constants=(0.5, 1.0, 2.0), prior_features=None, n_jobs=1, time_limit=None,
                 random_state=None, verbose=0, max_search_samples=BO_SEARCH_SAMPLES,
                 domain_margin=0.1):
        self.prior = prior
        self.phases = phases
        self.functions = functions
        self.n_features = n_features
        self.max_depth = max_depth
        self.population_size = population_size
        self.n_models = n_models
        self.ancestor_limit = ancestor_limit
        self.n_iterations = n_iterations
        self.n_generations = n_generations
        self.n_mixing_generations = n_mixing_generations
        self.constants = constants
        self.prior_features = prior_features
        self.n_jobs = n_jobs
        self.time_limit = time_limit
        self.random_state = random_state
        self.verbose = verbose
        self.max_search_samples = max_search_samples
        self.domain_margin = domain_margin

    # ------------------------------------------------------------------ fit
    @single_blas
    def fit(self, X, y):
        """Evolve the set of models of ``y`` from ``X``.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_variables) or DataFrame
        y : array-like of shape (n_samples,)

        Returns
        -------
        self : BOSNGPRegressor
        """
        deadline = Deadline.after(self.time_limit)
        check_params(type(self).__name__, self.get_params(), self._parameter_constraints)
        X, y, names, target = self._fit_data(X, y)
        user_vars = list(names or [f"x{i}" for i in range(X.shape[1])])
        variables = sanitize_names(user_vars)
        rng = check_random_state(self.random_state)
        sample_rng, run_rng = spawn(rng, 2)
        p_trees, p_cols, p_names = prior_columns(as_prior_features(self.prior_features), X,
                                                 variables)
        samples, stacked = self._constraint_points(X, user_vars, variables, p_trees, sample_rng)
        self.constraint_samples_ = samples
        if np.ptp(y) == 0:
            raw: Sequence[RawCandidate] = [RawCandidate((), np.zeros(0), float(y[0]), 0.0, 0.0,
                                                        1, 0)]
            self.result_ = BOResult(tuple(raw), 0, 0, 0.0, (0.0, 0.0), "constant_target")
        else:
            self.result_ = self._search(np.hstack([X, p_cols]), y, variables + p_names,
                                        len(p_names), stacked, deadline, run_rng)
            raw = self.result_.candidates
            if self.result_.stopped_by == "interrupted":
                warnings.warn("the fit was interrupted: the models are the best found so far",
                              FitInterrupted, stacklevel=2)
        mapping = dict(zip(p_names, p_trees, strict=True))
        self.history_ = np.asarray(self.result_.history or (0.0,))
        self.n_generations_ = len(self.result_.history)
        self.n_evaluations_ = self.result_.n_evaluations
        raw = safe_candidates(raw, np.hstack([X, p_cols]), variables + p_names, set(p_names),
                              self.domain_margin)
        self.candidates_ = [self._candidate(c, mapping, variables, target, X, y)
                            for c in raw]
        objectives = np.array([[c.c_t, c.c_c] for c in self.candidates_])
        self.pareto_front_ = [self.candidates_[i] for i in _nsga.pareto_indices(objectives)]
        return self.use_candidate(choose_index(objectives[:, 0], objectives[:, 1]))

    def _constraint_points(self, X, user_vars, variables, p_trees, sample_rng):
        """``(constraint samples or None, their stacked linear points)``; the points carry
        the prior features' values as extra columns."""
        samples = None
        if self.prior is not None:
            samples = self.prior.samples(user_vars, data_bounds(X, user_vars), seed=sample_rng)
        stacked = (samples.linear() if samples is not None
                   else ConstraintSamples(tuple(user_vars), (), ()).linear())
        if p_trees:
            at_points = compile_trees(p_trees, variables).evaluate(stacked.points).T \
                if stacked.points.shape[0] else np.zeros((0, len(p_trees)))
            stacked = dataclasses.replace(stacked, points=np.hstack([stacked.points, at_points]))
        return samples, stacked

    def _search(self, Xs, y, names, n_prior: int, stacked, deadline, run_rng) -> BOResult:
        """The engine's run on the working rows of ``Xs`` (inputs and prior columns)."""
        config = replace(self._config(Xs.shape[0], n_prior), deadline=deadline)
        ys = y
        rows = working_rows(Xs.shape[0], self.max_search_samples, run_rng)
        if rows is not None:
            if config.space.domain_margin is not None:   # the box of all the rows
                box = training_box(Xs, config.space.domain_margin)
                config = config.with_space(domain_box=tuple(tuple(map(float, side))
                                                     for side in box))
            Xs, ys = Xs[rows], y[rows]
        self._check_memory(config, Xs.shape, stacked.points.shape[0])
        with epoch_progress(self.verbose, config.n_generations + config.n_mixing_generations,
                            label="BOSNGP", unit="generations") as advance:
            return run_bosngp(Xs, ys, names, stacked, config, run_rng, advance)

    def _check_memory(self, config: BOConfig, shape, n_cons: int) -> None:
        """Raise before allocating when the run would not fit in memory."""
        n_rows, n_vars = shape
        cols = n_rows + n_cons
        n_nodes = n_vars + len(config.space.constants) + (config.population_size
                                                    if config.space.max_depth > 1 else 0)
        n_workers = max(1, min(config.n_jobs, config.n_models))
        per_row = (n_nodes * (2 * config.n_models + 1) + n_workers * (min(n_nodes, 128) + 2)
                   + config.n_models * (config.n_features + config.space.n_fixed) + n_vars)
        check_memory(type(self).__name__, 8.0 * cols * per_row,
                     f"{2 * config.n_models} SNGP populations of {n_nodes} nodes on {n_rows} "
                     f"rows and {n_cons} constraint points",
                     "lower max_search_samples, n_models or population_size")

    def _generations(self) -> tuple[int, int]:
        g1, g2 = PAPER_GENERATIONS[self.phases]
        if self.n_generations is not None:
            g1 = self.n_generations
        if self.phases == 2 and self.n_mixing_generations is not None:
            g2 = self.n_mixing_generations
        return g1, (g2 if self.phases == 2 else 0)

    def _config(self, n_samples: int, n_prior: int) -> BOConfig:
        n_features = self.n_features
        if n_samples <= n_features + n_prior:
            n_features = max(1, n_samples - 1 - n_prior)
            warnings.warn(
                f"only {n_samples} samples for n_features={self.n_features}: the models "
                f"use at most {n_features} feature(s)", UserWarning, stacklevel=3)
        g1, g2 = self._generations()
        return BOConfig(
            space=search_space(self.functions, self.constants, self.max_depth, n_prior,
                               self.domain_margin),
            n_features=n_features, population_size=self.population_size, n_models=self.n_models,
            ancestor_limit=self.ancestor_limit, n_iterations=self.n_iterations,
            n_generations=g1, n_mixing_generations=g2, time_limit=self.time_limit,
            n_jobs=self.n_jobs,
        )

    def _candidate(self, raw: RawCandidate, mapping, variables, target, X, y) -> Candidate:
        features = tuple(substitute(t, mapping) for t in raw.features)
        meta = {
            "estimator": type(self).__name__,
            "params": {k: _plain(v) for k, v in self.get_params().items() if k != "prior"},
            "prior": repr(self.prior) if self.prior is not None else None,
            "n_samples": int(X.shape[0]),
            "train_rmse": raw.c_t,
            "c_c": raw.c_c,
            "phase": raw.phase,
            "stopped_by": self.result_.stopped_by,
        }
        model = LinearModel(raw.intercept, raw.coefficients, features, variables, target=target,
                            metadata=meta)
        plan_printing(model, X, y, lazy=True)   # chosen when first printed
        return Candidate(model, raw.c_t, raw.c_c, raw.phase, raw.ancestor)

    def use_candidate(self, index: int) -> BOSNGPRegressor:
        """Make ``candidates_[index]`` the model that ``predict`` uses.

        Returns
        -------
        self : BOSNGPRegressor
        """
        check_is_fitted(self, "candidates_")
        if not 0 <= index < len(self.candidates_):
            raise IndexError(f"candidate index {index} out of range: the fit has "
                             f"{len(self.candidates_)} candidates")
        chosen = self.candidates_[index]
        self.candidate_index_ = int(index)
        self.model_ = chosen.model
        self.equation_ = chosen.model.to_string(precision=6)
        self.complexity_ = chosen.model.complexity
        self.rmse_ = chosen.c_t
        self.c_t_, self.c_c_ = chosen.c_t, chosen.c_c
        self.n_features_used_ = chosen.model.n_features
        return self

    @property
    def front_(self):
        """The accuracy--complexity front of the candidates: those no other candidate beats
        in both complexity (nodes) and training RMSE ``c_t``, by complexity.

        Columns ``candidate`` (index into ``candidates_``), ``n_terms``, ``complexity``,
        ``train_rmse``, ``c_c``, ``equation``, ``selected``.  BOSNGP holds no rows out: its
        candidates are chosen among by validation RMSE_sim in the dynamic models
        (Algorithm 2); :meth:`select` picks a row.
        """
        import pandas as pd

        check_is_fitted(self, "candidates_")
        rows = [{"candidate": i, "n_terms": c.model.n_features,
                 "complexity": c.model.complexity, "train_rmse": c.c_t, "c_c": c.c_c,
                 "equation": c.model.to_string(precision=6),
                 "selected": i == self.candidate_index_}
                for i, c in ((i, self.candidates_[i])
                             for i in _complexity_front(self.candidates_))]
        return pd.DataFrame(rows, columns=["candidate", "n_terms", "complexity", "train_rmse",
                                           "c_c", "equation", "selected"])

    def select(self, index: int) -> BOSNGPRegressor:
        """Make row ``index`` of ``front_`` the model ``predict`` uses.

        Returns
        -------
        self : BOSNGPRegressor
        """
        check_is_fitted(self, "candidates_")
        rows = _complexity_front(self.candidates_)
        return self.use_candidate(rows[front_row(index, len(rows))])


def _complexity_front(candidates) -> list[int]:
    """Indices of the candidates not dominated in (complexity, ``c_t``), by complexity."""
    order = sorted(range(len(candidates)),
                   key=lambda i: (candidates[i].model.complexity, candidates[i].c_t))
    front, best = [], np.inf
    for i in order:
        if candidates[i].c_t < best:
            front.append(i)
            best = candidates[i].c_t
    return front
