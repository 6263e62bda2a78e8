"""Benchmark of informed sample selection: time per iteration and its scaling with the buffer.

Run from the repository root::

    python benchmarks/sample_selection.py            # n_r = 10 models, buffers 1e3, 1e4
    python benchmarks/sample_selection.py --quick    # n_r = 5

Printed:

- time per iteration of :class:`symid.sampling.IterativeSelection` on the mobile robot
  (500-sample buffer, three state variables), split into fitting the ``n_r`` SR models
  and selecting (predicting the model set on the buffer and scoring it);
- the cost of one selection on buffers of 1e3 and 1e4 samples for MaxVariance, PERMIT
  and the outlier-aware RobustPERMIT: the model set's prediction on the whole buffer
  dominates and grows linearly with it; RobustPERMIT adds a k-d tree neighbour search
  (``O(n log n)``).
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings

import numpy as np
from rich.console import Console
from rich.table import Table

from symid.sampling import PERMIT, IterativeSelection, MaxVariance, RobustPERMIT
from symid.sr import SNGPRegressor
from symid.studies.sample_selection import STUDY_SR, get_problem, problem_data

console = Console(width=None if sys.stdout.isatty() else 120)
METHODS = {"MaxVariance": MaxVariance, "PERMIT": PERMIT, "RobustPERMIT": RobustPERMIT}


def per_iteration(n_r: int, n_i: int) -> Table:
    """Seconds per iteration (fit / select) of a 500-sample mobile-robot selection."""
    bX, bY, tX, tY = problem_data(get_problem("mobile-robot"))
    table = Table(title=f"mobile robot, buffer 500, n_r = {n_r}, {n_i} iterations "
                        "(s per iteration, 3 variables)")
    for col in ("method", "fit", "select", "total", "select share"):
        table.add_column(col, justify="right" if col != "method" else "left")
    for name, cls in METHODS.items():
        sel = IterativeSelection(cls(), SNGPRegressor(**STUDY_SR), n_i=n_i, n_r=n_r,
                                 random_state=0).fit(bX, bY, tX, tY)
        frame = sel.history_.to_frame()
        fit = frame["fit_seconds"].sum() / n_i
        pick = frame["select_seconds"].sum() / n_i
        table.add_row(name, f"{fit:.3f}", f"{pick:.3f}", f"{fit + pick:.3f}",
                      f"{pick / (fit + pick):.1%}")
    return table


def model_set(n_r: int):
    """``n_r`` models of ``x`` fitted on 20 buffer samples, and a 1e4-sample buffer."""
    problem = get_problem("mobile-robot", n_buffer=10_000, n_test=10)
    bX, bY, _, _ = problem_data(problem)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        models = [SNGPRegressor(**{**STUDY_SR, "random_state": r}).fit(bX[:20], bY["x"][:20])
                  for r in range(n_r)]
    return models, bX, bY["x"]


def _best_of(func, repeats: int = 3) -> float:
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        func()
        best = min(best, time.perf_counter() - start)
    return best


def scaling(n_r: int, sizes=(1_000, 10_000)) -> Table:
    """Seconds of one selection (n = 1) by buffer size; the prediction alone for reference."""
    models, bX, y = model_set(n_r)
    table = Table(title=f"one selection, n_r = {n_r} models (best of 3, s)")
    table.add_column("buffer", justify="right")
    table.add_column("predict set", justify="right")
    for name in METHODS:
        table.add_column(name, justify="right")
    table.add_column("us / (model x sample)", justify="right")
    for n in sizes:
        X, target = bX.iloc[:n], y.iloc[:n]
        predict = _best_of(lambda: [m.predict(X) for m in models])  # noqa: B023
        times = [_best_of(lambda c=cls: c().select(X, target, models=models))  # noqa: B023
                 for cls in METHODS.values()]
        table.add_row(f"{n:,}", f"{predict:.4f}", *(f"{t:.4f}" for t in times),
                      f"{1e6 * predict / (n * n_r):.3f}")
    return table


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--quick", action="store_true", help="5 models, 2 iterations")
    args = p.parse_args(argv)
    n_r, n_i = (5, 2) if args.quick else (10, 3)
    console.print(per_iteration(n_r, n_i))
    console.print(scaling(n_r))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
