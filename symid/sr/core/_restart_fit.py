"""The fit shared by the single-model SR estimators (SNGP, MGGP): restarts, one model.

An estimator using :class:`RestartFitMixin` provides ``_config(n_samples, n_prior)``,
``_search`` (the run function ``(X, y, variables, config, rng, advance) -> result``),
``_progress`` (label, unit and config field of the progress bar), ``_result_type``
(its result class, with the fields of :class:`symid.sr.SNGPResult`) and
``_terms_param`` (the parameter that bounds the model's terms, which may be
``"auto"``: :mod:`symid.sr.core._auto_terms`); the mixin
validates the data, adds the
prior-feature columns, runs the restarts (or takes a constant target as is), warns
:class:`~symid.sr.FitInterrupted` when Ctrl-C shortened a run, and keeps the best model
by training RMSE, then complexity.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Callable
from dataclasses import replace
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from joblib import Parallel, delayed

from symid._utils._params import Interval, check_n_jobs, check_params
from symid._utils._random import check_random_state, spawn
from symid._utils._threads import single_blas
from symid.expr import DOMAIN_MARGIN as MARGIN
from symid.expr import (
    LinearModel,
    plan_printing,
    sanitize_names,
    training_box,
)
from symid.sr.core._auto_terms import AUTO, fit_auto
from symid.sr.core._budget import Deadline
from symid.sr.core._checks import check_bool, check_constants
from symid.sr.core._domain_check import safe_result
from symid.sr.core._final import POST_SECONDS, QUANTUM_REL
from symid.sr.core._front import check_fraction, config_terms, front_seconds, ladder_sizes
from symid.sr.core._front_estimator import FrontMixin
from symid.sr.core._interrupt import FitInterrupted
from symid.sr.core._memory import check_memory, gib
from symid.sr.core._noise import noise_floor
from symid.sr.core._prior_features import (
    as_prior_features,
    check_prior_features,
    prior_columns,
    restore,
)
from symid.sr.core._progress import epoch_progress
from symid.sr.core._space import SearchSpace, search_space
from symid.sr.core._stopping import RESTART_PATIENCE, FrontStall
from symid.sr.core._transforms import as_transforms, check_transforms
from symid.sr.core._transforms import transformed_searches as _transformed_searches
from symid.sr.core._unit_search import plan_reduction, reduce_data, restore_result
from symid.sr.core._working_set import (
    check_search_samples,
    refit_result,
    refit_seconds,
    working_rows,
)

RESTART_CONSTRAINTS = {
    "constants": check_constants,
    "n_restarts": Interval(int, 1, None),
    "n_jobs": check_n_jobs,
    "time_limit": Interval(float, 0, None, closed="neither", allow_none=True),
    "max_search_samples": check_search_samples,
    "verbose": Interval(int, 0, None),
    "prior_features": check_prior_features,
    "validation_fraction": check_fraction,
    "tune_constants": check_bool,
    "round_constants": check_bool,
    "target_transforms": check_transforms,
    "domain_margin": Interval(float, 0, None, allow_none=True),
}
"""Checks of the parameters every estimator on :class:`RestartFitMixin` (SNGP, MGGP) has;
each adds its own engine's to these in its ``_parameter_constraints``."""

FLOOR_FACTOR = 1.5
"""A time-limited fit whose best training RMSE is above this many noise floors restarts
with the longer patience :data:`FLOOR_PATIENCE`."""
FLOOR_PATIENCE = 8
"""Restarts without a gain that end the further restarts of a fit above its noise floor."""


