"""Compiled kernels of the MGGP engine: genes in flat arrays, a column cache, least squares.

A population is the tuple ``pop = (code, meta, rmse)``:

``code[p, g, 0, :]`` / ``code[p, g, 1, :]``  int32, shape (P, G, 2, M)
    gene ``g`` of individual ``p`` in prefix order: the opcode of each node (see
    :mod:`symid.expr._opcodes`) and its operand -- the column of a ``VAR``, the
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
Evaluation calls :func:`symid.expr._kernels.apply_op`, the one definition of
every opcode's numeric meaning, so a gene computes exactly what the compiled
:class:`symid.expr.Program` of its tree computes.  Arrays are addressed by index
in the hot loops rather than sliced into views: numba reference-counts every
view and every array argument, which would cost more than the work itself.
"""

import numpy as np
from numba import njit

from symid.expr import _opcodes as oc
from symid.expr._domain import interval_op
from symid.expr._kernels import apply_op
from symid.sr._lstsq import _FAST, CONSTANT_TOL, solve_n
from symid.sr._population import randbelow

# columns of ``meta``
NGEN, IDIRTY, CX, LEN = 0, 1, 2, 3
# columns of the cache's ``cstats`` and ``cint``
MEAN, NORM, FY, OK = 0, 1, 2, 3
CLEN, USED, VERSION = 0, 1, 2
# indices into the int64 ``icfg`` vector
N_VARS, N_CONSTS, MAX_DEPTH, MAX_GENES, TOURNAMENT, N_FIXED = range(6)
N_ICFG = 6
# indices into the float64 ``fcfg`` vector
P_PARETO, P_CROSSOVER, P_HIGH_LEVEL, P_SUBTREE, P_CONSTANT, P_LEAF, P_INTERNAL = range(7)
QUANTUM, Y_SCALE = 7, 8
N_FCFG = 9
# the cache's int64 ``counters``: node-sample evaluations, look-ups of changed genes
# that found / did not find their column, free rows, Gram dot products computed / reused
N_EVALS, N_HITS, N_MISSES, N_FREE, N_DOTS, N_DOT_HITS = range(6)
N_COUNTERS = 6
# rows of the int64 scratch ``isc``: node levels and heights of two genes, a stack
LEVEL_A, HEIGHT_A, LEVEL_B, HEIGHT_B, STACK = range(5)

_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_SEED = np.uint64(0x9E3779B97F4A7C15)
_S30, _S27, _S31, _S32 = np.uint64(30), np.uint64(27), np.uint64(31), np.uint64(32)


# ------------------------------------------------------------------- structure
@njit(cache=True, nogil=True, inline="always")
def arity(op):
    if op < oc.FIRST_FUNCTION:
        return 0
    return 2 if op < oc.FIRST_UNARY else 1


@njit(cache=True, nogil=True, inline="always")
def subtree_end(code, p, g, i):
    """One past the last node of the subtree rooted at node ``i`` of gene ``(p, g)``."""
    need = 1
    j = i
    while need > 0:
        need += arity(code[p, g, 0, j]) - 1
        j += 1
    return j


@njit(cache=True, nogil=True, inline="always")
def node_levels(code, p, g, length, isc, row):
    """``isc[row, i]``: depth of node ``i`` in its tree (the root has level 1)."""
    isc[STACK, 0] = 1
    sp = 1
    for i in range(length):
        sp -= 1
        lev = isc[STACK, sp]
        isc[row, i] = lev
        for _ in range(arity(code[p, g, 0, i])):
            isc[STACK, sp] = lev + 1
            sp += 1


@njit(cache=True, nogil=True, inline="always")
def node_heights(code, p, g, length, isc, row):
    """``isc[row, i]``: depth of the subtree rooted at node ``i`` (a terminal: 1)."""
    sp = 0
    for i in range(length - 1, -1, -1):
        h = 1
        for _ in range(arity(code[p, g, 0, i])):
            sp -= 1
            h = max(h, isc[STACK, sp] + 1)
        isc[row, i] = h
        isc[STACK, sp] = h
        sp += 1


