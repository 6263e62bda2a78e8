"""One MGGP run: configuration, the generation loop and the result.

The population and its buffers are in ``_population``, the compiled breeding in
``_breeding``."""

from __future__ import annotations

import time

import numpy as np

from symid.expr import Expr, Var, compile_trees
from symid.sr.core._budget import Cadence, Deadline
from symid.sr.core._final import STALL_REL, finalize, search_data
from symid.sr.core._stopping import FrontStall
from symid.sr.core._tuned_elites import EliteArchive, tune_elites
from symid.sr.mggp import _layout as layout
from symid.sr.mggp._config import MGGPConfig, MGGPResult
from symid.sr.mggp._population import _Population, gene_tree


class _Interrupted(Exception):
    """Ctrl-C between generations: carries the best individual found so far."""

    def __init__(self, best, history):
        super().__init__("interrupted")
        self.best, self.history = best, history


def _generations(pop: _Population, config: MGGPConfig, rng, progress, cadence,
                 archive: EliteArchive, variables=()):
    """The generation loop of :func:`run_mggp`; returns ``(best genes, history, stopped_by)``.
    The best individual of a stalled population goes to ``archive`` before the restart."""
    best_key, best = pop.best_key, pop.snapshot()
    history: list[float] = []
    stopped_by, polish = "generations", None
    since, run_best = 0, best_key[0]
    front = FrontStall(config.patience, pop.yc.shape[0])
    front.observe(0, pop.best_key[1], pop.best_key[0])
    try:
        for gen in range(config.n_generations):
            if cadence is not None and cadence.run(1, lambda _: pop.generation(rng)) == 0:
                stopped_by = "time_limit"
                break
            if cadence is None:
                pop.generation(rng)
            if pop.best_key < best_key:
                best_key, best = pop.best_key, pop.snapshot()
            history.append(float(best_key[0] * pop.quantum))
            if progress is not None:
                progress(gen + 1, config.n_generations, history[-1])
            since += 1
            if pop.best_key[0] < run_best * (1.0 - STALL_REL):
                since, run_best = 0, pop.best_key[0]
            if best_key[0] == 0:
                polish = config.exact_generations if polish is None else polish - 1
                if polish <= 0:
                    stopped_by = "exact_fit"
                    break
                continue
            front.observe(gen + 1, pop.best_key[1], pop.best_key[0])
            if front.stalled(gen + 1):
                stopped_by = "stalled"
                break
            if since >= config.stall_generations:
                archive.offer(pop.best_key, lambda: (_gene_trees(pop.snapshot(), config,
                                                                 variables), None))
                pop.reset(rng)
                since, run_best = 0, pop.best_key[0]
    except KeyboardInterrupt:
        raise _Interrupted(best, history) from None
    archive.offer(pop.best_key, lambda: (_gene_trees(pop.snapshot(), config, variables), None))
    return best, history, stopped_by


def _cadence(config: MGGPConfig, start: float, reserve: float) -> Cadence | None:
    """The run's clock schedule (one generation a unit), or None without a time limit."""
    deadline = config.deadline
    if deadline is None and config.time_limit is not None:
        deadline = Deadline(start + config.time_limit, config.time_limit)
    return Cadence(deadline, reserve) if deadline is not None and deadline.limited else None


def _final_model(pop, best, X, y, variables, config):
    """The best genes as trees, refitted on the run's rows."""
    variables = list(variables)
    fixed_names = variables[len(variables) - config.space.n_fixed:] if config.space.n_fixed else []
    trees = _gene_trees(best, config, variables)
    columns = (compile_trees(trees, variables).evaluate(X).T if trees
               else np.empty((len(y), 0)))
    return finalize(trees, columns, np.asarray(y, dtype=float), pop.quantum,
                    {Var(v) for v in fixed_names})


def _gene_trees(genes, config, variables) -> list[Expr]:
    """The prior-feature variables and the genes of an individual, as trees."""
    variables = list(variables)
    fixed_names = variables[len(variables) - config.space.n_fixed:] if config.space.n_fixed else []
    return ([Var(v) for v in fixed_names]
            + [gene_tree(ops, args, config.space.constants, variables) for ops, args in genes])


def run_mggp(X, y, variables, config: MGGPConfig, rng: np.random.Generator,
             progress=None, rows=None) -> MGGPResult:
    """Run MGGP on ``X`` of shape (n_samples, n_variables) and ``y`` of shape (n_samples,).

    The best individual seen (quantised training RMSE, then complexity) is
    returned after refitting: identical genes merged, genes whose removal does
    not change the quantised RMSE dropped, coefficients snapped to 0 and +-1
    where that costs nothing (:func:`symid.sr.core._final.finalize`).  Once the fit
    is exact the run goes on for ``config.exact_generations`` generations, in
    which only simpler exact models can win, and stops.  A population whose best
    RMSE has not improved by 5 % in ``config.stall_generations`` generations is
    replaced by a new random one (*ours*, as SNGP restarts a stalled run).

    ``progress``, if given, is called as ``progress(generation, n_generations,
    rmse)`` after every generation.  Ctrl-C (``KeyboardInterrupt``) stops the run
    at the next generation boundary and returns the best model so far, with
    ``stopped_by == "interrupted"``.  ``rows``, if given, are the only rows the run
    works on (the estimator refits the winning model on all rows).  With a deadline
    (``config.deadline``, else ``config.time_limit`` from now) a generation starts
    only when its measured cost fits in the time left.
    """
    start = time.perf_counter()
    box, X, y = search_data(X, y, config, rows)
    pop = _Population(X, y, config, box)
    pop.reset(rng)
    cadence = _cadence(config, start, 0.0)
    archive = EliteArchive(config.tune_constants)
    try:
        best, history, stopped_by = _generations(pop, config, rng, progress, cadence,
                                                 archive, variables)
    except _Interrupted as stop:
        best, history, stopped_by = stop.best, stop.history, "interrupted"
    final = _final_model(pop, best, X, y, variables, config)
    fixed = set(_gene_trees([], config, variables))
    (trees, coef, intercept, rmse), tuning = tune_elites(
        final, archive, np.asarray(X, dtype=float), np.asarray(y, dtype=float), variables,
        pop.quantum, fixed, finalize,
        None if cadence is None else cadence.deadline.remaining, config.space.max_depth)
    counters = pop.counters
    return MGGPResult(
        features=tuple(trees), coefficients=coef, intercept=intercept, rmse=rmse,
        complexity=int(sum(t.size for t in trees)), history=tuple(history),
        n_generations=len(history), n_evaluations=int(counters[layout.N_EVALS]),
        seconds=time.perf_counter() - start, stopped_by=stopped_by,
        n_cache_hits=int(counters[layout.N_HITS]), n_cache_misses=int(counters[layout.N_MISSES]),
        n_search_rows=len(y),
        n_clock_checks=0 if cadence is None else cadence.n_checks,
        tuning=tuning if config.tune_constants else None)
