"""Benchmark of the MGGP engine: recovery of the mobile-robot models and evaluation throughput.

Run from the repository root::

    python benchmarks/mggp.py            # full run, under a minute on 2 cores
    python benchmarks/mggp.py --quick    # smoke test
    python benchmarks/mggp.py --seeds 10 --out results.json

(plus a one-off numba compile of ~1 min whenever the symid sources changed).

Sections
--------
1. Recovery: default :class:`symid.sr.MGGPRegressor` (``n_jobs=1``) on the three
   next-state models of ``symid.systems.make("mobile-robot")`` from 24 noise-free
   transitions, one seed per run; recovered = RMSE on 1000 fresh transitions
   below 1e-8.
2. Evaluation throughput, MGGP and SNGP side by side in the same process, on the
   same data (a target neither can fit exactly, so no run stops early), timed
   interleaved.  A *node-sample* is one function node computed on one sample.
   Terminals are read in place by MGGP's kernel and are not counted, except that a
   gene that is a single terminal counts one (its column is copied); SNGP's
   counters and sweep count function nodes only, as in ``benchmarks/sngp_engine.py``.

   Evaluators at their limit:

   * SNGP sweep: :func:`symid.expr.kernels.run_program` over SNGP's node array;
   * MGGP kernel sweep: MGGP's whole current population evaluated from an empty
     column cache by its kernel (``evaluate_offspring``: structure hashing, cache
     look-ups, evaluation, column statistics, pruning), node-samples of the
     distinct genes per second;
   * run_program on MGGP's genes: the same distinct genes as one flat program.

   In search:

   * SNGP search: ``counters[N_EVALS]`` / seconds of a 1000-generation epoch;
   * MGGP kernel in search: node-samples of the genes a generation had to evaluate
     / seconds in its evaluation step;
   * MGGP generation: the same node-samples / seconds of the whole generation
     (breeding, evaluation, least squares of every changed individual).

All random numbers come from ``np.random.default_rng``; kernels are loaded or
compiled before anything is timed; BLAS runs in one thread and the process is
pinned to one CPU when the platform allows it.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

import numba
import numpy as np
from _machine import fmt, load_average, median, pin_to_one_cpu
from rich.console import Console
from rich.table import Table
from threadpoolctl import threadpool_limits

import symid
from symid.expr import opcodes as oc
from symid.expr import resolve_functions
from symid.expr.kernels import run_program
from symid.sr.core._population import A0, A1, OP
from symid.sr.mggp import _evaluation as gene_cache
from symid.sr.mggp import _layout as layout
from symid.sr.mggp._config import MGGPConfig
from symid.sr.mggp._estimator import MGGPRegressor
from symid.sr.mggp._population import _new_cache, _Population
from symid.sr.sngp import _kernels as ls
from symid.sr.sngp._config import SNGPConfig
from symid.sr.sngp._search import _Population as SNGPPopulation
from symid.systems import make

OPCODES = tuple(f.opcode for f in resolve_functions(("+", "-", "*", "sin", "cos")))
MODELS = ("x", "y", "phi")
CLEAN_TOL = 1e-8
N_TEST = 1000

console = Console(width=None if sys.stdout.isatty() else 132)










# ------------------------------------------------------------------ 1. recovery
def robot_data(seed: int, n: int, stream: int):
    X, X_next = make("mobile-robot").sample_transitions(n, np.random.default_rng([seed, stream]))
    return X, X_next


def recovery_run(seed: int, model: int) -> dict:
    X, Y = robot_data(seed, 24, 0)
    Xt, Yt = robot_data(seed, N_TEST, 1)
    est = MGGPRegressor(random_state=seed, n_jobs=1)
    t0 = time.perf_counter()
    est.fit(X, Y[:, model])
    seconds = time.perf_counter() - t0
    err = float(np.sqrt(np.mean((est.predict(Xt) - Yt[:, model]) ** 2)))
    return {"seed": seed, "model": MODELS[model], "test_rmse": err,
            "recovered": bool(err < CLEAN_TOL), "fit_seconds": seconds,
            "generations": int(est.n_generations_), "complexity": int(est.complexity_),
            "stopped_by": est.results_[0].stopped_by, "equation": est.equation_}


def section_recovery(n_seeds: int) -> dict:
    console.rule("[bold]1. Recovery of the mobile-robot models (default MGGPRegressor)")
    console.print("x' = x + 0.05 vf cos(phi), y' = y + 0.05 vf sin(phi), phi' = phi + 0.05 va "
                  "from 24 noise-free transitions of make('mobile-robot').sample_transitions; "
                  f"recovered = RMSE on {N_TEST} fresh transitions < {CLEAN_TOL:g}; "
                  f"{n_seeds} seeds; defaults: {_defaults()}.")
    runs = [recovery_run(seed, m) for seed in range(n_seeds) for m in range(3)]
    t = Table(title="Recovery from 24 samples")
    for c in ("model", "recovered", "median fit (s)", "median fit (s), recovered",
              "max fit (s)", "median generations", "median test RMSE", "median nodes"):
        t.add_column(c, justify="right")
    for name in MODELS:
        rs = [r for r in runs if r["model"] == name]
        rec = [r for r in rs if r["recovered"]]
        t.add_row(name, f"{len(rec)}/{len(rs)}", fmt(median(r["fit_seconds"] for r in rs)),
                  fmt(median(r["fit_seconds"] for r in rec)),
                  fmt(max(r["fit_seconds"] for r in rs)),
                  fmt(median(r["generations"] for r in rs), ".0f"),
                  fmt(median(r["test_rmse"] for r in rs), ".2e"),
                  fmt(median(r["complexity"] for r in rs), ".0f"))
    all3 = sum(all(r["recovered"] for r in runs if r["seed"] == s) for s in range(n_seeds))
    t.add_row("all three", f"{all3}/{n_seeds} seeds", fmt(median(
        sum(r["fit_seconds"] for r in runs if r["seed"] == s) for s in range(n_seeds))),
        "", "", "", "", "")
    console.print(t)
    for r in runs:
        if not r["recovered"]:
            console.print(f"  not recovered: seed {r['seed']} {r['model']}': {r['equation']}")
    return {"runs": runs, "all_three": all3}


def _defaults() -> str:
    p = MGGPRegressor().get_params()
    keys = ("population_size", "n_generations", "max_genes", "max_depth", "tournament_size",
            "p_pareto", "elite_fraction", "p_crossover", "p_high_level")
    return ", ".join(f"{k}={p[k]}" for k in keys)


# ---------------------------------------------------------------- 2. throughput
def hard_problem(n: int, rng: np.random.Generator):
    """The target of ``benchmarks/sngp_engine.py``: not in the function set, plus noise."""
    X = rng.uniform(-1.0, 1.0, size=(n, 5))
    y = (np.exp(-X[:, 0] ** 2) * X[:, 1] + np.abs(X[:, 3]) * np.sin(2.0 * X[:, 2])
         + 0.01 * rng.standard_normal(n))
    return X, y


def sngp_population(X, y, rng):
    cfg = SNGPConfig.build(opcodes=OPCODES, population_size=400, max_depth=7, n_features=10,
                     epoch_length=1000, n_epochs=1000)
    pop = SNGPPopulation(X, y, cfg)
    pop.reset(rng)
    pop.epoch(rng, fresh=True)
    return pop


def mggp_population(X, y, rng, warm: int = 5):
    d = MGGPRegressor().get_params()
    cfg = MGGPConfig.build(opcodes=OPCODES, max_genes=d["max_genes"], max_depth=d["max_depth"],
                     population_size=d["population_size"],
                     tournament_size=d["tournament_size"], elite_fraction=d["elite_fraction"])
    pop = _Population(X, y, cfg)
    pop.reset(rng)
    for _ in range(warm):
        pop.generation(rng)
    return pop


def sngp_epoch(pop, rng):
    """Seconds and node-sample evaluations of one epoch of the SNGP local search."""
    e0 = int(pop.counters[ls.N_EVALS])
    t0 = time.perf_counter()
    pop.epoch(rng, fresh=False)
    return time.perf_counter() - t0, int(pop.counters[ls.N_EVALS]) - e0


def mggp_generation(pop, rng):
    """``(seconds total, seconds evaluating, node-samples)`` of one MGGP generation."""
    nxt = pop.pops[1]
    t0 = time.perf_counter()
    pop.breed(rng)
    pop.reserve(nxt)
    e0 = int(pop.counters[layout.N_EVALS])
    t1 = time.perf_counter()
    pop.evaluate(nxt)
    t2 = time.perf_counter()
    pop.fit(nxt)
    pop.pops.reverse()
    return time.perf_counter() - t0, t2 - t1, int(pop.counters[layout.N_EVALS]) - e0


def mggp_generations(pop, rng, min_seconds):
    total = evaluating = evals = 0.0
    n = 0
    while total < min_seconds or n < 3:
        dt, de, ev = mggp_generation(pop, rng)
        total, evaluating, evals, n = total + dt, evaluating + de, evals + ev, n + 1
    return total, evaluating, evals


def _sweep(ops, a0, a1, constants, X, n_func, min_seconds):
    values = np.empty((ops.shape[0], X.shape[0]))
    reps, t0 = 0, time.perf_counter()
    while True:
        run_program(ops, a0, a1, constants, X, values)
        reps += 1
        dt = time.perf_counter() - t0
        if dt >= min_seconds:
            return n_func * X.shape[0] * reps / dt


def sngp_sweep_rate(pop, min_seconds=0.02) -> float:
    ops, a0, a1 = (np.ascontiguousarray(pop.nodes[r]) for r in (OP, A0, A1))
    return _sweep(ops, a0, a1, pop.constants, pop.X, pop.n_nodes - pop.n_terminals,
                  min_seconds)


def genes_program(genes):
    """Genes ``(ops, args)`` in prefix order as one flat node program, with no sharing
    between genes: the very nodes MGGP's kernel computes for them."""
    ops, a0, a1 = [], [], []

    def emit(g_ops, g_args, pos):
        op, arg = int(g_ops[pos]), int(g_args[pos])
        if op < oc.FIRST_FUNCTION:
            ops.append(op), a0.append(arg), a1.append(0)
            return len(ops) - 1, pos + 1
        left, pos = emit(g_ops, g_args, pos + 1)
        right = left
        if op < oc.FIRST_UNARY:
            right, pos = emit(g_ops, g_args, pos)
        ops.append(op), a0.append(left), a1.append(right)
        return len(ops) - 1, pos

    for g_ops, g_args in genes:
        emit(g_ops, g_args, 0)
    return tuple(np.asarray(v, dtype=np.int64) for v in (ops, a0, a1))


