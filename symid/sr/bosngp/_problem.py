"""One BOSNGP run's problem (data, constraints, scratch) and its models: new models,
children, objectives."""

from __future__ import annotations

import numpy as np

from symid.sr.bosngp import _kernels as bk
from symid.sr.bosngp import _tuning as tuning
from symid.sr.bosngp._config import BOConfig
from symid.sr.core import _nsga as _nsga
from symid.sr.core._final import QUANTUM_REL, search_box
from symid.sr.core._population import (
    compute_cone,
    evaluate_all,
    init_population,
    new_bounds,
    new_population,
)
from symid.sr.sngp import _kernels as ls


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
        self.constants = np.asarray(config.space.constants, dtype=np.float64)
        self.n_terminals = self.n_vars + self.constants.shape[0]
        n_functions = config.population_size if config.space.max_depth > 1 else 0
        self.n_nodes = self.n_terminals + n_functions
        self.func_ops = np.asarray(config.space.opcodes, dtype=np.int64)
        self.n_feat = config.n_features + config.space.n_fixed
        self.state = np.zeros(7)
        self.state[[ls.P_FEATURE, ls.P_CONE, ls.P_TERMINAL]] = (
            config.p_feature if n_functions else 1.0, config.p_cone, config.p_terminal)
        self.config = config

    def tune_work(self) -> tuple:
        return tuning.TuneWork(self.n_feat, self.n_cons, self.n_train).arrays()

    def scratch(self) -> tuple:
        return ls.Workspace(self.n_nodes, self.X.shape[0], self.n_feat).scratch()


class _Model:
    """One phase-I model: an SNGP population and the features it uses."""

    __slots__ = ("nodes", "flags", "values", "bounds", "feat", "theta", "obj", "counters",
                 "ancestor")

    nodes: np.ndarray
    flags: np.ndarray
    values: np.ndarray
    bounds: np.ndarray
    feat: np.ndarray
    theta: np.ndarray
    obj: np.ndarray
    counters: np.ndarray
    ancestor: int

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
                    cfg.space.max_depth, cfg.p_terminal, m.bounds, prob.constants)
    n_eval = evaluate_all(m.nodes, m.flags, m.values, m.bounds, prob.X, prob.constants)
    targets = np.concatenate([np.arange(prob.n_vars), np.arange(prob.n_terminals, prob.n_nodes)])
    m.feat = rng.choice(targets, size=prob.n_feat).astype(np.int64)
    m.feat[:cfg.space.n_fixed] = np.arange(prob.n_vars - cfg.space.n_fixed, prob.n_vars)
    m.counters = np.zeros(ls.N_COUNTERS, dtype=np.int64)
    m.counters[[ls.N_VARS, ls.N_TERMINALS, ls.MAX_DEPTH, ls.N_FIXED]] = (
        prob.n_vars, prob.n_terminals, cfg.space.max_depth, cfg.space.n_fixed)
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
