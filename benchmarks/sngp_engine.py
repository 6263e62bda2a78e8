"""Benchmark of the compiled SNGP engine: throughput, recovery and scaling.

Run from the repository root::

    python benchmarks/sngp_engine.py            # full run, ~1-2 min on 2 cores
    python benchmarks/sngp_engine.py --quick    # smoke test, ~15 s

(plus a one-off ~35 s numba compile whenever the symid sources changed, see
``_isolated_numba_cache``).
    python benchmarks/sngp_engine.py --seeds 10 --out results.json

Sections
--------
1. Evaluation throughput during search: node-sample evaluations per second of
   the local search (``_Population.epoch``, read from ``counters[N_EVALS]``),
   next to the practical limit measured in the same process, interleaved: a
   straight feed-forward sweep of :func:`symid.expr.kernels.run_program` over
   the same population's nodes.  Also an estimate of the share of search time
   spent evaluating nodes, and unit costs of the least-squares kernels.
2. Recovery of the three discrete-time unicycle models with default
   :class:`symid.SNGPRegressor` settings on one core, clean and noisy.
3. Scaling of the time per generation with the number of samples and the
   population size.

All random numbers come from ``np.random.default_rng``; numba kernels are
loaded / compiled once before anything is timed.  Everything runs in one
thread; the process is pinned to one CPU when the platform allows it.
"""

from __future__ import annotations

import argparse
import hashlib
import importlib.util
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _isolated_numba_cache() -> str | None:
    """A numba cache directory keyed by the content of every symid source file.

    numba's ``cache=True`` invalidates a cached function only when *its own*
    source file changes, not when a callee in another file does, so the
    default ``__pycache__`` can silently hold kernels compiled against older
    code.  Keying the directory by a hash of the whole package rules that out
    (a changed source costs one fresh compile, ~30 s).  ``--repo-cache`` keeps
    numba's default instead.
    """
    if "--repo-cache" in sys.argv[1:] or "NUMBA_CACHE_DIR" in os.environ:
        return None
    spec = importlib.util.find_spec("symid")
    if spec is None or not spec.submodule_search_locations:
        return None
    root = Path(list(spec.submodule_search_locations)[0])
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        digest.update(str(path.relative_to(root)).encode())
        digest.update(path.read_bytes())
    return str(Path(tempfile.gettempdir()) / f"symid-bench-numba-{digest.hexdigest()[:16]}")


NUMBA_CACHE = _isolated_numba_cache()
if NUMBA_CACHE is not None:  # must happen before numba is imported
    os.environ["NUMBA_CACHE_DIR"] = NUMBA_CACHE

import numba  # noqa: E402
import numpy as np  # noqa: E402
from _machine import fmt, load_average, median, pin_to_one_cpu  # noqa: E402
from numba import njit  # noqa: E402
from rich.console import Console  # noqa: E402
from rich.panel import Panel  # noqa: E402
from rich.table import Table  # noqa: E402
from threadpoolctl import threadpool_limits  # noqa: E402

import symid  # noqa: E402
from symid import SNGPRegressor  # noqa: E402
from symid.expr import resolve_functions  # noqa: E402
from symid.expr.kernels import run_program  # noqa: E402
from symid.sr.core._lstsq import solve, update_gram_row  # noqa: E402
from symid.sr.core._population import A0, A1, OP, STALE  # noqa: E402
from symid.sr.sngp import _kernels as ls  # noqa: E402
from symid.sr.sngp._config import SNGPConfig  # noqa: E402
from symid.sr.sngp._search import _Population, run_sngp  # noqa: E402

FUNCTIONS = ("+", "-", "*", "sin", "cos")
OPCODES = tuple(f.opcode for f in resolve_functions(FUNCTIONS))
POPULATION = 400
EPOCH_LENGTH = 1000
TS = 0.05
NOISE_STD = 1e-3
CLEAN_TOL = 1e-8
N_TEST = 1000
BRACKETS = (1, 2, 4, 8, 16)
MODEL_NAMES = ("x'", "y'", "phi'")
PEERS = (
    ("Operon (multi-objective, pop 1000, 100 gens)", "3/3 seeds", "~6 s per model"),
    ("Operon (single-objective)", "~1/3 recovered", "1.5-5 s"),
    ("gplearn", "never recovers", "6-40 s"),
)

