"""Benchmark of constant tuning inside features (``tune_constants``): cost and payoff.

Run from the repository root::

    python benchmarks/constants.py            # 5 seeds per case, ~12 min on 2 loaded cores
    python benchmarks/constants.py --quick    # smoke test (1 seed, small search)
    python benchmarks/constants.py --seeds 10

Sections
--------
1. Reachability: four targets whose constant is not in the constant set (0.5, 1, 2),
   fitted by ``SNGPRegressor`` (default settings, the function set of the case) with
   ``tune_constants=False`` and ``True`` from the same seed (the search is the same run:
   tuning happens when it ends), on clean and noisy data.  Recovered, clean: RMSE on
   fresh rows below 1e-6 of the target's spread.  Recovered, noisy: RMSE against the
   noise-free target on fresh rows within 1.5x that of least squares on the true form
   (``scipy.optimize.curve_fit``, same rows), with at most 3 features.  The estimator's
   other settings are its defaults (the accuracy--complexity front on held-out rows
   included).  "front+tune": the tuned fit's backward-stepwise submodels of 1-3 features,
   each through :func:`symid.sr.tune_model` on all rows, the smallest whose training RMSE
   is within 10 % of the best of them -- what tuning the models of a front gives.
2. Cost: seconds per fit and per generation with and without tuning (the ratio of the
   same runs), the seconds spent tuning, how many candidates were tuned, in how many
   fits tuning improved one, and where the run's chosen model came from ("won f/s/e":
   the run's best model, tuned or not / one of its 1-3-feature submodels, tuned / another
   restart's elite, tuned); "f+t s": seconds of the front+tune step.
3. The magnetic-levitation force of the issue, ``f = a*d/(d**2 + c)**3`` (the magman
   coil law, ``d`` in cm, ``c = 1.75`` cm^2, 600 noisy samples on |d| <= 2 cm):
   extrapolation RMSE on 2 <= |d| <= 4 cm of SNGP without / with tuning, of front+tune,
   of ``tune_constants`` given the true structure with ``c`` starting at 2, of least
   squares on the true form, and of predicting zero.
4. The clean mobile robot (24 transitions): exact recoveries and seconds per model
   with and without tuning (an exact fit is not tuned, so it costs nothing there).
"""

from __future__ import annotations

import argparse
import time
import warnings
from dataclasses import dataclass

import numpy as np
from _machine import fmt, load_average, median
from scipy.optimize import curve_fit

from symid.expr import LinearModel
from symid.sr import SNGPRegressor, tune_constants, tune_model
from symid.sr.core._constants import stable_lstsq


@dataclass(frozen=True)
class Case:
    """A target with one constant outside the constant set."""

    name: str
    functions: str
    variables: tuple
    low: tuple
    high: tuple
    truth: object                 # f(X, c) on rows X
    c: float
    c0: float                     # start of the true-form least squares


CASES = (
    Case("a*x/(x**2 + c)**3", "+,-,*,/,square,cube", ("x",), (-2.0,), (2.0,),
         lambda X, c: -3.312 * X[:, 0] / (X[:, 0] ** 2 + c) ** 3, 1.75, 1.0),
    Case("x*y/(1 + c*x**2)", "+,-,*,/,square", ("x", "y"), (-2.0, -2.0), (2.0, 2.0),
         lambda X, c: X[:, 0] * X[:, 1] / (1.0 + c * X[:, 0] ** 2), 0.37, 1.0),
    Case("exp(-c*t)", "+,-,*,exp", ("t",), (0.0,), (4.0,),
         lambda X, c: 1.5 + 2.0 * np.exp(-c * X[:, 0]), 0.73, 1.0),
    Case("sqrt(x - c)", "+,-,*,sqrt", ("x",), (1.0,), (4.0,),
         lambda X, c: np.sqrt(X[:, 0] - c), 0.8, 0.5),
)
NOISE = 0.01
"""Noise standard deviation, as a fraction of the clean target's standard deviation."""


