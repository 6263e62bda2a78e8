"""One bi-objective SNGP run: Algorithm 1 of Kubalik, Derner & Babuska (2021).

Phase I evolves ``M`` models, each its own SNGP population: every generation, ``M``
parents chosen by binary tournament are cloned, each clone takes ``I`` single SNGP
mutations accepted unless the parent or the current clone dominates the result
(:func:`symid.sr.bosngp._kernels.iterate_child`), and the NSGA-II merge with the ancestor
limit ``A`` keeps ``M`` of the ``2M`` models.  Phase II (``phases=2``) freezes the
features of the phase-I models into a pool and evolves models that are sets of pool
features by crossover and add / replace / remove feature.  The run returns every
final model of both phases with its objectives ``(C_t, C_c)``.

*Ours*: a child mutation is one SNGP successor mutation (the paper's "sequence of
mutations" is the ``I`` of them); children of a generation are independent, so they
run on threads with one random generator each, spawned from the run's generator in a
fixed order -- the result does not depend on ``n_jobs``.
"""

from __future__ import annotations

import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from symid.expr import tree_from_nodes
from symid.sr.bosngp import _tuning as tuning
from symid.sr.bosngp._config import BOConfig, BOResult, RawCandidate
from symid.sr.bosngp._phases import _FeaturePool, _Phase1, _Phase2
from symid.sr.bosngp._problem import _Problem
from symid.sr.core import _nsga as _nsga
from symid.sr.core._budget import Cadence, Deadline


def _candidate(prob: _Problem, trees, rows, theta, obj, phase, ancestor) -> RawCandidate:
    """The model ``y_mean + b0' + sum beta_j (F_j - mean_j)`` in plain form."""
    keep = [j for j in range(len(trees)) if theta[j + 1] != 0.0]
    coef = np.array([theta[j + 1] for j in keep])
    means = np.array([rows[j][:prob.n_train].mean() for j in keep])
    b0 = prob.y_mean + theta[0] - float(coef @ means) if keep else prob.y_mean + theta[0]
    return RawCandidate(tuple(trees[j] for j in keep), coef, float(b0), float(obj[tuning.C_T]),
                        float(obj[tuning.C_C]), phase, int(ancestor))


def _phase1_candidates(prob, population, variables) -> list[RawCandidate]:
    out = []
    for m in population:
        trees = [tree_from_nodes(m.nodes[0], m.nodes[1], m.nodes[2], prob.constants, variables,
                                 m.feat[j]) for j in range(prob.n_feat)]
        rows = [m.values[m.feat[j]] for j in range(prob.n_feat)]
        out.append(_candidate(prob, trees, rows, m.theta, m.obj, 1, m.ancestor))
    return out


def _phase2_candidates(prob, pool: _FeaturePool, population) -> list[RawCandidate]:
    out = []
    for m in population:
        trees = [pool.trees[k] for k in m.feat]
        rows = [pool.values[k] for k in m.feat]
        out.append(_candidate(prob, trees, rows, m.theta, m.obj, 2, m.ancestor))
    return out


def _unique(candidates) -> list[RawCandidate]:
    seen, out = set(), []
    for c in candidates:
        key = (tuple(sorted(str(t) for t in c.features)), round(c.c_t, 12), round(c.c_c, 12))
        if key not in seen:
            seen.add(key)
            out.append(c)
    return out


PHASE2_WEIGHT = 0.25
"""Cost of a phase-II generation in phase-I generations, for sharing the budget (*ours*:
a mixing generation tunes coefficients only, no SNGP mutation; measured lower still)."""


def _cadences(config: BOConfig, start: float):
    """Clock schedules of the two phases (None without a time limit): phase I may use the
    share ``G_I / (G_I + PHASE2_WEIGHT * G_II)`` of the budget, phase II what is left."""
    deadline = config.deadline
    if deadline is None and config.time_limit is not None:
        deadline = Deadline(start + config.time_limit, config.time_limit)
    if deadline is None or not deadline.limited:
        return None, None
    g1, g2 = config.n_generations, config.n_mixing_generations
    share = g1 / max(1e-9, g1 + PHASE2_WEIGHT * g2) if g1 else 0.0
    first = Deadline(time.perf_counter() + share * deadline.remaining(),
                     share * (deadline.budget or 0.0))
    return Cadence(first), Cadence(deadline)


def _phase_loop(phase, n_generations, rng, executor, cadence, tick) -> bool:
    """Run the generations of one phase; False when the time stopped it."""
    for _ in range(n_generations):
        if cadence is None:
            phase.generation(rng, executor)
        elif isinstance(phase, _Phase1):
            if not phase.generation(rng, executor, cadence):
                return False
        elif cadence.run(1, lambda _: phase.generation(rng)) == 0:
            return False
        tick()
    return True


def run_bosngp(X, y, variables, constraints, config: BOConfig, rng: np.random.Generator,
               progress=None) -> BOResult:
    """Run Algorithm 1 on ``X`` (n_samples, n_variables), ``y`` and the stacked constraints.

    ``constraints`` is a :class:`symid.prior.StackedConstraints` over ``variables``.
    ``progress(generation, n_generations, best_c_t)`` is called after each generation;
    Ctrl-C ends the run after the current generation, with what the run has so far.
    With a deadline (``config.deadline``, else ``config.time_limit`` from now) phase I
    grows children while its share of the budget lasts (a generation cut short merges
    the children grown), then phase II runs its generations while time is left.
    """
    start = time.perf_counter()
    prob = _Problem(np.asarray(X, dtype=np.float64), np.asarray(y, dtype=np.float64),
                    constraints, config)
    total = config.n_generations + config.n_mixing_generations
    stopped_by = "generations"
    cadences = _cadences(config, start)
    phase1 = _Phase1(prob, rng, cadences[0])
    phase2 = None
    history: list[float] = []

    def tick():
        pop = phase2.population if phase2 is not None else phase1.population
        history.append(float(min(m.obj[tuning.C_T] for m in pop)))
        if progress is not None:
            progress(len(history), total, history[-1])

    executor = ThreadPoolExecutor(len(phase1.works)) if len(phase1.works) > 1 else None
    try:
        if not _phase_loop(phase1, config.n_generations, rng, executor, cadences[0], tick):
            stopped_by = "time_limit"
        t1 = time.perf_counter() - start
        if config.n_mixing_generations > 0 and not (
                cadences[1] is not None and cadences[1].deadline.expired()):
            phase2 = _Phase2(prob, _FeaturePool(prob, phase1.population, variables))
            if not _phase_loop(phase2, config.n_mixing_generations, rng, None, cadences[1],
                               tick):
                stopped_by = "time_limit"
        elif config.n_mixing_generations > 0:
            stopped_by = "time_limit"
    except KeyboardInterrupt:
        stopped_by = "interrupted"
        t1 = time.perf_counter() - start if phase2 is None else t1
    finally:
        if executor is not None:
            executor.shutdown()
    candidates = _phase1_candidates(prob, phase1.population, variables)
    n_model_evals = phase1.model_evals
    if phase2 is not None:
        candidates += _phase2_candidates(prob, phase2.pool, phase2.population)
        n_model_evals += phase2.model_evals
    seconds = time.perf_counter() - start
    checks = sum(c.n_checks for c in cadences if c is not None)
    return BOResult(tuple(_unique(candidates)), int(phase1.evals), int(n_model_evals), seconds,
                    (t1, seconds - t1), stopped_by, tuple(history), prob.n_train, checks)
