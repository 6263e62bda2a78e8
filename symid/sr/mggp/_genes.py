"""Compiled kernels of MGGP's genes: structure (subtree ends, node levels and heights),
random trees, mutation and crossover."""

from __future__ import annotations

from numba import njit

from symid.expr import opcodes as oc
from symid.sr.core._population import randbelow
from symid.sr.mggp._layout import (
    HEIGHT_A,
    HEIGHT_B,
    LEVEL_A,
    LEVEL_B,
    MAX_DEPTH,
    N_CONSTS,
    N_VARS,
    P_CONSTANT,
    P_INTERNAL,
    P_LEAF,
    STACK,
)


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
def node_levels(code, p, g, length, int_scratch, row):
    """``int_scratch[row, i]``: depth of node ``i`` in its tree (the root has level 1)."""
    int_scratch[STACK, 0] = 1
    sp = 1
    for i in range(length):
        sp -= 1
        lev = int_scratch[STACK, sp]
        int_scratch[row, i] = lev
        for _ in range(arity(code[p, g, 0, i])):
            int_scratch[STACK, sp] = lev + 1
            sp += 1


@njit(cache=True, nogil=True, inline="always")
def node_heights(code, p, g, length, int_scratch, row):
    """``int_scratch[row, i]``: depth of the subtree rooted at node ``i`` (a terminal: 1)."""
    sp = 0
    for i in range(length - 1, -1, -1):
        h = 1
        for _ in range(arity(code[p, g, 0, i])):
            sp -= 1
            h = max(h, int_scratch[STACK, sp] + 1)
        int_scratch[row, i] = h
        int_scratch[STACK, sp] = h
        sp += 1


@njit(cache=True, nogil=True, inline="always")
def random_terminal(rng, int_cfg, float_cfg):
    """``(op, arg)`` of a random variable, or a constant with probability ``P_CONSTANT``."""
    if int_cfg[N_CONSTS] > 0 and rng.random() < float_cfg[P_CONSTANT]:
        return oc.CONST, randbelow(rng, int_cfg[N_CONSTS])
    return oc.VAR, randbelow(rng, int_cfg[N_VARS])


@njit(cache=True, nogil=True, inline="always")
def random_tree(rng, code, p, g, start, depth, full, func_ops, int_cfg, float_cfg, int_scratch):
    """Write a random tree of depth <= ``depth`` at node ``start`` of gene ``(p, g)``;
    return one past its end.  ``full``: every branch reaches ``depth``; otherwise
    (grow) a node below the root is a terminal with probability ``P_LEAF``."""
    int_scratch[STACK, 0] = depth
    sp = 1
    k = start
    while sp > 0:
        sp -= 1
        d = int_scratch[STACK, sp]
        if d <= 1 or (not full and k > start and rng.random() < float_cfg[P_LEAF]):
            op, arg = random_terminal(rng, int_cfg, float_cfg)
        else:
            op, arg = func_ops[randbelow(rng, func_ops.shape[0])], 0
            for _ in range(arity(op)):
                int_scratch[STACK, sp] = d - 1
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
def subtree_mutation(rng, code, p, g, length, tmp, func_ops, int_cfg, float_cfg, int_scratch):
    """Replace a random subtree of gene ``(p, g)`` by a new grown tree that keeps the
    depth limit (in place, through ``tmp``); returns the new length."""
    node_levels(code, p, g, length, int_scratch, LEVEL_A)
    i = randbelow(rng, length)
    room = int_cfg[MAX_DEPTH] - int_scratch[LEVEL_A, i] + 1
    end = random_tree(rng, tmp, 0, 0, 0, 1 + randbelow(rng, room), False, func_ops, int_cfg,
                      float_cfg, int_scratch)
    n = splice(code, p, g, length, i, subtree_end(code, p, g, i), tmp, 0, 0, 0, end, tmp, 1,
               0)
    for t in range(n):
        code[p, g, 0, t], code[p, g, 1, t] = tmp[1, 0, 0, t], tmp[1, 0, 1, t]
    return n


@njit(cache=True, nogil=True, inline="always")
def point_mutation(rng, code, p, g, length, func_ops, int_cfg, float_cfg):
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
        new_op, new_arg = random_terminal(rng, int_cfg, float_cfg)
        if new_op != op or new_arg != code[p, g, 1, i]:
            code[p, g, 0, i], code[p, g, 1, i] = new_op, new_arg
            return True
    return False


@njit(cache=True, nogil=True, inline="always")
def subtree_crossover(rng, src, a, ga, la, b, gb, lb, out1, i1, g1, out2, i2, g2, int_cfg,
                      float_cfg, int_scratch):
    """Swap random subtrees of genes ``src[a, ga]`` and ``src[b, gb]`` (Koza's 90/10 node
    choice) into ``out1[i1, g1]`` and ``out2[i2, g2]``; returns their lengths.

    A length of 0 means that child would break the depth limit after four tries,
    and the caller keeps the parent's gene.
    """
    node_levels(src, a, ga, la, int_scratch, LEVEL_A)
    node_heights(src, a, ga, la, int_scratch, HEIGHT_A)
    node_levels(src, b, gb, lb, int_scratch, LEVEL_B)
    node_heights(src, b, gb, lb, int_scratch, HEIGHT_B)
    depth = int_cfg[MAX_DEPTH]
    ok1 = ok2 = False
    i = j = 0
    for _ in range(4):
        i = pick_node(rng, src, a, ga, la, float_cfg[P_INTERNAL])
        j = pick_node(rng, src, b, gb, lb, float_cfg[P_INTERNAL])
        ok1 = int_scratch[LEVEL_A, i] - 1 + int_scratch[HEIGHT_B, j] <= depth
        ok2 = int_scratch[LEVEL_B, j] - 1 + int_scratch[HEIGHT_A, i] <= depth
        if ok1 or ok2:
            break
    i_end, j_end = subtree_end(src, a, ga, i), subtree_end(src, b, gb, j)
    len1 = len2 = 0
    if ok1:
        len1 = splice(src, a, ga, la, i, i_end, src, b, gb, j, j_end, out1, i1, g1)
    if ok2:
        len2 = splice(src, b, gb, lb, j, j_end, src, a, ga, i, i_end, out2, i2, g2)
    return len1, len2