def _rows(case: Case, n: int, rng) -> np.ndarray:
    return rng.uniform(case.low, case.high, (n, len(case.variables)))


def _true_form_rmse(case: Case, X, y, X_test, clean_test) -> float:
    """RMSE (vs the clean target) of least squares on the true form ``b0 + b1 f(x; c)``."""
    def model(X, b0, b1, c):
        return b0 + b1 * case.truth(X, c)

    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        p, _ = curve_fit(model, X, y, p0=[0.0, 1.0, case.c0], maxfev=5000)
    return float(np.sqrt(np.mean((model(X_test, *p) - clean_test) ** 2)))


def _fit(case: Case, X, y, tune: bool, seed: int, kw: dict):
    est = SNGPRegressor(functions=case.functions, tune_constants=tune, random_state=seed,
                        **kw)
    t0 = time.perf_counter()
    est.fit(X, y)
    return est, time.perf_counter() - t0


def run_case(case: Case, seed: int, noisy: bool, kw: dict) -> dict:
    """One seed of one case, clean or noisy: both settings from the same seed."""
    rng = np.random.default_rng(1000 * seed + (7 if noisy else 0))
    X, X_test = _rows(case, 200, rng), _rows(case, 1000, rng)
    clean, clean_test = case.truth(X, case.c), case.truth(X_test, case.c)
    sigma = NOISE * float(np.std(clean)) if noisy else 0.0
    y = clean + sigma * rng.standard_normal(clean.shape[0])
    ref = _true_form_rmse(case, X, y, X_test, clean_test) if noisy else 0.0
    out = {}
    for tune in (False, True):
        est, seconds = _fit(case, X, y, tune, seed, kw)
        err = float(np.sqrt(np.mean((est.predict(X_test) - clean_test) ** 2)))
        ok = (err < 1e-6 * np.std(clean_test) if not noisy
              else err <= 1.5 * ref and est.model_.n_features <= 3)
        res = est.results_[0]
        out[tune] = {"ok": bool(ok), "err": err, "seconds": seconds,
                     "per_gen": seconds / max(res.n_generations, 1),
                     "n_terms": est.model_.n_features, "tuning": res.tuning,
                     "equation": est.equation_}
    t0 = time.perf_counter()
    small = small_tuned(est.model_, X, y)
    err = float(np.sqrt(np.mean((small.predict(X_test) - clean_test) ** 2)))
    ok = err < 1e-6 * np.std(clean_test) if not noisy else err <= 1.5 * ref
    out["front"] = {"ok": bool(ok), "err": err, "n_terms": small.n_features,
                    "seconds": time.perf_counter() - t0}
    out["ref"] = ref
    return out


def small_tuned(model: LinearModel, X, y, sizes=(1, 2, 3)) -> LinearModel:
    """What a front of small models gains from :func:`symid.sr.tune_model`: the backward
    stepwise submodels of 1-3 features (drop the feature whose removal costs least),
    each tuned; the smallest whose training RMSE is within 10 % of the best of them."""
    F = model.feature_values(X)
    keep = list(range(F.shape[1]))
    subsets = {}
    while len(keep) > 1:
        if len(keep) in sizes:
            subsets[len(keep)] = list(keep)
        costs = [stable_lstsq(F[:, [k for k in keep if k != j]], y)[2] for j in keep]
        keep.pop(int(np.argmin(costs)))
    subsets[1] = keep
    tuned = []
    for n in sorted(subsets):
        idx = subsets[n]
        coef, b0, _, _ = stable_lstsq(F[:, idx], y)
        sub = LinearModel(b0, coef, [model.features[i] for i in idx], model.variables)
        sub = tune_model(sub, X, y)
        tuned.append((float(np.sqrt(np.mean((y - sub.predict(X)) ** 2))), sub))
    best = min(r for r, _ in tuned)
    return next(m for r, m in tuned if r <= 1.1 * best)