console = Console(width=None if sys.stdout.isatty() else 132)


# --------------------------------------------------------------------------- helpers




def loglog_slope(xs, ys) -> float:
    """Least-squares slope of log(y) against log(x)."""
    slope, _ = np.polyfit(np.log(np.asarray(xs, float)), np.log(np.asarray(ys, float)), 1)
    return float(slope)






def git_commit() -> str:
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                             text=True, cwd=Path(__file__).resolve().parent, check=False)
        dirty = subprocess.run(["git", "status", "--porcelain", "--", "symid"],
                               capture_output=True, text=True, check=False,
                               cwd=Path(__file__).resolve().parent).stdout.strip()
        return out.stdout.strip() + (" (symid/ modified)" if dirty else "")
    except OSError:
        return "unknown"


# ------------------------------------------------------------ compiled unit-cost loops
@njit(cache=False)
def _gram_rows(values, feat, yc, G, Fy, means, colok, reps):
    nf = feat.shape[0]
    for r in range(reps):
        update_gram_row(values, feat, r % nf, yc, G, Fy, means, colok)


@njit(cache=False)
def _solves(values, feat, yc, y_scale, G, Fy, means, colok, coef, kept, work, r, reps):
    acc = 0.0
    for _ in range(reps):
        acc += solve(values, feat, yc, y_scale, G, Fy, means, colok, coef, kept, work, r,
                     np.inf)
    return acc


# ------------------------------------------------------------------ search problems
def hard_problem(n: int, rng: np.random.Generator):
    """A target SNGP cannot fit exactly (exp, abs are outside the set; plus noise)."""
    X = rng.uniform(-1.0, 1.0, size=(n, 5))
    y = (np.exp(-X[:, 0] ** 2) * X[:, 1] + np.abs(X[:, 3]) * np.sin(2.0 * X[:, 2])
         + 0.01 * rng.standard_normal(n))
    return X, y


def search_config(population_size=POPULATION, n_epochs=30) -> SNGPConfig:
    return SNGPConfig.build(opcodes=OPCODES, population_size=population_size, max_depth=7,
                      n_features=10, epoch_length=EPOCH_LENGTH, n_epochs=n_epochs)


def warm_population(n: int, rng: np.random.Generator, population_size=POPULATION):
    """A population after its initial evaluation and one (untimed) epoch."""
    X, y = hard_problem(n, rng)
    pop = _Population(X, y, search_config(population_size))
    pop.reset(rng)
    pop.epoch(rng, fresh=True)
    return pop


def timed_epoch(pop: _Population, rng) -> tuple[float, int, int]:
    """Seconds, node-sample evaluations and generations of one epoch."""
    e0, g0 = int(pop.counters[ls.N_EVALS]), int(pop.counters[ls.N_GENS])
    t0 = time.perf_counter()
    pop.epoch(rng, fresh=False)
    dt = time.perf_counter() - t0
    return dt, int(pop.counters[ls.N_EVALS]) - e0, int(pop.counters[ls.N_GENS]) - g0


def program_of(pop: _Population):
    return tuple(np.ascontiguousarray(pop.nodes[row]) for row in (OP, A0, A1))


def sweep_rate(pop: _Population, min_seconds: float = 0.02) -> float:
    """Function-node-sample evaluations per second of a from-scratch sweep.

    The sweep also copies the terminal rows, which are not counted, so the
    limit is slightly conservative (8 terminals vs 400 function nodes here).
    """
    ops, a0, a1 = program_of(pop)
    values = np.empty_like(pop.values)
    n_func = pop.n_nodes - pop.n_terminals
    reps, t0 = 0, time.perf_counter()
    while True:
        run_program(ops, a0, a1, pop.constants, pop.X, values)
        reps += 1
        dt = time.perf_counter() - t0
        if dt >= min_seconds:
            return n_func * pop.X.shape[0] * reps / dt