@njit(cache=True, nogil=True, inline="always")
def random_terminal(rng, icfg, fcfg):
    """``(op, arg)`` of a random variable, or a constant with probability ``P_CONSTANT``."""
    if icfg[N_CONSTS] > 0 and rng.random() < fcfg[P_CONSTANT]:
        return oc.CONST, randbelow(rng, icfg[N_CONSTS])
    return oc.VAR, randbelow(rng, icfg[N_VARS])


@njit(cache=True, nogil=True, inline="always")
def random_tree(rng, code, p, g, start, depth, full, func_ops, icfg, fcfg, isc):
    """Write a random tree of depth <= ``depth`` at node ``start`` of gene ``(p, g)``;
    return one past its end.  ``full``: every branch reaches ``depth``; otherwise
    (grow) a node below the root is a terminal with probability ``P_LEAF``."""
    isc[STACK, 0] = depth
    sp = 1
    k = start
    while sp > 0:
        sp -= 1
        d = isc[STACK, sp]
        if d <= 1 or (not full and k > start and rng.random() < fcfg[P_LEAF]):
            op, arg = random_terminal(rng, icfg, fcfg)
        else:
            op, arg = func_ops[randbelow(rng, func_ops.shape[0])], 0
            for _ in range(arity(op)):
                isc[STACK, sp] = d - 1
                sp += 1
        code[p, g, 0, k] = op
        code[p, g, 1, k] = arg
        k += 1
    return k


@njit(cache=True, nogil=True, inline="always")
def splice(src, sp, sg, length, i, i_end, don, dp, dg, j, j_end, out, op, og):
    """Gene ``out[op, og]`` = gene ``src[sp, sg]`` (``length`` nodes) with its subtree
    ``[i, i_end)`` replaced by nodes ``[j, j_end)`` of gene ``don[dp, dg]``."""
    n = 0
    for t in range(i):
        out[op, og, 0, n], out[op, og, 1, n] = src[sp, sg, 0, t], src[sp, sg, 1, t]
        n += 1
    for t in range(j, j_end):
        out[op, og, 0, n], out[op, og, 1, n] = don[dp, dg, 0, t], don[dp, dg, 1, t]
        n += 1
    for t in range(i_end, length):
        out[op, og, 0, n], out[op, og, 1, n] = src[sp, sg, 0, t], src[sp, sg, 1, t]
        n += 1
    return n


@njit(cache=True, nogil=True, inline="always")
def pick_node(rng, code, p, g, length, p_internal):
    """A random node; a function node with probability ``p_internal`` if there is one."""
    n_internal = 0
    for i in range(length):
        if code[p, g, 0, i] >= oc.FIRST_FUNCTION:
            n_internal += 1
    want = n_internal > 0 and rng.random() < p_internal
    k = randbelow(rng, n_internal if want else length - n_internal)
    for i in range(length):
        if (code[p, g, 0, i] >= oc.FIRST_FUNCTION) == want:
            if k == 0:
                return i
            k -= 1
    return length - 1


# ------------------------------------------------------------------- variation
@njit(cache=True, nogil=True, inline="always")
def subtree_mutation(rng, code, p, g, length, tmp, func_ops, icfg, fcfg, isc):
    """Replace a random subtree of gene ``(p, g)`` by a new grown tree that keeps the
    depth limit (in place, through ``tmp``); returns the new length."""
    node_levels(code, p, g, length, isc, LEVEL_A)
    i = randbelow(rng, length)
    room = icfg[MAX_DEPTH] - isc[LEVEL_A, i] + 1
    end = random_tree(rng, tmp, 0, 0, 0, 1 + randbelow(rng, room), False, func_ops, icfg,
                      fcfg, isc)
    n = splice(code, p, g, length, i, subtree_end(code, p, g, i), tmp, 0, 0, 0, end, tmp, 1,
               0)
    for t in range(n):
        code[p, g, 0, t], code[p, g, 1, t] = tmp[1, 0, 0, t], tmp[1, 0, 1, t]
    return n


