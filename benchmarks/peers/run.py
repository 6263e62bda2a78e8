"""Peer benchmark: symid's engines against Operon, gplearn and PySINDy on symid's problems.

Run from the repository root (after ``pip install -e ".[bench]"``)::

    python benchmarks/peers/run.py --quick           # smoke run, about a minute
    python benchmarks/peers/run.py                   # every problem, 3 seeds, 20 s
    python benchmarks/peers/run.py --seeds 5 --budget 60 --jobs 2 --out results/peers
    python benchmarks/peers/run.py --peer symid-sngp operon --problem strogatz
    python benchmarks/peers/run.py --list            # problems and peers

Every (problem, peer, seed) is one run with the same wall-time budget ``B``
(``--budget``): each peer's own time or generation limit is set from ``B`` (see
``peers.py``), and the fit runs in a forked child process that is killed after
``1.5 B + --grace`` seconds (status ``timeout``).  A fit that returns but took more
than ``1.25 B + 1`` s is kept with status ``overrun``; an exception is ``crashed``.
Runs go through one joblib pool (``--jobs``, default 1; with more than one job the
runs share the cores and their wall times with each other).

Metrics per run: test R^2 and RMSE of the peer's own predictions, model size
(SymPy nodes, the same count for every peer; the peer's own count as
``native_size``), wall time of the fit, *exact solution* (SRBench's symbolic
solution, :func:`symid.metrics.symbolic_solution` with 3 significant digits, when the
problem has a true expression), *accuracy solution* (test R^2 > 0.999,
:func:`symid.metrics.accuracy_solution`), and *time to solution*: the wall time of a
run that solved, where "solved" is the exact solution when the truth is known and
the accuracy solution otherwise.  The ``noisy`` and ``real`` problems (no exact truth)
are scored instead by test RMSE and its ratio to the problem's reference (least squares
on the true structure, or linear ARX), size, additive terms, and *structure recovery*
where a structure is known (``structure.py``); "solved" is the structure recovery there.

Outputs in ``--out`` (default ``runs/peers`` of the repository, git-ignored):
``peers.sqlite`` (symid's :class:`~symid.experiments.RunStore`: every finished run is
recorded as it arrives, so an interrupted benchmark resumes where it stopped when
started again with the same ``--out``; ``--rerun`` runs everything again),
``peers.csv`` (one row per run of this selection) and ``peers.md`` (per family and
peer, then per problem and peer: exact-solution rate, accuracy-solution rate, median
test R^2, median test RMSE, median size, median wall time, median time to solution,
and the count of runs that did not end ``ok``).
"""

from __future__ import annotations

import argparse
import multiprocessing
import platform
import sys
import time
from importlib import metadata
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent))

import peers as peer_module  # noqa: E402
import problems as problem_module  # noqa: E402
from structure import n_terms, structure_solution  # noqa: E402

from symid.experiments import RunRecord, RunStore  # noqa: E402
from symid.metrics import accuracy_solution, symbolic_solution  # noqa: E402
from symid.metrics._bounded import call_bounded  # noqa: E402

HERE = Path(__file__).resolve().parent
DEFAULT_OUT = HERE.parents[1] / "runs" / "peers"
QUICK_PROBLEMS = ("mobile-robot/n=24/x", "strogatz/glider/v",
                  "pendulum/random-100/acceleration")
QUICK_BUDGET = 2.0
HARD_FACTOR = 1.5
OVERRUN_FACTOR, OVERRUN_SLACK = 1.25, 1.0
COLUMNS = ("problem", "family", "peer", "seed", "budget_s", "status", "r2", "rmse", "size",
           "native_size", "wall_s", "exact", "exact_real", "accuracy", "solved", "time_to_solution",
           "n_train", "has_truth", "structure", "terms", "true_terms", "reference_rmse",
           "rmse_ratio",
           "model", "truth", "error")
SUMMARY_COLUMNS = ("runs", "exact rate", "accuracy rate", "structure rate", "median R2",
                   "median RMSE", "median RMSE / reference", "median size", "median terms",
                   "true terms",
                   "median wall s", "median time to solution s", "not ok")