def cache_mismatches(pop: _Population) -> int:
    """Non-stale cached rows that differ from a fresh evaluation (should be 0)."""
    ops, a0, a1 = program_of(pop)
    values = np.empty_like(pop.values)
    run_program(ops, a0, a1, pop.constants, pop.X, values)
    fresh = ~pop.flags[STALE]
    same = np.all((values == pop.values) | (np.isnan(values) & np.isnan(pop.values)), axis=1)
    return int(np.sum(fresh & ~same))


def lsq_unit_costs(pop: _Population, min_seconds: float = 0.02) -> tuple[float, float]:
    """Seconds per Gram-row update and per solve on copies of the population's system."""
    G, Fy, means, colok, coef, kept, work, r = (a.copy() for a in pop.lsq[:8])
    args = (pop.values, pop.feat, pop.yc)
    costs = []
    for kind in ("gram", "solve"):
        reps = 16
        while True:
            t0 = time.perf_counter()
            if kind == "gram":
                _gram_rows(*args, G, Fy, means, colok, reps)
            else:
                _solves(*args, pop.state[ls.Y_SCALE], G, Fy, means, colok, coef, kept, work, r,
                        reps)
            dt = time.perf_counter() - t0
            if dt >= min_seconds:
                costs.append(dt / reps)
                break
            reps *= 4
    return costs[0], costs[1]


def warm_up() -> float:
    """Load / compile every kernel used below; returns the seconds it took."""
    t0 = time.perf_counter()
    rng = np.random.default_rng(12345)
    pop = warm_population(50, rng, population_size=40)
    timed_epoch(pop, rng)
    sweep_rate(pop, 0.0)
    cache_mismatches(pop)
    lsq_unit_costs(pop, 0.0)
    X, y = hard_problem(30, rng)
    run_sngp(X, y, [f"x{i}" for i in range(5)], search_config(40, n_epochs=1), rng)
    X, Y = unicycle(30, rng)
    SNGPRegressor(n_epochs=1, population_size=40, random_state=0, n_jobs=1).fit(
        X, Y[:, 0]).predict(X)
    return time.perf_counter() - t0


# ------------------------------------------------------------------ 1. throughput
def throughput_one(n: int, repeats: int, seed: int) -> dict:
    rng = np.random.default_rng(seed)
    pop = warm_population(n, rng)
    rows = []
    for _ in range(repeats):  # search epoch, limit sweep and unit costs interleaved
        dt, evals, gens = timed_epoch(pop, rng)
        rows.append((dt, evals, gens, sweep_rate(pop), *lsq_unit_costs(pop)))
    dt, evals, gens, limit, gram, solve_s = (np.array(c, dtype=float)
                                             for c in zip(*rows, strict=True))
    ratio = evals / dt / limit
    return {
        "n_samples": n, "repeats": repeats,
        "epoch_seconds": median(dt), "generations_per_second": median(gens / dt),
        "nodes_evaluated_per_generation": median(evals / gens / n),
        "search_evals_per_second": median(evals / dt), "limit_evals_per_second": median(limit),
        "ratio": median(ratio), "ratio_min": float(ratio.min()), "ratio_max": float(ratio.max()),
        "eval_fraction": median((evals / limit) / dt),
        "us_per_generation": median(dt / gens) * 1e6,
        "us_eval_per_generation": median(evals / gens / limit) * 1e6,
        "us_per_gram_row": median(gram) * 1e6, "us_per_solve": median(solve_s) * 1e6,
        "cache_mismatches": cache_mismatches(pop),
    }


