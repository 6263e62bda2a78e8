"""The SNGP population: an ordered node array held in numpy arrays, compiled.

Layout (``L`` nodes, ``T`` terminals):

* ``nodes[OP | A0 | A1 | DEPTH | SIZE, k]`` -- opcode, operands, tree depth
  (a terminal has depth 1) and expanded tree size of node ``k``.  Nodes
  ``0 .. n_vars-1`` are the input variables, ``n_vars .. T-1`` the constants,
  ``T .. L-1`` function nodes whose operands lie strictly to their left, so the
  array is a feed-forward DAG.  A unary node keeps ``A1 == A0``.
* ``values[k, :]`` -- cached value of node ``k`` on every training sample.
* ``bounds[:, k]`` -- enclosure ``[lo, hi]`` of node ``k``'s values over the
  training box (:mod:`symid.expr._domain`), computed with its row from its
  operands' enclosures; ``nan`` marks a node that is unsafe somewhere in the box
  (pole, overflow, protected-operator switch), and such a node's row is all
  ``nan``, so the least squares drops it like any invalid column.  The variables'
  columns hold the box itself and never change.  An array of shape ``(2, 0)``
  turns the check off.
* ``flags[STALE | CONE | MARK, k]`` -- ``STALE``: the cached row is out of
  date (only ever true outside the model's cone); ``CONE``: node ``k`` is used
  by the current model; ``MARK``: scratch for one mutation.

Caching is lazy: a mutation re-evaluates the changed nodes that the model uses
and only marks the others stale; a node is brought up to date when a model
starts to use it (:func:`refresh`).  Invariant: no node in the cone is stale.
"""

import numpy as np
from numba import njit

from symid.expr import interval_op
from symid.expr import opcodes as oc
from symid.expr.kernels import apply_op

OP, A0, A1, DEPTH, SIZE = 0, 1, 2, 3, 4
STALE, CONE, MARK = 0, 1, 2
TOURNAMENT = 2
SAFE_DRAWS = 4


@njit(cache=True, nogil=True)
def is_binary(op):
    return op >= oc.FIRST_FUNCTION and op < oc.FIRST_UNARY


@njit(cache=True, nogil=True)
def randbelow(rng, n):
    """A uniform integer in ``[0, n)``; several times cheaper than ``rng.integers``.

    Like :func:`is_binary` a plain compiled function, not ``inline="always"``: numba would
    inline it again at each of its many call sites, while LLVM inlines it anyway.
    """
    return min(np.int64(rng.random() * n), n - 1)


@njit(cache=True, nogil=True)
def node_shape(nodes, k):
    """Recompute depth and size of function node ``k`` from its operands."""
    a = nodes[A0, k]
    if is_binary(nodes[OP, k]):
        b = nodes[A1, k]
        nodes[DEPTH, k] = 1 + max(nodes[DEPTH, a], nodes[DEPTH, b])
        nodes[SIZE, k] = 1 + nodes[SIZE, a] + nodes[SIZE, b]
    else:
        nodes[DEPTH, k] = 1 + nodes[DEPTH, a]
        nodes[SIZE, k] = 1 + nodes[SIZE, a]


@njit(cache=True, nogil=True)
def pick_operand(rng, nodes, k, n_terminals, max_depth, p_terminal):
    """A random operand for node ``k``: a node left of ``k`` shallow enough to use.

    With probability ``p_terminal`` the operand is a terminal: small
    expressions such as ``vf * cos(phi)`` are then common in the population
    instead of needing a lucky pick among hundreds of deep nodes.
    """
    if rng.random() < p_terminal:
        return randbelow(rng, n_terminals)
    best = -1
    drawn = 0
    for _ in range(16):
        j = randbelow(rng, k)
        if nodes[DEPTH, j] < max_depth:
            if best < 0 or nodes[SIZE, j] < nodes[SIZE, best]:
                best = j
            drawn += 1
            if drawn == TOURNAMENT:
                break
    return best if best >= 0 else randbelow(rng, n_terminals)


@njit(cache=True, nogil=True)
def random_node(rng, nodes, k, func_ops, n_terminals, max_depth, p_terminal, bounds, constants):
    """Give node ``k`` a random function and random admissible operands.

    A draw that is unsafe on the box by its operands' enclosures is drawn again, up to
    ``SAFE_DRAWS`` times in all (*ours*): with ``/`` in the function set most random
    divisions by a variable that crosses zero would otherwise be dead nodes, and dead
    nodes make their users dead too.  The enclosures of stale operands may be old, so
    this only steers the draw; the node's evaluation decides.
    """
    for _ in range(SAFE_DRAWS):
        op = func_ops[randbelow(rng, func_ops.shape[0])]
        nodes[OP, k] = op
        nodes[A0, k] = pick_operand(rng, nodes, k, n_terminals, max_depth, p_terminal)
        if is_binary(op):
            nodes[A1, k] = pick_operand(rng, nodes, k, n_terminals, max_depth, p_terminal)
        else:
            nodes[A1, k] = nodes[A0, k]
        if node_bounds(nodes, bounds, constants, k):
            break
    node_shape(nodes, k)


@njit(cache=True, nogil=True)
def init_population(rng, nodes, n_vars, n_consts, func_ops, max_depth, p_terminal, bounds,
                    constants):
    """Terminals first (variables, then constants), then random function nodes."""
    n_terminals = n_vars + n_consts
    for k in range(n_terminals):
        nodes[OP, k] = oc.VAR if k < n_vars else oc.CONST
        nodes[A0, k] = k if k < n_vars else k - n_vars
        nodes[A1, k] = 0
        nodes[DEPTH, k] = 1
        nodes[SIZE, k] = 1
        node_bounds(nodes, bounds, constants, k)
    for k in range(n_terminals, nodes.shape[1]):
        random_node(rng, nodes, k, func_ops, n_terminals, max_depth, p_terminal, bounds,
                    constants)


