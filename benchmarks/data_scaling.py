"""Benchmark of how a fit's cost grows with its rows: time per generation and memory, 1e3-1e6.

Run from the repository root::

    python benchmarks/data_scaling.py                 # SNGP and MGGP, 1e3 .. 1e6 rows
    python benchmarks/data_scaling.py --quick         # SNGP, 1e3 .. 1e5 rows
    python benchmarks/data_scaling.py --engines sngp --rows 1e3,1e4,1e5,1e6

For each engine (default settings, one restart, ``patience=None`` and a fixed number of
epochs or generations, so every fit does the same search work), data kind and number of
rows, one fit runs in a fresh child process.  The data are 4 inputs uniform in [-1, 1]
and the target ``x0 * cos(x1) + 0.5 * x2**2 / (1 + x3**2)``: *clean*, or *noisy* with
Gaussian noise of 1 % of the target's RMS.  The child reports

* the wall time of ``fit`` divided by the generations it ran (an SNGP generation is one
  mutation and its evaluation; an MGGP generation one population), which includes the
  fixed work after the search (finalize, the refit on all rows, the front's selection);
* the memory of the fit: the peak resident memory during ``fit`` (``VmHWM`` of
  ``/proc/self/status``, reset before the fit where the kernel allows it) minus the
  resident memory before it, when the data are already built.

Printed: a table of both per fit, then per engine and data kind the slopes of
``log(cost)`` against ``log(rows)``: the least-squares slope over all sizes and the
largest slope between neighbouring sizes.  A slope of 1.0 is cost in proportion to the
rows; the target is at most 1.0.  The load average is printed: the machine may be shared.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import sys
import time

import numpy as np
from _machine import fmt, load_average
from rich.console import Console
from rich.table import Table

console = Console(width=None if sys.stdout.isatty() else 150)
ENGINES = ("sngp", "mggp")
ROWS = (1_000, 10_000, 100_000, 1_000_000)
KINDS = ("clean", "noisy")
NOISE = 0.01
#: fixed search work per fit (the stall rule off)
WORK = {"sngp": {"n_epochs": 4, "epoch_length": 500, "patience": None},
        "mggp": {"n_generations": 20, "patience": None}}


def data(n_rows: int, kind: str, seed: int = 0):
    """The benchmark's data: 4 inputs and a known target, clean or with 1 % noise."""
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1.0, 1.0, size=(n_rows, 4))
    y = X[:, 0] * np.cos(X[:, 1]) + 0.5 * X[:, 2] ** 2 / (1 + X[:, 3] ** 2)
    if kind == "noisy":
        y = y + NOISE * float(np.sqrt(np.mean(y ** 2))) * rng.normal(size=n_rows)
    return X, y


def estimator(engine: str):
    from symid.sr import ESTIMATORS

    return ESTIMATORS[engine](random_state=0, **WORK[engine])


def _status(field: str) -> int:
    with open("/proc/self/status", encoding="ascii") as fh:
        for line in fh:
            if line.startswith(field + ":"):
                return int(line.split()[1]) * 1024
    return 0


def _reset_peak() -> bool:
    """Reset the peak resident memory to the current one (Linux ``clear_refs`` 5)."""
    try:
        with open("/proc/self/clear_refs", "w", encoding="ascii") as fh:
            fh.write("5")
        return True
    except OSError:
        return False


def _child(engine, n_rows, kind, queue) -> None:
    import warnings

    warnings.simplefilter("ignore")
    X0, y0 = data(400, kind, seed=1)          # load the compiled engine first
    estimator(engine).fit(X0, y0)
    X, y = data(n_rows, kind)
    reset = _reset_peak()
    before = _status("VmRSS")
    start = time.perf_counter()
    est = estimator(engine).fit(X, y)
    wall = time.perf_counter() - start
    peak = _status("VmHWM")
    generations = sum(int(r.n_generations) for r in est.results_)
    if engine == "mggp":  # MGGP's result counts generations, not evaluations of a node
        generations = sum(len(r.history) for r in est.results_)
    queue.put({"wall": wall, "generations": generations, "memory": peak - before,
               "reset": reset, "rows": int(est.results_[0].n_search_rows),
               "r2": float(est.score(X[:2000], y[:2000]))})


def run_child(engine, n_rows, kind) -> dict:
    """One fit in a fresh process; its report (or how it died)."""
    ctx = mp.get_context("spawn")
    queue = ctx.Queue()
    proc = ctx.Process(target=_child, args=(engine, n_rows, kind, queue))
    proc.start()
    proc.join()
    if not queue.empty():
        return queue.get()
    return {"error": f"child exited with code {proc.exitcode}"}


def slopes(rows, values) -> tuple[float, float]:
    """(least-squares slope of log value on log rows, largest slope between neighbours)."""
    x, v = np.log(np.asarray(rows, float)), np.log(np.maximum(np.asarray(values, float),
                                                              1.0e-300))
    ok = np.isfinite(v)
    x, v = x[ok], v[ok]
    if len(x) < 2:
        return float("nan"), float("nan")
    fit = float(np.polyfit(x, v, 1)[0])
    return fit, float(np.max(np.diff(v) / np.diff(x)))


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="SNGP, up to 1e5 rows")
    parser.add_argument("--engines", default=None)
    parser.add_argument("--rows", default=None, help="comma-separated row counts")
    parser.add_argument("--kinds", default=",".join(KINDS))
    args = parser.parse_args(argv)
    engines = (args.engines or ("sngp" if args.quick else ",".join(ENGINES))).split(",")
    rows = [int(float(r)) for r in args.rows.split(",")] if args.rows else (
        list(ROWS[:3]) if args.quick else list(ROWS))
    kinds = args.kinds.split(",")
    console.print(f"load average before: {load_average()}")
    for engine in engines:                      # compile and cache the engines once
        run_child(engine, 200, "noisy")
    table = Table(title="cost of a fit against its rows (one child process per fit)")
    for col in ("engine", "data", "rows", "searched rows", "wall s", "generations",
                "ms / generation", "fit memory MiB", "R2"):
        table.add_column(col, justify="right")
    summary = Table(title="slopes of log(cost) on log(rows) (1.0 = in proportion)")
    for col in ("engine", "data", "time/generation: fit", "time/generation: max local",
                "memory: fit", "memory: max local"):
        summary.add_column(col, justify="right")
    for engine in engines:
        for kind in kinds:
            per_gen, memory = [], []
            for n in rows:
                r = run_child(engine, n, kind)
                if "error" in r:
                    table.add_row(engine, kind, f"{n:.0e}", "-", "-", "-", "-",
                                  r["error"][:40], "-")
                    per_gen.append(np.nan)
                    memory.append(np.nan)
                    continue
                per_gen.append(r["wall"] / max(r["generations"], 1))
                memory.append(max(r["memory"], 1))
                table.add_row(engine, kind, f"{n:.0e}", str(r["rows"]), fmt(r["wall"]),
                              str(r["generations"]), fmt(1e3 * per_gen[-1]),
                              fmt(r["memory"] / 2**20, ".1f")
                              + ("" if r["reset"] else " (peak of process)"),
                              fmt(r["r2"], ".5f"))
            t_fit, t_max = slopes(rows, per_gen)
            m_fit, m_max = slopes(rows, memory)
            summary.add_row(engine, kind, fmt(t_fit, ".2f"), fmt(t_max, ".2f"),
                            fmt(m_fit, ".2f"), fmt(m_max, ".2f"))
    console.print(table)
    console.print(summary)
    console.print(f"load average after: {load_average()}")


if __name__ == "__main__":
    main()