def run_sngp_rate(n: int, n_epochs: int, seed: int) -> dict:
    rng = np.random.default_rng(seed)
    X, y = hard_problem(n, rng)
    res = run_sngp(X, y, [f"x{i}" for i in range(5)], search_config(n_epochs=n_epochs), rng)
    return {"n_samples": n, "n_epochs": n_epochs, "seconds": res.seconds,
            "n_evaluations": res.n_evaluations, "n_generations": res.n_generations,
            "evals_per_second": res.n_evaluations / res.seconds, "stopped_by": res.stopped_by}


def section_throughput(sizes, repeats, run_epochs) -> dict:
    console.rule("[bold]1. Evaluation throughput during search")
    console.print(f"function set {' '.join(FUNCTIONS)}; population {POPULATION}, max_depth 7, "
                  f"n_features 10, epoch_length {EPOCH_LENGTH}; target "
                  "exp(-x0^2)*x1 + |x3|*sin(2*x2) + N(0, 0.01^2) (not exactly fittable).")
    console.print(f"Per size: one untimed epoch, then {repeats} repeats of (one timed epoch, "
                  "one timed run_program sweep over the same population); medians shown.")
    rows = [throughput_one(n, repeats, seed=100 + i) for i, n in enumerate(sizes)]
    t = Table(title="Search vs straight feed-forward sweep (node-sample evaluations / s)")
    for col in ("samples", "ms/epoch", "gen/s", "nodes eval'd/gen", "search evals/s",
                "sweep evals/s (limit)", "search/limit", "(min-max)", "~eval share of time"):
        t.add_column(col, justify="right")
    for r in rows:
        t.add_row(str(r["n_samples"]), fmt(r["epoch_seconds"] * 1e3, ".1f"),
                  fmt(r["generations_per_second"], ".3g"),
                  fmt(r["nodes_evaluated_per_generation"], ".2f"),
                  fmt(r["search_evals_per_second"], ".3e"),
                  fmt(r["limit_evals_per_second"], ".3e"), fmt(r["ratio"], ".3f"),
                  f"{r['ratio_min']:.3f}-{r['ratio_max']:.3f}",
                  f"{100 * r['eval_fraction']:.0f} %")
    console.print(t)
    t = Table(title="Where a generation's time goes (estimates; unit costs timed in compiled "
                    "loops on the same population)")
    for col in ("samples", "us/generation", "us evaluating (est.)", "us other (est.)",
                "us per Gram-row update", "us per solve (Cholesky+residual)",
                "stale-cache mismatches"):
        t.add_column(col, justify="right")
    for r in rows:
        t.add_row(str(r["n_samples"]), fmt(r["us_per_generation"], ".1f"),
                  fmt(r["us_eval_per_generation"], ".1f"),
                  fmt(r["us_per_generation"] - r["us_eval_per_generation"], ".1f"),
                  fmt(r["us_per_gram_row"], ".2f"), fmt(r["us_per_solve"], ".2f"),
                  str(r["cache_mismatches"]))
    console.print(t)
    console.print("Evaluation time is estimated as (evaluations in the epoch) / (sweep rate), "
                  "i.e. assuming the search evaluates a node as fast as the sweep does (so "
                  "it equals search/limit); the rest is least squares (one Gram row per "
                  "changed feature column, one "
                  "Cholesky solve per tried mutation, plus an explicit residual pass near exact "
                  "fits), row backups/restores, mutation, shape propagation and cone "
                  "bookkeeping.  Mismatches: non-stale cached rows that differ from a fresh "
                  "evaluation (must be 0; non-zero means the search ran kernels compiled "
                  "against other sources, e.g. a stale numba cache).")
    ends = [run_sngp_rate(n, run_epochs, seed=200 + i) for i, n in enumerate(sizes)]
    t = Table(title=f"End to end: run_sngp(n_epochs={run_epochs}) n_evaluations / seconds "
                    "(includes initial full evaluation, restarts and finalisation)")
    for col in ("samples", "seconds", "generations", "evaluations", "evals/s", "stopped by"):
        t.add_column(col, justify="right")
    for e in ends:
        t.add_row(str(e["n_samples"]), fmt(e["seconds"], ".3f"), str(e["n_generations"]),
                  f"{e['n_evaluations']:.3e}", fmt(e["evals_per_second"], ".3e"),
                  e["stopped_by"])
    console.print(t)
    return {"epochs": rows, "run_sngp": ends}


