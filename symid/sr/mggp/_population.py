"""Python side of an MGGP population: the two generation buffers, the column cache,
fitting and ranking, the gene trees."""

from __future__ import annotations

import numpy as np

from symid.expr import BY_OPCODE, Call, Const, Expr, Var
from symid.expr import opcodes as oc
from symid.sr.core._final import QUANTUM_REL
from symid.sr.mggp._breeding import breed, init_population
from symid.sr.mggp._config import MGGPConfig
from symid.sr.mggp._evaluation import count_dirty, evaluate_offspring, fill_stats, rank, sweep
from symid.sr.mggp._layout import (
    CX,
    LEN,
    MAX_DEPTH,
    MAX_GENES,
    N_CONSTS,
    N_COUNTERS,
    N_FIXED,
    N_FLOAT_CFG,
    N_FREE,
    N_INT_CFG,
    N_VARS,
    NGEN,
    P_CONSTANT,
    P_CROSSOVER,
    P_HIGH_LEVEL,
    P_INTERNAL,
    P_LEAF,
    P_PARETO,
    P_SUBTREE,
    QUANTUM,
    TOURNAMENT,
    Y_SCALE,
)
from symid.sr.mggp._least_squares import fit_population, fit_workspace


# ------------------------------------------------------------------- population
def _new_pop(n, max_genes, max_nodes):
    return (np.zeros((n, max_genes, 2, max_nodes), np.int32),
            np.zeros((n, LEN + 2 * max_genes), np.int64), np.zeros(n))


def _new_cache(n_rows, n_samples, max_nodes):
    """Column cache arrays (see :mod:`symid.sr.mggp._layout`); :func:`sweep` readies them."""
    return (np.zeros((n_rows, n_samples)), np.zeros((n_rows, 4)),
            np.zeros((n_rows, 2, max_nodes), np.int32), np.zeros((n_rows, 3), np.int64),
            np.zeros(n_rows, np.uint64), np.zeros(n_rows, np.int64),
            np.zeros((1 << int(np.ceil(np.log2(2 * n_rows))), 2), np.uint64),
            np.zeros(N_COUNTERS, np.int64))


