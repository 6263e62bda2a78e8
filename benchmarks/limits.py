"""Benchmark of the time and memory limits of a fit: overshoot of ``time_limit`` and peak memory.

Run from the repository root::

    python benchmarks/limits.py             # 1e3 .. 1e6 rows, time_limit 1 and 5 s
    python benchmarks/limits.py --quick     # 1e3 .. 1e5 rows, time_limit 1 s
    python benchmarks/limits.py --engines sngp --rows 1000000 --limits 1 --restarts 4

For each engine (SNGP, MGGP, BOSNGP with their default settings), number of rows
(4 inputs uniform in [-1, 1], target ``x0 * cos(x1) + 0.5 * x2**2 - x3`` plus 1 % noise)
and time limit, one fit runs in a fresh child process.  The engine is compiled and
cached beforehand by a warm-up child and loaded in each child by a tiny fit: a first
fit in a process spends about 0.5 s more loading the compiled engine (tens of seconds
compiling it when the cache is cold), which no ``time_limit`` can bound.  The child
reports the wall time of ``fit`` (the overshoot is that minus the limit; the target is
under 10 % + 0.5 s), how the run stopped, the rows it searched, its training RMSE
against the noise level, and its peak resident memory (``VmHWM`` of
``/proc/self/status``, else ``ru_maxrss``), which includes about 0.4 GiB of the
interpreter and its libraries.  The load average is printed: the machine may be shared.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import resource
import sys
import time

import numpy as np
from _machine import fmt, load_average
from rich.console import Console
from rich.table import Table

console = Console(width=None if sys.stdout.isatty() else 140)
NOISE = 0.01
ENGINES = ("sngp", "mggp", "bosngp")


def data(n_rows: int, seed: int = 0):
    """The benchmark's data: 4 inputs, a known target plus noise."""
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1.0, 1.0, size=(n_rows, 4))
    y = X[:, 0] * np.cos(X[:, 1]) + 0.5 * X[:, 2] ** 2 - X[:, 3]
    return X, y + NOISE * rng.normal(size=n_rows)


def estimator(engine: str, time_limit, n_restarts: int):
    from symid.sr import ESTIMATORS

    params = {"time_limit": time_limit, "random_state": 0}
    if engine != "bosngp":
        params["n_restarts"] = n_restarts
    return ESTIMATORS[engine](**params)


def peak_bytes() -> int:
    """Peak resident memory of this process."""
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def warm_up(engine) -> None:
    """Load the compiled engine in this process (both the plain and the subsample path)."""
    X, y = data(400, seed=1)
    estimator(engine, 0.2, 1).fit(X, y)
    estimator(engine, 0.2, 1).set_params(max_search_samples=100).fit(X, y)


def _child(engine, n_rows, time_limit, n_restarts, queue) -> None:
    warm_up(engine)
    X, y = data(n_rows)
    est = estimator(engine, time_limit, n_restarts)
    try:
        start = time.perf_counter()
        est.fit(X, y)
        wall = time.perf_counter() - start
    except MemoryError as exc:
        queue.put({"error": str(exc), "peak": peak_bytes()})
        return
    result = getattr(est, "result_", None) or est.results_[0]
    queue.put({"wall": wall, "stopped_by": result.stopped_by, "rmse": float(est.rmse_),
               "rows": int(result.n_search_rows), "peak": peak_bytes()})


def run_child(engine, n_rows, time_limit, n_restarts) -> dict:
    """One fit in a fresh process; its report (or the way it died)."""
    ctx = mp.get_context("spawn")
    queue = ctx.Queue()
    proc = ctx.Process(target=_child, args=(engine, n_rows, time_limit, n_restarts, queue))
    proc.start()
    proc.join()
    if not queue.empty():
        return queue.get()
    return {"error": f"child exited with code {proc.exitcode}"}


def row(engine, n_rows, time_limit, n_restarts, report) -> list[str]:
    if "error" in report:
        return [engine, f"{n_rows:.0e}", fmt(time_limit), str(n_restarts), "-", "-",
                report["error"][:60], "-", "-", fmt(report.get("peak", np.nan) / 2**30)]
    over = report["wall"] - time_limit
    ok = "yes" if over <= 0.1 * time_limit + 0.5 else "NO"
    return [engine, f"{n_rows:.0e}", fmt(time_limit), str(n_restarts), fmt(report["wall"]),
            f"{fmt(over, '+.2f')} ({ok})", report["stopped_by"], str(report["rows"]),
            fmt(report["rmse"] / NOISE, ".2f"), fmt(report["peak"] / 2**30, ".2f")]


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="up to 1e5 rows, 1 s only")
    parser.add_argument("--engines", default=",".join(ENGINES))
    parser.add_argument("--rows", default=None, help="comma-separated row counts")
    parser.add_argument("--limits", default=None, help="comma-separated time limits (s)")
    parser.add_argument("--restarts", type=int, default=1, help="n_restarts of SNGP/MGGP")
    args = parser.parse_args(argv)
    rows = [1000, 10_000, 100_000] if args.quick else [1000, 10_000, 100_000, 1_000_000]
    limits = [1.0] if args.quick else [1.0, 5.0]
    if args.rows:
        rows = [int(float(r)) for r in args.rows.split(",")]
    if args.limits:
        limits = [float(t) for t in args.limits.split(",")]
    engines = args.engines.split(",")
    console.print(f"load average before: {load_average()}")
    for engine in engines:                 # compile and cache the engines once
        run_child(engine, 200, 0.5, 1)
    table = Table(title="time_limit overshoot and peak memory (one child process per fit)")
    for col in ("engine", "rows", "limit s", "restarts", "wall s", "overshoot s",
                "stopped by", "searched rows", "rmse/noise", "peak GiB"):
        table.add_column(col, justify="right")
    for engine in engines:
        for n_rows in rows:
            for time_limit in limits:
                report = run_child(engine, n_rows, time_limit, args.restarts)
                table.add_row(*row(engine, n_rows, time_limit, args.restarts, report))
    console.print(table)
    console.print(f"load average after: {load_average()}")


if __name__ == "__main__":
    main()
