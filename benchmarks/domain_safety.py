"""Benchmark of the domain check: interval arithmetic against dense sampling, and its cost
in the searches.

Run from the repository root::

    python benchmarks/domain_safety.py              # 4000 random features, 3 repeats
    python benchmarks/domain_safety.py --features 1000 --repeats 1

Part 1 draws random feature trees (depth up to 5, every function of symid, variables
and the constants 0.5, 1, 2, -1.5) over random boxes in two variables and judges each
feature twice: by interval arithmetic (:func:`symid.expr.feature_safe`) and by dense
sampling (a 101 x 101 grid of the box: a feature is unsafe when a value is not finite,
or when the operand of ``/``, ``log``, ``sqrt``, ``tan`` or ``exp`` spans a pole or a
protection switch over the grid).  Printed: the share of the features that sampling
finds safe which the intervals reject (false rejections), the share that the intervals
accept and sampling finds unsafe (must be 0), and the time per feature of each check.

Part 2 times whole searches with the check on (``domain_margin=0.1``) and off
(``None``), side by side in one process, same data and seeds: SNGP (seconds per
generation), MGGP (seconds per generation), BOSNGP (seconds per run), on 100 rows of a
rational target with the function set ``+ - * / sin cos tan log sqrt exp``.  The
ratio on / off is the check's cost.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from symid.expr import Call, Const, Var, feature_safe
from symid.expr._functions import FUNCTIONS
from symid.testing import box_grid, sampled_violation

VARS = ["a", "b"]
CONSTS = (0.5, 1.0, 2.0, -1.5)
SEARCH_SET = ("+", "-", "*", "/", "sin", "cos", "tan", "log", "sqrt", "exp")


def random_tree(rng, depth: int):
    if depth <= 1 or rng.random() < 0.25:
        if rng.random() < 0.7:
            return Var(VARS[rng.integers(2)])
        return Const(float(CONSTS[rng.integers(len(CONSTS))]))
    name = list(FUNCTIONS)[rng.integers(len(FUNCTIONS))]
    return Call(name, tuple(random_tree(rng, depth - 1) for _ in range(FUNCTIONS[name].arity)))


def sampled_safe(tree, grid) -> bool:
    """Dense sampling's verdict on ``grid`` (rows: points of the box)."""
    return sampled_violation(tree, VARS, grid) is None


def part_intervals(n_features: int, seed: int = 0) -> None:
    rng = np.random.default_rng(seed)
    feature_safe(Var("a"), VARS, [0, 0], [1, 1])  # compile first
    counts = {"both": 0, "false_reject": 0, "false_accept": 0, "unsafe": 0}
    t_int = t_grid = 0.0
    for _ in range(n_features):
        tree = random_tree(rng, 5)
        lower = rng.uniform(-3, 3, 2)
        upper = lower + rng.uniform(0.05, 4, 2)
        t0 = time.perf_counter()
        by_interval = feature_safe(tree, VARS, lower, upper)
        t1 = time.perf_counter()
        by_grid = sampled_safe(tree, box_grid(lower, upper, 101))
        t2 = time.perf_counter()
        t_int += t1 - t0
        t_grid += t2 - t1
        key = ("both" if by_interval else "false_reject") if by_grid else (
            "false_accept" if by_interval else "unsafe")
        counts[key] += 1
    safe = counts["both"] + counts["false_reject"]
    print(f"part 1: {n_features} random features (depth <= 5) on random boxes")
    print(f"  safe by dense sampling: {safe}; rejected by the intervals among them: "
          f"{counts['false_reject']} ({100 * counts['false_reject'] / max(safe, 1):.1f} % "
          "false rejections)")
    print(f"  unsafe by sampling: {counts['unsafe'] + counts['false_accept']}; accepted by "
          f"the intervals among them: {counts['false_accept']} (must be 0)")
    print(f"  time per feature: intervals {1e6 * t_int / n_features:.1f} us (compile the "
          f"tree + one compiled pass), dense sampling {1e3 * t_grid / n_features:.2f} ms "
          "(10 201 points)")


def _data(seed=0):
    rng = np.random.default_rng(seed)
    X = np.column_stack([rng.uniform(0.5, 3, 100), rng.uniform(-2, 2, 100)])
    y = X[:, 0] * X[:, 1] / (1 + 0.5 * X[:, 0] ** 2) + np.cos(X[:, 1]) / X[:, 0]
    return X, y


def _sngp_seconds_per_generation(margin, seed):
    from symid.sr.sngp._config import SNGPConfig
    from symid.sr.sngp._search import run_sngp

    X, y = _data()
    codes = tuple(FUNCTIONS[n].opcode for n in SEARCH_SET)
    cfg = SNGPConfig.build(opcodes=codes, n_epochs=8, epoch_length=2000, stall_epochs=100,
                     domain_margin=margin)
    r = run_sngp(X, y, ["a", "b"], cfg, np.random.default_rng(seed))
    return r.seconds / r.n_generations


def _mggp_seconds_per_generation(margin, seed):
    from symid.sr.mggp._config import MGGPConfig
    from symid.sr.mggp._search import run_mggp

    X, y = _data()
    codes = tuple(FUNCTIONS[n].opcode for n in SEARCH_SET)
    cfg = MGGPConfig.build(opcodes=codes, n_generations=60, stall_generations=1000,
                     exact_generations=0, domain_margin=margin)
    r = run_mggp(X, y, ["a", "b"], cfg, np.random.default_rng(seed))
    return r.seconds / r.n_generations


def _bosngp_seconds(margin, seed):
    from dataclasses import replace

    from symid.prior import ConstraintSamples
    from symid.sr import BOSNGPRegressor
    from symid.sr.bosngp._search import run_bosngp

    X, y = _data()
    est = BOSNGPRegressor(functions=SEARCH_SET, n_models=10, n_generations=10,
                          n_mixing_generations=5, random_state=seed)
    config = replace(est._config(X.shape[0], 0), domain_margin=margin)
    stacked = ConstraintSamples(("a", "b"), (), ()).linear()
    return run_bosngp(X, y, ["a", "b"], stacked, config, np.random.default_rng(seed)).seconds


def part_searches(repeats: int) -> None:
    print("part 2: the searches with the check on / off (same data, seeds; median of runs)")
    for name, fn, unit in (("SNGP", _sngp_seconds_per_generation, "us per generation"),
                           ("MGGP", _mggp_seconds_per_generation, "ms per generation"),
                           ("BOSNGP", _bosngp_seconds, "s per run")):
        fn(0.1, 0)
        fn(None, 0)   # compile both paths first
        on, off = [], []
        for seed in range(repeats):
            for margin, out in ((None, off), (0.1, on)):
                out.append(fn(margin, seed))
        scale = {"us per generation": 1e6, "ms per generation": 1e3, "s per run": 1.0}[unit]
        m_on, m_off = float(np.median(on)), float(np.median(off))
        print(f"  {name:7s} on {scale * m_on:9.3f} {unit}, off {scale * m_off:9.3f} {unit}, "
              f"ratio on/off {m_on / m_off:.3f}")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--features", type=int, default=4000)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    part_intervals(args.features)
    part_searches(args.repeats)


if __name__ == "__main__":
    main()
