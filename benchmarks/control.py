"""Benchmark of model-based RL with learned models: value iteration speed and swing-up.

Run from the repository root::

    python benchmarks/control.py                  # VI timing + 20-seed swing-up study
    python benchmarks/control.py --only vi        # value-iteration timing only
    python benchmarks/control.py --seeds 5 --jobs 2
    python benchmarks/control.py --only swing-up --learners mggp

Sections:

- ``vi``: value iteration on the pendulum (true simulator as the model), 3 actions
  ``{-2, 0, 2}`` V and the paper's 41, grids 51^2 .. 301^2: seconds to convergence
  (model transitions, locating them on the grid, sweeps) and the number of sweeps.
  The target is under 2 s on the 101 x 101 grid with 3 actions.
- ``swing-up``: the pendulum pipeline (5 s of random data -> model -> value
  iteration on a 101 x 101 grid with 41 actions -> swing-up on the true simulator)
  over seeds, with every learner of the pipeline (``--learners``): plain SNGP, BOSNGP
  that knows the two equilibria (:func:`symid.prior.pendulum_prior`) and MGGP: success
  (within 0.1 rad of upright for 1 s), discounted return and its ratio to the
  true-model policy's (returns are negative: ratio = R_true / R_learned, 1 at parity),
  then the same after refinement with the data of executed swing-ups.
- ``online``: the online loop in real time (``OnlineLearner``, speed 1): simulated
  seconds from the start until the first successful swing-up.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np
from rich.console import Console
from rich.table import Table

from symid.control import pendulum_swing_up, value_iteration
from symid.mbrl import OnlineLearner
from symid.studies.control import LEARNERS, PENDULUM_FUNCTIONS, summarize, swing_up_study
from symid.systems import make

console = Console(width=None if sys.stdout.isatty() else 140)


def vi_timing() -> None:
    pend = make("pendulum")
    table = Table(title="Value iteration, pendulum (true simulator as the model)")
    for col in ("grid", "actions", "transitions s", "locate s", "sweeps s", "total s",
                "sweeps", "converged"):
        table.add_column(col, justify="right")
    small = pendulum_swing_up(n_points=(11, 11), n_actions=3)
    value_iteration(pend.step, small.reward, small.grid, small.actions, small.gamma)  # compile
    for n in (51, 101, 201, 301):
        for n_actions in (3, 41):
            task = pendulum_swing_up(n_points=(n, n), n_actions=n_actions)
            res = value_iteration(pend.step, task.reward, task.grid, task.actions, task.gamma)
            t = res.timings
            table.add_row(f"{n}x{n}", str(n_actions), f"{t['transitions']:.2f}",
                          f"{t['locate']:.2f}", f"{t['sweeps']:.2f}", f"{t['total']:.2f}",
                          str(res.n_sweeps), str(res.converged))
    console.print(table)


def swing_up(seeds: int, jobs: int, learners) -> None:
    for learner in learners:
        swing_up_learner(seeds, jobs, learner)


def swing_up_learner(seeds: int, jobs: int, learner: str) -> None:
    start = time.perf_counter()
    records = swing_up_study(range(seeds), n_jobs=jobs, learner=learner)
    table = Table(title=f"Pendulum swing-up from 5 s of random data ({seeds} seeds, "
                        f"learner {learner})")
    for col in ("seed", "success", "return", "ratio", "refined success", "refined ratio",
                "fit s", "VI s", "sweeps", "clipped"):
        table.add_column(col, justify="right")
    for r in records:
        ref = r.get("refined", {})
        table.add_row(str(r["seed"]), str(r["success"]), f"{r['discounted']:.3f}",
                      f"{r['ratio']:.3f}", str(ref.get("success", "-")),
                      f"{ref.get('ratio', float('nan')):.3f}", f"{r['fit_seconds']:.1f}",
                      f"{r['vi_seconds']:.1f}", str(r["sweeps"]), str(r["n_clipped"]))
    console.print(table)
    s = summarize(records)
    console.print(f"true-model policy return {records[0]['true_discounted']:.3f}; "
                  f"success {s['success']}/{s['n']}, median ratio {s['median_ratio']:.3f}; "
                  f"refined: success {s.get('refined_success')}/{s['n']}, median ratio "
                  f"{s.get('refined_median_ratio', float('nan')):.3f}; median VI "
                  f"{s['median_vi_seconds']:.2f} s; wall {time.perf_counter() - start:.0f} s")


def online(seeds: int) -> None:
    table = Table(title="Online learning loop, real time (speed 1)")
    for col in ("seed", "first success (sim s)", "first policy at (sim s)", "swaps", "wall s"):
        table.add_column(col, justify="right")
    times = []
    for seed in range(seeds):
        out = OnlineLearner(make("pendulum"), pendulum_swing_up(), seed=seed,
                            regressor_params={"functions": PENDULUM_FUNCTIONS}).run(60.0)
        first = out.swaps[0].sim_time if out.swaps else float("nan")
        times.append(out.first_success if out.first_success is not None else np.inf)
        success = "never" if out.first_success is None else f"{out.first_success:.2f}"
        table.add_row(str(seed), success, f"{first:.2f}", str(len(out.swaps)),
                      f"{out.wall_seconds:.1f}")
    console.print(table)
    console.print(f"median simulated seconds to the first swing-up: {np.median(times):.2f}")


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--only", default="vi,swing-up,online")
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--online-seeds", type=int, default=3)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--learners", default=",".join(LEARNERS),
                        help="comma-separated pipeline learners of the swing-up section")
    args = parser.parse_args(argv)
    sections = args.only.split(",")
    if "vi" in sections:
        vi_timing()
    if "swing-up" in sections:
        swing_up(args.seeds, args.jobs, args.learners.split(","))
    if "online" in sections:
        online(args.online_seeds)


if __name__ == "__main__":
    main()
