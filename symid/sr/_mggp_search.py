"""One MGGP run: configuration, compiled breeding, the generation loop and the result.

The population lives in two buffers of flat arrays (``pop = (code, meta, rmse)``,
see :mod:`symid.sr._mggp_kernels`), the current and the next generation, swapped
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

import time
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from symid.expr import Call, Const, Expr, Var, compile_trees
from symid.expr import _opcodes as oc
from symid.expr._functions import BY_OPCODE
from symid.sr import _mggp_kernels as mk
from symid.sr._budget import Cadence, Deadline
from symid.sr._population import randbelow
from symid.sr._search import QUANTUM_REL, STALL_REL, finalize, search_box
from symid.sr._tuned_elites import EliteArchive, tune_elites


@dataclass(frozen=True)
class MGGPConfig:
    """Settings of one MGGP run (never mutated by running).

    Parameters mirror :class:`symid.sr.MGGPRegressor`; ``opcodes`` are the
    compiled codes of the function set.  The fields below ``p_high_level`` are
    internal (*ours*): ``p_subtree``, the share of subtree (vs point) mutations;
    ``p_constant``, the chance that a new terminal is a constant; ``p_leaf``, the
    chance that a grown node below the root is a terminal; ``p_internal``, the
    chance that crossover cuts at a function node (Koza's 90/10 rule);
    ``exact_generations``, the generations run after an exact fit, in which only
    simpler exact models can win; ``stall_generations``, the generations without a
    5 % better RMSE after which the population restarts from random genes (the
    best model so far is kept apart).
    """

    opcodes: tuple[int, ...]
    constants: tuple[float, ...] = (0.5, 1.0, 2.0)
    max_genes: int = 4
    max_depth: int = 4
    population_size: int = 500
    n_generations: int = 100
    tournament_size: int = 3
    p_pareto: float = 0.0
    elite_fraction: float = 0.02
    p_crossover: float = 0.84
    p_high_level: float = 0.2
    p_subtree: float = 0.6
    p_constant: float = 0.1
    p_leaf: float = 0.3
    p_internal: float = 0.9
    #: the last ``n_fixed`` columns of X are prior features, held in every model
    n_fixed: int = 0
    exact_generations: int = 10
    stall_generations: int = 25
    time_limit: float | None = None
    #: the end of the run's share of the fit's budget (else ``time_limit`` from its start)
    deadline: Deadline | None = None
    #: tune the constants inside the genes of the run's elites when it ends
    tune_constants: bool = False
    #: genes must be safe on the training box plus this margin (None: no check)
    domain_margin: float | None = 0.1
    #: that box, ``(lower, upper)``, when the run sees only some of the training rows
    domain_box: tuple | None = None


@dataclass(frozen=True)
class MGGPResult:
    """What one run found (the fields of :class:`symid.sr.SNGPResult`, plus cache counts).

    ``n_evaluations`` counts node-sample evaluations: function nodes computed
    (a single-terminal gene counts one copied node) times the number of samples.
    """

    features: tuple[Expr, ...]
    coefficients: np.ndarray
    intercept: float
    rmse: float
    complexity: int
    history: tuple[float, ...]
    n_generations: int
    n_evaluations: int
    seconds: float
    stopped_by: str = field(default="generations")
    n_cache_hits: int = 0
    n_cache_misses: int = 0
    n_search_rows: int = 0
    n_clock_checks: int = 0
    tuning: dict | None = None


# --------------------------------------------------------------------- breeding
@njit(cache=True, nogil=True, inline="always")
def random_gene(rng, code, p, g, func_ops, icfg, fcfg, isc):
    """Ramped half-and-half: a depth in ``1..max_depth``, full or grow alike."""
    depth = 1 + randbelow(rng, icfg[mk.MAX_DEPTH])
    return mk.random_tree(rng, code, p, g, 0, depth, rng.random() < 0.5, func_ops, icfg, fcfg,
                          isc)


@njit(cache=True, nogil=True, inline="always")
def new_gene(rng, pop, p, g, func_ops, icfg, fcfg, isc):
    code, meta = pop[0], pop[1]
    meta[p, mk.LEN + g] = random_gene(rng, code, p, g, func_ops, icfg, fcfg, isc)
    meta[p, mk.LEN + code.shape[1] + g] = -1


@njit(cache=True, nogil=True)
def init_population(rng, pop, func_ops, icfg, fcfg, isc):
    """Every individual: 1 to ``max_genes`` random genes, all to be evaluated."""
    meta = pop[1]
    for p in range(meta.shape[0]):
        n = 1 + randbelow(rng, icfg[mk.MAX_GENES])
        for g in range(n):
            new_gene(rng, pop, p, g, func_ops, icfg, fcfg, isc)
        meta[p, mk.NGEN] = n
        meta[p, mk.IDIRTY] = 1


@njit(cache=True, nogil=True, inline="always")
def copy_gene(s_code, s_meta, a, ga, d_code, d_meta, i, g):
    length = s_meta[a, mk.LEN + ga]
    for t in range(length):
        d_code[i, g, 0, t], d_code[i, g, 1, t] = s_code[a, ga, 0, t], s_code[a, ga, 1, t]
    col0 = mk.LEN + s_code.shape[1]
    d_meta[i, mk.LEN + g] = length
    d_meta[i, col0 + g] = s_meta[a, col0 + ga]


@njit(cache=True, nogil=True, inline="always")
def copy_individual(src, a, dst, i):
    """Individual ``a`` of ``src`` becomes individual ``i`` of ``dst``, fitness included."""
    s_code, s_meta, s_rmse = src
    d_code, d_meta, d_rmse = dst
    for g in range(s_meta[a, mk.NGEN]):
        copy_gene(s_code, s_meta, a, g, d_code, d_meta, i, g)
    d_meta[i, mk.NGEN] = s_meta[a, mk.NGEN]
    d_meta[i, mk.IDIRTY] = 0
    d_meta[i, mk.CX] = s_meta[a, mk.CX]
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
            if key1[j] <= key1[i] and meta[j, mk.CX] <= meta[i, mk.CX] and (
                    key1[j] < key1[i] or meta[j, mk.CX] < meta[i, mk.CX]):
                dominated = True
                break
        if not dominated:
            cand[size + n_front] = i
            n_front += 1
    return cand[size + randbelow(rng, n_front)]


@njit(cache=True, nogil=True, inline="always")
def select(rng, key1, meta, icfg, fcfg, cand):
    """Tournament selection: Pareto tournament with probability ``p_pareto``, else the
    best of ``tournament_size`` by quantised RMSE, ties to the smaller model."""
    size = icfg[mk.TOURNAMENT]
    if fcfg[mk.P_PARETO] > 0.0 and rng.random() < fcfg[mk.P_PARETO]:
        return _pareto_pick(rng, key1, meta, size, cand)
    n = key1.shape[0]
    best = randbelow(rng, n)
    for _ in range(size - 1):
        j = randbelow(rng, n)
        if key1[j] < key1[best] or (key1[j] == key1[best] and meta[j, mk.CX] < meta[best, mk.CX]):
            best = j
    return best


@njit(cache=True, nogil=True, inline="always")
def mutate(rng, pop, i, func_ops, icfg, fcfg, tmp, isc):
    """Mutate one gene of individual ``i`` in place (a gene-less individual gets one)."""
    code, meta = pop[0], pop[1]
    meta[i, mk.IDIRTY] = 1
    if meta[i, mk.NGEN] == 0:
        new_gene(rng, pop, i, 0, func_ops, icfg, fcfg, isc)
        meta[i, mk.NGEN] = 1
        return
    g = randbelow(rng, meta[i, mk.NGEN])
    meta[i, mk.LEN + code.shape[1] + g] = -1
    length = meta[i, mk.LEN + g]
    if rng.random() >= fcfg[mk.P_SUBTREE] and mk.point_mutation(rng, code, i, g, length,
                                                                 func_ops, icfg, fcfg):
        return
    meta[i, mk.LEN + g] = mk.subtree_mutation(rng, code, i, g, length, tmp, func_ops, icfg,
                                              fcfg, isc)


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
    for g in range(c_meta[p, mk.NGEN]):
        if sel[flip, g] == 0:
            sel[2, n], sel[3, n] = p, g
            n += 1
    for g in range(c_meta[q, mk.NGEN]):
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
    n_meta[i, mk.NGEN] = n
    n_meta[i, mk.IDIRTY] = 1


@njit(cache=True, nogil=True, inline="always")
def high_level_crossover(rng, cur, a, b, nxt, i, second, icfg, sel):
    """Exchange randomly chosen whole genes between parents ``a`` and ``b``."""
    _choose_genes(rng, sel, 0, cur[1][a, mk.NGEN])
    _choose_genes(rng, sel, 1, cur[1][b, mk.NGEN])
    _assemble(rng, cur, a, b, 0, nxt, i, icfg[mk.MAX_GENES], sel)
    if second:
        _assemble(rng, cur, b, a, 1, nxt, i + 1, icfg[mk.MAX_GENES], sel)


@njit(cache=True, nogil=True, inline="always")
def low_level_crossover(rng, cur, a, b, nxt, i, second, icfg, fcfg, tmp, isc):
    """Swap subtrees of one random gene of each parent (both parents need a gene)."""
    c_code, c_meta = cur[0], cur[1]
    n_code, n_meta = nxt[0], nxt[1]
    col0 = mk.LEN + c_code.shape[1]
    copy_individual(cur, a, nxt, i)
    ga, gb = randbelow(rng, c_meta[a, mk.NGEN]), randbelow(rng, c_meta[b, mk.NGEN])
    if second:
        copy_individual(cur, b, nxt, i + 1)
    len1, len2 = mk.subtree_crossover(
        rng, c_code, a, ga, c_meta[a, mk.LEN + ga], b, gb, c_meta[b, mk.LEN + gb], n_code, i,
        ga, n_code if second else tmp, i + 1 if second else 0, gb if second else 0, icfg,
        fcfg, isc)
    if len1 > 0:
        n_meta[i, mk.LEN + ga], n_meta[i, col0 + ga], n_meta[i, mk.IDIRTY] = len1, -1, 1
    if second and len2 > 0:
        n_meta[i + 1, mk.LEN + gb], n_meta[i + 1, col0 + gb] = len2, -1
        n_meta[i + 1, mk.IDIRTY] = 1


@njit(cache=True, nogil=True)
def breed(rng, cur, nxt, key1, elites, func_ops, icfg, fcfg, tmp, isc, sel):
    """Fill ``nxt``: the elites unchanged, then children of tournament-selected parents."""
    meta = cur[1]
    n = key1.shape[0]
    cand = np.empty(2 * icfg[mk.TOURNAMENT], dtype=np.int64)
    for e in range(elites.shape[0]):
        copy_individual(cur, elites[e], nxt, e)
    i = elites.shape[0]
    while i < n:
        second = i + 1 < n
        if rng.random() < fcfg[mk.P_CROSSOVER]:
            a = select(rng, key1, meta, icfg, fcfg, cand)
            b = select(rng, key1, meta, icfg, fcfg, cand)
            if rng.random() < fcfg[mk.P_HIGH_LEVEL] or meta[a, mk.NGEN] == 0 or (
                    meta[b, mk.NGEN] == 0):
                high_level_crossover(rng, cur, a, b, nxt, i, second, icfg, sel)
            else:
                low_level_crossover(rng, cur, a, b, nxt, i, second, icfg, fcfg, tmp, isc)
            i += 2 if second else 1
        else:
            copy_individual(cur, select(rng, key1, meta, icfg, fcfg, cand), nxt, i)
            mutate(rng, nxt, i, func_ops, icfg, fcfg, tmp, isc)
            i += 1


# ------------------------------------------------------------------- population
def _new_pop(n, max_genes, max_nodes):
    return (np.zeros((n, max_genes, 2, max_nodes), np.int32),
            np.zeros((n, mk.LEN + 2 * max_genes), np.int64), np.zeros(n))


def _new_cache(n_rows, n_samples, max_nodes):
    """Column cache arrays (see :mod:`symid.sr._mggp_kernels`); :func:`sweep` readies them."""
    return (np.zeros((n_rows, n_samples)), np.zeros((n_rows, 4)),
            np.zeros((n_rows, 2, max_nodes), np.int32), np.zeros((n_rows, 3), np.int64),
            np.zeros(n_rows, np.uint64), np.zeros(n_rows, np.int64),
            np.zeros((1 << int(np.ceil(np.log2(2 * n_rows))), 2), np.uint64),
            np.zeros(mk.N_COUNTERS, np.int64))


class _Population:
    """The arrays of one MGGP run: two population buffers, the column cache, scratch."""

    def __init__(self, X, y, config: MGGPConfig, box=None):
        X = np.array(X, dtype=np.float64, order="C", copy=True)
        n_samples, n_vars = X.shape
        self.config = config
        self.XT = np.ascontiguousarray(X.T)
        consts = np.asarray(config.constants, dtype=np.float64)
        self.CT = np.ascontiguousarray(np.repeat(consts[:, None], n_samples, axis=1))
        P, G, fixed = config.population_size, config.max_genes, config.n_fixed
        M = 2 ** config.max_depth - 1
        self.pops = [_new_pop(P, G, M), _new_pop(P, G, M)]
        self.func_ops = np.asarray(config.opcodes, dtype=np.int64)
        self.yc = np.ascontiguousarray(y, dtype=np.float64) - float(np.mean(y))
        y_scale = max(float(np.std(y)), 1e-300)
        self.quantum = QUANTUM_REL * y_scale
        self.icfg = np.zeros(mk.N_ICFG, dtype=np.int64)
        self.icfg[[mk.N_VARS, mk.N_CONSTS, mk.MAX_DEPTH, mk.MAX_GENES, mk.TOURNAMENT,
                   mk.N_FIXED]] = (n_vars, consts.shape[0], config.max_depth, G,
                                   config.tournament_size, fixed)
        self.fcfg = np.zeros(mk.N_FCFG)
        self.fcfg[[mk.P_PARETO, mk.P_CROSSOVER, mk.P_HIGH_LEVEL, mk.P_SUBTREE, mk.P_CONSTANT,
                   mk.P_LEAF, mk.P_INTERNAL, mk.QUANTUM, mk.Y_SCALE]] = (
            config.p_pareto, config.p_crossover, config.p_high_level, config.p_subtree,
            config.p_constant, config.p_leaf, config.p_internal, self.quantum, y_scale)
        # the cache grows on demand up to the worst case (live genes + one new gene each)
        self.max_rows = fixed + 2 * P * G
        self.cache = _new_cache(min(self.max_rows, fixed + P * G // 2 + 64), n_samples, M)
        self.cache[0][:fixed] = self.XT[n_vars - fixed:]
        for c in range(fixed):
            mk.fill_stats(self.cache[0], self.cache[1], c, self.yc)
        mk.sweep(self.cache, self.cur, fixed)
        n_pairs = 1 << int(np.ceil(np.log2(8 * P * G)))
        self.pairs = (np.full((n_pairs, 4), -1, np.int64), np.zeros(n_pairs))
        self.scratch = np.zeros((M, n_samples))
        self.isc = np.zeros((5, M + 1), np.int64)
        # the variables' box, then one enclosure per node position (gene_safe)
        self.dom = np.zeros((2, 0))
        if box is not None:
            self.dom = np.zeros((2, n_vars + M))
            self.dom[0, :n_vars], self.dom[1, :n_vars] = box
        self.tmp = np.zeros((2, 1, 2, M), np.int32)
        self.sel = np.zeros((4, 2 * G), np.int64)
        self.ws = mk.fit_workspace(fixed + G, n_samples)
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
        init_population(rng, self.cur, self.func_ops, self.icfg, self.fcfg, self.isc)
        self.settle(self.cur)

    def generation(self, rng) -> None:
        """Breed the next generation into the spare buffer, evaluate and fit it, swap."""
        self.breed(rng)
        self.settle(self.pops[1])
        self.pops.reverse()

    def breed(self, rng) -> None:
        """Elites and children of the current population into the spare buffer."""
        breed(rng, self.cur, self.pops[1], self.key1, self.order[:self.n_elite], self.func_ops,
              self.icfg, self.fcfg, self.tmp, self.isc, self.sel)

    def settle(self, pop) -> None:
        """Columns for the changed genes of ``pop``, fits for its changed individuals."""
        self.reserve(pop)
        self.evaluate(pop)
        self.fit(pop)

    def reserve(self, pop) -> None:
        """Enough free cache rows for every changed gene of ``pop``: first evict the rows
        the live population does not use, then, if that is not enough, grow the cache."""
        needed = mk.count_dirty(pop)
        if self.counters[mk.N_FREE] >= needed:
            return
        used = mk.sweep(self.cache, self.cur, self.config.n_fixed)
        if self.counters[mk.N_FREE] >= needed:
            return
        old = self.cache
        rows = min(self.max_rows, max(used + needed, int(1.5 * old[0].shape[0])))
        self.cache = _new_cache(rows, old[0].shape[1], old[2].shape[2])
        for new, kept in zip(self.cache[:5], old[:5], strict=True):
            new[:kept.shape[0]] = kept
        self.cache[7][:] = old[7]
        mk.sweep(self.cache, self.cur, self.config.n_fixed)

    def evaluate(self, pop) -> None:
        mk.evaluate_offspring(pop, self.cache, self.XT, self.CT, self.yc, self.scratch,
                              self.isc, self.dom)

    def fit(self, pop) -> None:
        mk.fit_population(pop, self.cache, self.pairs, self.yc, self.fcfg[mk.Y_SCALE],
                          self.config.n_fixed, self.ws)
        self.order = mk.rank(pop, self.quantum, self.key1)

    @property
    def best_key(self) -> tuple[float, int]:
        """Quantised RMSE and complexity of the population's best individual."""
        b = self.order[0]
        return float(self.key1[b]), int(self.cur[1][b, mk.CX])

    def genes(self, p) -> list[tuple[np.ndarray, np.ndarray, int]]:
        """``(ops, args, cache row)`` of every gene of individual ``p`` (copies)."""
        code, meta = self.cur[0], self.cur[1]
        col0 = mk.LEN + code.shape[1]
        return [(code[p, g, 0, :meta[p, mk.LEN + g]].copy(),
                 code[p, g, 1, :meta[p, mk.LEN + g]].copy(), int(meta[p, col0 + g]))
                for g in range(meta[p, mk.NGEN])]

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


# ------------------------------------------------------------------------ a run
class _Interrupted(Exception):
    """Ctrl-C between generations: carries the best individual found so far."""

    def __init__(self, best, history):
        super().__init__("interrupted")
        self.best, self.history = best, history


def _generations(pop: _Population, config: MGGPConfig, rng, progress, cadence,
                 archive: EliteArchive, variables=()):
    """The generation loop of :func:`run_mggp`; returns ``(best genes, history, stopped_by)``.
    The best individual of a stalled population goes to ``archive`` before the restart."""
    best_key, best = pop.best_key, pop.snapshot()
    history: list[float] = []
    stopped_by, polish = "generations", None
    since, run_best = 0, best_key[0]
    try:
        for gen in range(config.n_generations):
            if cadence is not None and cadence.run(1, lambda _: pop.generation(rng)) == 0:
                stopped_by = "time_limit"
                break
            if cadence is None:
                pop.generation(rng)
            if pop.best_key < best_key:
                best_key, best = pop.best_key, pop.snapshot()
            history.append(float(best_key[0] * pop.quantum))
            if progress is not None:
                progress(gen + 1, config.n_generations, history[-1])
            since += 1
            if pop.best_key[0] < run_best * (1.0 - STALL_REL):
                since, run_best = 0, pop.best_key[0]
            if best_key[0] == 0:
                polish = config.exact_generations if polish is None else polish - 1
                if polish <= 0:
                    stopped_by = "exact_fit"
                    break
            elif since >= config.stall_generations:
                archive.offer(pop.best_key, lambda: (_gene_trees(pop.snapshot(), config,
                                                                 variables), None))
                pop.reset(rng)
                since, run_best = 0, pop.best_key[0]
    except KeyboardInterrupt:
        raise _Interrupted(best, history) from None
    archive.offer(pop.best_key, lambda: (_gene_trees(pop.snapshot(), config, variables), None))
    return best, history, stopped_by


def _cadence(config: MGGPConfig, start: float, reserve: float) -> Cadence | None:
    """The run's clock schedule (one generation a unit), or None without a time limit."""
    deadline = config.deadline
    if deadline is None and config.time_limit is not None:
        deadline = Deadline(start + config.time_limit, config.time_limit)
    return Cadence(deadline, reserve) if deadline is not None and deadline.limited else None


def _final_model(pop, best, X, y, variables, config):
    """The best genes as trees, refitted on the run's rows."""
    variables = list(variables)
    fixed_names = variables[len(variables) - config.n_fixed:] if config.n_fixed else []
    trees = _gene_trees(best, config, variables)
    columns = (compile_trees(trees, variables).evaluate(X).T if trees
               else np.empty((len(y), 0)))
    return finalize(trees, columns, np.asarray(y, dtype=float), pop.quantum,
                    {Var(v) for v in fixed_names})


def _gene_trees(genes, config, variables) -> list[Expr]:
    """The prior-feature variables and the genes of an individual, as trees."""
    variables = list(variables)
    fixed_names = variables[len(variables) - config.n_fixed:] if config.n_fixed else []
    return ([Var(v) for v in fixed_names]
            + [gene_tree(ops, args, config.constants, variables) for ops, args in genes])


def run_mggp(X, y, variables, config: MGGPConfig, rng: np.random.Generator,
             progress=None, rows=None) -> MGGPResult:
    """Run MGGP on ``X`` of shape (n_samples, n_variables) and ``y`` of shape (n_samples,).

    The best individual seen (quantised training RMSE, then complexity) is
    returned after refitting: identical genes merged, genes whose removal does
    not change the quantised RMSE dropped, coefficients snapped to 0 and +-1
    where that costs nothing (:func:`symid.sr._search.finalize`).  Once the fit
    is exact the run goes on for ``config.exact_generations`` generations, in
    which only simpler exact models can win, and stops.  A population whose best
    RMSE has not improved by 5 % in ``config.stall_generations`` generations is
    replaced by a new random one (*ours*, as SNGP restarts a stalled run).

    ``progress``, if given, is called as ``progress(generation, n_generations,
    rmse)`` after every generation.  Ctrl-C (``KeyboardInterrupt``) stops the run
    at the next generation boundary and returns the best model so far, with
    ``stopped_by == "interrupted"``.  ``rows``, if given, are the only rows the run
    works on (the estimator refits the winning model on all rows).  With a deadline
    (``config.deadline``, else ``config.time_limit`` from now) a generation starts
    only when its measured cost fits in the time left.
    """
    start = time.perf_counter()
    box = search_box(X, config)
    if rows is not None:
        X, y = np.asarray(X)[rows], np.asarray(y, dtype=np.float64)[rows]
    pop = _Population(X, y, config, box)
    pop.reset(rng)
    cadence = _cadence(config, start, 0.0)
    archive = EliteArchive(config.tune_constants)
    try:
        best, history, stopped_by = _generations(pop, config, rng, progress, cadence,
                                                 archive, variables)
    except _Interrupted as stop:
        best, history, stopped_by = stop.best, stop.history, "interrupted"
    final = _final_model(pop, best, X, y, variables, config)
    fixed = set(_gene_trees([], config, variables))
    (trees, coef, intercept, rmse), tuning = tune_elites(
        final, archive, np.asarray(X, dtype=float), np.asarray(y, dtype=float), variables,
        pop.quantum, fixed, finalize,
        None if cadence is None else cadence.deadline.remaining, config.max_depth)
    counters = pop.counters
    return MGGPResult(
        features=tuple(trees), coefficients=coef, intercept=intercept, rmse=rmse,
        complexity=int(sum(t.size for t in trees)), history=tuple(history),
        n_generations=len(history), n_evaluations=int(counters[mk.N_EVALS]),
        seconds=time.perf_counter() - start, stopped_by=stopped_by,
        n_cache_hits=int(counters[mk.N_HITS]), n_cache_misses=int(counters[mk.N_MISSES]),
        n_search_rows=len(y),
        n_clock_checks=0 if cadence is None else cadence.n_checks,
        tuning=tuning if config.tune_constants else None)