# -------------------------------------------------------------------- 2. recovery
def unicycle(n: int, rng: np.random.Generator):
    """Inputs (x, y, phi, vf, va) and the three next states of the unicycle."""
    X = np.column_stack([rng.uniform(-1, 1, n), rng.uniform(-1, 1, n),
                         rng.uniform(-np.pi, np.pi, n), rng.uniform(-1, 1, n),
                         rng.uniform(-np.pi / 2, np.pi / 2, n)])
    x, y, phi, vf, va = X.T
    Y = np.column_stack([x + TS * vf * np.cos(phi), y + TS * vf * np.sin(phi), phi + TS * va])
    return X, Y


def true_features(X, model: int):
    x, y, phi, vf, va = X.T
    return [np.column_stack([x, vf * np.cos(phi)]), np.column_stack([y, vf * np.sin(phi)]),
            np.column_stack([phi, va])][model]


def oracle_rmse(X, y, Xt, yt, model: int) -> float:
    """Test RMSE of least squares on the true features (what the noise allows)."""
    A = np.column_stack([np.ones(len(y)), true_features(X, model)])
    coef, *_ = np.linalg.lstsq(A, y, rcond=None)
    At = np.column_stack([np.ones(len(yt)), true_features(Xt, model)])
    return float(np.sqrt(np.mean((At @ coef - yt) ** 2)))


def timed_fit(X, y, seed: int, **params):
    est = SNGPRegressor(random_state=seed, n_jobs=1, **params)
    t0 = time.perf_counter()
    est.fit(X, y)
    return est, time.perf_counter() - t0


def rmse(est, X, y) -> float:
    return float(np.sqrt(np.mean((est.predict(X) - y) ** 2)))


def first_recovered_bracket(X, y, Xt, yt, seed, full, full_seconds) -> dict:
    """Smallest k in BRACKETS + (n_epochs,) whose truncated run is recovered.

    A run is deterministic in its seed and ``n_epochs`` only bounds the epoch
    loop, so the fit with ``n_epochs=k`` returns the model the full run held
    after epoch k; this is checked by comparing the RMSE histories.
    """
    consistent = True
    for k in BRACKETS:
        if k >= len(full.history_):
            break
        est, seconds = timed_fit(X, y, seed, n_epochs=k)
        consistent &= bool(np.array_equal(est.history_, full.history_[:k]))
        if rmse(est, Xt, yt) < NOISE_STD:
            return {"first_k": k, "t_first_k": seconds, "consistent": consistent}
    if rmse(full, Xt, yt) < NOISE_STD:
        return {"first_k": len(full.history_), "t_first_k": full_seconds,
                "consistent": consistent}
    return {"first_k": None, "t_first_k": None, "consistent": consistent}


def recovery_run(seed: int, n: int, noisy: bool, model: int) -> dict:
    X, Y = unicycle(n, np.random.default_rng([seed, n]))
    noise = np.random.default_rng([seed, n, 1]).standard_normal((n, 3)) * NOISE_STD
    Xt, Yt = unicycle(N_TEST, np.random.default_rng([seed, n, 2]))
    y = Y[:, model] + (noise[:, model] if noisy else 0.0)
    est, seconds = timed_fit(X, y, seed)
    err = rmse(est, Xt, Yt[:, model])
    row = {"seed": seed, "n": n, "noisy": noisy, "model": MODEL_NAMES[model],
           "test_rmse": err, "recovered": bool(err < (NOISE_STD if noisy else CLEAN_TOL)),
           "fit_seconds": seconds, "stopped_by": est.results_[0].stopped_by,
           "epochs": len(est.history_), "generations": int(est.n_generations_),
           "n_features_used": int(est.n_features_used_),
           "equation": est.equation_}
    if noisy:
        row["oracle_rmse"] = oracle_rmse(X, y, Xt, Yt[:, model], model)
        row.update(first_recovered_bracket(X, y, Xt, Yt[:, model], seed, est, seconds))
    return row


