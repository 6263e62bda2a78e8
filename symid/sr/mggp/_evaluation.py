"""Compiled evaluation of MGGP's genes: the column cache, domain checks, hashing, pruning,
sweeping and ranking."""

from __future__ import annotations

import numpy as np
from numba import njit

from symid.expr import interval_op
from symid.expr import opcodes as oc
from symid.expr.kernels import apply_op
from symid.sr.core._lstsq import _FAST, CONSTANT_TOL
from symid.sr.mggp._layout import (
    _MIX1,
    _MIX2,
    _S27,
    _S30,
    _S31,
    _S32,
    _SEED,
    CLEN,
    CX,
    FY,
    IDIRTY,
    LEN,
    MEAN,
    N_EVALS,
    N_FREE,
    N_HITS,
    N_MISSES,
    NGEN,
    NORM,
    OK,
    STACK,
    USED,
    VERSION,
)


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
def eval_gene(code, p, g, length, XT, CT, scratch, out, int_scratch):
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
            a = int_scratch[STACK, sp]
            b = a
            if op < oc.FIRST_UNARY:
                sp -= 1
                b = int_scratch[STACK, sp]
            apply_op(op, _row(code, p, g, a, XT, CT, scratch),
                     _row(code, p, g, b, XT, CT, scratch), out if i == 0 else scratch[i])
        int_scratch[STACK, sp] = i
        sp += 1
    return n_func


@njit(cache=True, nogil=True)
def gene_safe(code, p, g, length, CT, dom, int_scratch):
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
            a = n_vars + int_scratch[STACK, sp]
            b = a
            if op < oc.FIRST_UNARY:
                sp -= 1
                b = n_vars + int_scratch[STACK, sp]
            lo, hi = interval_op(op, dom[0, a], dom[1, a], dom[0, b], dom[1, b])
            if not lo == lo:
                return False
            dom[0, at], dom[1, at] = lo, hi
        int_scratch[STACK, sp] = i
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
def evaluate_offspring(pop, cache, XT, CT, yc, scratch, int_scratch, dom):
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
                n_eval = eval_gene(code, p, g, length, XT, CT, scratch, cols[c], int_scratch)
                if not gene_safe(code, p, g, length, CT, dom, int_scratch):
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
