"""Compiled child search of bi-objective SNGP (coefficients: ``_tuning``).

:func:`iterate_child` is lines 11-18 of Algorithm 1: ``I`` single mutations of the
child's SNGP population, each kept unless the parent or the current child dominates
the result (objectives quantised as in SNGP; with equal objectives the simpler model
wins).  The mutation operators and the exact undo are SNGP's
(:mod:`symid.sr.sngp._kernels`); only the acceptance differs.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from symid.sr.bosngp._tuning import C_C, C_T, CX, QUANTUM, tune
from symid.sr.core._population import (
    SIZE,
    compute_cone,
    randbelow,
    refresh,
)
from symid.sr.sngp._kernels import (
    N_CONE,
    N_EVALS,
    N_FIXED,
    N_TERMINALS,
    N_VARS,
    OUTSIDE_CONE,
    P_FEATURE,
    REEVALUATED,
    keep_node_change,
    propose_node_change,
    undo_node_change,
)


@njit(cache=True, nogil=True)
def dominates(a, b, quantum):
    """Whether objective vector ``a`` dominates ``b`` (quantised; equal: simpler wins)."""
    at, ac = np.floor(a[C_T] / quantum), np.floor(a[C_C] / quantum)
    bt, bc = np.floor(b[C_T] / quantum), np.floor(b[C_C] / quantum)
    if at > bt or ac > bc:
        return False
    if at < bt or ac < bc:
        return True
    return a[CX] < b[CX]


@njit(cache=True, nogil=True)
def model_complexity(nodes, feat, theta):
    total = 0
    for j in range(feat.shape[0]):
        if theta[j + 1] != 0.0:
            total += nodes[SIZE, feat[j]]
    return total


@njit(cache=True, nogil=True)
def evaluate_model(nodes, values, feat, n_train, yc, cons, params, tw, theta, obj):
    """Tune the model's coefficients into ``theta`` and its objectives into ``obj``."""
    c_t, c_c = tune(values, feat, n_train, yc, cons, params, tw, theta)
    obj[C_T] = c_t if np.isfinite(c_t) else np.inf
    obj[C_C] = c_c if np.isfinite(c_c) else np.inf
    obj[CX] = model_complexity(nodes, feat, theta)


@njit(cache=True, nogil=True)
def _accept(parent, trial, child, quantum):
    return not dominates(parent, trial, quantum) and not dominates(child, trial, quantum)


@njit(cache=True, nogil=True)
def _try_feature(rng, nodes, flags, values, bounds, X, constants, feat, n_train, yc, cons,
                 params, tw, counters, cone_list, parent, obj, theta, trial_obj, trial_theta):
    n_vars = counters[N_VARS]
    n_terminals = counters[N_TERMINALS]
    n_fixed = counters[N_FIXED]
    if n_fixed >= feat.shape[0]:
        return False
    slot = n_fixed + randbelow(rng, feat.shape[0] - n_fixed)
    r = randbelow(rng, n_vars + nodes.shape[1] - n_terminals)
    target = r if r < n_vars else n_terminals + r - n_vars
    if target == feat[slot]:
        return False
    counters[N_EVALS] += refresh(nodes, flags, values, bounds, X, constants,
                                 target) * X.shape[0]
    old = feat[slot]
    feat[slot] = target
    evaluate_model(nodes, values, feat, n_train, yc, cons, params, tw, trial_theta, trial_obj)
    if _accept(parent, trial_obj, obj, params[QUANTUM]):
        obj[:] = trial_obj
        theta[:] = trial_theta
        counters[N_CONE] = compute_cone(nodes, flags, feat, n_terminals, cone_list)
        return True
    feat[slot] = old
    return False


@njit(cache=True, nogil=True)
def _try_node(rng, nodes, flags, values, bounds, X, constants, feat, func_ops, n_train, yc,
              cons, params, tw, state, counters, scratch, parent, obj, theta, trial_obj,
              trial_theta):
    """SNGP's node mutation (:func:`symid.sr.sngp._kernels.propose_node_change`), BO
    acceptance."""
    outcome, i, op, a0, a1, n, n_staled, evals = propose_node_change(
        rng, nodes, flags, values, bounds, X, constants, func_ops, state, counters, scratch)
    if outcome != REEVALUATED:
        return outcome == OUTSIDE_CONE
    counters[N_EVALS] += evals * X.shape[0]
    evaluate_model(nodes, values, feat, n_train, yc, cons, params, tw, trial_theta, trial_obj)
    if _accept(parent, trial_obj, obj, params[QUANTUM]):
        keep_node_change(flags, n, scratch)
        obj[:] = trial_obj
        theta[:] = trial_theta
        counters[N_CONE] = compute_cone(nodes, flags, feat, counters[N_TERMINALS], scratch[4])
        return True
    undo_node_change(nodes, flags, values, bounds, constants, i, op, a0, a1, n, n_staled,
                     scratch)
    return False


@njit(cache=True, nogil=True)
def iterate_child(rng, n_iterations, nodes, flags, values, bounds, X, constants, feat,
                  func_ops, n_train, yc, cons, params, tw, state, counters, scratch, parent,
                  obj, theta, trial_obj, trial_theta):
    """Lines 11-18 of Algorithm 1 on a clone of the parent; returns the mutations kept."""
    kept = 0
    cone_list = scratch[4]
    for _ in range(n_iterations):
        if rng.random() < state[P_FEATURE]:
            ok = _try_feature(rng, nodes, flags, values, bounds, X, constants, feat, n_train,
                              yc, cons, params, tw, counters, cone_list, parent, obj, theta,
                              trial_obj, trial_theta)
        else:
            ok = _try_node(rng, nodes, flags, values, bounds, X, constants, feat, func_ops,
                           n_train, yc, cons, params, tw, state, counters, scratch, parent,
                           obj, theta, trial_obj, trial_theta)
        kept += ok
    return kept