def mggp_sweep_rate(pop, X, genes, min_seconds=0.02) -> float:
    """``run_program`` over MGGP's genes (function nodes counted, plus one per
    single-terminal gene, as the kernel counts its copy)."""
    ops, a0, a1 = genes_program(genes)
    n_func = int(np.sum(ops >= oc.FIRST_FUNCTION)) + sum(len(g[0]) == 1 for g in genes)
    Xc = np.array(X, dtype=np.float64, order="C", copy=True)
    return _sweep(ops, a0, a1, np.asarray(pop.config.space.constants, dtype=np.float64), Xc,
                  n_func, min_seconds)


def mggp_kernel_sweep(pop, min_seconds=0.02):
    """MGGP's evaluation kernel at its limit: the whole current population evaluated
    from an empty column cache (each distinct gene once, with hashing, look-ups,
    column statistics and pruning), like SNGP's from-scratch sweep.  Returns the
    rate and the distinct genes, as ``(ops, args)``."""
    code, meta, rmse = pop.cur
    G, n_samples = code.shape[1], pop.XT.shape[1]
    template = meta.copy()
    template[:, layout.IDIRTY] = 1
    template[:, layout.LEN + G:layout.LEN + 2 * G] = -1
    empty = (code, np.zeros_like(meta), rmse)
    cache = _new_cache(int(meta[:, layout.NGEN].sum()) + 1, n_samples, code.shape[3])
    evals, seconds, reps = 0, 0.0, 0
    while seconds < min_seconds or reps == 0:
        reps += 1
        gene_cache.sweep(cache, empty, 0)
        trial, e0 = (code.copy(), template.copy(), rmse.copy()), int(cache[7][layout.N_EVALS])
        t0 = time.perf_counter()
        gene_cache.evaluate_offspring(trial, cache, pop.XT, pop.CT, pop.yc, pop.scratch,
                                      pop.int_scratch, pop.dom)
        seconds += time.perf_counter() - t0
        evals += int(cache[7][layout.N_EVALS]) - e0
    rows = np.flatnonzero(cache[3][:, layout.CLEN] > 0)
    genes = [(cache[2][c, 0, :cache[3][c, layout.CLEN]], cache[2][c, 1, :cache[3][c, layout.CLEN]])
             for c in rows]
    return evals / seconds, genes