@njit(cache=True, nogil=True, inline="always")
def point_mutation(rng, code, p, g, length, func_ops, icfg, fcfg):
    """Change one node of gene ``(p, g)`` in place: a function for another of its arity,
    a terminal for another terminal.  False when the node has no alternative."""
    i = randbelow(rng, length)
    op = code[p, g, 0, i]
    if op >= oc.FIRST_FUNCTION:
        n_alt = 0
        for f in func_ops:
            if f != op and arity(f) == arity(op):
                n_alt += 1
        if n_alt == 0:
            return False
        k = randbelow(rng, n_alt)
        for f in func_ops:
            if f != op and arity(f) == arity(op):
                if k == 0:
                    code[p, g, 0, i] = f
                    return True
                k -= 1
        return False
    for _ in range(8):
        new_op, new_arg = random_terminal(rng, icfg, fcfg)
        if new_op != op or new_arg != code[p, g, 1, i]:
            code[p, g, 0, i], code[p, g, 1, i] = new_op, new_arg
            return True
    return False


@njit(cache=True, nogil=True, inline="always")
def subtree_crossover(rng, src, a, ga, la, b, gb, lb, out1, i1, g1, out2, i2, g2, icfg, fcfg,
                      isc):
    """Swap random subtrees of genes ``src[a, ga]`` and ``src[b, gb]`` (Koza's 90/10 node
    choice) into ``out1[i1, g1]`` and ``out2[i2, g2]``; returns their lengths.

    A length of 0 means that child would break the depth limit after four tries,
    and the caller keeps the parent's gene.
    """
    node_levels(src, a, ga, la, isc, LEVEL_A)
    node_heights(src, a, ga, la, isc, HEIGHT_A)
    node_levels(src, b, gb, lb, isc, LEVEL_B)
    node_heights(src, b, gb, lb, isc, HEIGHT_B)
    depth = icfg[MAX_DEPTH]
    ok1 = ok2 = False
    i = j = 0
    for _ in range(4):
        i = pick_node(rng, src, a, ga, la, fcfg[P_INTERNAL])
        j = pick_node(rng, src, b, gb, lb, fcfg[P_INTERNAL])
        ok1 = isc[LEVEL_A, i] - 1 + isc[HEIGHT_B, j] <= depth
        ok2 = isc[LEVEL_B, j] - 1 + isc[HEIGHT_A, i] <= depth
        if ok1 or ok2:
            break
    i_end, j_end = subtree_end(src, a, ga, i), subtree_end(src, b, gb, j)
    len1 = len2 = 0
    if ok1:
        len1 = splice(src, a, ga, la, i, i_end, src, b, gb, j, j_end, out1, i1, g1)
    if ok2:
        len2 = splice(src, b, gb, lb, j, j_end, src, a, ga, i, i_end, out2, i2, g2)
    return len1, len2


# ------------------------------------------------------------------ evaluation
@njit(cache=True, nogil=True, inline="always")
def _row(code, p, g, k, XT, CT, scratch):
    op = code[p, g, 0, k]
    if op == oc.VAR:
        return XT[code[p, g, 1, k]]
    if op == oc.CONST:
        return CT[code[p, g, 1, k]]
    return scratch[k]


@njit(cache=True, nogil=True, inline="always")
def eval_gene(code, p, g, length, XT, CT, scratch, out, isc):
    """Evaluate gene ``(p, g)`` on every sample into ``out``; returns the nodes computed.

    ``XT`` holds the inputs as rows, ``CT`` one row per constant, ``scratch`` a
    row per node position.  Terminals are read in place, so the count is the
    number of function nodes (or 1 for a gene that is one terminal, copied).
    """
    if length == 1:
        src = _row(code, p, g, 0, XT, CT, scratch)
        for s in range(out.shape[0]):
            out[s] = src[s]
        return 1
    sp = 0
    n_func = 0
    for i in range(length - 1, -1, -1):
        op = code[p, g, 0, i]
        if op >= oc.FIRST_FUNCTION:
            n_func += 1
            sp -= 1
            a = isc[STACK, sp]
            b = a
            if op < oc.FIRST_UNARY:
                sp -= 1
                b = isc[STACK, sp]
            apply_op(op, _row(code, p, g, a, XT, CT, scratch),
                     _row(code, p, g, b, XT, CT, scratch), out if i == 0 else scratch[i])
        isc[STACK, sp] = i
        sp += 1
    return n_func


