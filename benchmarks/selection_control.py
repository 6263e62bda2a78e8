"""The control check of the sample-selection study: 24 selected samples -> a controller.

Run from the repository root::

    python benchmarks/selection_control.py                    # PERMIT, 10 seeds, n_r = 50
    python benchmarks/selection_control.py --method random --seeds 5 --n-r 20
    python benchmarks/selection_control.py --noise-std 0.002    # from measured, noisy poses

For each seed, the iterative selection picks 24 transitions from the mobile robot's
500-sample buffer (repetitive task with 20 % random input), SNGP learns the model from
them, value iteration on it gives a goal-reaching policy, and that policy and the one
computed on the true model both drive the true robot from four starts.  Printed per
seed: success from every start, the discounted returns and their ratio
``R_true / R_learned`` (returns are negative; 1 = as good as the true-model policy).
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np
from rich.console import Console
from rich.table import Table

from symid.studies.sample_selection import control_check, mobile_robot_problem

console = Console(width=None if sys.stdout.isatty() else 140)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--method", default="permit")
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--n-r", type=int, default=50)
    parser.add_argument("--samples", type=int, default=24)
    parser.add_argument("--noise-std", type=float, default=0.0,
                        help="measurement noise on the buffer's poses (m, rad), as in the "
                             "study's mobile-robot-noisy problem; the test set stays exact")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    problem = mobile_robot_problem(options={"random_fraction": 0.2,
                                            "noise_std": args.noise_std})
    records = control_check(range(args.seeds), args.method, args.samples, args.n_r,
                            problem=problem)
    table = Table(title=f"Mobile robot controlled with a model from {args.samples} samples "
                        f"chosen by {args.method} (n_r = {args.n_r}, "
                        f"pose noise {args.noise_std:g})")
    for col in ("seed", "success", "starts reached", "R learned", "R true model", "ratio"):
        table.add_column(col, justify="right")
    for r in records:
        table.add_row(str(r["seed"]), str(r["success"]), f"{r['n_starts_reached']}/4",
                      f"{r['return_learned']:.3f}", f"{r['return_reference']:.3f}",
                      f"{r['ratio']:.3f}")
    console.print(table)
    ratios = [r["ratio"] for r in records]
    console.print(f"{args.method}: success {sum(r['success'] for r in records)}/{len(records)}, "
                  f"median ratio {np.median(ratios):.3f} (min {np.min(ratios):.3f}); "
                  f"wall {time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