def recovery_table(runs, noisy: bool, n_seeds: int) -> Table:
    title = ("Noisy targets (std 1e-3): recovered = test RMSE vs noise-free truth < 1e-3"
             if noisy else "Clean targets: recovered = RMSE on 1000 fresh transitions < 1e-8")
    t = Table(title=title)
    cols = ["n", "model", "recovered", "median t-to-recovery (s)", "median fit (s), all runs",
            "median test RMSE", "median epochs", "median features"]
    if noisy:
        cols = cols[:3] + ["rec. at some k<=30", "median t to first such k (s)"] + cols[4:]
        cols += ["median oracle RMSE"]
    for c in cols:
        t.add_column(c, justify="right")
    for n in sorted({r["n"] for r in runs}):
        for name in MODEL_NAMES:
            rs = [r for r in runs if r["n"] == n and r["model"] == name and r["noisy"] == noisy]
            rec = [r for r in rs if r["recovered"]]
            row = [str(n), name, f"{len(rec)}/{len(rs)}"]
            if noisy:
                ever = [r for r in rs if r["first_k"] is not None]
                row += [f"{len(ever)}/{len(rs)}", fmt(median(r["t_first_k"] for r in ever))]
            else:
                row += [fmt(median(r["fit_seconds"] for r in rec))]
            row += [fmt(median(r["fit_seconds"] for r in rs)),
                    fmt(median(r["test_rmse"] for r in rs), ".2e"),
                    fmt(median(r["epochs"] for r in rs), ".0f"),
                    fmt(median(r["n_features_used"] for r in rs), ".0f")]
            if noisy:
                row += [fmt(median(r["oracle_rmse"] for r in rs), ".2e")]
            t.add_row(*row)
        all3 = sum(all(r["recovered"] for r in runs if r["n"] == n and r["seed"] == s
                       and r["noisy"] == noisy) for s in range(n_seeds))
        t.add_row(str(n), "all three", f"{all3}/{n_seeds} seeds", *[""] * (len(cols) - 3),
                  end_section=True)
    return t


def section_recovery(n_seeds: int, sizes=(24, 100)) -> dict:
    console.rule("[bold]2. Recovery of the unicycle models (default SNGPRegressor, n_jobs=1)")
    console.print(f"x' = x + Ts*vf*cos(phi), y' = y + Ts*vf*sin(phi), phi' = phi + Ts*va, "
                  f"Ts = {TS}; x, y ~ U(-1,1), phi ~ U(-pi,pi), vf ~ U(-1,1), "
                  f"va ~ U(-pi/2,pi/2); {n_seeds} seeds; default settings (pop 400, 30 epochs "
                  "x 1000 generations, 10 features, depth 7, + - * sin cos).")
    t0 = time.perf_counter()
    runs = [recovery_run(seed, n, noisy, m) for n in sizes for noisy in (False, True)
            for seed in range(n_seeds) for m in range(3)]
    console.print(recovery_table(runs, noisy=False, n_seeds=n_seeds))
    console.print("Clean time-to-recovery: wall time of the fits that recovered (a fit stops "
                  "early at an exact training fit); numba kernels were loaded beforehand.")
    console.print(recovery_table(runs, noisy=True, n_seeds=n_seeds))
    console.print(
        "Noisy runs never fit exactly, so every fit runs all 30 epochs: 'median fit' is the "
        "full 30-epoch fit time and 'recovered' judges the final model.  'rec. at some k' "
        f"re-runs the same seed with n_epochs = k in {BRACKETS} (then 30) and counts the run "
        "if one of these truncated models is recovered; 'median t to first such k' is the "
        "wall time of that truncated fit -- an upper bound (within a factor 2 in epochs) on "
        "the time to recovery.  A truncated run returns exactly the model the full run held "
        "after epoch k (histories checked: "
        f"{'all consistent' if all(r['consistent'] for r in runs if r['noisy']) else 'MISMATCH'}"
        ").  'oracle' is least squares on the true features: the error the noise allows; "
        "'features': features in the final model (the default allows 10).")
    peers = Table(title="Peers, recorded figures quoted from the issue (not measured here)")
    for c in ("method", "recovery", "time"):
        peers.add_column(c)
    for p in PEERS:
        peers.add_row(*p)
    console.print(peers)
    console.print(f"recovery section: {time.perf_counter() - t0:.1f} s")
    return {"runs": runs, "criteria": {"clean": f"test RMSE < {CLEAN_TOL:g}",
                                       "noisy": f"test RMSE vs noise-free truth < {NOISE_STD:g}"},
            "peers_recorded_elsewhere": [list(p) for p in PEERS]}