@njit(cache=True, nogil=True)
def gene_safe(code, p, g, length, CT, dom, isc):
    """Whether gene ``(p, g)`` is safe on the box, by interval arithmetic in O(length).

    ``dom[:, :n_vars]`` holds the box of the variables, ``dom[:, n_vars + i]`` receives
    the enclosure of node ``i``; ``dom`` of shape ``(2, 0)`` turns the check off.
    """
    if dom.shape[1] == 0:
        return True
    n_vars = dom.shape[1] - code.shape[3]
    sp = 0
    for i in range(length - 1, -1, -1):
        op, arg, at = code[p, g, 0, i], code[p, g, 1, i], n_vars + i
        if op == oc.VAR:
            dom[0, at], dom[1, at] = dom[0, arg], dom[1, arg]
        elif op == oc.CONST:
            dom[0, at] = dom[1, at] = CT[arg, 0]
        else:
            sp -= 1
            a = n_vars + isc[STACK, sp]
            b = a
            if op < oc.FIRST_UNARY:
                sp -= 1
                b = n_vars + isc[STACK, sp]
            lo, hi = interval_op(op, dom[0, a], dom[1, a], dom[0, b], dom[1, b])
            if not lo == lo:
                return False
            dom[0, at], dom[1, at] = lo, hi
        isc[STACK, sp] = i
        sp += 1
    return True


@njit(cache=True, nogil=True, inline="always")
def gene_hash(code, p, g, length):
    """64-bit structure hash of gene ``(p, g)`` (splitmix64 over its ``(op, arg)``)."""
    h = _SEED ^ np.uint64(length)
    for i in range(length):
        h ^= (np.uint64(code[p, g, 0, i]) << _S32) | np.uint64(code[p, g, 1, i])
        h ^= h >> _S30
        h *= _MIX1
        h ^= h >> _S27
        h *= _MIX2
        h ^= h >> _S31
    return h


@njit(cache=True, nogil=True, fastmath=_FAST)
def fill_stats(cols, cstats, c, yc):
    """Mean, centred square sum and centred product with ``yc`` of cache row ``c``, and
    whether it is usable: finite and not constant, the least-squares kernel's test."""
    n = cols.shape[1]
    m = 0.0
    for s in range(n):
        m += cols[c, s]
    m /= n
    norm = fy = 0.0
    for s in range(n):
        d = cols[c, s] - m
        norm += d * d
        fy += d * yc[s]
    ok = (np.isfinite(m) and np.isfinite(norm) and np.isfinite(fy)
          and norm / n > (CONSTANT_TOL * (abs(m) + 1e-150)) ** 2)
    cstats[c, MEAN], cstats[c, NORM], cstats[c, FY] = m, norm, fy
    cstats[c, OK] = 1.0 if ok else 0.0


@njit(cache=True, nogil=True, inline="always")
def _find(ccode, cint, table, code, p, g, length, h):
    """``(row, slot)``: the cache row holding gene ``(p, g)`` (-1 if none) and the table
    slot where the search ended."""
    mask = table.shape[0] - 1
    slot = np.int64(h & np.uint64(mask))
    while table[slot, 1] != 0:
        c = np.int64(table[slot, 1]) - 1
        if table[slot, 0] == h and cint[c, CLEN] == length:
            same = True
            for i in range(length):
                if (ccode[c, 0, i] != code[p, g, 0, i]) or (ccode[c, 1, i] != code[p, g, 1, i]):
                    same = False
                    break
            if same:
                return c, slot
        slot = (slot + 1) & mask
    return -1, slot


@njit(cache=True, nogil=True, inline="always")
def _register(ccode, cint, chash, table, code, p, g, length, h, slot, c):
    """Record that cache row ``c`` now holds gene ``(p, g)``."""
    chash[c] = h
    cint[c, CLEN] = length
    cint[c, VERSION] += 1
    for i in range(length):
        ccode[c, 0, i], ccode[c, 1, i] = code[p, g, 0, i], code[p, g, 1, i]
    table[slot, 0], table[slot, 1] = h, np.uint64(c + 1)


@njit(cache=True, nogil=True, inline="always")
def prune(code, meta, p, cstats):
    """Drop the genes of individual ``p`` whose column is unusable or repeats an
    earlier gene's column (identical genes, merged)."""
    col0 = LEN + code.shape[1]
    n = 0
    for g in range(meta[p, NGEN]):
        c = meta[p, col0 + g]
        keep = cstats[c, OK] > 0.0
        for h in range(n):
            keep = keep and meta[p, col0 + h] != c
        if keep:
            if n != g:
                length = meta[p, LEN + g]
                for i in range(length):
                    code[p, n, 0, i], code[p, n, 1, i] = code[p, g, 0, i], code[p, g, 1, i]
                meta[p, LEN + n] = length
                meta[p, col0 + n] = c
            n += 1
    meta[p, NGEN] = n