PACKAGES = ("symid", "pyoperon", "gplearn", "pysindy", "numpy", "sympy", "scikit-learn")
EXPERIMENT = "peers"
STORE_NAME = "peers.sqlite"


# ----------------------------------------------------------------------------- one run
def _fit(peer, problem, budget, seed):
    return peer.fit(problem.X_train, problem.y_train, budget, seed,
                    variables=problem.variables, X_test=problem.X_test,
                    library=problem.library, units=problem.meta.get("units"))


def fit_isolated(peer, problem, budget: float, seed: int, hard_timeout: float):
    """``peer.fit`` in a child process (:func:`symid.metrics._bounded.call_bounded`, no
    memory limit), killed after ``hard_timeout`` seconds."""
    start = time.perf_counter()
    out = call_bounded(_fit, (peer, problem, budget, seed), timeout=hard_timeout, memory=None)
    waited = time.perf_counter() - start
    if out.done:
        return out.value
    if out.status == "timeout":
        return peer_module.Result("timeout", waited, error=f"killed after {hard_timeout:.0f} s")
    error = (f"worker died (exit code {out.exitcode})" if out.status == "died"
             else f"worker raised {out.value}")
    return peer_module.Result("crashed", waited, error=error)


def fit_one(peer, problem, budget: float, seed: int, *, isolate: bool = True,
            grace: float = 10.0):
    """One fit within the budget: a :class:`peers.Result` whatever happens."""
    if not isolate:
        return _fit(peer, problem, budget, seed)
    try:
        peer.warm_up()
    except Exception as exc:  # a peer that cannot even start is a crashed run
        return peer_module.Result("crashed", 0.0, error=f"warm-up failed: {exc}"[:300])
    return fit_isolated(peer, problem, budget, seed, HARD_FACTOR * budget + grace)


def _test_fit(problem, result) -> tuple[float, float]:
    """Test ``(R^2, RMSE)`` of the run's predictions (``(-inf, inf)`` if not finite)."""
    y, p = problem.y_test, np.asarray(result.y_pred, dtype=float)
    if not (p.shape == y.shape and np.all(np.isfinite(p))):
        return -np.inf, np.inf
    resid = y - p
    ss = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - float(np.sum(resid ** 2)) / ss if ss > 0 else np.nan
    return r2, float(np.sqrt(np.mean(resid ** 2)))


def _checked(check, what: str, result, failed=False):
    """``check()``, or ``failed`` if it raises (a failed check is not a solution; the
    failure is noted in the run's error)."""
    try:
        return check()
    except Exception as exc:
        note = f"[{what} check failed: {type(exc).__name__}: {exc}]"
        result.error = (result.error + " " + note).strip()[:300]
        return failed


def _recovery(problem, result, r2: float) -> dict:
    """``exact`` (clean problems with a truth), ``accuracy`` (clean problems) and
    ``structure`` (noisy problems with a known structure) of a scored run."""
    out = {"exact": None, "exact_real": None, "accuracy": None, "structure": None}
    if not problem.noisy:
        out["accuracy"] = accuracy_solution(r2) if np.isfinite(r2) else False
    if result.model is None:
        return out
    if problem.truth is not None:
        nonnegative = problem.meta.get("nonnegative", ())
        positive = problem.meta.get("positive", ())
        out["exact"] = bool(_checked(lambda: symbolic_solution(
            result.model, problem.truth, r2, variables=problem.variables,
            nonnegative=nonnegative, positive=positive), "exact", result))
        # the same decision over real symbols only (SRBench's own), where they differ
        signed = bool(nonnegative or positive)
        out["exact_real"] = out["exact"] if not (signed and out["exact"]) else bool(
            _checked(lambda: symbolic_solution(result.model, problem.truth, r2,
                                               variables=problem.variables),
                     "exact", result))
    if problem.structure:
        out["structure"] = bool(np.isfinite(r2)) and bool(_checked(
            lambda: structure_solution(result.model, problem.structure, problem.variables,
                                       problem.X_test, r2), "structure", result))
    return out


