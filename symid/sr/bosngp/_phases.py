"""The two phases of a BOSNGP run: phase I (``M`` SNGP models, the NSGA-II merge with the
ancestor limit) and phase II (models over a pool of frozen features)."""

from __future__ import annotations

import numpy as np

from symid.expr import Expr, tree_from_nodes
from symid.sr.bosngp import _kernels as bk
from symid.sr.bosngp._problem import _grow_child, _Model, _new_model, _objectives, _Problem
from symid.sr.core import _nsga as _nsga
from symid.sr.core._budget import Cadence
from symid.sr.core._population import (
    SIZE,
)
from symid.sr.sngp import _kernels as ls


class _Phase1:
    """The mutation-based phase; ``population`` holds the current ``M`` models."""

    def __init__(self, prob: _Problem, rng, cadence: Cadence | None = None):
        self.prob = prob
        cfg = prob.config
        n_workers = max(1, min(cfg.n_jobs, cfg.n_models))
        self.works = [(prob.tune_work(), prob.scratch()) for _ in range(n_workers)]
        self.evals = 0
        self.model_evals = 0
        self.population: list[_Model] = []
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
        rows: list[np.ndarray] = []
        trees: list[Expr] = []
        self.models = []
        fixed = prob.config.space.n_fixed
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

    feat: np.ndarray
    theta: np.ndarray
    obj: np.ndarray
    ancestor: int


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