# --------------------------------------------------------------------- 3. scaling
def per_generation(n: int, population_size: int, n_epochs: int, seed: int) -> dict:
    rng = np.random.default_rng(seed)
    pop = warm_population(n, rng, population_size)
    times, evals = [], []
    for _ in range(n_epochs):
        dt, ev, gens = timed_epoch(pop, rng)
        times.append(dt / gens)
        evals.append(ev / gens / n)
    mem = pop.values.nbytes + pop.work.backup.nbytes  # cached values and the undo buffer
    return {"n_samples": n, "population_size": population_size, "epochs": n_epochs,
            "seconds_per_generation": median(times),
            "min_seconds_per_generation": float(np.min(times)),
            "nodes_evaluated_per_generation": median(evals), "cache_mbytes": mem / 2**20}


def scaling_table(rows, key: str, title: str) -> Table:
    t = Table(title=title)
    for c in (key.replace("_", " "), "epochs timed", "us/generation (median)", "us/gen (min)",
              "ns/gen/sample", "nodes eval'd/gen", "values+backup MB"):
        t.add_column(c, justify="right")
    for r in rows:
        t.add_row(str(r[key]), str(r["epochs"]), fmt(r["seconds_per_generation"] * 1e6, ".1f"),
                  fmt(r["min_seconds_per_generation"] * 1e6, ".1f"),
                  fmt(r["seconds_per_generation"] / r["n_samples"] * 1e9, ".2f"),
                  fmt(r["nodes_evaluated_per_generation"], ".2f"), fmt(r["cache_mbytes"], ".1f"))
    return t


def section_scaling(sample_sizes, pop_sizes, n_epochs) -> dict:
    console.rule("[bold]3. Scaling of the time per generation")
    console.print(f"Same non-fittable target as section 1; one untimed epoch, then median over "
                  f"timed epochs of {EPOCH_LENGTH} generations (fewer at 1e5 samples).")
    by_n = [per_generation(n, POPULATION, n_epochs if n < 10**5 else max(2, n_epochs // 2),
                           seed=300 + i) for i, n in enumerate(sample_sizes)]
    console.print(scaling_table(by_n, "n_samples", f"Samples (population {POPULATION})"))
    xs, ts = [r["n_samples"] for r in by_n], [r["seconds_per_generation"] for r in by_n]
    slopes_n = {"all": loglog_slope(xs, ts)}
    if len(xs) > 2:
        slopes_n[f">= {xs[1]}"] = loglog_slope(xs[1:], ts[1:])
    console.print("log-log slope of time/generation vs n_samples: "
                  + ", ".join(f"{k}: {v:.3f}" for k, v in slopes_n.items())
                  + "  (1 = linear; small n is dominated by per-generation overhead)")
    by_pop = [per_generation(1000, p, n_epochs, seed=400 + i) for i, p in enumerate(pop_sizes)]
    console.print(scaling_table(by_pop, "population_size", "Population (1000 samples)"))
    slope_p = loglog_slope(pop_sizes, [r["seconds_per_generation"] for r in by_pop])
    console.print(f"log-log slope of time/generation vs population size: {slope_p:.3f}")
    return {"by_samples": by_n, "slopes_samples": slopes_n, "by_population": by_pop,
            "slope_population": slope_p}


# ------------------------------------------------------------------------------ main
def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="smoke test: fewer seeds and sizes")
    p.add_argument("--seeds", type=int, default=None,
                   help="seeds per recovery condition (default 10, --quick 2)")
    p.add_argument("--out", type=Path, default=None, help="write the figures as JSON here")
    p.add_argument("--repo-cache", action="store_true",
                   help="use numba's default __pycache__ cache instead of an isolated one keyed "
                        "by the symid sources (the default cache may hold stale kernels)")
    return p.parse_args(argv)


