"""SNGP's first-improvement local search, compiled.

One generation applies one successor mutation -- re-point a feature, change an
operand of a function node, or change its function -- re-evaluates only the
changed nodes the model uses, updates the least-squares system for the
changed feature columns and keeps the change when the objective does not get
worse.  The objective is the training RMSE, quantised to ``q``, ties broken by
lower complexity (total size of the model's feature trees).  A rejected change
is undone exactly: structure, cached rows and enclosures, stale flags and the Gram
system.  A node unsafe on the training box (:mod:`symid.expr._domain`) has a ``nan``
row, so the least squares never uses it as a feature.

The whole epoch runs in compiled code; Python only sees epoch boundaries.

Compile time (the first fit compiles all of this): numba links every compiled callee
into its caller and LLVM optimises and generates the whole linked module again at each
level, so the helpers that one mutation calls once (``inline="always"``) are compiled
as part of :func:`run_generations` instead of each as a level of its own, and arrays
are copied by explicit loops, not slice assignments (those compile numba's
shape-mismatch message, string formatting included).
"""

import numpy as np
from numba import njit

from symid.sr.core._lstsq import solve, update_gram_row
from symid.sr.core._population import (
    A0,
    A1,
    CONE,
    DEPTH,
    MARK,
    OP,
    SIZE,
    STALE,
    compute_cone,
    eval_node,
    is_binary,
    node_bounds,
    node_shape,
    pick_operand,
    randbelow,
    refresh,
)

# indices into the float64 ``state`` vector
RMSE, COMPLEXITY, QUANTUM, Y_SCALE, P_FEATURE, P_CONE, P_TERMINAL = 0, 1, 2, 3, 4, 5, 6
BACKUP_ROWS = 128

# indices into the int64 ``counters`` vector
N_EVALS, N_GENS, N_ACCEPTED, N_CONE, N_VARS, N_TERMINALS, MAX_DEPTH, N_FIXED = range(8)
N_COUNTERS = 8


@njit(cache=True, nogil=True)
def complexity(nodes, feat, kept):
    total = 0
    for j in range(feat.shape[0]):
        if kept[j]:
            total += nodes[SIZE, feat[j]]
    return total


@njit(cache=True, nogil=True)
def not_worse(rmse, cx, state):
    q = state[QUANTUM]
    new_key = np.floor(rmse / q)
    old_key = np.floor(state[RMSE] / q)
    return new_key < old_key or (new_key == old_key and cx <= state[COMPLEXITY])


class Workspace:
    """Plain holder of the arrays one search needs (built in Python, unpacked for numba)."""

    def __init__(self, n_nodes, n_samples, n_features):
        nf = n_features
        self.G = np.zeros((nf, nf))
        self.Fy = np.zeros(nf)
        self.means = np.zeros(nf)
        self.colok = np.zeros(nf, dtype=np.bool_)
        self.coef = np.zeros(nf)
        self.kept = np.zeros(nf, dtype=np.bool_)
        self.lsq_work = np.zeros((nf + 4, nf))
        self.residual = np.zeros(n_samples)
        self.saved_G = np.zeros((nf, nf))
        self.saved_vec = np.zeros((4, nf))
        self.saved_ok = np.zeros((2, nf), dtype=np.bool_)
        # old rows of the changed cone nodes of one mutation; a mutation that
        # would change more cone nodes than this is rejected (it almost never is)
        self.backup = np.zeros((min(n_nodes, BACKUP_ROWS), n_samples))
        self.changed = np.zeros(n_nodes, dtype=np.int64)
        self.old_shape = np.zeros((2, n_nodes), dtype=np.int64)
        self.staled = np.zeros(n_nodes, dtype=np.int64)
        self.cone_list = np.zeros(n_nodes, dtype=np.int64)

    def lsq(self):
        return (self.G, self.Fy, self.means, self.colok, self.coef, self.kept,
                self.lsq_work, self.residual, self.saved_G, self.saved_vec, self.saved_ok)

    def scratch(self):
        return self.backup, self.changed, self.old_shape, self.staled, self.cone_list