class _Population:
    """The arrays of one MGGP run: two population buffers, the column cache, scratch."""

    def __init__(self, X, y, config: MGGPConfig, box=None):
        X = np.array(X, dtype=np.float64, order="C", copy=True)
        n_samples, n_vars = X.shape
        self.config = config
        self.XT = np.ascontiguousarray(X.T)
        consts = np.asarray(config.space.constants, dtype=np.float64)
        self.CT = np.ascontiguousarray(np.repeat(consts[:, None], n_samples, axis=1))
        P, G, fixed = config.population_size, config.max_genes, config.space.n_fixed
        M = 2 ** config.space.max_depth - 1
        self.pops = [_new_pop(P, G, M), _new_pop(P, G, M)]
        self.func_ops = np.asarray(config.space.opcodes, dtype=np.int64)
        self.yc = np.ascontiguousarray(y, dtype=np.float64) - float(np.mean(y))
        y_scale = max(float(np.std(y)), 1e-300)
        self.quantum = QUANTUM_REL * y_scale
        self.int_cfg = np.zeros(N_INT_CFG, dtype=np.int64)
        self.int_cfg[[N_VARS, N_CONSTS, MAX_DEPTH, MAX_GENES, TOURNAMENT,
                   N_FIXED]] = (n_vars, consts.shape[0], config.space.max_depth, G,
                                   config.tournament_size, fixed)
        self.float_cfg = np.zeros(N_FLOAT_CFG)
        self.float_cfg[[P_PARETO, P_CROSSOVER, P_HIGH_LEVEL, P_SUBTREE, P_CONSTANT,
                   P_LEAF, P_INTERNAL, QUANTUM, Y_SCALE]] = (
            config.p_pareto, config.p_crossover, config.p_high_level, config.p_subtree,
            config.p_constant, config.p_leaf, config.p_internal, self.quantum, y_scale)
        # the cache grows on demand up to the worst case (live genes + one new gene each)
        self.max_rows = fixed + 2 * P * G
        self.cache = _new_cache(min(self.max_rows, fixed + P * G // 2 + 64), n_samples, M)
        self.cache[0][:fixed] = self.XT[n_vars - fixed:]
        for c in range(fixed):
            fill_stats(self.cache[0], self.cache[1], c, self.yc)
        sweep(self.cache, self.cur, fixed)
        n_pairs = 1 << int(np.ceil(np.log2(8 * P * G)))
        self.pairs = (np.full((n_pairs, 4), -1, np.int64), np.zeros(n_pairs))
        self.scratch = np.zeros((M, n_samples))
        self.int_scratch = np.zeros((5, M + 1), np.int64)
        # the variables' box, then one enclosure per node position (gene_safe)
        self.dom = np.zeros((2, 0))
        if box is not None:
            self.dom = np.zeros((2, n_vars + M))
            self.dom[0, :n_vars], self.dom[1, :n_vars] = box
        self.tmp = np.zeros((2, 1, 2, M), np.int32)
        self.sel = np.zeros((4, 2 * G), np.int64)
        self.ws = fit_workspace(fixed + G, n_samples)
        self.n_elite = min(P, int(np.ceil(config.elite_fraction * P)))
        self.order = np.arange(P)
        self.key1 = np.zeros(P)

    @property
    def cur(self):
        return self.pops[0]

    @property
    def counters(self):
        return self.cache[7]

    def reset(self, rng) -> None:
        """A new random population, evaluated and fitted."""
        init_population(rng, self.cur, self.func_ops, self.int_cfg, self.float_cfg,
                        self.int_scratch)
        self.settle(self.cur)

    def generation(self, rng) -> None:
        """Breed the next generation into the spare buffer, evaluate and fit it, swap."""
        self.breed(rng)
        self.settle(self.pops[1])
        self.pops.reverse()

    def breed(self, rng) -> None:
        """Elites and children of the current population into the spare buffer."""
        breed(rng, self.cur, self.pops[1], self.key1, self.order[:self.n_elite], self.func_ops,
              self.int_cfg, self.float_cfg, self.tmp, self.int_scratch, self.sel)

    def settle(self, pop) -> None:
        """Columns for the changed genes of ``pop``, fits for its changed individuals."""
        self.reserve(pop)
        self.evaluate(pop)
        self.fit(pop)

    def reserve(self, pop) -> None:
        """Enough free cache rows for every changed gene of ``pop``: first evict the rows
        the live population does not use, then, if that is not enough, grow the cache."""
        needed = count_dirty(pop)
        if self.counters[N_FREE] >= needed:
            return
        used = sweep(self.cache, self.cur, self.config.space.n_fixed)
        if self.counters[N_FREE] >= needed:
            return
        old = self.cache
        rows = min(self.max_rows, max(used + needed, int(1.5 * old[0].shape[0])))
        self.cache = _new_cache(rows, old[0].shape[1], old[2].shape[2])
        for new, kept in zip(self.cache[:5], old[:5], strict=True):
            new[:kept.shape[0]] = kept
        self.cache[7][:] = old[7]
        sweep(self.cache, self.cur, self.config.space.n_fixed)

    def evaluate(self, pop) -> None:
        evaluate_offspring(pop, self.cache, self.XT, self.CT, self.yc, self.scratch,
                              self.int_scratch, self.dom)

    def fit(self, pop) -> None:
        fit_population(pop, self.cache, self.pairs, self.yc, self.float_cfg[Y_SCALE],
                          self.config.space.n_fixed, self.ws)
        self.order = rank(pop, self.quantum, self.key1)

    @property
    def best_key(self) -> tuple[float, int]:
        """Quantised RMSE and complexity of the population's best individual."""
        b = self.order[0]
        return float(self.key1[b]), int(self.cur[1][b, CX])

    def genes(self, p) -> list[tuple[np.ndarray, np.ndarray, int]]:
        """``(ops, args, cache row)`` of every gene of individual ``p`` (copies)."""
        code, meta = self.cur[0], self.cur[1]
        col0 = LEN + code.shape[1]
        return [(code[p, g, 0, :meta[p, LEN + g]].copy(),
                 code[p, g, 1, :meta[p, LEN + g]].copy(), int(meta[p, col0 + g]))
                for g in range(meta[p, NGEN])]

    def snapshot(self):
        """The genes of the best individual, as ``(ops, args)`` pairs."""
        return [(ops, args) for ops, args, _ in self.genes(self.order[0])]


def gene_tree(ops, args, constants, variables) -> Expr:
    """The expression tree of a gene in prefix order."""
    pos = 0

    def build() -> Expr:
        nonlocal pos
        op, arg = int(ops[pos]), int(args[pos])
        pos += 1
        if op == oc.VAR:
            return Var(variables[arg])
        if op == oc.CONST:
            return Const(float(constants[arg]))
        fn = BY_OPCODE[op]
        return Call(fn.name, tuple(build() for _ in range(fn.arity)))

    return build()