def score(problem, result, budget: float) -> dict:
    """The row of one run: metrics of ``result`` on ``problem``."""
    status = result.status
    if status == "ok" and result.wall_s > OVERRUN_FACTOR * budget + OVERRUN_SLACK:
        status = "overrun"
    r2 = rmse = np.nan
    found = {"exact": None, "exact_real": None, "accuracy": None, "structure": None}
    if result.y_pred is not None and status in ("ok", "overrun"):
        r2, rmse = _test_fit(problem, result)
        found = _recovery(problem, result, r2)
    if problem.truth is not None:
        solved = found["exact"]
    else:
        solved = found["structure"] if problem.noisy else found["accuracy"]
    reference = problem.meta.get("reference_rmse")
    terms = None if result.model is None else _checked(
        lambda: n_terms(result.model, problem.variables), "terms", result, None)
    return {
        "problem": problem.name, "family": problem.family, "budget_s": budget,
        "status": status, "r2": r2, "rmse": rmse, "size": result.size,
        "native_size": result.native_size, "wall_s": result.wall_s, **found,
        "solved": solved, "time_to_solution": result.wall_s if solved else np.nan,
        "n_train": problem.n_train, "has_truth": problem.truth is not None,
        "terms": terms, "true_terms": problem.meta.get("true_terms"),
        "reference_rmse": reference,
        "rmse_ratio": rmse / reference if reference else np.nan,
        "model": result.model, "truth": problem.truth or _structure_text(problem),
        "error": result.error}


def _structure_text(problem):
    return "structure: " + ", ".join(problem.structure) if problem.structure else None


def run_task(problem, peer_name: str, seed: int, budget: float, isolate: bool = True,
             grace: float = 10.0) -> dict:
    """Fit and score one (problem, peer, seed); never raises for a peer's failure."""
    peer = peer_module.PEERS[peer_name]
    result = fit_one(peer, problem, budget, seed, isolate=isolate, grace=grace)
    row = score(problem, result, budget)
    row.update(peer=peer_name, seed=seed)
    return {c: row.get(c) for c in COLUMNS}


# ----------------------------------------------------------------------------- the store
def task_key(problem_name: str, peer_name: str, seed: int, budget: float,
             experiment: str = EXPERIMENT) -> str:
    """The store key of one run: a run is the same run only at the same budget."""
    return f"{experiment}/{problem_name}/{peer_name}/seed={seed}/budget={budget:g}"


def to_record(row: dict, versions: dict, experiment: str = EXPERIMENT) -> RunRecord:
    """One harness row as a :class:`~symid.experiments.RunRecord` (the row in ``metrics``)."""
    wall = row.get("wall_s")
    return RunRecord(
        key=task_key(row["problem"], row["peer"], int(row["seed"]), float(row["budget_s"]),
                     experiment),
        experiment=experiment, spec_hash=f"budget={float(row['budget_s']):g}",
        problem=row["problem"], method=row["peer"], variable="", seed=int(row["seed"]),
        status="done", metrics={c: _plain(row.get(c)) for c in COLUMNS}, model=None,
        wall_s=float(wall) if wall is not None else float("nan"), cpu_s=float("nan"),
        versions=versions, host=platform.node(), error=row.get("error") or None,
        finished_at=time.time(), params={"budget_s": float(row["budget_s"])})


def _plain(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, float) and np.isnan(value):
        return None
    return value


def run_all(tasks, store: RunStore, *, budget: float, jobs: int, isolate: bool, grace: float,
            rerun: bool = False, log=print, experiment: str = EXPERIMENT,
            label: str = "peer runs") -> pd.DataFrame:
    """Every task ``(problem, peer name, seed)``: the stored row, or a new run recorded as
    soon as it ends (so an interrupted benchmark loses only the runs in flight); returns
    the rows of all tasks, in task order.  ``experiment`` names the runs in the store."""
    from joblib import Parallel, delayed
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeRemainingColumn

    keys = [task_key(p.name, name, seed, budget, experiment) for p, name, seed in tasks]
    done = set() if rerun else store.done_keys(experiment)
    todo = [t for t, k in zip(tasks, keys, strict=True) if k not in done]
    if len(todo) < len(tasks):
        log(f"resuming: {len(tasks) - len(todo)} of {len(tasks)} runs already in {store.path}")
    runs_versions = versions()
    columns = ("[progress.description]{task.description}", BarColumn(), MofNCompleteColumn(),
               TimeRemainingColumn())
    with Progress(*columns, transient=not sys.stderr.isatty()) as progress:
        bar = progress.add_task(label, total=len(todo))
        rows = Parallel(n_jobs=jobs, return_as="generator")(
            delayed(run_task)(p, name, seed, budget, isolate, grace) for p, name, seed in todo)
        for row in rows:
            store.record(to_record(row, runs_versions, experiment))
            progress.advance(bar)
    by_key = {r.key: r.metrics for r in store.records(experiment)}
    return pd.DataFrame([by_key[k] for k in keys], columns=list(COLUMNS))


