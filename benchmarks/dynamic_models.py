"""Benchmark of dynamic-model learning on the papers' systems (accuracy, not speed).

Run from the repository root::

    python benchmarks/dynamic_models.py               # 10 seeds per problem
    python benchmarks/dynamic_models.py --quick       # 2 seeds, smoke test
    python benchmarks/dynamic_models.py --only pendulum,turtlebot --seeds 5

Sections (each prints a table; medians over seeds, each seed a fresh data set
and a fresh SNGP seed; a free run that blows up is counted as diverged and left
out of the median, which is then over the other runs):

- ``pendulum``: the lab pendulum from the 100-sample random-input protocol (5 s):
  test one-step RMSE of the angular-velocity model and 5-s RMSE_sim on fresh
  random-input logs, beside least squares on the true physical structure.
- ``turtlebot``: the TurtleBot protocol (actuator lag and noise); one random
  sequence trains, another validates, three test (as in the paper); per-variable
  validation and test RMSE_sim, beside the paper's Baseline (plain SNGP).
- ``hopper``: NARX model of body height; 5-s free-run RMSE of the height.
- ``drone``, ``magman``: per-variable RMSE_sim on their validation protocols.

Seeds run in parallel processes (``--jobs``, default 2); the times are wall
times of one fit inside its worker.
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from joblib import Parallel, delayed
from rich.console import Console
from rich.table import Table

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _protocols import (  # noqa: E402
    DRONE_NOISE,
    DRONE_TESTS,
    drone_data,
    hopper_data,
    magman_data,
    pendulum_data,
    turtlebot_data,
)

console = Console(width=None if sys.stdout.isatty() else 140)


@dataclass
class Row:
    """One (problem, variable, method) line: the per-seed values of each metric."""

    problem: str
    variable: str
    method: str
    metrics: dict[str, list[float]] = field(default_factory=dict)

    def add(self, **values) -> None:
        for k, v in values.items():
            self.metrics.setdefault(k, []).append(float(v))


def median(values) -> float:
    """Median; a diverged run (inf) counts as a large value, not as missing."""
    v = [x for x in values if not np.isnan(x)]
    return float(np.median(v)) if v else float("nan")


def fmt(value: float) -> str:
    return "-" if np.isnan(value) else ("diverged" if np.isinf(value) else f"{value:.3g}")


def cell(values, count: bool = False) -> str:
    """Median over the runs that did not diverge, and how many diverged."""
    finite = [v for v in values if np.isfinite(v)]
    text = fmt(median(finite)) if finite else ("diverged" if values else "-")
    bad = len(values) - len(finite)
    if bad and finite:
        text += f" [{bad}/{len(values)} diverged]"
    return text + (f" ({len(values)})" if count and values else "")


def sngp(functions, n_features=10, seed=0, **kw):
    import symid

    return symid.SNGPRegressor(functions=functions, n_features=n_features, random_state=seed,
                               n_jobs=1, **kw)


def table(title: str, rows: list[Row], columns: list[str], notes: str = "") -> None:
    t = Table(title=title)
    for c in ("variable", "method", *columns):
        t.add_column(c, justify="right" if c in columns else "left")
    for r in rows:
        t.add_row(r.variable, r.method, *[cell(r.metrics.get(c, []), c == columns[0])
                                          for c in columns])
    console.print(t)
    if notes:
        console.print(notes)


def rmse_sim(model, data, variable=None, **kw):
    """RMSE_sim, or inf for a simulation that diverges (counted as a failure)."""
    from symid.integrate import SimulationDiverged

    if variable is None:
        return {v: rmse_sim(model, data, v, **kw) for v in model.predictors_}
    try:
        return model.rmse_sim(data, variable, **kw)
    except SimulationDiverged:
        return float("inf")


def run_seeds(fn, seeds, jobs):
    return Parallel(n_jobs=jobs)(delayed(fn)(s) for s in seeds)


# ------------------------------------------------------------------------ turtlebot
TURTLEBOT_PAPER = {"x": ("9.38e-2", "9.43e-1 / 1.44e-1 / 2.74"),
                   "y": ("8.2e-2", "8.86e-1 / 2.83e-1 / 8.53e-2"),
                   "phi": ("2.47", "6.91 / 5.32 / 1.99")}


def turtlebot_seed(seed: int, n_features: int = 10) -> dict:
    from symid.dynamics import StateSpaceModel

    train, val, test = turtlebot_data(seed)
    est = sngp(("+", "-", "*", "cube", "sin", "cos", "sign"), n_features, seed)
    t0 = time.perf_counter()
    model = StateSpaceModel(est).fit(train)
    seconds = time.perf_counter() - t0
    out = {"seconds": seconds / 3, "train": model.rmse_step(train),
           "val_sim": rmse_sim(model, val)}
    out["test_sim"] = {v: float(np.median([rmse_sim(model, test.select([i]), v)
                                           for i in test.sequence_ids])) for v in model.states_}
    return out


def section_turtlebot(seeds, jobs) -> None:
    rows = []
    for nf in (10, 3):
        results = run_seeds(lambda s, nf=nf: turtlebot_seed(s, nf), seeds, jobs)
        for v in ("x", "y", "phi"):
            r = Row("turtlebot", v, f"SNGP, {nf} features")
            for res in results:
                r.add(**{"train RMSE": res["train"][v], "val RMSE_sim": res["val_sim"][v],
                         "test RMSE_sim": res["test_sim"][v], "fit s": res["seconds"]})
            rows.append(r)
    table("TurtleBot protocol (Ts = 0.2 s, actuator lag + noise), 1 train / 1 val / 3 test "
          "sequences of 150 samples", rows,
          ["train RMSE", "val RMSE_sim", "test RMSE_sim", "fit s"],
          "Paper (real TurtleBot, plain SNGP 'Baseline', Table 2), validation RMSE_sim | test "
          "1/2/3: " + "; ".join(f"{v}: {a} | {b}" for v, (a, b) in TURTLEBOT_PAPER.items())
          + "\nFunction set {+,-,*,cube,sin,cos,sign} and 10 features are the paper's; with "
          "noisy, lagged data 10 features overfit (3 shown for contrast).  'fit s' is per "
          "variable; test RMSE_sim is the median over the three test sequences.")


# ------------------------------------------------------------------------ pendulum
class PhysicalLS:
    """Least squares on the true structure of the Euler-discretised pendulum.

    ``alpha_next`` from ``[alpha, omega]``; ``omega_next`` from
    ``[omega, u, sin(alpha), sign(omega)]`` (both with an intercept).
    """

    def get_params(self, deep=True):
        return {}

    def set_params(self, **params):
        return self

    def _features(self, X):
        from symid.systems._pendulum import physical_features

        if self.target_ == "alpha":
            return X[["alpha", "omega"]].to_numpy()
        return physical_features(X[["alpha", "omega"]].to_numpy(), X[["u"]].to_numpy())

    def fit(self, X, y):
        from sklearn.linear_model import LinearRegression

        # the alpha model is the one whose target moves with omega * Ts
        self.target_ = "alpha" if np.corrcoef(y, X["alpha"])[0, 1] > 0.999 else "omega"
        self.lr_ = LinearRegression().fit(self._features(X), y)
        return self

    def predict(self, X):
        return self.lr_.predict(self._features(X))


PENDULUM_METHODS = {
    "SNGP {+,-,*,sin,cos} (default)": lambda seed: sngp(("+", "-", "*", "sin", "cos"), 10,
                                                        seed),
    "SNGP {+,-,*,sin,cos,sign}": lambda seed: sngp(("+", "-", "*", "sin", "cos", "sign"), 10,
                                                   seed),
    "LS on the Euler-discretised structure": lambda seed: PhysicalLS(),
}
GRAY_BOX = "gray box: true ODE, RK4, parameters by nonlinear LS"


def _gray_box_pendulum(train, test):
    """The true continuous-time structure, integrated by RK4, fitted by nonlinear LS.

    ``omega_dot = p0 u + p1 sin(alpha) + p2 omega + p3 sign(omega)``; the four
    parameters minimise the one-step error of both states (scipy least_squares).
    """
    from scipy.optimize import least_squares

    from symid.data import wrap_angle
    from symid.integrate import step

    def field(x, u, p):
        return np.stack([x[..., 1], p[0] * u[..., 0] + p[1] * np.sin(x[..., 0])
                         + p[2] * x[..., 1] + p[3] * np.sign(x[..., 1])], axis=-1)

    def advance(x, u, p):
        return step(lambda z, v: field(z, v, p), x, u, train.Ts, "rk4", 10)

    X, Y = train.transitions()
    Z, U, T = X[["alpha", "omega"]].to_numpy(), X[["u"]].to_numpy(), Y.to_numpy()

    def residual(p):
        r = advance(Z, U, p) - T
        return np.concatenate([r[:, 0] / 0.05, r[:, 1]])

    p = least_squares(residual, x0=[1.0, -10.0, -1.0, 0.0]).x
    nxt = lambda x, u: advance(x, u, p)  # noqa: E731
    return _errors_of_step(nxt, test, wrap_angle)


def _errors_of_step(nxt, data, wrap):
    """One-step RMSE, Eq. (4) RMSE_sim and full-state error of a step function."""
    out = {"step": {}, "sim": {}, "full": {}}
    seqs = data.arrays(["alpha", "omega", "u"])
    for j, v in enumerate(("alpha", "omega")):
        e_step, e_sim, e_full = [], [], []
        for Z in seqs:
            X, U = Z[:, :2], Z[:, 2:]
            pred = nxt(X[:-1], U[:-1])
            e_step.append(pred[:, j] - X[1:, j])
            fed, full = X[0].copy(), X[0].copy()
            for k in range(len(X) - 1):
                row = X[k].copy()
                row[j] = fed[j]
                fed = nxt(row, U[k])
                full = nxt(full, U[k])
                e_sim.append(fed[j] - X[k + 1, j])
                e_full.append(full[j] - X[k + 1, j])
        for key, e in (("step", np.concatenate(e_step)), ("sim", np.array(e_sim)),
                       ("full", np.array(e_full))):
            e = wrap(e) if v == "alpha" else e
            out[key][v] = float(np.sqrt(np.mean(e ** 2)))
    return out


def pendulum_seed(seed: int) -> dict:
    from symid.dynamics import StateSpaceModel

    train, test = pendulum_data(seed)
    out = {}
    for name, make_est in PENDULUM_METHODS.items():
        t0 = time.perf_counter()
        model = StateSpaceModel(make_est(seed)).fit(train)
        seconds = (time.perf_counter() - t0) / 2
        try:
            full = model.rmse_sim_full(test)
        except Exception:  # a diverging free run of every state
            full = {"alpha": float("inf"), "omega": float("inf")}
        out[name] = {"step": model.rmse_step(test), "sim": rmse_sim(model, test),
                     "full": full, "seconds": seconds,
                     "equation": model.equations()["omega"]}
    t0 = time.perf_counter()
    out[GRAY_BOX] = _gray_box_pendulum(train, test)
    out[GRAY_BOX]["seconds"] = time.perf_counter() - t0
    return out


def section_pendulum(seeds, jobs) -> None:
    results = run_seeds(pendulum_seed, seeds, jobs)
    rows = []
    for v in ("omega", "alpha"):
        for name in (*PENDULUM_METHODS, GRAY_BOX):
            r = Row("pendulum", v, name)
            for res in results:
                m = res[name]
                r.add(**{"test one-step RMSE": m["step"][v], "5-s RMSE_sim": m["sim"][v],
                         "5-s full-state sim RMSE": m["full"][v], "fit s": m["seconds"]})
            rows.append(r)
    table("Pendulum (lab set-up, Ts = 0.05 s): trained on 5 s of random input (100 samples), "
          "tested on five fresh 5-s random-input logs", rows,
          ["test one-step RMSE", "5-s RMSE_sim", "5-s full-state sim RMSE", "fit s"],
          "RMSE_sim (Eq. 4) feeds back only the modelled variable; the full-state run feeds "
          "back both.  omega in rad/s, alpha in rad (wrapped errors).")
    console.print("Example learned omega models (seed 0): " + "; ".join(
        f"{n}: {results[0][n]['equation']}" for n in PENDULUM_METHODS if "SNGP" in n))


# ------------------------------------------------------------------------ hopper
HOPPER_LAGS = ((2, 1), (3, 2))
HOPPER_HORIZONS = {"0.2 s": 10, "1 s": 50, "5 s": 250}


def hopper_seed(seed: int) -> dict:
    from sklearn.linear_model import LinearRegression

    from symid.dynamics import NARXModel

    train, test = hopper_data(seed)               # 10 s, 500 samples; two 10-s test logs
    out = {"std": float(test.frame["h"].std())}
    for ny, nu in HOPPER_LAGS:
        for name, reg in (("SNGP", sngp(("+", "-", "*", "sin", "cos", "sign"), 10, seed)),
                          ("linear ARX", LinearRegression())):
            t0 = time.perf_counter()
            model = NARXModel(ny=ny, nu=nu, regressor=reg).fit(train)
            res = {"seconds": time.perf_counter() - t0, "step": model.rmse_step(test)["h"]}
            for label, horizon in HOPPER_HORIZONS.items():
                res[label] = rmse_sim(model, test, "h", horizon=horizon)
            out[f"{name}, ny={ny}, nu={nu}"] = res
    return out


def section_hopper(seeds, jobs) -> None:
    results = run_seeds(hopper_seed, seeds, jobs)
    rows = []
    for key in [k for k in results[0] if k != "std"]:
        r = Row("hopper", "h", key)
        for res in results:
            m = res[key]
            r.add(**{"one-step RMSE": m["step"], "fit s": m["seconds"]},
                  **{f"free run {label}": m[label] for label in HOPPER_HORIZONS})
        rows.append(r)
    std = median([res["std"] for res in results])
    table("Hopper (Ts = 0.02 s): NARX model of the body height h from 10 s of random spring "
          "input; free runs restarted from the data every horizon, on two fresh 10-s logs",
          rows, ["one-step RMSE", *[f"free run {label}" for label in HOPPER_HORIZONS], "fit s"],
          f"std of h on the test logs: {std:.3g} m (the error of always predicting the mean).  "
          "A hopping robot's phase drifts in a long free run, so the 5-s figure approaches "
          "that level; the shorter horizons show how well one hop is predicted.")


# ------------------------------------------------------------------------ drone
DRONE_PAPER = {"vx": "1.27e-2 | 1.54e-1 / 3.75e-1 / 6.51e-1",
               "vy": "1.91e-2 | 2.87e-1 / 8.13e-1 / 1.55e-1"}


def _gray_box(train, tests):
    """Least squares on the Gray-box regressors of Eqs. (5)-(6): ``a v + b g f``."""
    from sklearn.linear_model import LinearRegression

    from symid.systems._drone import gray_box_features

    X, Y = train.transitions()
    feats = gray_box_features(X[["vx", "vy", "vz", "theta", "phi", "psi"]].to_numpy())
    coef = {v: LinearRegression(fit_intercept=False).fit(feats[v], Y[v]).coef_
            for v in ("vx", "vy")}
    out = {}
    for name, data in tests.items():
        errs = {v: [] for v in coef}
        for Z in data.arrays(["vx", "vy", "vz", "theta", "phi", "psi"]):
            for v, c in coef.items():
                j = ("vx", "vy").index(v)
                fed = Z[0, j]
                for k in range(len(Z) - 1):
                    row = Z[k].copy()
                    row[j] = fed
                    fed = float(gray_box_features(row[None])[v][0] @ c)
                    errs[v].append(fed - Z[k + 1, j])
        out[name] = {v: float(np.sqrt(np.mean(np.square(e)))) for v, e in errs.items()}
    return out


def drone_seed(seed: int) -> dict:
    from symid.dynamics import StateSpaceModel

    train, tests = drone_data(seed)
    est = sngp(("+", "-", "*", "square", "cube", "sin", "cos", "tan"), 5, seed)
    inputs = {v: [v, "theta", "phi", "psi"] for v in ("vx", "vy")}
    t0 = time.perf_counter()
    model = StateSpaceModel(est, states=["vx", "vy"], model_inputs=inputs).fit(train)
    seconds = (time.perf_counter() - t0) / 2
    return {"seconds": seconds, "train": model.rmse_step(train),
            "sim": {n: rmse_sim(model, d) for n, d in tests.items()},
            "gray": _gray_box(train, tests)}


def section_drone(seeds, jobs) -> None:
    results = run_seeds(drone_seed, seeds, jobs)
    rows = []
    cols = ["validation", *DRONE_TESTS]
    for v in ("vx", "vy"):
        r, g = Row("drone", v, "SNGP (symid)"), Row("drone", v, "Gray-box (LS, Eqs. 5-6)")
        for res in results:
            r.add(**{"train RMSE": res["train"][v], "fit s": res["seconds"]},
                  **{f"{c} RMSE_sim": res["sim"][c][v] for c in cols})
            g.add(**{f"{c} RMSE_sim": res["gray"][c][v] for c in cols})
        rows += [r, g]
    table("Drone (Bebop 2 model, Ts = 0.05 s): train on one figure-8 flight (160 samples), "
          "validate on another", rows, ["train RMSE", *[f"{c} RMSE_sim" for c in cols], "fit s"],
          "Paper (real drone, Baseline SNGP, Table 3) validation | square / pitch / roll: "
          + "; ".join(f"{v}: {t}" for v, t in DRONE_PAPER.items())
          + f"\nMeasurement noise std {DRONE_NOISE} (vx, vy, vz, theta, phi, psi); function set "
          "{+,-,*,square,cube,sin,cos,tan}, 5 features; vx from (vx, theta, phi, psi), vy from "
          "(vy, theta, phi, psi), as in the paper.")


# ------------------------------------------------------------------------ magman
MAGMAN_PAPER = "validation 2.08e-3, test 2.02e-3 / 1.95e-3 / 2.0e-3 (Baseline, Table 4)"


def magman_seed(seed: int) -> dict:
    from symid.dynamics import StateSpaceModel

    train, tests = magman_data(seed)
    est = sngp(("+", "-", "*", "cube", "sin", "cos"), 5, seed)
    t0 = time.perf_counter()
    model = StateSpaceModel(est, states=["y"], model_inputs={"y": ["y", "v"]}).fit(train)
    seconds = time.perf_counter() - t0
    return {"seconds": seconds, "n_train": train.n_samples // 2,
            "train": model.rmse_step(train)["y"],
            "sim": {n: rmse_sim(model, d, "y") for n, d in tests.items()}}


def section_magman(seeds, jobs) -> None:
    results = run_seeds(magman_seed, seeds, jobs)
    cols = ["validation", "coil 1", "coil 2", "coil 4"]
    r = Row("magman", "y", "SNGP (symid)")
    for res in results:
        r.add(**{"train samples": res["n_train"], "train RMSE": res["train"],
                 "fit s": res["seconds"]}, **{f"{c} RMSE_sim": res["sim"][c] for c in cols})
    table("Magman (Ts = 0.02 s): y_next = f(y, v) from the sparse coil-3 training set "
          "(v >= 0.1 m/s, half kept)", [r],
          ["train samples", "train RMSE", *[f"{c} RMSE_sim" for c in cols], "fit s"],
          f"Paper (real magman): {MAGMAN_PAPER}.  Function set {{+,-,*,cube,sin,cos}}, "
          "5 features; noise-free simulated data.")


SECTIONS = {"pendulum": section_pendulum, "turtlebot": section_turtlebot,
            "hopper": section_hopper, "drone": section_drone, "magman": section_magman}


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--seeds", type=int, default=10)
    p.add_argument("--quick", action="store_true", help="2 seeds")
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--only", default=None, help=f"comma-separated of {sorted(SECTIONS)}")
    return p.parse_args(argv)


def main(argv=None) -> int:
    args = parse_args(argv)
    n = 2 if args.quick else args.seeds
    chosen = args.only.split(",") if args.only else list(SECTIONS)
    unknown = [c for c in chosen if c not in SECTIONS]
    if unknown:
        console.print(f"unknown section(s) {unknown}; known: {sorted(SECTIONS)}")
        return 2
    t0 = time.perf_counter()
    for name in chosen:
        t = time.perf_counter()
        SECTIONS[name](list(range(n)), args.jobs)
        console.print(f"[dim]{name}: {time.perf_counter() - t:.1f} s[/dim]\n")
    console.print(f"total {time.perf_counter() - t0:.1f} s, {n} seed(s), {args.jobs} job(s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
