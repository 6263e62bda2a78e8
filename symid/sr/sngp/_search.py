"""One SNGP run: problem, algorithm configuration, termination and frozen result.

:func:`run_sngp` owns the Python side of a run -- allocation, the epoch loop,
the time limit, progress reporting -- and hands every generation to the
compiled local search (:mod:`symid.sr.sngp._kernels`).  At the end it turns
the best model's feature nodes into expression trees, refits the
coefficients with an SVD-based least-squares solver and drops features that
do not help.

With a time limit the epochs run in chunks of generations scheduled by a
:class:`~symid.sr.core._budget.Cadence`, so the run stops within a slice of its deadline
however many rows it has; given ``rows`` (a working subsample,
:mod:`symid.sr.core._working_set`) it works on those rows only.
"""

from __future__ import annotations

import time

import numpy as np

from symid.expr import Expr, Var, tree_from_nodes
from symid.sr.core._budget import Cadence, Deadline
from symid.sr.core._final import (
    QUANTUM_REL,
    STALL_REL,
    finalize,
    lstsq_fit,
    search_data,
)
from symid.sr.core._population import (
    SIZE,
    evaluate_all,
    init_population,
    new_bounds,
    new_population,
    reinit_unused,
)
from symid.sr.core._stopping import FrontStall
from symid.sr.core._tuned_elites import EliteArchive, tune_elites
from symid.sr.sngp import _kernels as ls
from symid.sr.sngp._config import SNGPConfig, SNGPResult
from symid.sr.sngp._library import forward_nodes

LIBRARY_ROWS = 5000
"""Most rows (evenly strided) on which the final population's nodes are forward-selected."""
NODE_SECONDS_PER_ROW = 2.5e-8
"""Time to evaluate a node on a row (measured on a loaded machine: 0.27 s for 545 nodes on
20 000 rows)."""
PRODUCT_SECONDS_PER_CELL = 4e-9
"""Time of a node value in a matrix-vector product of the forward selection (measured
loaded: 0.94 s for 10 steps over 545 nodes and 20 000 rows)."""
TUNE_RESERVE = 4.0
"""With constant tuning, a run keeps this many times ``finalize``'s estimated time."""