@njit(cache=True, nogil=True)
def evaluate_offspring(pop, cache, XT, CT, yc, scratch, isc, dom):
    """Give every gene waiting for a column its cache row -- found by its structure,
    or evaluated into a free row -- then prune the changed individuals."""
    code, meta = pop[0], pop[1]
    cols, cstats, ccode, cint, chash, free, table, counters = cache
    col0 = LEN + code.shape[1]
    for p in range(meta.shape[0]):
        if meta[p, IDIRTY] == 0:
            continue
        for g in range(meta[p, NGEN]):
            if meta[p, col0 + g] >= 0:
                continue
            length = meta[p, LEN + g]
            h = gene_hash(code, p, g, length)
            c, slot = _find(ccode, cint, table, code, p, g, length, h)
            if c >= 0:
                counters[N_HITS] += 1
            else:
                counters[N_FREE] -= 1
                c = free[counters[N_FREE]]
                n_eval = eval_gene(code, p, g, length, XT, CT, scratch, cols[c], isc)
                if not gene_safe(code, p, g, length, CT, dom, isc):
                    cols[c, :] = np.nan
                counters[N_EVALS] += n_eval * cols.shape[1]
                counters[N_MISSES] += 1
                fill_stats(cols, cstats, c, yc)
                _register(ccode, cint, chash, table, code, p, g, length, h, slot, c)
            meta[p, col0 + g] = c
        prune(code, meta, p, cstats)


@njit(cache=True, nogil=True)
def sweep(cache, pop, n_fixed):
    """Free every cache row that no evaluated gene of ``pop`` uses; rebuild the table.

    Returns the number of rows in use.
    """
    cint, chash, free, table, counters = cache[3], cache[4], cache[5], cache[6], cache[7]
    code, meta = pop[0], pop[1]
    col0 = LEN + code.shape[1]
    n_rows = cint.shape[0]
    for c in range(n_rows):
        cint[c, USED] = 1 if c < n_fixed else 0
    for p in range(meta.shape[0]):
        for g in range(meta[p, NGEN]):
            if meta[p, col0 + g] >= 0:
                cint[meta[p, col0 + g], USED] = 1
    for s in range(table.shape[0]):
        table[s, 0], table[s, 1] = 0, 0
    mask = table.shape[0] - 1
    n_free = 0
    for c in range(n_rows - 1, n_fixed - 1, -1):
        if cint[c, USED] == 0:
            free[n_free] = c
            n_free += 1
            continue
        slot = np.int64(chash[c] & np.uint64(mask))
        while table[slot, 1] != 0:
            slot = (slot + 1) & mask
        table[slot, 0], table[slot, 1] = chash[c], np.uint64(c + 1)
    counters[N_FREE] = n_free
    return n_rows - n_free


@njit(cache=True, nogil=True)
def count_dirty(pop):
    """Genes of ``pop`` waiting for a column: an upper bound on the new rows it needs."""
    code, meta = pop[0], pop[1]
    col0 = LEN + code.shape[1]
    n = 0
    for p in range(meta.shape[0]):
        if meta[p, IDIRTY]:
            for g in range(meta[p, NGEN]):
                if meta[p, col0 + g] < 0:
                    n += 1
    return n


@njit(cache=True, nogil=True)
def rank(pop, quantum, key1):
    """Quantised RMSE of every individual into ``key1`` (NaN counts as +inf); returns the
    population's order by it, ties to the smaller model (``np.lexsort((cx, key1))``)."""
    meta, rmse = pop[1], pop[2]
    n = rmse.shape[0]
    cx = np.empty(n)
    for p in range(n):
        k = np.floor(rmse[p] / quantum)
        key1[p] = np.inf if np.isnan(k) else k
        cx[p] = meta[p, CX]
    by_cx = np.argsort(cx, kind="mergesort")
    return by_cx[np.argsort(key1[by_cx], kind="mergesort")]