def throughput_one(n: int, repeats: int, seed: int) -> dict:
    rng = np.random.default_rng([seed, n])
    X, y = hard_problem(n, rng)
    sngp, mggp = sngp_population(X, y, rng), mggp_population(X, y, rng)
    rows = []
    for _ in range(repeats):
        dt_s, ev_s = sngp_epoch(sngp, rng)
        tot, ev_t, ev_m = mggp_generations(mggp, rng, min_seconds=dt_s)
        kernel_sweep, genes = mggp_kernel_sweep(mggp)
        rows.append((ev_s / dt_s, sngp_sweep_rate(sngp), ev_m / ev_t, ev_m / tot,
                     kernel_sweep, mggp_sweep_rate(mggp, X, genes), ev_t / tot))
    cols = [np.array(c, dtype=float) for c in zip(*rows, strict=True)]
    names = ("sngp_search", "sngp_sweep", "mggp_kernel_in_search", "mggp_generation",
             "mggp_kernel_sweep", "run_program_on_mggp_genes", "mggp_eval_share")
    out = {"n_samples": n, **{k: float(np.median(c)) for k, c in zip(names, cols, strict=True)}}
    for key, (num, den), _ in RATIOS:
        out[key] = float(np.median(cols[names.index(num)] / cols[names.index(den)]))
    out["cache_hits"] = int(mggp.counters[layout.N_HITS])
    out["cache_misses"] = int(mggp.counters[layout.N_MISSES])
    return out