class RestartFitMixin(FrontMixin):
    """``fit`` of an SR estimator whose restarts each return one linear-in-features model."""

    _result_type: type
    _terms_param: str
    # what the estimator provides: its search and progress bar, its parameters (set by its
    # __init__), the checks of them and the scikit-learn and data-check methods
    _search: ClassVar[Callable[..., Any]]
    _progress: ClassVar[tuple[str, str, str]]
    _parameter_constraints: ClassVar[dict]
    functions: Any
    constants: Any
    max_depth: int
    n_restarts: int
    n_jobs: int | None
    time_limit: float | None
    max_search_samples: int | None
    verbose: int
    prior_features: Any

    if TYPE_CHECKING:
        def get_params(self, deep: bool = True) -> dict: ...

        def _fit_data(self, X, y): ...

        def _config(self, n_samples: int, n_prior: int = 0) -> Any: ...

        @staticmethod
        def _sized(config, k: int | None) -> Any: ...

        @staticmethod
        def _search_bytes(config, n_rows: int, n_vars: int) -> tuple[float, str]: ...

    @single_blas
    def fit(self, X, y, units=None):
        """Evolve a model of ``y`` from ``X``.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_variables) or DataFrame
            Inputs; DataFrame column names become the variable names.
        y : array-like of shape (n_samples,)
            Target.
        units : mapping of str to str, optional
            The physical unit of every variable and of the target (under its name: the
            Series' name, else ``"y"``), as unit text such as ``"kg*m/s**2"`` or
            ``"1"`` (:func:`symid.sr.parse_unit`).  With units the search is
            dimensionless: it fits ``y / M(x)`` from the dimensionless groups of the
            inputs, ``M`` a product of their powers with the target's unit, and the
            model is ``M`` times what it found, in the original variables
            (:mod:`symid.sr.core._unit_search`; ``dimensional_analysis_`` says what
            ``M`` and the groups are).  Not with ``prior_features`` or an ``"auto"``
            size.

        Returns
        -------
        self
        """
        deadline = self.__dict__.pop("_deadline", None) or Deadline.after(self.time_limit)
        check_params(type(self).__name__, self.get_params(), self._parameter_constraints)
        if units is not None and (getattr(self, self._terms_param) == AUTO
                                  or as_prior_features(self.prior_features)):
            raise ValueError(f"units cannot be combined with prior_features or "
                             f"{self._terms_param}='auto' yet")
        transforms = as_transforms(getattr(self, "target_transforms", ()))
        if transforms and (getattr(self, self._terms_param) == AUTO
                           or as_prior_features(self.prior_features)):
            raise ValueError(f"target_transforms cannot be combined with prior_features or "
                             f"{self._terms_param}='auto' yet")
        if getattr(self, self._terms_param) == AUTO:
            checked = self._fit_data(X, y)[0]  # bad input named against the rows as given
            final = fit_auto(self, X, y, self._terms_param,
                             len(as_prior_features(self.prior_features)), checked, deadline)
            self.__dict__.update({k: v for k, v in vars(final).items()
                                  if k.endswith("_") and not k.startswith("_")})
            return self
        self.auto_selection_ = None
        X, y, names, target = self._fit_data(X, y)
        variables = sanitize_names(names or [f"x{i}" for i in range(X.shape[1])])
        reduction = None if units is None else plan_reduction(units, variables, target)
        self.dimensional_analysis_ = None if reduction is None else reduction.describe()
        p_trees, p_cols, p_names = prior_columns(as_prior_features(self.prior_features), X,
                                                 variables)
        X_search, y_search, search_names = np.hstack([X, p_cols]), y, variables + p_names
        if reduction is not None:
            X_search, y_search = reduce_data(reduction, X, y, variables)
            search_names = list(reduction.names)
        split = self._split(X.shape[0])
        rows = slice(None) if split is None else split[0]
        config = self._config(len(y[rows]), len(p_names))
        if split is not None and config.space.domain_margin is not None:  # the box of all rows
            box = training_box(X_search, config.space.domain_margin)
            config = config.with_space(domain_box=tuple(tuple(map(float, side)) for side in box))
        rng = check_random_state(self.random_state)
        trusted: set = set()
        if np.ptp(y) == 0:
            results, best, extra = [self._constant_result(y)], 0, []
        else:
            results, best, extra, transformed = self._all_searches(
                X_search[rows], y_search[rows], search_names, config, split, rng, deadline,
                len(y), transforms if split is not None else ())
            if reduction is not None:   # the models in the original variables
                results = [restore_result(reduction, r, X, y, variables) for r in results]
                extra = [restore_result(reduction, r, X, y, variables) for r in extra]
                transformed = [restore_result(reduction, r, X, y, variables)
                               for r in transformed]
            trusted.update(f for r in transformed for f in r.features
                           if reduction is None or f != reduction.scale)
            extra += transformed
            results = [restore(r, p_names, p_trees) for r in results]
            extra = [restore(r, p_names, p_trees) for r in extra]
            # the final domain check (the search already rejects unsafe features)
            results[best] = safe_result(results[best], X, y, variables, set(p_trees),
                                        config.space.domain_margin)
        if any(r.stopped_by == "interrupted" for r in results + extra):
            warnings.warn("the fit was interrupted: the model is the best one found so far",
                          FitInterrupted, stacklevel=2)
        self.results_ = results
        self._set_front([results[best], *extra], variables, target, X, y, split, p_trees,
                        config_terms(config) + (reduction is not None),
                        deadline.minus(POST_SECONDS), trusted)
        return self

    def _all_searches(self, X, y, variables, config, split, rng, deadline, n_all: int,
                      transforms):
        """``(results, best, extra, transformed)``: :meth:`_searches` and, when its best
        is not exact, the searches of the ``transforms`` of ``y``
        (:mod:`symid.sr.core._transforms`).  With transforms each of the
        ``1 + len(transforms)`` searches gets its share of a time limit and starts with
        one restart (more follow while it stalls)."""
        first = 1 if transforms and deadline.limited else None
        results, best, extra = self._searches(
            X, y, variables, config, split, rng,
            deadline.share(1 + len(transforms)) if transforms else deadline, n_all, first)
        exact = results[best].rmse < QUANTUM_REL * float(np.std(y))
        if not transforms or exact or any(r.stopped_by == "interrupted" for r in results):
            return results, best, extra, []
        return results, best, extra, _transformed_searches(
            self, X, y, variables, config, rng, deadline.minus(front_seconds(n_all, config)),
            transforms)

    def _searches(self, X, y, variables, config, split, rng, deadline, n_all: int,
                  n_runs: int | None = None):
        """The restarts' results at the size the parameters give, and (with held-out
        rows, on at most ``LADDER_ROWS`` rows, when that search is not exact) the best
        result at each smaller size of ``LADDER`` (:mod:`symid.sr.core._front`).
        ``n_runs``: the restarts each search starts with (None: ``n_restarts``)."""
        if split is None:
            return (*self._search_all(X, y, variables, config, rng,
                                      deadline.minus(front_seconds(n_all, config)), n_runs),
                    [])
        sizes = ladder_sizes(config_terms(config) - config.space.n_fixed, len(y))
        main = self._sized(config, None)
        deadline = deadline.minus(front_seconds(n_all, main, len(sizes) + 1))
        results, best = self._search_all(X, y, variables, main, rng,
                                         deadline.share(len(sizes) + 1), n_runs)
        extra = []
        if results[best].rmse >= QUANTUM_REL * max(float(np.std(y)), 1e-300):
            for i, k in enumerate(sizes):
                found, b = self._search_all(X, y, variables, self._sized(config, k), rng,
                                            deadline.share(len(sizes) - i), n_runs)
                extra.append(found[b])
        return results, best, extra

    def _search_all(self, X, y, variables, config, rng, deadline, n_runs: int | None = None):
        """The restarts' results and the index of the best (training RMSE, then
        complexity).  Above ``max_search_samples`` rows the restarts search a working
        subsample and are ranked on it; the winner is then refitted on all rows, and the
        time of that refit and of the model's equation is kept out of their budget.
        ``n_runs``: the restarts to start with (None: ``n_restarts``); more follow while
        the time limit allows (:meth:`_more_restarts`)."""
        n_samples, n_vars = X.shape
        rows = working_rows(n_samples, self.max_search_samples, rng)
        n_search = n_samples if rows is None else rows.shape[0]
        self._check_memory(config, n_samples, n_search, n_vars)
        after = POST_SECONDS + (0.0 if rows is None else
                                refit_seconds(n_samples, config_terms(config)))
        results = self._run_restarts(X, y, variables, config, rng, rows,
                                     deadline.minus(after), n_runs)
        y_rank = y if rows is None else y[rows]
        results += self._more_restarts(X, y, variables, config, rng, rows,
                                       deadline.minus(after), results, y_rank)
        best = min(range(len(results)), key=lambda i: rank(results[i], y_rank))
        if rows is not None:
            results[best] = refit_result(results[best], X, y, variables)
        return results, best

    def _run_restarts(self, X, y, variables, config, rng, rows=None,
                      deadline: Deadline | None = None, n_runs: int | None = None) -> list:
        """Every restart's result, in order (threads when ``n_jobs`` allows; the result
        does not depend on it: each restart has its own spawned generator).

        With a limited ``deadline`` the restarts share what is left of it: restart ``i``
        runs in wave ``i // n_workers`` and stops at the end of its wave, so a restart
        that ends early leaves its time to the next wave."""
        search = type(self)._search
        label, unit, field = self._progress
        n_runs = self.n_restarts if n_runs is None else n_runs
        rngs = spawn(rng, n_runs)
        total = n_runs * getattr(config, field)
        parallel = self.n_jobs not in (None, 1) and n_runs > 1
        configs = [config] * n_runs
        if deadline is not None and deadline.limited:
            n_workers = _n_workers(self.n_jobs, n_runs) if parallel else 1
            configs = [replace(config, deadline=d)
                       for d in deadline.waves(n_runs, n_workers)]
        with epoch_progress(self.verbose, total, label, unit) as advance:
            if not parallel:
                return [search(X, y, variables, c, r, advance, rows)
                        for c, r in zip(configs, rngs, strict=True)]
            jobs = (delayed(search)(X, y, variables, c, r, advance, rows)
                    for c, r in zip(configs, rngs, strict=True))
            return list(Parallel(n_jobs=self.n_jobs, prefer="threads")(jobs))

    def _more_restarts(self, X, y, variables, config, rng, rows, deadline, results,
                       y_rank) -> list:
        """Restarts beyond ``n_restarts`` while a time limit leaves room for them (*ours*).

        A run ends when its front stalls (:mod:`symid.sr.core._stopping`), often long
        before its share of ``time_limit``.  The time left then goes to further restarts,
        a wave of as many as run at once each time, as long as no restart is exact, the
        next wave is expected to end in time (the mean length of a restart so far), and
        the restarts' best models keep improving: the stall rule again, one step a
        restart, with patience :data:`RESTART_PATIENCE` -- or the longer
        :data:`FLOOR_PATIENCE` while the best is still more than :data:`FLOOR_FACTOR`
        times the data's noise floor (:mod:`symid.sr.core._noise`: there is more to find
        than noise), or less than the floor over :data:`FLOOR_FACTOR` (the floor erred
        high, as the Gamma test does in many inputs, and the true one is unknown).  Both
        are bounded, whatever the limit.  Without a time limit the fit runs
        ``n_restarts`` restarts, as before.
        """
        if deadline is None or not deadline.limited or self.n_restarts < 1:
            return []
        quantum = QUANTUM_REL * max(float(np.std(y_rank)), 1e-300)
        X_rank = X if rows is None else X[rows]
        floor = noise_floor(X_rank, y_rank)
        rule = FrontStall(RESTART_PATIENCE, len(y_rank))
        long_rule = FrontStall(FLOOR_PATIENCE, len(y_rank))
        for i, r in enumerate(results):
            rule.observe(i + 1, r.complexity, r.rmse)
            long_rule.observe(i + 1, r.complexity, r.rmse)
        parallel = self.n_jobs not in (None, 1)
        n_wave = _n_workers(self.n_jobs, 1 << 20) if parallel else 1
        more: list = []
        while not any(r.rmse < quantum for r in results + more):
            done = len(results) + len(more)
            seconds = float(np.mean([r.seconds for r in results + more]))
            best = min(r.rmse for r in results + more)
            # a best model far below the floor refutes it (the Gamma test errs high in
            # many inputs): the floor is then somewhere below, there may be more to find
            above_floor = floor is not None and not (floor / FLOOR_FACTOR <= best
                                                     <= FLOOR_FACTOR * floor)
            stalled = long_rule.stalled(done) if above_floor else rule.stalled(done)
            if stalled or deadline.remaining() < max(seconds, 1e-3):
                break
            wave = self._run_restarts(X, y, variables, config, rng, rows, deadline,
                                      n_runs=n_wave)
            for j, r in enumerate(wave):
                rule.observe(done + j + 1, r.complexity, r.rmse)
                long_rule.observe(done + j + 1, r.complexity, r.rmse)
            more += wave
            if all(r.stopped_by == "time_limit" for r in wave):
                break
        return more

    def _check_memory(self, config, n_samples: int, n_search: int, n_vars: int) -> None:
        """Raise before allocating when the search would not fit in memory."""
        parallel = self.n_jobs not in (None, 1) and self.n_restarts > 1
        n_live = _n_workers(self.n_jobs, self.n_restarts) if parallel else 1
        per_run, what = self._search_bytes(config, n_search, n_vars)
        data = 8.0 * n_samples * (3 * n_vars + 4 * config_terms(config) + 4)
        check_memory(type(self).__name__, n_live * per_run + data,
                     f"{n_live} run(s) of {gib(per_run)} on {n_search} rows: {what}, and "
                     f"{gib(data)} for the {n_samples} rows",
                     "lower max_search_samples, population_size or n_jobs")

    def _capped_terms(self, name: str, unit: str, n_samples: int, n_prior: int) -> int:
        """Parameter ``name`` (features or genes), capped so that the model's terms stay
        fewer than the samples (with a warning naming it)."""
        wanted = getattr(self, name)
        if n_samples > wanted + n_prior:
            return wanted
        capped = max(1, n_samples - 1 - n_prior)
        warnings.warn(f"only {n_samples} samples for {name}={wanted}: the model uses at most "
                      f"{capped} {unit}(s)", UserWarning, stacklevel=4)
        return capped

    def _space(self, n_prior: int = 0) -> SearchSpace:
        """The run config's search space: the estimator's function set, constants, depth
        and domain margin, and ``n_prior`` prior-feature columns."""
        return search_space(self.functions, self.constants, self.max_depth, n_prior,
                            getattr(self, "domain_margin", MARGIN))

    def _constant_result(self, y):
        return self._result_type(features=(), coefficients=np.zeros(0), intercept=float(y[0]),
                                 rmse=0.0, complexity=0, history=(0.0,), n_generations=0,
                                 n_evaluations=0, seconds=0.0, stopped_by="constant_target")

    def _set_model(self, result, variables, target, X, y) -> None:
        """``model_`` and the fitted attributes from a search result; the model's
        printing is planned on the training rows ``X, y``."""
        meta = {
            "estimator": type(self).__name__,
            "params": {k: plain(v) for k, v in self.get_params().items()},
            "n_samples": int(X.shape[0]),
            "train_rmse": result.rmse,
            "generations": result.n_generations,
            "seconds": result.seconds,
            "stopped_by": result.stopped_by,
        }
        self.model_ = LinearModel(result.intercept, result.coefficients, result.features,
                                  variables, target=target, metadata=meta)
        plan_printing(self.model_, X, y)
        self.equation_ = self.model_.to_string(precision=6)
        self.complexity_ = self.model_.complexity
        self.rmse_ = result.rmse
        self.history_ = np.asarray(result.history)
        self.n_features_used_ = self.model_.n_features
        self.n_generations_ = result.n_generations
        self.n_evaluations_ = result.n_evaluations


def _n_workers(n_jobs, n_restarts: int) -> int:
    """Restarts that run at once with ``n_jobs`` threads."""
    if n_jobs is None:
        return 1
    if n_jobs < 0:
        n_jobs = max(1, (os.cpu_count() or 1) + 1 + n_jobs)
    return max(1, min(n_jobs, n_restarts))


def rank(result, y) -> tuple:
    """Training RMSE in quanta of the target's spread (near-ties equal), then complexity."""
    quantum = QUANTUM_REL * max(float(np.std(y)), 1e-300)
    return (np.floor(result.rmse / quantum), result.complexity)


def plain(value):
    """A parameter value as JSON-safe data (``repr`` for objects)."""
    if isinstance(value, (str, int, float, bool)) or value is None:
        return value
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    return repr(value)