class _Population:
    """The arrays of one SNGP population and the model it carries."""

    def __init__(self, X, y, config: SNGPConfig, box=None):
        # a private, writeable, C-ordered copy: numba specialises on the array type
        # (a read-only view compiles to other code), and the result must not
        self.X = np.array(X, dtype=np.float64, order="C", copy=True)
        self.config = config
        n_samples, self.n_vars = self.X.shape
        self.constants = np.asarray(config.space.constants, dtype=np.float64)
        self.n_terminals = self.n_vars + self.constants.shape[0]
        # depth 1 admits variables only: no function nodes, only feature re-pointing
        n_functions = max(config.population_size, 1) if config.space.max_depth > 1 else 0
        self.n_nodes = self.n_terminals + n_functions
        self.func_ops = np.asarray(config.space.opcodes, dtype=np.int64)
        self.nodes, self.flags, self.values = new_population(self.n_nodes, n_samples)
        self.bounds = new_bounds(self.n_nodes, box)
        self.yc = np.ascontiguousarray(y, dtype=np.float64) - float(np.mean(y))
        y_scale = max(float(np.std(y)), 1e-300)
        self.n_feat = max(1, config.n_features)
        self.work = ls.Workspace(self.n_nodes, n_samples, self.n_feat)
        self.lsq, self.scratch = self.work.lsq(), self.work.scratch()
        self.state = np.zeros(7)
        self.state[[ls.QUANTUM, ls.Y_SCALE, ls.P_FEATURE, ls.P_CONE, ls.P_TERMINAL]] = (
            QUANTUM_REL * y_scale, y_scale, config.p_feature if n_functions else 1.0,
            config.p_cone, config.p_terminal)
        self.counters = np.zeros(ls.N_COUNTERS, dtype=np.int64)
        self.counters[[ls.N_VARS, ls.N_TERMINALS, ls.MAX_DEPTH, ls.N_FIXED]] = (
            self.n_vars, self.n_terminals, config.space.max_depth, config.space.n_fixed)
        self.feat = np.zeros(self.n_feat, dtype=np.int64)

    @property
    def rmse(self) -> float:
        return float(self.state[ls.RMSE])

    @property
    def key(self) -> tuple[float, float]:
        """The objective as the search compares it: quantised RMSE, then complexity."""
        return (np.floor(self.state[ls.RMSE] / self.state[ls.QUANTUM]),
                self.state[ls.COMPLEXITY])

    @property
    def exact(self) -> bool:
        return self.state[ls.RMSE] < self.state[ls.QUANTUM]

    def reset(self, rng) -> None:
        """A new random population and a random model."""
        cfg = self.config
        init_population(rng, self.nodes, self.n_vars, self.constants.shape[0], self.func_ops,
                        cfg.space.max_depth, cfg.p_terminal, self.bounds, self.constants)
        n = evaluate_all(self.nodes, self.flags, self.values, self.bounds, self.X,
                         self.constants)
        self.counters[ls.N_EVALS] += n * self.X.shape[0]
        targets = np.concatenate([np.arange(self.n_vars),
                                  np.arange(self.n_terminals, self.n_nodes)])
        self.feat[:] = rng.choice(targets, size=self.n_feat)
        # prior features: the last n_fixed variables, in the first slots, for good
        fixed = self.config.space.n_fixed
        self.feat[:fixed] = np.arange(self.n_vars - fixed, self.n_vars)
        self.state[ls.RMSE] = ls.fit_all_rows(self.values, self.feat, self.yc, self.lsq,
                                              self.state)
        self.state[ls.COMPLEXITY] = ls.complexity(self.nodes, self.feat, self.work.kept)
        self.counters[ls.N_CONE] = ls.compute_cone(self.nodes, self.flags, self.feat,
                                                   self.n_terminals, self.work.cone_list)

    def epoch(self, rng, fresh: bool, cadence: Cadence | None = None) -> bool:
        """One epoch: re-randomise unused nodes (unless ``fresh``), then local search.

        With a ``cadence`` the generations run in chunks it schedules; returns False
        when the time ran out before the epoch's last generation.
        """
        cfg = self.config
        if not fresh:
            self.counters[ls.N_CONE] = reinit_unused(
                rng, self.nodes, self.flags, self.feat, self.func_ops, self.n_terminals,
                cfg.space.max_depth, cfg.p_terminal, self.work.cone_list, self.bounds,
                self.constants)
        if cadence is None:
            self.generations(rng, cfg.epoch_length)
            return True
        return cadence.run(cfg.epoch_length,
                           lambda k: self.generations(rng, k)) == cfg.epoch_length

    def generations(self, rng, n: int) -> None:
        ls.run_generations(rng, n, self.nodes, self.flags, self.values, self.bounds, self.X,
                           self.constants, self.feat, self.yc, self.func_ops, self.lsq,
                           self.state, self.counters, self.scratch)

    def snapshot(self, variables):
        """The current model as feature trees and their training columns."""
        kept = np.flatnonzero(self.work.kept)
        nodes = self.nodes
        trees = [tree_from_nodes(nodes[0], nodes[1], nodes[2], self.constants, variables,
                                 self.feat[j]) for j in kept]
        return trees, self.values[self.feat[kept]].T.copy()

    def library(self, variables, k: int) -> tuple[Expr, ...]:
        """Up to ``k`` nodes of the population chosen by forward selection, as trees."""
        self.counters[ls.N_EVALS] += self.X.shape[0] * evaluate_all(
            self.nodes, self.flags, self.values, self.bounds, self.X, self.constants)
        fixed = self.config.space.n_fixed
        free = np.concatenate([np.arange(self.n_vars - fixed),
                               np.arange(self.n_terminals, self.n_nodes)])
        step = -(-self.X.shape[0] // LIBRARY_ROWS)       # a strided view over the rows
        picked = forward_nodes(self.values[:, ::step], self.yc[::step] - self.yc[::step].mean(),
                               k, self.nodes[SIZE], free)
        nodes = self.nodes
        return tuple(tree_from_nodes(nodes[0], nodes[1], nodes[2], self.constants,
                                     variables, j) for j in picked)


class _Interrupted(Exception):
    """Ctrl-C between epochs: carries the best model found so far."""

    def __init__(self, best_model, history):
        super().__init__("interrupted")
        self.best_model, self.history = best_model, history


def _epochs(pop: _Population, config: SNGPConfig, rng, variables, progress, cadence,
            archive: EliteArchive):
    """The epoch loop of :func:`run_sngp`; returns ``(best_model, history, stopped_by)``.
    The model a stalled run ends with goes to ``archive`` before the restart."""
    best_key, best_model = pop.key, pop.snapshot(variables)
    history: list[float] = []
    stopped_by, fresh = "epochs", True
    since_improved, run_best = 0, pop.rmse
    front = FrontStall(config.patience, pop.X.shape[0])
    front.observe(0, pop.state[ls.COMPLEXITY], pop.rmse)
    try:
        for epoch in range(config.n_epochs):
            if cadence is not None and cadence.deadline.expired(cadence.reserve):
                stopped_by = "time_limit"
                break
            complete = pop.epoch(rng, fresh, cadence)
            fresh = False
            since_improved += 1
            if pop.rmse < run_best * (1.0 - STALL_REL):
                since_improved, run_best = 0, pop.rmse
            if pop.key < best_key:
                best_key, best_model = pop.key, pop.snapshot(variables)
            history.append(float(best_key[0] * pop.state[ls.QUANTUM]))
            if progress is not None:
                progress(epoch + 1, config.n_epochs, history[-1])
            if not complete:
                stopped_by = "time_limit"
                break
            if pop.exact:
                # one more epoch in which only simpler exact models are accepted, so
                # x + 0.05*(vf + 0.5)*cos(phi) - 0.025*cos(phi) becomes x + 0.05*vf*cos(phi)
                pop.epoch(rng, False, cadence)
                if pop.key < best_key:
                    best_key, best_model = pop.key, pop.snapshot(variables)
                stopped_by = "exact_fit"
                break
            front.observe(epoch + 1, pop.state[ls.COMPLEXITY], pop.rmse)
            if front.stalled(epoch + 1):
                stopped_by = "stalled"
                break
            if since_improved >= config.stall_epochs:
                archive.offer(pop.key, lambda: pop.snapshot(variables))
                pop.reset(rng)
                since_improved, run_best, fresh = 0, pop.rmse, True
    except KeyboardInterrupt:
        raise _Interrupted(best_model, history) from None
    archive.offer(pop.key, lambda: pop.snapshot(variables))
    return best_model, history, stopped_by


def _cadence(config: SNGPConfig, start: float, reserve) -> Cadence | None:
    """The run's clock schedule, or None without a time limit; ``reserve()`` estimates
    the seconds the work after the search takes."""
    deadline = config.deadline
    if deadline is None and config.time_limit is not None:
        deadline = Deadline(start + config.time_limit, config.time_limit)
    if deadline is None or not deadline.limited:
        return None
    return Cadence(deadline, reserve())


def final_reserve(columns: np.ndarray, y: np.ndarray, n_features: int) -> float:
    """Seconds to keep for ``finalize`` after a search (*ours*): about ``n_features + 3``
    least-squares fits on the search's rows, one of them timed here on ``columns``."""
    columns = np.where(np.isfinite(columns), columns, 0.0)  # an unsafe node's row is nan
    t0 = time.perf_counter()
    lstsq_fit(columns, y)
    return (n_features + 3) * (time.perf_counter() - t0)


def library_reserve(n_nodes: int, n_rows: int, k: int) -> float:
    """Seconds to keep for :meth:`_Population.library` (*ours*): the population evaluated
    afresh and about ``2 k`` passes over its values on at most ``LIBRARY_ROWS`` rows."""
    if not k:
        return 0.0
    return n_nodes * (NODE_SECONDS_PER_ROW * n_rows
                      + PRODUCT_SECONDS_PER_CELL * 2 * k * min(n_rows, LIBRARY_ROWS))


def run_sngp(X, y, variables, config: SNGPConfig, rng: np.random.Generator,
             progress=None, rows=None) -> SNGPResult:
    """Run SNGP on ``X`` of shape (n_samples, n_variables) and ``y`` of shape (n_samples,).

    The run restarts from a new random population when the objective has not
    improved for ``config.stall_epochs`` epochs (*ours*); the best model seen
    is returned.  It stops when the front of the models it held has stalled
    (``config.patience``, :mod:`symid.sr.core._stopping`), after ``config.n_epochs``
    epochs at most.  Once the fit is exact (training RMSE below ``1e-10`` of the
    target's standard deviation) it runs one more epoch, in which only simpler
    exact models can be accepted, and stops.

    ``progress``, if given, is called as ``progress(epoch, n_epochs, rmse)``
    after every epoch.  Ctrl-C (``KeyboardInterrupt``) stops the run at the
    next epoch boundary and returns the best model so far, with
    ``stopped_by == "interrupted"``.  ``rows``, if given, are the only rows the run
    works on (the estimator refits the winning model on all rows).  With a deadline
    (``config.deadline``, else ``config.time_limit`` from now) the run stops within a
    check slice of it, keeping time for ``finalize``.
    """
    start = time.perf_counter()
    box, X, y = search_data(X, y, config, rows)
    pop = _Population(X, y, config, box)
    pop.reset(rng)
    tune_share = TUNE_RESERVE if config.tune_constants else 1.0
    cadence = _cadence(config, start, lambda: tune_share * final_reserve(
        pop.values[pop.feat].T, y, pop.n_feat)
        + library_reserve(pop.n_nodes, y.shape[0], config.n_library))
    archive = EliteArchive(config.tune_constants)
    try:
        best_model, history, stopped_by = _epochs(pop, config, rng, variables, progress,
                                                  cadence, archive)
    except _Interrupted as stop:
        best_model, history, stopped_by = stop.best_model, stop.history, "interrupted"
    trees, columns = best_model
    library = pop.library(variables, config.n_library) if config.n_library else ()
    names = list(variables)[len(variables) - config.space.n_fixed:] if config.space.n_fixed else []
    fixed = {Var(v) for v in names}
    quantum = pop.state[ls.QUANTUM]
    final = finalize(trees, columns, y, quantum, fixed)
    (trees, coef, intercept, rmse), tuning = tune_elites(
        final, archive, pop.X, y, variables, quantum, fixed, finalize,
        None if cadence is None
        else lambda: cadence.deadline.remaining() - cadence.reserve / tune_share,
        config.space.max_depth)
    return SNGPResult(
        features=tuple(trees), coefficients=coef, intercept=intercept, rmse=rmse,
        complexity=int(sum(t.size for t in trees)), history=tuple(history),
        n_generations=int(pop.counters[ls.N_GENS]),
        n_evaluations=int(pop.counters[ls.N_EVALS]),
        seconds=time.perf_counter() - start, stopped_by=stopped_by,
        n_search_rows=int(X.shape[0]),
        n_clock_checks=0 if cadence is None else cadence.n_checks,
        library=tuple(t for t in library if t not in set(trees)),
        tuning=tuning if config.tune_constants else None,
    )