@njit(cache=True, nogil=True, inline="always")
def _save_lsq(lsq):
    G, Fy, means, colok, coef, kept, _, _, saved_G, saved_vec, saved_ok = lsq
    nf = Fy.shape[0]
    for j in range(nf):
        for k in range(nf):
            saved_G[j, k] = G[j, k]
        saved_vec[0, j] = Fy[j]
        saved_vec[1, j] = means[j]
        saved_vec[2, j] = coef[j]
        saved_ok[0, j] = colok[j]
        saved_ok[1, j] = kept[j]


@njit(cache=True, nogil=True, inline="always")
def _restore_lsq(lsq):
    G, Fy, means, colok, coef, kept, _, _, saved_G, saved_vec, saved_ok = lsq
    nf = Fy.shape[0]
    for j in range(nf):
        for k in range(nf):
            G[j, k] = saved_G[j, k]
        Fy[j] = saved_vec[0, j]
        means[j] = saved_vec[1, j]
        coef[j] = saved_vec[2, j]
        colok[j] = saved_ok[0, j]
        kept[j] = saved_ok[1, j]


@njit(cache=True, nogil=True)
def fit_all_rows(values, feat, yc, lsq, state):
    """Build the Gram system for every feature slot and solve it; returns the RMSE."""
    G, Fy, means, colok, coef, kept, work, r = lsq[:8]
    for j in range(feat.shape[0]):
        update_gram_row(values, feat, j, yc, G, Fy, means, colok)
    return solve(values, feat, yc, state[Y_SCALE], G, Fy, means, colok, coef, kept, work, r,
                 np.inf)


@njit(cache=True, nogil=True, inline="always")
def _try_model(values, nodes, feat, yc, lsq, state):
    """Solve the (already updated) Gram system; say whether the model is not worse."""
    G, Fy, means, colok, coef, kept, work, r = lsq[:8]
    rmse = solve(values, feat, yc, state[Y_SCALE], G, Fy, means, colok, coef, kept, work, r,
                 state[RMSE] + state[QUANTUM])
    cx = complexity(nodes, feat, kept)
    if not_worse(rmse, cx, state):
        state[RMSE] = rmse
        state[COMPLEXITY] = cx
        return True
    return False


@njit(cache=True, nogil=True, inline="always")
def mutate_feature(rng, nodes, flags, values, bounds, X, constants, feat, yc, lsq, state,
                   counters, cone_list):
    """Re-point one feature to a random variable or function node.

    The first ``counters[N_FIXED]`` slots hold prior features and never move.
    """
    n_vars = counters[N_VARS]
    n_terminals = counters[N_TERMINALS]
    n_nodes = nodes.shape[1]
    n_fixed = counters[N_FIXED]
    if n_fixed >= feat.shape[0]:
        return False
    slot = n_fixed + randbelow(rng, feat.shape[0] - n_fixed)
    t = randbelow(rng, n_vars + n_nodes - n_terminals)
    target = t if t < n_vars else n_terminals + t - n_vars
    if target == feat[slot]:
        return False
    counters[N_EVALS] += refresh(nodes, flags, values, bounds, X, constants,
                                 target) * yc.shape[0]
    _save_lsq(lsq)
    old = feat[slot]
    feat[slot] = target
    G, Fy, means, colok = lsq[:4]
    update_gram_row(values, feat, slot, yc, G, Fy, means, colok)
    if _try_model(values, nodes, feat, yc, lsq, state):
        counters[N_CONE] = compute_cone(nodes, flags, feat, n_terminals, cone_list)
        return True
    feat[slot] = old
    _restore_lsq(lsq)
    return False


@njit(cache=True, nogil=True)
def _propagate_shape(nodes, flags, i, changed, old_shape, max_depth):
    """Mark ``i`` and its dependents, update their depth and size.

    Returns the number of marked nodes, or ``-n - 1`` when some depth exceeds
    ``max_depth`` (the caller undoes the ``n`` recorded nodes).
    """
    n = 0
    for k in range(i, nodes.shape[1]):
        if k > i:
            # a unary node keeps A1 == A0, so no opcode test is needed here
            if not (flags[MARK, nodes[A0, k]] | flags[MARK, nodes[A1, k]]):
                continue
        flags[MARK, k] = True
        changed[n] = k
        old_shape[0, n] = nodes[DEPTH, k]
        old_shape[1, n] = nodes[SIZE, k]
        n += 1
        node_shape(nodes, k)
        if nodes[DEPTH, k] > max_depth:
            return -n - 1
    return n


