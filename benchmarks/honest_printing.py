"""What honest printing costs and fixes on fitted models of the project's systems.

Run from the repository root::

    python benchmarks/honest_printing.py            # ~2-4 min on 2 cores
    python benchmarks/honest_printing.py --quick    # one seed, ~1 min

Small SNGP fits (clean and noisy) of the one-step models of the mobile robot, the
pendulum and the drone's pitch axis (``vx`` from ``vx, theta`` with ``tan``).  For each
fitted model it prints, before (the former printer: 6 significant digits, any number
below ``1e-12`` of the largest one, capped at ``1e-12``, zeroed) and after (the printing
plan chosen on the training rows): the terms printed, the significant digits, and the
largest ``|printed - predict|`` over the training rows as a fraction of the target's
range (``1e-5`` is the promise).
"""

from __future__ import annotations

import argparse

import numpy as np
import pandas as pd
import sympy

from symid.expr import parse_sympy
from symid.expr._honest import evaluation_error
from symid.sr import SNGPRegressor
from symid.systems import Drone, MobileRobot, Pendulum

DRONE_FUNCTIONS = ("+", "-", "*", "square", "cube", "sin", "cos", "tan")


def _before(model) -> str:
    """The former printer, kept here for the comparison."""
    expr = model.sympy()
    floats = expr.atoms(sympy.Float)
    largest = max((abs(float(f)) for f in floats), default=0.0)
    negligible = min(largest * 1e-12, 1e-12)
    expr = expr.xreplace({f: (sympy.Integer(0) if abs(float(f)) <= negligible
                              else sympy.Float(float(f), 6)) for f in floats})
    return sympy.sstr(expr, full_prec=False)


def _terms(model, text: str) -> int:
    """Features that appear in the printed text (a feature is gone when zeroed)."""
    expr = parse_sympy(text, model.variables)
    return len(sympy.Add.make_args(sympy.expand(expr)) if expr != 0 else ())


def _error(model, text: str, X, y) -> float:
    expr = parse_sympy(text, model.variables)
    return evaluation_error(expr, model.variables, X, model.predict(X)) / (np.ptp(y) or 1.0)


def _problems(seeds, noise: float):
    for seed in seeds:
        robot = MobileRobot()
        rng = np.random.default_rng(seed)
        X, X_next = robot.sample_transitions(100, rng)
        names = list(robot.state_names + robot.input_names)
        for j, target in enumerate(robot.state_names):
            y = X_next[:, j] + noise * np.std(X_next[:, j]) * rng.standard_normal(len(X))
            yield f"robot {target} s{seed}", X, y, names, {}
        data = Pendulum().collect(seed=seed)
        Xp, Yp = data.transitions()
        for col in Yp.columns:
            y = Yp[col].to_numpy() + noise * np.std(Yp[col]) * rng.standard_normal(len(Yp))
            yield f"pendulum {col} s{seed}", Xp.to_numpy(), y, list(Xp.columns), {}
        Xd, Yd = Drone().collect("test-pitch", seed=seed).transitions()
        y = Yd["vx"].to_numpy()
        y = y + noise * np.std(y) * rng.standard_normal(len(y))
        yield (f"drone vx s{seed}", Xd[["vx", "theta"]].to_numpy(), y, ["vx", "theta"],
               {"functions": DRONE_FUNCTIONS})


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args(argv)
    seeds = [0] if args.quick else [0, 1, 2]
    print(f"{'model':24} {'noise':>5} | {'terms':>5} {'digits':>6} {'err/range':>9} |"
          f" {'terms':>5} {'digits':>6} {'err/range':>9}")
    print(f"{'':24} {'':5} | {'before':^22} | {'after':^22}")
    rows = []
    for noise in (0.0, 0.05):
        for name, X, y, names, params in _problems(seeds, noise):
            est = SNGPRegressor(population_size=100, n_epochs=4, epoch_length=500,
                                random_state=0, **params).fit(pd.DataFrame(X, columns=names), y)
            m = est.model_
            old, new = _before(m), m.to_string(precision=6, lhs=False)
            row = (_terms(m, old), 6, _error(m, old, X, y),
                   _terms(m, new), max(6, m.printing["digits"]), _error(m, new, X, y))
            rows.append(row)
            print(f"{name:24} {noise:5.2f} | {row[0]:5d} {row[1]:6d} {row[2]:9.1e} |"
                  f" {row[3]:5d} {row[4]:6d} {row[5]:9.1e}")
    arr = np.array(rows)
    print(f"\n{len(rows)} models: before {int(np.sum(arr[:, 2] > 1e-5))} print more than 1e-5 of"
          f" the range off predict() (worst {arr[:, 2].max():.1e}); after "
          f"{int(np.sum(arr[:, 5] > 1e-5))} (worst {arr[:, 5].max():.1e}).")
    print(f"terms printed: before {int(arr[:, 0].sum())}, after {int(arr[:, 3].sum())}; "
          f"models needing more than 6 digits: {int(np.sum(arr[:, 4] > 6))} "
          f"(most {int(arr[:, 4].max())}).")


if __name__ == "__main__":
    main()