RATES = (("sngp_search", "SNGP search"), ("sngp_sweep", "SNGP sweep"),
         ("mggp_kernel_in_search", "MGGP kernel in search"),
         ("mggp_kernel_sweep", "MGGP kernel sweep"), ("mggp_generation", "MGGP generation"),
         ("run_program_on_mggp_genes", "run_program, MGGP's genes"))
RATIOS = (("sweep_vs_sweep", ("mggp_kernel_sweep", "sngp_sweep"),
           "kernel sweep / SNGP sweep"),
          ("search_vs_search", ("mggp_generation", "sngp_search"),
           "MGGP generation / SNGP search"),
          ("in_search_vs_sngp_sweep", ("mggp_kernel_in_search", "sngp_sweep"),
           "kernel in search / SNGP sweep"),
          ("kernel_vs_run_program", ("mggp_kernel_sweep", "run_program_on_mggp_genes"),
           "kernel sweep / run_program, same genes"))


def section_throughput(sizes, repeats) -> dict:
    console.rule("[bold]2. Evaluation throughput per node-sample, MGGP vs SNGP (same data)")
    console.print("Node-sample = one function node on one sample (see the module docstring). "
                  "SNGP: default population (400 nodes, depth 7, 10 features), epochs of 1000 "
                  "generations; MGGP: default settings, generations timed until they add up "
                  f"to at least one SNGP epoch; medians over {repeats} interleaved repeats.")
    rows = [throughput_one(n, repeats, seed=10 + i) for i, n in enumerate(sizes)]
    t = Table(title="node-samples per second (median)")
    for c in ["samples"] + [title for _, title in RATES] + ["MGGP eval share", "cache hits"]:
        t.add_column(c, justify="right")
    for r in rows:
        hits = r["cache_hits"] / max(1, r["cache_hits"] + r["cache_misses"])
        t.add_row(str(r["n_samples"]), *(f"{r[key]:.3e}" for key, _ in RATES),
                  fmt(r["mggp_eval_share"], ".2f"), fmt(hits, ".2f"))
    console.print(t)
    t = Table(title="ratios, MGGP / reference (median of the repeats; 0.5 = MGGP twice as slow "
                    "per node-sample)")
    t.add_column("samples", justify="right")
    for _, _, title in RATIOS:
        t.add_column(title, justify="right")
    for r in rows:
        t.add_row(str(r["n_samples"]), *(fmt(r[key], ".2f") for key, _, _ in RATIOS))
    console.print(t)
    console.print(
        "Sweeps are evaluators at their limit: 'SNGP sweep' evaluates SNGP's whole node array "
        "with run_program (benchmarks/sngp_engine.py takes SNGP's search to evaluate at that "
        "rate); 'MGGP kernel sweep' evaluates MGGP's whole current population from an empty "
        "column cache through its evaluation kernel (hashing, look-ups, column statistics and "
        "pruning included); 'run_program, MGGP's genes' sweeps the same distinct genes with "
        "symid's compiled evaluator as one program.  In search: 'SNGP search' is SNGP's "
        "node-samples per second of whole search time; 'MGGP kernel in search' the node-samples "
        "of a generation's new genes per second of its evaluation step; 'MGGP generation' the "
        "same node-samples per second of whole generation time (breeding and least squares "
        "of every changed individual included: children inherit most genes with their cached "
        "columns, so a generation evaluates few nodes per individual it refits).  The two "
        "engines' populations mix functions differently (sin and cos cost more than + - *).  "
        "Cache hits: look-ups of changed genes that found their column (unchanged genes are "
        "never looked up).")
    return {"rows": rows}