# ----------------------------------------------------------------------------- tables
def _rate(values) -> str:
    v = [bool(x) for x in values if x is not None and not (isinstance(x, float)
                                                            and np.isnan(x))]
    return f"{np.mean(v):.2f} ({sum(v)}/{len(v)})" if v else "-"


def _median(values, fmt: str) -> str:
    v = pd.to_numeric(pd.Series(values), errors="coerce").dropna()
    v = v[~np.isnan(v)] if len(v) else v
    return format(float(np.median(v)), fmt) if len(v) else "-"


def summarize(frame: pd.DataFrame, by) -> pd.DataFrame:
    """One row per group of ``by``: the columns of :data:`SUMMARY_COLUMNS`."""
    rows = []
    for key, g in frame.groupby(list(by), sort=False):
        key = key if isinstance(key, tuple) else (key,)
        truth = g[g["has_truth"].astype(bool)]
        rows.append(dict(zip(by, key, strict=True)) | {
            "runs": len(g),
            "exact rate": _rate(truth["exact"]) if len(truth) else "-",
            "accuracy rate": _rate(g["accuracy"]),
            "structure rate": _rate(g["structure"]),
            "median R2": _median(g["r2"], ".4g"),
            "median RMSE": _median(g["rmse"], ".3g"),
            "median RMSE / reference": _median(g["rmse_ratio"], ".3g"),
            "median size": _median(g["size"], ".0f"),
            "median terms": _median(g["terms"], ".0f"),
            "true terms": _median(g["true_terms"], ".0f"),
            "median wall s": _median(g["wall_s"], ".2f"),
            "median time to solution s": _median(g["time_to_solution"], ".2f"),
            "not ok": ", ".join(f"{n} {s}" for s, n in g["status"].value_counts().items()
                                if s != "ok") or "-"})
    return pd.DataFrame(rows, columns=list(by) + list(SUMMARY_COLUMNS))


def markdown_table(frame: pd.DataFrame) -> str:
    """A GitHub Markdown table of ``frame`` (no dependency on ``tabulate``)."""
    cols = [str(c) for c in frame.columns]
    lines = ["| " + " | ".join(cols) + " |", "|" + "|".join(" --- " for _ in cols) + "|"]
    for _, row in frame.iterrows():
        cells = [str(v).replace("|", "\\|") for v in row.tolist()]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def versions() -> dict:
    out = {}
    for name in PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def write_report(frame: pd.DataFrame, out: Path, *, skipped=(), settings=None) -> Path:
    """``peers.csv`` and ``peers.md`` in ``out``; returns the Markdown path."""
    out.mkdir(parents=True, exist_ok=True)
    frame = frame.reindex(columns=list(COLUMNS))
    frame.to_csv(out / "peers.csv", index=False)
    lines = ["# Peer benchmark", ""]
    if settings:
        lines += [", ".join(f"{k}: {v}" for k, v in settings.items()), ""]
    lines += ["Versions: " + ", ".join(f"{k} {v}" for k, v in versions().items()), ""]
    for name, why in skipped:
        lines.append(f"- skipped {name}: {why}")
    if skipped:
        lines.append("")
    lines += ["Exact = SRBench symbolic solution (3 significant digits) where the truth is "
              "known; accuracy = test R^2 > 0.999; time to solution = median wall time of "
              "the runs that solved (exact where the truth is known, else accuracy); size "
              "= SymPy nodes of the model.", "",
              "## Per family and peer", "", markdown_table(summarize(frame, ("family", "peer"))),
              "", "## Per problem and peer", "",
              markdown_table(summarize(frame, ("problem", "peer"))), ""]
    path = out / "peers.md"
    path.write_text("\n".join(lines))
    return path


