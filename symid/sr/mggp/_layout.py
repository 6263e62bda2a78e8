"""The data layout of the MGGP engine's compiled kernels: genes in flat arrays, a column cache.

The kernels are ``_genes`` (structure and variation), ``_evaluation`` (the column cache)
and ``_least_squares``.

A population is the tuple ``pop = (code, meta, rmse)``:

``code[p, g, 0, :]`` / ``code[p, g, 1, :]``  int32, shape (P, G, 2, M)
    gene ``g`` of individual ``p`` in prefix order: the opcode of each node (see
    :mod:`symid.expr.opcodes`) and its operand -- the column of a ``VAR``, the
    index of a ``CONST`` in the constant table, 0 for a function.
    ``M = 2**max_depth - 1`` slots hold any tree of the maximum depth; the subtree
    rooted at node ``i`` is ``code[p, g, :, i:subtree_end(...)]``, so subtree
    crossover and mutation are three slice copies.
``meta[p, :]``  int64, shape (P, 3 + 2G)
    ``NGEN`` (number of genes, 0 allowed), ``IDIRTY`` (needs its least-squares
    fit), ``CX`` (complexity: total gene nodes), then ``LEN + g`` (node count of
    gene ``g``) and ``LEN + G + g`` (its row in the column cache, ``-1`` while the
    gene waits for one).
``rmse[p]``
    training RMSE of individual ``p``.

Gene values live in a column cache, the tuple
``cache = (cols, cstats, ccode, cint, chash, free, table, counters)``:
``cols[c]`` is the value of cached gene ``c`` on every training sample (rows
``0 .. n_fixed-1`` hold the prior-feature columns and are never evicted);
``cstats[c]`` its mean ``m``, ``sum (col - m)**2``, ``sum (col - m) * yc`` and
whether it is usable (finite and not constant); ``ccode``, ``chash`` and
``cint[c] = (length, used, version)`` the gene's structure, to recognise it
again; ``free`` the free rows, ``table`` an open-addressing hash table of
``(hash, row + 1)`` pairs (``row + 1 == 0``: empty slot), and ``counters`` the
statistics below.

A new gene is also enclosed by interval arithmetic over the training box
(:func:`gene_safe`, ``dom``); a gene unsafe somewhere in the box (pole, overflow,
protected-operator switch: :mod:`symid.expr._domain`) gets a ``nan`` column, so it is
unusable and pruned like a gene with invalid values.

A gene that an operator did not touch keeps its parent's cache row; a changed
gene is looked up by its structure hash and evaluated only when it is new.
Evaluation calls :func:`symid.expr.kernels.apply_op`, the one definition of
every opcode's numeric meaning, so a gene computes exactly what the compiled
:class:`symid.expr.Program` of its tree computes.  Arrays are addressed by index
in the hot loops rather than sliced into views: numba reference-counts every
view and every array argument, which would cost more than the work itself.
"""

from __future__ import annotations

import numpy as np

# columns of ``meta``
NGEN, IDIRTY, CX, LEN = 0, 1, 2, 3
# columns of the cache's ``cstats`` and ``cint``
MEAN, NORM, FY, OK = 0, 1, 2, 3
CLEN, USED, VERSION = 0, 1, 2
# the kernels' integer settings: indices into the int64 ``int_cfg`` vector (one per run)
N_VARS, N_CONSTS, MAX_DEPTH, MAX_GENES, TOURNAMENT, N_FIXED = range(6)
N_INT_CFG = 6
# the kernels' real settings: indices into the float64 ``float_cfg`` vector
P_PARETO, P_CROSSOVER, P_HIGH_LEVEL, P_SUBTREE, P_CONSTANT, P_LEAF, P_INTERNAL = range(7)
QUANTUM, Y_SCALE = 7, 8
N_FLOAT_CFG = 9
# the cache's int64 ``counters``: node-sample evaluations, look-ups of changed genes
# that found / did not find their column, free rows, Gram dot products computed / reused
N_EVALS, N_HITS, N_MISSES, N_FREE, N_DOTS, N_DOT_HITS = range(6)
N_COUNTERS = 6
# rows of the int64 work array ``int_scratch``: node levels and heights of two genes, a stack
LEVEL_A, HEIGHT_A, LEVEL_B, HEIGHT_B, STACK = range(5)

_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_SEED = np.uint64(0x9E3779B97F4A7C15)
_S30, _S27, _S31, _S32 = np.uint64(30), np.uint64(27), np.uint64(31), np.uint64(32)