# --------------------------------------------------------------- least squares
@njit(cache=True, nogil=True, fastmath=_FAST)
def _centred_dot(cols, a, ma, b, mb):
    acc = 0.0
    for s in range(cols.shape[1]):
        acc += (cols[a, s] - ma) * (cols[b, s] - mb)
    return acc


@njit(cache=True, nogil=True, inline="always")
def gram_system(cache, pairs, feat, k, G, Fy, means, colok):
    """The centred Gram system of the cache rows ``feat[:k]``: cached diagonal, means and
    right-hand side; one centred dot product per pair of usable columns, remembered in
    the direct-mapped table ``pairs = (keys, values)`` under both rows and their
    versions (a row refilled with another gene gets a new version)."""
    cols, cstats, cint, counters = cache[0], cache[1], cache[3], cache[7]
    keys, values = pairs
    mask = np.uint64(values.shape[0] - 1)
    for j in range(k):
        c = feat[j]
        means[j], G[j, j], Fy[j] = cstats[c, MEAN], cstats[c, NORM], cstats[c, FY]
        colok[j] = cstats[c, OK] > 0.0
    for j in range(k):
        for t in range(j + 1, k):
            acc = 0.0
            if colok[j] and colok[t]:
                a, b = min(feat[j], feat[t]), max(feat[j], feat[t])
                h = (np.uint64(a) << _S32) | np.uint64(b)
                h ^= h >> _S30
                h *= _MIX1
                h ^= h >> _S27
                slot = np.int64(h & mask)
                va, vb = cint[a, VERSION], cint[b, VERSION]
                if keys[slot, 0] == a and keys[slot, 1] == b and keys[slot, 2] == va and (
                        keys[slot, 3] == vb):
                    acc = values[slot]
                    counters[N_DOT_HITS] += 1
                else:
                    acc = _centred_dot(cols, a, cstats[a, MEAN], b, cstats[b, MEAN])
                    keys[slot, 0], keys[slot, 1], keys[slot, 2], keys[slot, 3] = a, b, va, vb
                    values[slot] = acc
                    counters[N_DOTS] += 1
            G[j, t] = acc
            G[t, j] = acc


def fit_workspace(n_features, n_samples):
    """Scratch of :func:`fit_population` for models of up to ``n_features`` columns."""
    k = n_features
    return (np.zeros(k, np.int64), np.zeros((k, k)), np.zeros(k), np.zeros(k),
            np.zeros(k, np.bool_), np.zeros(k), np.zeros(k, np.bool_), np.zeros((k, k)),
            np.zeros((4, k)), np.zeros(k, np.int64), np.zeros(n_samples))


@njit(cache=True, nogil=True)
def fit_population(pop, cache, pairs, yc, y_scale, n_fixed, ws):
    """Least-squares RMSE and complexity of every individual marked ``IDIRTY``.

    The model of an individual is intercept + weighted prior columns + weighted
    genes; :func:`symid.sr._lstsq.solve_n` drops non-finite, constant and
    collinear columns.  Poor models get the normal-equation RMSE estimate, near
    exact ones the explicit residual.  Complexity is the genes' total node count.
    ``ws`` comes from :func:`fit_workspace`: whole buffers, never sliced per model.
    """
    code, meta, rmse = pop
    col0 = LEN + code.shape[1]
    feat, G, Fy, means, colok, coef, kept, Lm, vec, order, r = ws
    scale, delta, z, rhs = vec[0], vec[1], vec[2], vec[3]
    for p in range(meta.shape[0]):
        if meta[p, IDIRTY] == 0:
            continue
        meta[p, IDIRTY] = 0
        n_genes = meta[p, NGEN]
        k = n_fixed + n_genes
        total = 0
        for g in range(n_genes):
            total += meta[p, LEN + g]
        meta[p, CX] = total
        if k == 0:
            rmse[p] = y_scale
            continue
        for j in range(n_fixed):
            feat[j] = j
        for g in range(n_genes):
            feat[n_fixed + g] = meta[p, col0 + g]
        gram_system(cache, pairs, feat, k, G, Fy, means, colok)
        rmse[p] = solve_n(cache[0], feat, k, yc, y_scale, G, Fy, means, colok, coef, kept, Lm,
                          scale, delta, z, rhs, order, r, 0.0)