# ------------------------------------------------------------------------ main
def warm_up() -> float:
    t0 = time.perf_counter()
    rng = np.random.default_rng(0)
    X, y = hard_problem(40, rng)
    pop = mggp_population(X, y, rng, warm=1)
    mggp_generation(pop, rng)
    mggp_sweep_rate(pop, X, mggp_kernel_sweep(pop, 0.0)[1], 0.0)
    sngp = sngp_population(X, y, rng)
    sngp_sweep_rate(sngp, 0.0)
    MGGPRegressor(population_size=30, n_generations=2, random_state=0).fit(X, y)
    return time.perf_counter() - t0


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="smoke test: fewer seeds and sizes")
    p.add_argument("--seeds", type=int, default=None, help="recovery seeds (default 10)")
    p.add_argument("--out", type=Path, default=None, help="write the figures as JSON here")
    return p.parse_args(argv)


def to_json(obj):
    if isinstance(obj, dict):
        return {str(k): to_json(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [to_json(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, float) and not np.isfinite(obj):
        return None
    return obj


def main(argv=None) -> int:
    args = parse_args(argv)
    n_seeds = args.seeds if args.seeds is not None else (3 if args.quick else 10)
    sizes, repeats = ((100, 1000), 3) if args.quick else ((100, 1000, 10000), 7)
    start, cpu_start = time.perf_counter(), time.process_time()
    pinned = pin_to_one_cpu()
    with threadpool_limits(limits=1):
        compile_s = warm_up()
        console.print(f"symid {symid.__version__}, numba {numba.__version__}, numpy "
                      f"{np.__version__}, Python {platform.python_version()}, "
                      f"{os.cpu_count()} CPUs, {pinned}, load average {load_average()}, "
                      f"kernel load/compile before timing {compile_s:.1f} s"
                      + ("; QUICK mode" if args.quick else ""))
        results = {"recovery": section_recovery(n_seeds),
                   "throughput": section_throughput(sizes, repeats)}
    results["total_seconds"] = time.perf_counter() - start
    results["cpu_share"] = (time.process_time() - cpu_start) / results["total_seconds"]
    console.print(f"total {results['total_seconds']:.1f} s; CPU time / wall time = "
                  f"{results['cpu_share']:.2f} (1.00 = had its core to itself); load average "
                  f"now {load_average()}")
    if args.out is not None:
        args.out.write_text(json.dumps(to_json(results), indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
