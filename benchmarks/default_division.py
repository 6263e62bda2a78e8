"""Benchmark of the default function set with and without protected division.

Run from the repository root::

    python benchmarks/default_division.py                # 5 seeds (ODE), 10 (robot)
    python benchmarks/default_division.py --seeds 2      # quicker
    python benchmarks/default_division.py --only strogatz/glider

``SNGPRegressor`` with its default settings fits every ODE-Strogatz target (14) and
the clean mobile-robot next-state targets (``n = 24`` and ``n = 100``) of the peer
benchmark (``benchmarks/peers/problems.py``), once with the old default set
``+ - * sin cos sign`` and once with :data:`symid.expr.DEFAULT_FUNCTIONS` (which adds
``/``, made safe on the training box by the domain check).  Both variants run side by
side in the same process, so their times compare.  Printed per target: exact
solutions (SRBench's symbolic solution, 3 significant digits) out of the seeds and the
median wall time of one fit; then totals for the rational targets, the other ODE
targets and the robot.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent / "peers"))

import problems as problem_module  # noqa: E402

from symid import SNGPRegressor  # noqa: E402
from symid.expr import DEFAULT_FUNCTIONS  # noqa: E402
from symid.metrics import symbolic_solution  # noqa: E402

OLD_FUNCTIONS = ("+", "-", "*", "sin", "cos", "sign")
RATIONAL = ("strogatz/bacterial-respiration/x", "strogatz/bacterial-respiration/y",
            "strogatz/glider/theta", "strogatz/predator-prey/x", "strogatz/predator-prey/y")
ROBOT = tuple(f"mobile-robot/n={n}/{v}" for n in (24, 100) for v in ("x", "y", "phi"))


def fit_once(problem, functions, seed: int) -> tuple[bool, float]:
    """One default fit: (exact solution, wall seconds)."""
    X = pd.DataFrame(problem.X_train, columns=list(problem.variables))
    est = SNGPRegressor(functions=functions, random_state=seed)
    start = time.perf_counter()
    est.fit(X, problem.y_train)
    seconds = time.perf_counter() - start
    pred = est.predict(pd.DataFrame(problem.X_test, columns=list(problem.variables)))
    resid = problem.y_test - pred
    ss = float(np.sum((problem.y_test - problem.y_test.mean()) ** 2))
    r2 = 1.0 - float(np.sum(resid ** 2)) / ss if np.all(np.isfinite(pred)) else -np.inf
    exact = bool(symbolic_solution(est.model_, problem.truth, r2,
                                   variables=problem.variables))
    return exact, seconds


def problems_for(seed: int, only) -> list:
    names = list(only) if only else ["strogatz", *ROBOT]
    keep = [p for p in problem_module.make_problems(seed, names)
            if p.truth is not None and (p.family == "strogatz" or p.name in ROBOT)]
    return keep


def run(seeds_ode: int, seeds_robot: int, only) -> pd.DataFrame:
    rows = []
    for seed in range(max(seeds_ode, seeds_robot)):
        for problem in problems_for(seed, only):
            n_seeds = seeds_robot if problem.name in ROBOT else seeds_ode
            if seed >= n_seeds:
                continue
            for label, functions in (("before", OLD_FUNCTIONS), ("after", DEFAULT_FUNCTIONS)):
                exact, seconds = fit_once(problem, functions, seed)
                rows.append({"problem": problem.name, "set": label, "seed": seed,
                             "exact": exact, "seconds": seconds})
    return pd.DataFrame(rows)


def group(name: str) -> str:
    if name in RATIONAL:
        return "rational ODE"
    return "mobile robot" if name in ROBOT else "other ODE"


def report(frame: pd.DataFrame) -> None:
    table = frame.groupby(["problem", "set"]).agg(exact=("exact", "sum"), runs=("exact", "size"),
                                                  median_s=("seconds", "median"))
    table = table.unstack("set")
    print("per target: exact solutions / runs, median seconds per fit")
    for problem in table.index:
        row = table.loc[problem]
        print(f"  {problem:38s} before {int(row[('exact', 'before')])}/"
              f"{int(row[('runs', 'before')])} {row[('median_s', 'before')]:6.3f} s   after "
              f"{int(row[('exact', 'after')])}/{int(row[('runs', 'after')])} "
              f"{row[('median_s', 'after')]:6.3f} s")
    frame = frame.assign(group=frame["problem"].map(group))
    print("totals")
    for (grp, label), sub in frame.groupby(["group", "set"]):
        solved = sub[sub["exact"]]
        tts = float(solved["seconds"].median()) if len(solved) else float("nan")
        print(f"  {grp:14s} {label:6s} exact {int(sub['exact'].sum())}/{len(sub)}  median "
              f"{sub['seconds'].median():.3f} s per fit, median time to solution {tts:.3f} s")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5, help="seeds per ODE target")
    ap.add_argument("--robot-seeds", type=int, default=10, help="seeds per robot target")
    ap.add_argument("--only", nargs="*", help="problem names or prefixes")
    args = ap.parse_args(argv)
    # compile the kernels once before timing anything
    warm = problems_for(0, ["strogatz/glider/theta"])[0]
    fit_once(warm, DEFAULT_FUNCTIONS, 0)
    report(run(args.seeds, args.robot_seeds, args.only))


if __name__ == "__main__":
    main()