@njit(cache=True, nogil=True)
def _undo_shape(nodes, flags, changed, old_shape, n):
    for p in range(n):
        k = changed[p]
        nodes[DEPTH, k] = old_shape[0, p]
        nodes[SIZE, k] = old_shape[1, p]
        flags[MARK, k] = False


@njit(cache=True, nogil=True)
def _change_node(rng, nodes, i, func_ops, n_terminals, max_depth, p_terminal):
    """Apply a random operand or function change to node ``i`` in place."""
    op = nodes[OP, i]
    if rng.random() < 0.5 or func_ops.shape[0] == 1:
        if is_binary(op) and rng.random() < 0.5:
            nodes[A1, i] = pick_operand(rng, nodes, i, n_terminals, max_depth, p_terminal)
        else:
            nodes[A0, i] = pick_operand(rng, nodes, i, n_terminals, max_depth, p_terminal)
            if not is_binary(op):
                nodes[A1, i] = nodes[A0, i]
        return
    new_op = func_ops[randbelow(rng, func_ops.shape[0])]
    if new_op == op:
        at = 0
        while func_ops[at] != op:
            at += 1
        new_op = func_ops[(1 + randbelow(rng, func_ops.shape[0] - 1) + at) % func_ops.shape[0]]
    if is_binary(new_op) and not is_binary(op):
        nodes[A1, i] = pick_operand(rng, nodes, i, n_terminals, max_depth, p_terminal)
    elif not is_binary(new_op):
        nodes[A1, i] = nodes[A0, i]
    nodes[OP, i] = new_op


@njit(cache=True, nogil=True, inline="always")
def _reevaluate(nodes, flags, values, bounds, X, constants, i, n, scratch):
    """After a change at cone node ``i``: evaluate the changed cone nodes, stale the rest.

    Returns ``(n_staled, n_evaluated)``; the old rows of the changed cone nodes
    are kept in ``backup``, in the order of ``changed``.
    """
    backup, changed, _, staled, _ = scratch
    refreshed = refresh(nodes, flags, values, bounds, X, constants, nodes[A0, i])
    if is_binary(nodes[OP, i]):
        refreshed += refresh(nodes, flags, values, bounds, X, constants, nodes[A1, i])
    n_rows = 0
    n_staled = 0
    for p in range(n):
        k = changed[p]
        if flags[CONE, k]:
            for s in range(values.shape[1]):
                backup[n_rows, s] = values[k, s]
            eval_node(nodes, values, bounds, X, constants, k)
            n_rows += 1
        elif not flags[STALE, k]:
            flags[STALE, k] = True
            staled[n_staled] = k
            n_staled += 1
    return n_staled, refreshed + n_rows


@njit(cache=True, nogil=True, inline="always")
def _undo_values(flags, values, n, n_staled, scratch):
    backup, changed, _, staled, _ = scratch
    row = 0
    for p in range(n):
        k = changed[p]
        if flags[CONE, k]:
            for s in range(values.shape[1]):
                values[k, s] = backup[row, s]
            row += 1
    for p in range(n_staled):
        flags[STALE, staled[p]] = False


@njit(cache=True, nogil=True)
def undo_bounds(nodes, flags, bounds, constants, n, scratch):
    """After the structure of a rejected change is restored: the enclosures of its
    re-evaluated (cone) nodes, recomputed in order from their restored operands."""
    changed = scratch[1]
    for p in range(n):
        if flags[CONE, changed[p]]:
            node_bounds(nodes, bounds, constants, changed[p])


# what propose_node_change did: undone (no change), kept outside the cone (no model
# change), or changed inside the cone (re-evaluated: the caller accepts or undoes it)
REJECTED, OUTSIDE_CONE, REEVALUATED = 0, 1, 2