# ----------------------------------------------------------------------------- main
def parse_args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true",
                    help=f"smoke run: 1 seed, {len(QUICK_PROBLEMS)} problems, "
                         f"{QUICK_BUDGET:g}-s budget")
    ap.add_argument("--seeds", type=int, default=None, help="seeds 0..N-1 (default 3)")
    ap.add_argument("--budget", type=float, default=None,
                    help="wall-time budget per run in s (default 20)")
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT,
                    help="output folder (default runs/peers, git-ignored)")
    ap.add_argument("--peer", nargs="+", default=None, help="peers to run (default all)")
    ap.add_argument("--problem", nargs="+", default=None,
                    help="problem names, families or name prefixes (default all)")
    ap.add_argument("--jobs", type=int, default=1, help="joblib workers (default 1)")
    ap.add_argument("--grace", type=float, default=10.0,
                    help="seconds beyond 1.5 x budget before a run is killed")
    ap.add_argument("--no-isolate", action="store_true",
                    help="fit in the worker itself (no fork, no hard timeout)")
    ap.add_argument("--rerun", action="store_true",
                    help="run every selected run again (default: resume, reusing the runs "
                         "already in OUT/peers.sqlite)")
    ap.add_argument("--list", action="store_true", help="list problems and peers, then exit")
    args = ap.parse_args(argv)
    if args.quick:
        args.seeds = args.seeds or 1
        args.budget = args.budget or QUICK_BUDGET
        args.problem = args.problem or list(QUICK_PROBLEMS)
    args.seeds = args.seeds or 3
    args.budget = args.budget or 20.0
    return args


def select_peers(names=None, log=print):
    """``(runnable names, [(skipped name, reason)])``; unknown names are an error."""
    names = list(names) if names else list(peer_module.PEERS)
    unknown = [n for n in names if n not in peer_module.PEERS]
    if unknown:
        raise SystemExit(f"unknown peer(s) {unknown}; known: {list(peer_module.PEERS)}")
    ok, skipped = [], []
    for name in names:
        available, why = peer_module.PEERS[name].available()
        if available:
            ok.append(name)
        else:
            skipped.append((name, why))
            log(f"skipping {name}: {why}")
    return ok, skipped


def main(argv=None) -> int:
    args = parse_args(argv)
    if args.list:
        for p in problem_module.make_problems(0, args.problem):
            known = f"truth={p.truth}" if not p.noisy else (
                f"structure={list(p.structure or [])} "
                f"reference={p.meta['reference']} ({p.meta['reference_rmse']:.3g})")
            print(f"{p.name:40s} n={p.n_train:4d} {known}")
        print("peers:", ", ".join(peer_module.PEERS))
        return 0
    names, skipped = select_peers(args.peer)
    start = time.perf_counter()
    problems = {seed: problem_module.make_problems(seed, args.problem)
                for seed in range(args.seeds)}
    tasks = [(p, name, seed) for seed in range(args.seeds) for p in problems[seed]
             for name in names]
    print(f"{len(tasks)} runs: {len(problems[0])} problems x {len(names)} peers x "
          f"{args.seeds} seed(s), budget {args.budget:g} s, {args.jobs} job(s)", flush=True)
    with RunStore(args.out / STORE_NAME) as store:
        frame = run_all(tasks, store, budget=args.budget, jobs=args.jobs,
                        isolate=not args.no_isolate, grace=args.grace, rerun=args.rerun)
    settings = {"seeds": args.seeds, "budget per run": f"{args.budget:g} s",
                "jobs": args.jobs, "machine": f"{platform.machine()}, "
                f"{multiprocessing.cpu_count()} cores", "python": platform.python_version(),
                "total": f"{time.perf_counter() - start:.0f} s"}
    path = write_report(frame, args.out, skipped=skipped, settings=settings)
    print(markdown_table(summarize(frame, ("family", "peer"))))
    print(f"wrote {path} and {args.out / 'peers.csv'} ({time.perf_counter() - start:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