def _print_reachability(results: dict, n_seeds: int) -> None:
    print(f"\n1. Reachability: recovered fits out of {n_seeds} seeds (SNGP, same seed "
          "without | with tuning)")
    print("   front+tune: the with-tuning model's backward-stepwise submodels of 1-3 "
          "features, each tuned (tune_model), the smallest within 10 % of the best")
    print(f"{'case':22s} {'data':6s} {'without':>8s} {'with':>6s} {'front+tune':>10s} "
          f"{'terms w/o':>10s} {'terms w/':>9s} {'terms f+t':>9s} {'err w/o':>9s} "
          f"{'err w/':>9s} {'err f+t':>9s} {'true form':>10s}")
    for (name, noisy), runs in results.items():
        ok0 = sum(r[False]["ok"] for r in runs)
        ok1 = sum(r[True]["ok"] for r in runs)
        ok2 = sum(r["front"]["ok"] for r in runs)
        print(f"{name:22s} {'noisy' if noisy else 'clean':6s} {ok0:>8d} {ok1:>6d} {ok2:>10d} "
              f"{median([r[False]['n_terms'] for r in runs]):>10.3g} "
              f"{median([r[True]['n_terms'] for r in runs]):>9.3g} "
              f"{median([r['front']['n_terms'] for r in runs]):>9.3g} "
              f"{fmt(median([r[False]['err'] for r in runs])):>9s} "
              f"{fmt(median([r[True]['err'] for r in runs])):>9s} "
              f"{fmt(median([r['front']['err'] for r in runs])):>9s} "
              f"{fmt(median([r['ref'] for r in runs])) if noisy else '-':>10s}")


def _print_cost(results: dict) -> None:
    print("\n2. Cost (medians over the seeds; ratio = with / without, same runs)")
    print(f"{'case':22s} {'data':6s} {'s/fit w/o':>9s} {'s/fit w/':>9s} {'ratio':>6s} "
          f"{'ms/gen w/o':>10s} {'ms/gen w/':>9s} {'tune s':>7s} {'elites':>6s} "
          f"{'improved':>8s} {'won f/s/e':>10s} {'f+t s':>6s}")
    for (name, noisy), runs in results.items():
        tun = [r[True]["tuning"] for r in runs]
        ratio = median([r[True]["seconds"] / r[False]["seconds"] for r in runs])
        print(f"{name:22s} {'noisy' if noisy else 'clean':6s} "
              f"{fmt(median([r[False]['seconds'] for r in runs])):>9s} "
              f"{fmt(median([r[True]['seconds'] for r in runs])):>9s} {ratio:>6.2f} "
              f"{fmt(1e3 * median([r[False]['per_gen'] for r in runs])):>10s} "
              f"{fmt(1e3 * median([r[True]['per_gen'] for r in runs])):>9s} "
              f"{fmt(median([t['seconds'] for t in tun])):>7s} "
              f"{median([t['n_tuned'] for t in tun]):>6.3g} "
              f"{sum(t['n_improved'] > 0 for t in tun):>8d} "
              f"{_won(tun):>10s} "
              f"{fmt(median([r['front']['seconds'] for r in runs])):>6s}")


def _won(tunings) -> str:
    """How often the chosen model was the run's best (f), a submodel (s), an elite (e)."""
    return "/".join(str(sum(t["won_by"] == k for t in tunings))
                    for k in ("final", "submodel", "elite"))


