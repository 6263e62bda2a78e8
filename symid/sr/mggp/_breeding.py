"""Compiled breeding of one MGGP generation: selection, crossover and mutation.

The population lives in two buffers of flat arrays (``pop = (code, meta, rmse)``,
see :mod:`symid.sr.mggp._layout`), the current and the next generation, swapped
after each generation.  A generation copies the elites, then fills the
population with children of tournament-selected parents (:func:`breed`):
crossover with probability ``p_crossover`` -- high-level (exchange whole genes)
with probability ``p_high_level``, else low-level (swap subtrees of one gene of
each parent) -- and otherwise mutation of one gene (subtree mutation with
probability ``p_subtree``, else point mutation).  Only the genes an operator
changed wait for a column: they are looked up in the column cache and evaluated
when new, and only the changed individuals are refitted, all in compiled code;
Python sees generation boundaries only.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from symid.sr.core._population import randbelow
from symid.sr.mggp._genes import point_mutation, random_tree, subtree_crossover, subtree_mutation
from symid.sr.mggp._layout import (
    CX,
    IDIRTY,
    LEN,
    MAX_DEPTH,
    MAX_GENES,
    NGEN,
    P_CROSSOVER,
    P_HIGH_LEVEL,
    P_PARETO,
    P_SUBTREE,
    TOURNAMENT,
)


# --------------------------------------------------------------------- breeding
@njit(cache=True, nogil=True, inline="always")
def random_gene(rng, code, p, g, func_ops, int_cfg, float_cfg, int_scratch):
    """Ramped half-and-half: a depth in ``1..max_depth``, full or grow alike."""
    depth = 1 + randbelow(rng, int_cfg[MAX_DEPTH])
    return random_tree(rng, code, p, g, 0, depth, rng.random() < 0.5, func_ops, int_cfg, float_cfg,
                          int_scratch)


@njit(cache=True, nogil=True, inline="always")
def new_gene(rng, pop, p, g, func_ops, int_cfg, float_cfg, int_scratch):
    code, meta = pop[0], pop[1]
    meta[p, LEN + g] = random_gene(rng, code, p, g, func_ops, int_cfg, float_cfg, int_scratch)
    meta[p, LEN + code.shape[1] + g] = -1


@njit(cache=True, nogil=True)
def init_population(rng, pop, func_ops, int_cfg, float_cfg, int_scratch):
    """Every individual: 1 to ``max_genes`` random genes, all to be evaluated."""
    meta = pop[1]
    for p in range(meta.shape[0]):
        n = 1 + randbelow(rng, int_cfg[MAX_GENES])
        for g in range(n):
            new_gene(rng, pop, p, g, func_ops, int_cfg, float_cfg, int_scratch)
        meta[p, NGEN] = n
        meta[p, IDIRTY] = 1


@njit(cache=True, nogil=True, inline="always")
def copy_gene(s_code, s_meta, a, ga, d_code, d_meta, i, g):
    length = s_meta[a, LEN + ga]
    for t in range(length):
        d_code[i, g, 0, t], d_code[i, g, 1, t] = s_code[a, ga, 0, t], s_code[a, ga, 1, t]
    col0 = LEN + s_code.shape[1]
    d_meta[i, LEN + g] = length
    d_meta[i, col0 + g] = s_meta[a, col0 + ga]


@njit(cache=True, nogil=True, inline="always")
def copy_individual(src, a, dst, i):
    """Individual ``a`` of ``src`` becomes individual ``i`` of ``dst``, fitness included."""
    s_code, s_meta, s_rmse = src
    d_code, d_meta, d_rmse = dst
    for g in range(s_meta[a, NGEN]):
        copy_gene(s_code, s_meta, a, g, d_code, d_meta, i, g)
    d_meta[i, NGEN] = s_meta[a, NGEN]
    d_meta[i, IDIRTY] = 0
    d_meta[i, CX] = s_meta[a, CX]
    d_rmse[i] = s_rmse[a]


@njit(cache=True, nogil=True, inline="always")
def _pareto_pick(rng, key1, meta, size, cand):
    """A random member of the non-dominated set (error vs complexity) of a tournament."""
    n = key1.shape[0]
    for t in range(size):
        cand[t] = randbelow(rng, n)
    n_front = 0
    for t in range(size):
        i = cand[t]
        dominated = False
        for u in range(size):
            j = cand[u]
            if key1[j] <= key1[i] and meta[j, CX] <= meta[i, CX] and (
                    key1[j] < key1[i] or meta[j, CX] < meta[i, CX]):
                dominated = True
                break
        if not dominated:
            cand[size + n_front] = i
            n_front += 1
    return cand[size + randbelow(rng, n_front)]


@njit(cache=True, nogil=True, inline="always")
def select(rng, key1, meta, int_cfg, float_cfg, cand):
    """Tournament selection: Pareto tournament with probability ``p_pareto``, else the
    best of ``tournament_size`` by quantised RMSE, ties to the smaller model."""
    size = int_cfg[TOURNAMENT]
    if float_cfg[P_PARETO] > 0.0 and rng.random() < float_cfg[P_PARETO]:
        return _pareto_pick(rng, key1, meta, size, cand)
    n = key1.shape[0]
    best = randbelow(rng, n)
    for _ in range(size - 1):
        j = randbelow(rng, n)
        if key1[j] < key1[best] or (key1[j] == key1[best] and meta[j, CX] < meta[best, CX]):
            best = j
    return best


@njit(cache=True, nogil=True, inline="always")
def mutate(rng, pop, i, func_ops, int_cfg, float_cfg, tmp, int_scratch):
    """Mutate one gene of individual ``i`` in place (a gene-less individual gets one)."""
    code, meta = pop[0], pop[1]
    meta[i, IDIRTY] = 1
    if meta[i, NGEN] == 0:
        new_gene(rng, pop, i, 0, func_ops, int_cfg, float_cfg, int_scratch)
        meta[i, NGEN] = 1
        return
    g = randbelow(rng, meta[i, NGEN])
    meta[i, LEN + code.shape[1] + g] = -1
    length = meta[i, LEN + g]
    if rng.random() >= float_cfg[P_SUBTREE] and point_mutation(rng, code, i, g, length,
                                                                 func_ops, int_cfg, float_cfg):
        return
    meta[i, LEN + g] = subtree_mutation(rng, code, i, g, length, tmp, func_ops, int_cfg,
                                              float_cfg, int_scratch)


@njit(cache=True, nogil=True, inline="always")
def _choose_genes(rng, sel, row, n):
    """Each of ``n`` genes with probability 1/2, at least one."""
    any_chosen = False
    for g in range(n):
        sel[row, g] = 1 if rng.random() < 0.5 else 0
        any_chosen = any_chosen or sel[row, g] == 1
    if n > 0 and not any_chosen:
        sel[row, randbelow(rng, n)] = 1


@njit(cache=True, nogil=True, inline="always")
def _assemble(rng, cur, p, q, flip, nxt, i, max_genes, sel):
    """Child ``i``: the genes of ``p`` not chosen plus the chosen genes of ``q`` (rows
    ``flip`` and ``1 - flip`` of ``sel``); random genes dropped down to ``max_genes``."""
    c_code, c_meta = cur[0], cur[1]
    n = 0
    for g in range(c_meta[p, NGEN]):
        if sel[flip, g] == 0:
            sel[2, n], sel[3, n] = p, g
            n += 1
    for g in range(c_meta[q, NGEN]):
        if sel[1 - flip, g] == 1:
            sel[2, n], sel[3, n] = q, g
            n += 1
    while n > max_genes:
        k = randbelow(rng, n)
        n -= 1
        sel[2, k], sel[3, k] = sel[2, n], sel[3, n]
    n_code, n_meta = nxt[0], nxt[1]
    for t in range(n):
        copy_gene(c_code, c_meta, sel[2, t], sel[3, t], n_code, n_meta, i, t)
    n_meta[i, NGEN] = n
    n_meta[i, IDIRTY] = 1


@njit(cache=True, nogil=True, inline="always")
def high_level_crossover(rng, cur, a, b, nxt, i, second, int_cfg, sel):
    """Exchange randomly chosen whole genes between parents ``a`` and ``b``."""
    _choose_genes(rng, sel, 0, cur[1][a, NGEN])
    _choose_genes(rng, sel, 1, cur[1][b, NGEN])
    _assemble(rng, cur, a, b, 0, nxt, i, int_cfg[MAX_GENES], sel)
    if second:
        _assemble(rng, cur, b, a, 1, nxt, i + 1, int_cfg[MAX_GENES], sel)


@njit(cache=True, nogil=True, inline="always")
def low_level_crossover(rng, cur, a, b, nxt, i, second, int_cfg, float_cfg, tmp, int_scratch):
    """Swap subtrees of one random gene of each parent (both parents need a gene)."""
    c_code, c_meta = cur[0], cur[1]
    n_code, n_meta = nxt[0], nxt[1]
    col0 = LEN + c_code.shape[1]
    copy_individual(cur, a, nxt, i)
    ga, gb = randbelow(rng, c_meta[a, NGEN]), randbelow(rng, c_meta[b, NGEN])
    if second:
        copy_individual(cur, b, nxt, i + 1)
    len1, len2 = subtree_crossover(
        rng, c_code, a, ga, c_meta[a, LEN + ga], b, gb, c_meta[b, LEN + gb], n_code, i,
        ga, n_code if second else tmp, i + 1 if second else 0, gb if second else 0, int_cfg,
        float_cfg, int_scratch)
    if len1 > 0:
        n_meta[i, LEN + ga], n_meta[i, col0 + ga], n_meta[i, IDIRTY] = len1, -1, 1
    if second and len2 > 0:
        n_meta[i + 1, LEN + gb], n_meta[i + 1, col0 + gb] = len2, -1
        n_meta[i + 1, IDIRTY] = 1


@njit(cache=True, nogil=True)
def breed(rng, cur, nxt, key1, elites, func_ops, int_cfg, float_cfg, tmp, int_scratch, sel):
    """Fill ``nxt``: the elites unchanged, then children of tournament-selected parents."""
    meta = cur[1]
    n = key1.shape[0]
    cand = np.empty(2 * int_cfg[TOURNAMENT], dtype=np.int64)
    for e in range(elites.shape[0]):
        copy_individual(cur, elites[e], nxt, e)
    i = elites.shape[0]
    while i < n:
        second = i + 1 < n
        if rng.random() < float_cfg[P_CROSSOVER]:
            a = select(rng, key1, meta, int_cfg, float_cfg, cand)
            b = select(rng, key1, meta, int_cfg, float_cfg, cand)
            if rng.random() < float_cfg[P_HIGH_LEVEL] or meta[a, NGEN] == 0 or (
                    meta[b, NGEN] == 0):
                high_level_crossover(rng, cur, a, b, nxt, i, second, int_cfg, sel)
            else:
                low_level_crossover(rng, cur, a, b, nxt, i, second, int_cfg, float_cfg, tmp,
                                    int_scratch)
            i += 2 if second else 1
        else:
            copy_individual(cur, select(rng, key1, meta, int_cfg, float_cfg, cand), nxt, i)
            mutate(rng, nxt, i, func_ops, int_cfg, float_cfg, tmp, int_scratch)
            i += 1