@njit(cache=True, nogil=True, inline="always")
def propose_node_change(rng, nodes, flags, values, bounds, X, constants, func_ops, state,
                        counters, scratch):
    """Change an operand or the function of one function node and re-evaluate its cone.

    Returns ``(outcome, i, op, a0, a1, n, n_staled, evals)``: the node and its old
    contents, the changed shape entries, the staled values and the node evaluations, for
    :func:`undo_node_change` (SNGP's and BOSNGP's node mutations share it; only the
    acceptance differs).
    """
    _, changed, old_shape, _, cone_list = scratch
    n_terminals = counters[N_TERMINALS]
    max_depth = counters[MAX_DEPTH]
    n_cone = counters[N_CONE]
    if n_cone > 0 and rng.random() < state[P_CONE]:
        i = cone_list[randbelow(rng, n_cone)]
    else:
        i = n_terminals + randbelow(rng, nodes.shape[1] - n_terminals)
    op, a0, a1 = nodes[OP, i], nodes[A0, i], nodes[A1, i]
    _change_node(rng, nodes, i, func_ops, n_terminals, max_depth, state[P_TERMINAL])
    n = _propagate_shape(nodes, flags, i, changed, old_shape, max_depth)
    if n < 0:
        _undo_shape(nodes, flags, changed, old_shape, -n - 1)
        nodes[OP, i], nodes[A0, i], nodes[A1, i] = op, a0, a1
        return REJECTED, i, op, a0, a1, 0, 0, 0
    if not flags[CONE, i]:
        for p in range(n):
            flags[STALE, changed[p]] = True
            flags[MARK, changed[p]] = False
        return OUTSIDE_CONE, i, op, a0, a1, n, 0, 0
    n_in_cone = 0
    for p in range(n):
        n_in_cone += flags[CONE, changed[p]]
    if n_in_cone > scratch[0].shape[0]:
        _undo_shape(nodes, flags, changed, old_shape, n)
        nodes[OP, i], nodes[A0, i], nodes[A1, i] = op, a0, a1
        return REJECTED, i, op, a0, a1, 0, 0, 0
    n_staled, evals = _reevaluate(nodes, flags, values, bounds, X, constants, i, n, scratch)
    return REEVALUATED, i, op, a0, a1, n, n_staled, evals


@njit(cache=True, nogil=True, inline="always")
def keep_node_change(flags, n, scratch):
    """The changed nodes' marks cleared once a re-evaluated change is accepted."""
    changed = scratch[1]
    for p in range(n):
        flags[MARK, changed[p]] = False


@njit(cache=True, nogil=True, inline="always")
def undo_node_change(nodes, flags, values, bounds, constants, i, op, a0, a1, n, n_staled,
                     scratch):
    """Undo a re-evaluated change of :func:`propose_node_change` exactly."""
    changed, old_shape = scratch[1], scratch[2]
    _undo_values(flags, values, n, n_staled, scratch)
    _undo_shape(nodes, flags, changed, old_shape, n)
    nodes[OP, i], nodes[A0, i], nodes[A1, i] = op, a0, a1
    undo_bounds(nodes, flags, bounds, constants, n, scratch)


@njit(cache=True, nogil=True)
def run_generations(rng, n_generations, nodes, flags, values, bounds, X, constants, feat, yc,
                    func_ops, lsq, state, counters, scratch):
    """Run ``n_generations`` mutations of the local search; returns how many were kept."""
    cone_list = scratch[4]
    G, Fy, means, colok = lsq[:4]
    accepted = 0
    for _ in range(n_generations):
        if rng.random() < state[P_FEATURE]:
            accepted += mutate_feature(rng, nodes, flags, values, bounds, X, constants, feat,
                                       yc, lsq, state, counters, cone_list)
            continue
        # Change an operand or the function of one function node, kept unless worse.  Written
        # out here rather than as an inlined function: numba's inlining copies a function's
        # whole code once per block of it, which for this one cost more than compiling the
        # loop around it.
        outcome, i, op, a0, a1, n, n_staled, evals = propose_node_change(
            rng, nodes, flags, values, bounds, X, constants, func_ops, state, counters, scratch)
        if outcome != REEVALUATED:
            accepted += outcome == OUTSIDE_CONE
            continue
        counters[N_EVALS] += evals * yc.shape[0]
        _save_lsq(lsq)
        for j in range(feat.shape[0]):
            if flags[MARK, feat[j]]:
                update_gram_row(values, feat, j, yc, G, Fy, means, colok)
        if _try_model(values, nodes, feat, yc, lsq, state):
            keep_node_change(flags, n, scratch)
            counters[N_CONE] = compute_cone(nodes, flags, feat, counters[N_TERMINALS],
                                            cone_list)
            accepted += 1
        else:
            undo_node_change(nodes, flags, values, bounds, constants, i, op, a0, a1, n,
                             n_staled, scratch)
            _restore_lsq(lsq)
    counters[N_GENS] += n_generations
    counters[N_ACCEPTED] += accepted
    return accepted
