"""One bi-objective SNGP run: Algorithm 1 of Kubalik, Derner & Babuska (2021).

Phase I evolves ``M`` models, each its own SNGP population: every generation, ``M``
parents chosen by binary tournament are cloned, each clone takes ``I`` single SNGP
mutations accepted unless the parent or the current clone dominates the result
(:func:`symid.sr._bo_kernels.iterate_child`), and the NSGA-II merge with the ancestor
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
from dataclasses import dataclass, field

import numpy as np

from symid.expr import Expr, tree_from_nodes
from symid.sr import _bo_kernels as bk
from symid.sr import _local_search as ls
from symid.sr import _nsga
from symid.sr._budget import Cadence, Deadline
from symid.sr._population import (
    SIZE,
    compute_cone,
    evaluate_all,
    init_population,
    new_bounds,
    new_population,
)
from symid.sr._search import QUANTUM_REL, search_box


@dataclass(frozen=True)
class BOConfig:
    """Settings of one bi-objective SNGP run (see :class:`symid.sr.BOSNGPRegressor`)."""

    opcodes: tuple[int, ...]
    constants: tuple[float, ...] = (0.5, 1.0, 2.0)
    n_features: int = 10
    n_fixed: int = 0
    max_depth: int = 7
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
    #: features must be safe on the training box plus this margin (None: no check)
    domain_margin: float | None = 0.1
    #: that box, ``(lower, upper)``, when the run sees only some of the training rows
    domain_box: tuple | None = None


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


class _Problem:
    """Training data and constraint points of a run, laid out for the kernels."""

    def __init__(self, X, y, stacked, config: BOConfig):
        self.n_train = X.shape[0]
        # the box of the training rows: constraint points may lie beyond it
        self.box = search_box(X, config)
        self.X = np.ascontiguousarray(np.vstack([X, stacked.points]), dtype=np.float64)
        self.n_vars = X.shape[1]
        self.y_mean = float(np.mean(y))
        self.yc = np.ascontiguousarray(y - self.y_mean, dtype=np.float64)
        y_scale = max(float(np.std(y)), 1e-300)
        self.quantum = QUANTUM_REL * y_scale
        self.params = np.array([self.quantum, self.y_mean])
        # equality rows first: the coefficient tuning forms their system once
        order = np.argsort(stacked.positive, kind="stable")
        self.cons = (np.ascontiguousarray(stacked.p[order], dtype=np.int64),
                     np.ascontiguousarray(stacked.q[order], dtype=np.int64),
                     np.ascontiguousarray(stacked.wp[order], dtype=np.float64),
                     np.ascontiguousarray(stacked.wq[order], dtype=np.float64),
                     np.ascontiguousarray(stacked.c[order], dtype=np.float64),
                     np.ascontiguousarray(stacked.positive[order], dtype=np.bool_))
        self.n_cons = stacked.n_samples
        self.constants = np.asarray(config.constants, dtype=np.float64)
        self.n_terminals = self.n_vars + self.constants.shape[0]
        n_functions = config.population_size if config.max_depth > 1 else 0
        self.n_nodes = self.n_terminals + n_functions
        self.func_ops = np.asarray(config.opcodes, dtype=np.int64)
        self.n_feat = config.n_features + config.n_fixed
        self.state = np.zeros(7)
        self.state[[ls.P_FEATURE, ls.P_CONE, ls.P_TERMINAL]] = (
            config.p_feature if n_functions else 1.0, config.p_cone, config.p_terminal)
        self.config = config

    def tune_work(self) -> tuple:
        return bk.TuneWork(self.n_feat, self.n_cons, self.n_train).arrays()

    def scratch(self) -> tuple:
        return ls.Workspace(self.n_nodes, self.X.shape[0], self.n_feat).scratch()


class _Model:
    """One phase-I model: an SNGP population and the features it uses."""

    __slots__ = ("nodes", "flags", "values", "bounds", "feat", "theta", "obj", "counters",
                 "ancestor")

    def clone(self) -> _Model:
        other = _Model.__new__(_Model)
        for name in self.__slots__:
            value = getattr(self, name)
            setattr(other, name, value.copy() if isinstance(value, np.ndarray) else value)
        return other


def _new_model(prob: _Problem, rng, ancestor: int, tw) -> tuple[_Model, int]:
    cfg = prob.config
    m = _Model()
    m.nodes, m.flags, m.values = new_population(prob.n_nodes, prob.X.shape[0])
    m.bounds = new_bounds(prob.n_nodes, prob.box)
    init_population(rng, m.nodes, prob.n_vars, prob.constants.shape[0], prob.func_ops,
                    cfg.max_depth, cfg.p_terminal, m.bounds, prob.constants)
    n_eval = evaluate_all(m.nodes, m.flags, m.values, m.bounds, prob.X, prob.constants)
    targets = np.concatenate([np.arange(prob.n_vars), np.arange(prob.n_terminals, prob.n_nodes)])
    m.feat = rng.choice(targets, size=prob.n_feat).astype(np.int64)
    m.feat[:cfg.n_fixed] = np.arange(prob.n_vars - cfg.n_fixed, prob.n_vars)
    m.counters = np.zeros(ls.N_COUNTERS, dtype=np.int64)
    m.counters[[ls.N_VARS, ls.N_TERMINALS, ls.MAX_DEPTH, ls.N_FIXED]] = (
        prob.n_vars, prob.n_terminals, cfg.max_depth, cfg.n_fixed)
    m.theta = np.zeros(prob.n_feat + 1)
    m.obj = np.zeros(3)
    m.ancestor = ancestor
    bk.evaluate_model(m.nodes, m.values, m.feat, prob.n_train, prob.yc, prob.cons, prob.params,
                      tw, m.theta, m.obj)
    return m, n_eval * prob.X.shape[0]


def _grow_child(prob: _Problem, parent: _Model, rng, tw, scratch) -> _Model:
    child = parent.clone()
    child.counters[ls.N_EVALS] = 0
    child.counters[ls.N_CONE] = compute_cone(child.nodes, child.flags, child.feat,
                                             prob.n_terminals, scratch[4])
    trial_obj, trial_theta = np.zeros(3), np.zeros(prob.n_feat + 1)
    bk.iterate_child(rng, prob.config.n_iterations, child.nodes, child.flags, child.values,
                     child.bounds, prob.X, prob.constants, child.feat, prob.func_ops,
                     prob.n_train, prob.yc, prob.cons, prob.params, tw, prob.state,
                     child.counters, scratch, parent.obj, child.obj, child.theta, trial_obj,
                     trial_theta)
    return child


def _objectives(models) -> np.ndarray:
    return np.array([m.obj for m in models])


class _Phase1:
    """The mutation-based phase; ``population`` holds the current ``M`` models."""

    def __init__(self, prob: _Problem, rng, cadence: Cadence | None = None):
        self.prob = prob
        cfg = prob.config
        n_workers = max(1, min(cfg.n_jobs, cfg.n_models))
        self.works = [(prob.tune_work(), prob.scratch()) for _ in range(n_workers)]
        self.evals = 0
        self.model_evals = 0
        self.population = []
        # with a deadline, the initial models after the first two are made while time
        # is left (each costs an evaluation of its whole population on every row)
        self._add_models(rng, 2)
        if cadence is None:
            self._add_models(rng, cfg.n_models - 2)
        else:
            cadence.run(cfg.n_models - 2, lambda k: self._add_models(rng, k))

    def _add_models(self, rng, k: int) -> None:
        for _ in range(k):
            model, n = _new_model(self.prob, rng, len(self.population), self.works[0][0])
            self.population.append(model)
            self.evals += n
            self.model_evals += 1

    def generation(self, rng, pool, cadence: Cadence | None = None) -> bool:
        """One generation; with a ``cadence`` the children are grown while time is left
        (those grown join the merge).  Returns False when the time cut it short."""
        prob, cfg = self.prob, self.prob.config
        obj = _nsga.quantised(_objectives(self.population), prob.quantum)
        rank = _nsga.fronts(obj)
        dist = _nsga.crowding(obj, rank)
        parents = [self.population[_nsga.tournament(rng, rank, dist)]
                   for _ in range(cfg.n_models)]
        rngs = rng.spawn(cfg.n_models)
        children = self._run(parents, rngs, pool, cadence)
        for child in children:
            self.evals += int(child.counters[ls.N_EVALS])
        self.model_evals += len(children) * cfg.n_iterations
        if children:
            self._merge(children)
        return len(children) == cfg.n_models

    def _merge(self, children) -> None:
        prob, cfg = self.prob, self.prob.config
        both = self.population + children
        keep = _nsga.merge(_nsga.quantised(_objectives(both), prob.quantum),
                           np.array([m.ancestor for m in both]), cfg.n_models,
                           cfg.ancestor_limit)
        self.population = [both[i] for i in keep]

    def _run(self, parents, rngs, pool, cadence) -> list[_Model]:
        n_workers = len(self.works)
        if pool is None or n_workers == 1:
            tw, scratch = self.works[0]
            if cadence is None:
                return [_grow_child(self.prob, p, r, tw, scratch)
                        for p, r in zip(parents, rngs, strict=True)]
            out: list = []

            def grow(k):
                for _ in range(k):
                    i = len(out)
                    out.append(_grow_child(self.prob, parents[i], rngs[i], tw, scratch))

            cadence.run(len(parents), grow)
            return out
        groups = [list(range(w, len(parents), n_workers)) for w in range(n_workers)]
        deadline = None if cadence is None else cadence.deadline

        def work(w):
            tw, scratch = self.works[w]
            grown = []
            for i in groups[w]:
                if deadline is not None and deadline.expired(cadence.reserve):
                    break
                grown.append(_grow_child(self.prob, parents[i], rngs[i], tw, scratch))
            return grown

        out = [None] * len(parents)
        for w, children in enumerate(pool.map(work, range(n_workers))):
            for i, child in zip(groups[w], children, strict=False):
                out[i] = child
        # keep the children in order up to the first one missing
        grown = []
        for child in out:
            if child is None:
                break
            grown.append(child)
        return grown


class _FeaturePool:
    """Frozen features of the phase-I models (Fig. 2a): value rows, trees and sizes."""

    def __init__(self, prob: _Problem, population, variables):
        index: dict[Expr, int] = {}
        rows, trees = [], []
        self.models = []
        fixed = prob.config.n_fixed
        self.fixed: list[int] = []
        for m in population:
            members = []
            for j in range(prob.n_feat):
                if m.theta[j + 1] == 0.0 and j >= fixed:
                    continue
                tree = tree_from_nodes(m.nodes[0], m.nodes[1], m.nodes[2], prob.constants,
                                       variables, m.feat[j])
                if tree not in index:
                    index[tree] = len(trees)
                    trees.append(tree)
                    rows.append(m.values[m.feat[j]])
                k = index[tree]
                if j < fixed and k not in self.fixed:
                    self.fixed.append(k)
                if k not in members:
                    members.append(k)
            self.models.append((members, m.ancestor))
        self.trees = trees
        self.values = np.ascontiguousarray(np.array(rows), dtype=np.float64)
        self.nodes = np.zeros((5, len(trees)), dtype=np.int64)
        self.nodes[SIZE] = [t.size for t in trees]
        self.free = [k for k in range(len(trees)) if k not in self.fixed]


class _MixModel:
    __slots__ = ("feat", "theta", "obj", "ancestor")


class _Phase2:
    """The feature-mixing phase (lines 22-38 of Algorithm 1)."""

    def __init__(self, prob: _Problem, pool: _FeaturePool):
        self.prob, self.pool = prob, pool
        self.tw = prob.tune_work()
        self.model_evals = 0
        self.population = [self._evaluate(members, a) for members, a in pool.models]

    def _evaluate(self, members, ancestor) -> _MixModel:
        m = _MixModel()
        m.feat = np.asarray(members, dtype=np.int64)
        m.theta = np.zeros(self.prob.n_feat + 1)
        m.obj = np.zeros(3)
        m.ancestor = ancestor
        bk.evaluate_model(self.pool.nodes, self.pool.values, m.feat, self.prob.n_train,
                          self.prob.yc, self.prob.cons, self.prob.params, self.tw, m.theta,
                          m.obj)
        self.model_evals += 1
        return m

    def _with_fixed(self, free) -> list[int]:
        return list(self.pool.fixed) + [k for k in free if k not in self.pool.fixed]

    def _children(self, rng, p1: _MixModel, p2: _MixModel) -> list[list[int]]:
        n_f = self.prob.config.n_features
        free1 = [k for k in p1.feat.tolist() if k not in self.pool.fixed]
        union = sorted(set(free1) | {k for k in p2.feat.tolist() if k not in self.pool.fixed})
        kids = []
        if union:
            k = int(rng.integers(1, n_f + 1))
            pick = rng.choice(union, size=min(k, len(union)), replace=False)
            kids.append(self._with_fixed(sorted(int(v) for v in pick)))
        others = [k for k in self.pool.free if k not in free1]
        if len(free1) < n_f and others:
            kids.append(self._with_fixed(free1 + [int(rng.choice(others))]))
        if free1 and others:
            out = int(rng.integers(len(free1)))
            kids.append(self._with_fixed(free1[:out] + [int(rng.choice(others))]
                                         + free1[out + 1:]))
        if len(free1) > 1:
            out = int(rng.integers(len(free1)))
            kids.append(self._with_fixed(free1[:out] + free1[out + 1:]))
        return kids

    def generation(self, rng, _pool=None) -> None:
        cfg, prob = self.prob.config, self.prob
        obj = _nsga.quantised(_objectives(self.population), prob.quantum)
        rank = _nsga.fronts(obj)
        dist = _nsga.crowding(obj, rank)
        inter: list[_MixModel] = []
        while len(inter) < cfg.n_models:
            p1 = self.population[_nsga.tournament(rng, rank, dist)]
            p2 = self.population[int(rng.integers(len(self.population)))]
            kids = self._children(rng, p1, p2)
            if not kids:
                break
            inter.extend(self._evaluate(k, p1.ancestor) for k in kids)
        both = self.population + inter
        keep = _nsga.merge(_nsga.quantised(_objectives(both), prob.quantum),
                           np.array([m.ancestor for m in both]), cfg.n_models,
                           cfg.ancestor_limit)
        self.population = [both[i] for i in keep]


def _candidate(prob: _Problem, trees, rows, theta, obj, phase, ancestor) -> RawCandidate:
    """The model ``y_mean + b0' + sum beta_j (F_j - mean_j)`` in plain form."""
    keep = [j for j in range(len(trees)) if theta[j + 1] != 0.0]
    coef = np.array([theta[j + 1] for j in keep])
    means = np.array([rows[j][:prob.n_train].mean() for j in keep])
    b0 = prob.y_mean + theta[0] - float(coef @ means) if keep else prob.y_mean + theta[0]
    return RawCandidate(tuple(trees[j] for j in keep), coef, float(b0), float(obj[bk.C_T]),
                        float(obj[bk.C_C]), phase, int(ancestor))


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
        history.append(float(min(m.obj[bk.C_T] for m in pop)))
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
