"""Benchmark of sampling MPC (MPPI) against value iteration on the pendulum swing-up.

Run from the repository root::

    python benchmarks/mppi_pendulum.py              # 10 seeds
    python benchmarks/mppi_pendulum.py --seeds 3    # a quick look

Per seed: 5 s of random input (the paper's protocol) -> an SNGP state-space model (the
papers' rule, as the swing-up study) -> a swing-up on the *true* pendulum, once with
value iteration on the model (101 x 101 grid, 41 actions: the study's planner) and once
with MPPI on the same model for every horizon and sample count below.  Printed: successes
(within 0.1 rad of upright for 1 s), the median discounted return, and the planning time
per control step beside the control period (MPPI plans at every step; value iteration
plans once, before the episode, and its policy looks the action up).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from rich.console import Console
from rich.table import Table

from symid import SNGPRegressor, StateSpaceModel
from symid.control import MPPI, pendulum_swing_up, rollout
from symid.studies.control import PENDULUM_FUNCTIONS, plan
from symid.systems import make

SETTINGS = ((30, 256), (40, 512))
"""MPPI (horizon, samples) pairs measured."""


def _model(pendulum, seed: int):
    data = pendulum.collect("random-5s", seed=seed)
    est = SNGPRegressor(functions=PENDULUM_FUNCTIONS, random_state=seed, n_jobs=1,
                        validation_fraction=0, tune_constants=False)
    return StateSpaceModel(est, refine=None).fit(data)


def _episode(pendulum, policy, task):
    start = time.perf_counter()
    run = rollout(pendulum.step, policy, task.start, task.horizon, task.reward, task.gamma)
    return run, (time.perf_counter() - start) / task.horizon


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=10)
    args = parser.parse_args(argv)
    console = Console()
    pendulum, task = make("pendulum"), pendulum_swing_up()
    rows = {"value iteration": []} | {f"MPPI H={h}, N={n}": [] for h, n in SETTINGS}
    for seed in range(args.seeds):
        model = _model(pendulum, seed)
        t0 = time.perf_counter()
        _, greedy = plan(model.predict_step, task)
        offline = time.perf_counter() - t0
        run, per_step = _episode(pendulum, greedy, task)
        rows["value iteration"].append((task.success(run.X), run.discounted, per_step, offline))
        for h, n in SETTINGS:
            mpc = MPPI(model.predict_step, task.reward, [(-2.0, 2.0)], horizon=h, n_samples=n,
                       gamma=task.gamma, random_state=seed)
            run, per_step = _episode(pendulum, mpc, task)
            rows[f"MPPI H={h}, N={n}"].append((task.success(run.X), run.discounted,
                                               per_step, 0.0))
    table = Table(title=f"Pendulum swing-up from 5 s of data, {args.seeds} seeds "
                        f"(control period {1000 * pendulum.Ts:.0f} ms)")
    for col in ("planner", "swung up", "median return", "ms per control step (median)",
                "planning before the episode (s, median)"):
        table.add_column(col, justify="right")
    for name, runs in rows.items():
        ok, ret, step, offline = (np.array(c, dtype=float) for c in zip(*runs, strict=True))
        table.add_row(name, f"{int(ok.sum())}/{len(ok)}", f"{np.median(ret):.3f}",
                      f"{1000 * np.median(step):.1f}", f"{np.median(offline):.2f}")
    console.print(table)
    console.print("Returns are discounted (gamma 0.95) and negative; the episode step "
                  "time includes the true simulator's step.")


if __name__ == "__main__":
    main()
