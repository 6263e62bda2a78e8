"""Benchmark of bi-objective SNGP at the paper's settings on the TurtleBot protocol.

Run from the repository root::

    python benchmarks/bosngp.py                 # x and y, 3 seeds, paper settings
    python benchmarks/bosngp.py --seeds 1 --vars x
    python benchmarks/bosngp.py --quick         # a tenth of the generations

For each modelled variable and seed it fits, on the same training sequence,
plain SNGP (the paper's Baseline), BOSNGP-1p and BOSNGP-2p with the paper's
settings (population 400, depth 7, M = 50, A = 5, I = 50, n_f = 10, function set
``+ - * cube sin cos sign``, G_I = 100 / 50, G_II = 0 / 50) and prints:

- wall and CPU time of the fit (the target is under 60 s per variable on one core
  for BOSNGP-2p; runs are sequential in one process, numba compiled beforehand);
- model evaluations per second (one evaluation = coefficient tuning and both
  objectives of one candidate model) and node-sample evaluations per second;
- training C_t and C_c of the selected model on the same constraint samples, and
  the ratio of the Baseline's C_c to BOSNGP's.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np
from rich.console import Console
from rich.table import Table

from symid.prior import data_bounds, turtlebot_prior
from symid.sr import BOSNGPRegressor, SNGPRegressor
from symid.systems import make

FUNCTIONS = ("+", "-", "*", "cube", "sin", "cos", "sign")
console = Console(width=None if sys.stdout.isatty() else 140)


def training_data(seed: int):
    data = make("mobile-robot").collect("turtlebot", seed=seed)
    train = data.split((1,), seed=seed)[0]
    return train.transitions(target="next")


def fit(kind: str, X, y, prior, seed: int, scale: float):
    if kind == "baseline":
        return SNGPRegressor(functions=FUNCTIONS, n_epochs=max(1, int(250 * scale)),
                             epoch_length=1000, random_state=seed)
    phases = 1 if kind == "bosngp-1p" else 2
    g1, g2 = (100, 0) if phases == 1 else (50, 50)
    return BOSNGPRegressor(prior=prior, phases=phases, functions=FUNCTIONS,
                           n_generations=max(1, int(g1 * scale)),
                           n_mixing_generations=max(1, int(g2 * scale)) if g2 else 0,
                           random_state=seed)


def warm_up() -> None:
    X, Y = training_data(0)
    pk = turtlebot_prior("x")
    BOSNGPRegressor(prior=pk, n_models=4, population_size=30, n_iterations=4,
                    n_generations=2, n_mixing_generations=2, functions=FUNCTIONS,
                    random_state=0).fit(X, Y["x"])
    SNGPRegressor(functions=FUNCTIONS, n_epochs=1, epoch_length=50, population_size=30,
                  random_state=0).fit(X, Y["x"])


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--vars", default="x,y")
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args(argv)
    scale = 0.1 if args.quick else 1.0
    warm_up()
    table = Table(title="BOSNGP on the TurtleBot protocol (one training sequence)")
    for col in ("var", "seed", "method", "wall s", "cpu s", "model evals/s", "node-sample/s",
                "C_t", "C_c", "C_c baseline / this"):
        table.add_column(col, justify="right")
    totals: dict[str, list[float]] = {}
    for var in args.vars.split(","):
        for seed in range(args.seeds):
            X, Y = training_data(seed)
            y = Y[var]
            prior = turtlebot_prior(var)
            samples = prior.samples(list(X.columns), data_bounds(X.to_numpy(), list(X.columns)),
                                    seed=seed)
            base_cc = None
            for kind in ("baseline", "bosngp-1p", "bosngp-2p"):
                est = fit(kind, X, y, prior, seed, scale)
                wall, cpu = time.perf_counter(), time.process_time()
                est.fit(X, y)
                wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
                c_c = samples.violation(est.model_.predict)
                c_t = float(np.sqrt(np.mean((est.predict(X) - y.to_numpy()) ** 2)))
                if kind == "baseline":
                    base_cc = c_c
                    evals = "-"
                    nodes = f"{est.n_evaluations_ / wall:.2e}"
                else:
                    evals = f"{est.result_.n_model_evaluations / wall:.3g}"
                    nodes = f"{est.result_.n_evaluations / wall:.2e}"
                ratio = "-" if kind == "baseline" else f"{base_cc / max(c_c, 1e-300):.3g}"
                totals.setdefault(f"{var}/{kind}", []).append(wall)
                table.add_row(var, str(seed), kind, f"{wall:.1f}", f"{cpu:.1f}", evals, nodes,
                              f"{c_t:.3e}", f"{c_c:.2e}", ratio)
    console.print(table)
    for key, walls in totals.items():
        console.print(f"{key}: median wall {np.median(walls):.1f} s over {len(walls)} run(s)")


if __name__ == "__main__":
    main()