def plan(quick: bool) -> dict:
    if quick:
        return {"throughput_sizes": (100, 1000), "repeats": 3, "run_epochs": 3,
                "sample_sizes": (100, 1000, 10000), "pop_sizes": (100, 400, 1600),
                "scaling_epochs": 2, "seeds": 2}
    return {"throughput_sizes": (100, 1000, 10000), "repeats": 11, "run_epochs": 10,
            "sample_sizes": (100, 1000, 10000, 100000), "pop_sizes": (100, 200, 400, 800, 1600),
            "scaling_epochs": 9, "seeds": 10}


def to_json(obj):
    if isinstance(obj, dict):
        return {str(k): to_json(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_json(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, float) and not np.isfinite(obj):
        return None
    return obj


def cache_description() -> str:
    if NUMBA_CACHE is not None:
        return f"isolated numba cache {NUMBA_CACHE} (keyed by the symid sources)"
    if "NUMBA_CACHE_DIR" in os.environ:
        return f"numba cache NUMBA_CACHE_DIR={os.environ['NUMBA_CACHE_DIR']} (from environment)"
    return "numba's default __pycache__ cache (--repo-cache)"


def main(argv=None) -> int:
    args = parse_args(argv)
    cfg = plan(args.quick)
    n_seeds = args.seeds if args.seeds is not None else cfg["seeds"]
    start, cpu_start = time.perf_counter(), time.process_time()
    pinned = pin_to_one_cpu()
    with threadpool_limits(limits=1):
        compile_s = warm_up()
        console.print(Panel(
            f"symid {symid.__version__} (commit {git_commit()}), numba {numba.__version__}, "
            f"numpy {np.__version__}, Python {platform.python_version()}, "
            f"load average {load_average()}, "
            f"{os.cpu_count()} CPUs, process {pinned}, BLAS threads limited to 1; "
            f"{cache_description()}; kernel load/compile before timing: {compile_s:.2f} s"
            + ("; QUICK mode" if args.quick else ""), title="sngp_engine benchmark"))
        results = {"mode": "quick" if args.quick else "full", "seeds": n_seeds,
                   "environment": {"symid": symid.__version__, "numba": numba.__version__,
                                   "numpy": np.__version__, "cpus": os.cpu_count(),
                                   "pinning": pinned, "warmup_seconds": compile_s,
                                   "numba_cache": cache_description(), "commit": git_commit()}}
        results["throughput"] = section_throughput(cfg["throughput_sizes"], cfg["repeats"],
                                                   cfg["run_epochs"])
        results["recovery"] = section_recovery(n_seeds)
        results["scaling"] = section_scaling(cfg["sample_sizes"], cfg["pop_sizes"],
                                             cfg["scaling_epochs"])
    results["total_seconds"] = time.perf_counter() - start
    results["cpu_share"] = (time.process_time() - cpu_start) / results["total_seconds"]
    console.print(f"total benchmark time: {results['total_seconds']:.1f} s; process CPU time / "
                  f"wall time = {results['cpu_share']:.2f} (1.00 = had its core to itself); "
                  f"load average now {load_average()}")
    if args.out is not None:
        args.out.write_text(json.dumps(to_json(results), indent=2))
        console.print(f"figures written to {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