def magman_force(seed: int, kw: dict) -> dict:
    """Extrapolation of the coil force law, SNGP without / with tuning vs the true form."""
    case = CASES[0]
    rng = np.random.default_rng(5000 + seed)
    d = rng.uniform(-2.0, 2.0, (600, 1))
    far = np.concatenate([rng.uniform(2.0, 4.0, 500), rng.uniform(-4.0, -2.0, 500)])[:, None]
    clean, clean_far = case.truth(d, case.c), case.truth(far, case.c)
    y = clean + 0.02 * float(np.max(np.abs(clean))) * rng.standard_normal(600)
    out = {"true form": _true_form_rmse(case, d, y, far, clean_far),
           "zero": float(np.sqrt(np.mean(clean_far**2)))}
    given = tune_constants(["x/cube(square(x) + 2)"], d, y, ["x"])   # c from 2
    model = LinearModel(given.intercept, given.coefficients, given.features, ["x"])
    out["structure"] = float(np.sqrt(np.mean((model.predict(far) - clean_far) ** 2)))
    for tune in (False, True):
        est, _ = _fit(case, d, y, tune, seed, kw)
        with np.errstate(all="ignore"):
            pred = est.predict(far)
        out[tune] = float(np.sqrt(np.mean((pred - clean_far) ** 2)))
        out[f"eq{tune}"] = est.equation_
    small = small_tuned(est.model_, d, y)
    with np.errstate(all="ignore"):
        out["front"] = float(np.sqrt(np.mean((small.predict(far) - clean_far) ** 2)))
    out["eqfront"] = str(small)
    return out


def _print_magman(runs: list) -> None:
    print("\n3. Magnetic force f = a*d/(d**2 + c)**3, 600 noisy samples on |d| <= 2 cm: "
          "extrapolation RMSE on 2 <= |d| <= 4 cm (median over seeds)")
    ref = median([r["true form"] for r in runs])
    for label, key in (("SNGP without tuning", False), ("SNGP with tuning", True),
                       ("front+tune", "front"),
                       ("tune_constants, true structure", "structure"),
                       ("least squares, true form", "true form"), ("predict zero", "zero")):
        value = median([r[key] for r in runs])
        print(f"  {label:30s} {fmt(value):>10s}   ({fmt(value / ref)} x the true form)")
    for r in runs[:2]:
        print(f"  e.g. without: {r['eqFalse'][:110]}")
        print(f"       with:    {r['eqTrue'][:110]}")
        print(f"       f+t:     {r['eqfront'][:110]}")


def robot(seed: int, kw: dict) -> dict:
    """Clean mobile robot (24 transitions), the three next-state models, both settings."""
    from symid.systems import make

    robot = make("mobile-robot")
    X, Y = robot.sample_transitions(24, np.random.default_rng([seed, 0]))
    Xt, Yt = robot.sample_transitions(1000, np.random.default_rng([seed, 1]))
    out = {False: [], True: []}
    for model in range(Y.shape[1]):
        for tune in (False, True):
            est = SNGPRegressor(tune_constants=tune, random_state=seed, **kw)
            t0 = time.perf_counter()
            est.fit(X, Y[:, model])
            seconds = time.perf_counter() - t0
            err = float(np.sqrt(np.mean((est.predict(Xt) - Yt[:, model]) ** 2)))
            out[tune].append((err < 1e-8, seconds))
    return out


def _print_robot(runs: list) -> None:
    print("\n4. Clean mobile robot, 24 transitions, x/y/phi models (SNGP defaults)")
    for tune in (False, True):
        fits = [f for r in runs for f in r[tune]]
        print(f"  tune_constants={tune!s:5s}: {sum(ok for ok, _ in fits)}/{len(fits)} exact, "
              f"median {fmt(median([s for _, s in fits]))} s per model")


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args(argv)
    n_seeds = 1 if args.quick else args.seeds
    kw = {"population_size": 100, "n_epochs": 5} if args.quick else {}
    print(f"constant tuning benchmark; load average {load_average()}")
    SNGPRegressor(population_size=20, n_epochs=1, epoch_length=10).fit(
        np.linspace(0, 1, 20)[:, None], np.linspace(0, 1, 20) ** 2)   # compile first
    results = {}
    for case in CASES:
        for noisy in (False, True):
            results[(case.name, noisy)] = [run_case(case, s, noisy, kw)
                                           for s in range(n_seeds)]
    _print_reachability(results, n_seeds)
    _print_cost(results)
    _print_magman([magman_force(s, kw) for s in range(n_seeds)])
    _print_robot([robot(s, kw) for s in range(n_seeds)])


if __name__ == "__main__":
    main()