@njit(cache=True, nogil=True)
def node_bounds(nodes, bounds, constants, k):
    """Recompute the enclosure of node ``k`` from its operands'; False if it is unsafe.

    O(1); a variable keeps its box, a check that is off (``bounds`` of shape
    ``(2, 0)``) always says True.
    """
    if bounds.shape[1] == 0:
        return True
    op = nodes[OP, k]
    if op == oc.VAR:
        return True
    if op == oc.CONST:
        bounds[0, k] = bounds[1, k] = constants[nodes[A0, k]]
        return True
    a, b = nodes[A0, k], nodes[A1, k]
    lo, hi = interval_op(op, bounds[0, a], bounds[1, a], bounds[0, b], bounds[1, b])
    bounds[0, k], bounds[1, k] = lo, hi
    return lo == lo


@njit(cache=True, nogil=True, inline="always")
def eval_node(nodes, values, bounds, X, constants, k):
    """Compute the cached row and the enclosure of node ``k`` from its operands'.

    An unsafe node's row is filled with ``nan`` instead of its values.  Inlined into
    its callers (one compile fewer in each engine), and the variable's column is copied
    by a loop: a slice assignment of an array compiles numba's shape-mismatch message.
    """
    op = nodes[OP, k]
    row = values[k]
    if not node_bounds(nodes, bounds, constants, k):
        row[:] = np.nan
    elif op == oc.VAR:
        a = nodes[A0, k]
        for s in range(row.shape[0]):
            row[s] = X[s, a]
    elif op == oc.CONST:
        row[:] = constants[nodes[A0, k]]
    else:
        apply_op(op, values[nodes[A0, k]], values[nodes[A1, k]], row)


@njit(cache=True, nogil=True)
def evaluate_all(nodes, flags, values, bounds, X, constants):
    """Evaluate every node afresh; nothing is stale afterwards."""
    for k in range(nodes.shape[1]):
        eval_node(nodes, values, bounds, X, constants, k)
        flags[STALE, k] = False
    return nodes.shape[1]


@njit(cache=True, nogil=True)
def refresh(nodes, flags, values, bounds, X, constants, k):
    """Bring node ``k`` and every stale node it depends on up to date.

    A downward scan from ``k`` marks the stale ancestors (they all lie to its
    left) and stops once no marked node is left to visit; an upward pass then
    evaluates them in order.  No allocation.  Returns the number of nodes
    evaluated.
    """
    if not flags[STALE, k]:
        return 0
    flags[MARK, k] = True
    pending = 1
    j = k
    lowest = k
    while pending > 0:
        if flags[MARK, j]:
            pending -= 1
            lowest = j
            a = nodes[A0, j]
            if flags[STALE, a] and not flags[MARK, a]:
                flags[MARK, a] = True
                pending += 1
            if is_binary(nodes[OP, j]):
                b = nodes[A1, j]
                if flags[STALE, b] and not flags[MARK, b]:
                    flags[MARK, b] = True
                    pending += 1
        j -= 1
    n_eval = 0
    for j in range(lowest, k + 1):
        if flags[MARK, j]:
            eval_node(nodes, values, bounds, X, constants, j)
            flags[MARK, j] = False
            flags[STALE, j] = False
            n_eval += 1
    return n_eval


@njit(cache=True, nogil=True)
def compute_cone(nodes, flags, feat, n_terminals, cone_list):
    """Mark the nodes the model uses; list its function nodes (highest first).

    Returns the number of function nodes in the cone.
    """
    n_nodes = nodes.shape[1]
    for k in range(n_nodes):
        flags[CONE, k] = False
    for j in range(feat.shape[0]):
        flags[CONE, feat[j]] = True
    n = 0
    for k in range(n_nodes - 1, n_terminals - 1, -1):
        if flags[CONE, k]:
            cone_list[n] = k
            n += 1
            flags[CONE, nodes[A0, k]] = True
            if is_binary(nodes[OP, k]):
                flags[CONE, nodes[A1, k]] = True
    return n


@njit(cache=True, nogil=True)
def reinit_unused(rng, nodes, flags, feat, func_ops, n_terminals, max_depth, p_terminal,
                  cone_list, bounds, constants):
    """Re-randomise every function node that the model does not use."""
    compute_cone(nodes, flags, feat, n_terminals, cone_list)
    for k in range(n_terminals, nodes.shape[1]):
        if not flags[CONE, k]:
            random_node(rng, nodes, k, func_ops, n_terminals, max_depth, p_terminal, bounds,
                        constants)
            flags[STALE, k] = True
    return compute_cone(nodes, flags, feat, n_terminals, cone_list)


def new_population(n_nodes, n_samples):
    """Allocate the arrays of a population of ``n_nodes`` nodes."""
    nodes = np.zeros((5, n_nodes), dtype=np.int64)
    flags = np.zeros((3, n_nodes), dtype=np.bool_)
    values = np.zeros((n_nodes, n_samples), dtype=np.float64)
    return nodes, flags, values


def new_bounds(n_nodes, box=None):
    """The enclosure array of a population whose first variables span ``box``.

    Parameters
    ----------
    n_nodes : int
    box : tuple of ndarray or None
        ``(lower, upper)`` of the variables (:func:`symid.expr.training_box`); None
        turns the domain check off (an array of shape ``(2, 0)``).
    """
    if box is None:
        return np.zeros((2, 0))
    lower, upper = (np.asarray(b, dtype=np.float64) for b in box)
    bounds = np.zeros((2, n_nodes))
    bounds[0, :lower.shape[0]] = lower
    bounds[1, :upper.shape[0]] = upper
    return bounds
