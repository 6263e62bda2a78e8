"""Benchmark of the accuracy--complexity front on the mobile robot (model size, accuracy, time).

Run from the repository root::

    python benchmarks/front.py              # 10 seeds, n = 24 and 100, clean and noisy
    python benchmarks/front.py --quick      # 3 seeds, n = 24

For every seed, size, cleanliness and state (x, y, phi of the unicycle, ``uniform``
protocol of ``symid.systems.make("mobile-robot")``, target noise std 1e-3 where noisy),
default ``SNGPRegressor`` (the front) and the papers' rule (``validation_fraction=0``)
are fitted side by side on the same data, one thread each.  Printed per condition:
clean runs recovered (RMSE on 1000 fresh transitions < 1e-8), median fit time,
median model size (terms, against the true 2), and the median ratio of test RMSE
(against the noise-free truth) to that of least squares on the true features (the
floor the noise allows).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from rich.console import Console
from rich.table import Table

from symid import SNGPRegressor
from symid.systems import make

NOISE = 1e-3
TRUE_FEATURES = {"x": ("x", "vf*cos(phi)"), "y": ("y", "vf*sin(phi)"), "phi": ("phi", "va")}
console = Console()


def _true_columns(X, state):
    x, y, phi, vf, va = (X[:, i] for i in range(5))
    return {"x": (x, vf * np.cos(phi)), "y": (y, vf * np.sin(phi)), "phi": (phi, va)}[state]


def _floor(X, y, Xt, yt, state) -> float:
    A = np.column_stack([np.ones(len(y)), *_true_columns(X, state)])
    coef = np.linalg.lstsq(A, y, rcond=None)[0]
    At = np.column_stack([np.ones(len(yt)), *_true_columns(Xt, state)])
    return float(np.sqrt(np.mean((At @ coef - yt) ** 2)))


def run(seed: int, n: int, noisy: bool, fraction: float) -> list[dict]:
    robot = make("mobile-robot")
    X, Y = robot.collect("uniform", n_samples=n, seed=seed).transitions("next")
    Xt, Yt = robot.collect("uniform", n_samples=1000, seed=seed + 1000).transitions("next")
    noise = np.random.default_rng([seed, n]).normal(0.0, NOISE, size=Y.shape)
    rows = []
    for j, state in enumerate(robot.state_names):
        y = Y[state].to_numpy() + (noise[:, j] if noisy else 0.0)
        est = SNGPRegressor(random_state=seed, n_jobs=1, validation_fraction=fraction)
        t0 = time.perf_counter()
        est.fit(X.to_numpy(), y)
        seconds = time.perf_counter() - t0
        err = float(np.sqrt(np.mean((est.predict(Xt.to_numpy()) - Yt[state].to_numpy()) ** 2)))
        floor = _floor(X.to_numpy(), y, Xt.to_numpy(), Yt[state].to_numpy(), state)
        rows.append({"seed": seed, "n": n, "noisy": noisy, "fraction": fraction, "state": state,
                     "seconds": seconds, "terms": est.model_.n_features, "test_rmse": err,
                     "ratio": err / max(floor, 1e-300), "recovered": err < 1e-8})
    return rows


def table(rows) -> Table:
    t = Table(title="Mobile robot: the front (default) beside the papers' rule, same data")
    for c in ("n", "data", "rule", "clean recovered", "median fit (s)", "median terms (true 2)",
              "median test RMSE / LS on true form", "max terms"):
        t.add_column(c, justify="right")
    for n in sorted({r["n"] for r in rows}):
        for noisy in (False, True):
            for fraction in (0.25, 0.0):
                rs = [r for r in rows if r["n"] == n and r["noisy"] == noisy
                      and r["fraction"] == fraction]
                if not rs:
                    continue
                rec = f"{sum(r['recovered'] for r in rs)}/{len(rs)}" if not noisy else "-"
                ratio = (f"{np.median([r['ratio'] for r in rs]):.3g}" if noisy else "-")
                t.add_row(str(n), "noisy" if noisy else "clean",
                          "front" if fraction else "papers'", rec,
                          f"{np.median([r['seconds'] for r in rs]):.3f}",
                          f"{np.median([r['terms'] for r in rs]):.0f}", ratio,
                          str(max(r["terms"] for r in rs)))
    return t


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seeds", type=int, default=None)
    p.add_argument("--quick", action="store_true", help="3 seeds, n = 24")
    args = p.parse_args(argv)
    n_seeds = args.seeds or (3 if args.quick else 10)
    sizes = (24,) if args.quick else (24, 100)
    SNGPRegressor(n_epochs=1, epoch_length=10).fit(np.eye(3), np.arange(3.0))  # compile
    t0 = time.perf_counter()
    rows = [r for n in sizes for noisy in (False, True) for fraction in (0.25, 0.0)
            for seed in range(n_seeds) for r in run(seed, n, noisy, fraction)]
    console.print(table(rows))
    console.print(f"{n_seeds} seeds x 3 states per row; noise std {NOISE:g} on the targets; "
                  f"one thread; {time.perf_counter() - t0:.0f} s in all")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
