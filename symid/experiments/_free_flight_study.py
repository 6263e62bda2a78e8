"""The free-flying-objects study of Kim & Billard 2012, on symid's simulated objects.

Building blocks of ``symid reproduce free-flight``.  One run is one (object, method,
fold): 20 throws of 1.5 s at 120 Hz are recorded from noisy markers and put through the
paper's pipeline (:func:`symid.systems.second_order_data`); the throws are split into
10 folds (2 throws each, a fixed permutation); the method learns ``xi_ddot = f(zeta)``
on the other 18 throws and is measured on the fold's two:

* Tables 7-8: RMSE of the translational (m/s^2) and rotational (deg/s^2) accelerations
  against the pipeline's targets (and, ours, against the simulator's true values);
* Fig. 5: the error of the position (cm) and orientation (deg) predicted by integrating
  the model from the pipeline's state 0.1 .. 1.0 s before the end of the throw;
* Table 9: how far ahead (s, in 0.01-s steps) the prediction stays within 1 cm and 1 deg;
* Tables 10-11: the EKF's RMS tracking error over the last 50 frames, measurements (the
  pose fitted to the markers) taken at 120, 60 and 30 Hz;
* Table 12: the time to predict a 1-s trajectory at 120 Hz; and the EKF's step time.

Errors are taken against the simulator's true grasp-point states (the paper, having no
ground truth, used its 25-Hz filtered measurements).  Methods: SVR with RBF and
polynomial kernels, GMR, ESN, LWPR, and the paper's "GP" column filled by symid's SR
(one SNGP model per output, the Table-6 population size and tree depth, and ballistic
prior features: quadratic drag ``|v| v_i`` on each translational acceleration, the
intercept carrying gravity); ``sr-mggp`` (ours, not in the experiment's methods) is the
same with symid's multi-gene GP in place of SNGP.  Parameters are the paper's Table-6
optima (the ball,
which the paper does not list, takes the full bottle's); the grid search of Table 6
is :func:`grid_search`.  Inputs of the non-SR methods are standardised and their
outputs normalised to ``[-0.5, 0.5]`` (Sec. 4.1.2); the Jacobian is mapped back.
"""

from __future__ import annotations

import time
import warnings
from pathlib import Path

import numpy as np
import pandas as pd

OBJECTS = ("ball", "bottle", "half-bottle", "hammer", "racket")
HORIZONS = tuple(round(0.1 * k, 1) for k in range(1, 11))
RATES = (120, 60, 30)
PRECISION = (1.0, 1.0)
"""Desired precision of Table 9: 1 cm in position, 1 deg in orientation."""
N_FOLDS = 10
ESN_HISTORY = 6
"""Frames (0.05 s at 120 Hz) the ESN's reservoir is warmed up on before it predicts."""

TABLE6 = {
    "svr-rbf": {"bottle": {"gamma": 0.16, "C": 3.0}, "half-bottle": {"gamma": 0.12, "C": 3.0},
                "hammer": {"gamma": 0.20, "C": 3.0}, "racket": {"gamma": 0.24, "C": 3.0}},
    "svr-poly": {o: {"degree": 6, "C": 3.0} for o in OBJECTS[1:]},
    "gmr": {"bottle": {"n_components": 10}, "half-bottle": {"n_components": 11},
            "hammer": {"n_components": 12}, "racket": {"n_components": 12}},
    "esn": {"bottle": {"n_reservoir": 80, "spectral_radius": 0.26},
            "half-bottle": {"n_reservoir": 80, "spectral_radius": 0.41},
            "hammer": {"n_reservoir": 80, "spectral_radius": 0.49},
            "racket": {"n_reservoir": 80, "spectral_radius": 0.57}},
    "sr": {"bottle": {"population_size": 150, "max_depth": 5},
           "half-bottle": {"population_size": 94, "max_depth": 4},
           "hammer": {"population_size": 94, "max_depth": 5},
           "racket": {"population_size": 122, "max_depth": 4}},
    "sr-mggp": {"bottle": {"population_size": 150, "max_depth": 5},
                "half-bottle": {"population_size": 94, "max_depth": 4},
                "hammer": {"population_size": 94, "max_depth": 5},
                "racket": {"population_size": 122, "max_depth": 4}},
    "lwpr": {"bottle": {"init_D": 1.4}, "half-bottle": {"init_D": 1.1},
             "hammer": {"init_D": 1.1}, "racket": {"init_D": 1.4}},
}
"""The optimum parameters of the paper's Table 6 (its "GP" column's population size and
maximum tree depth are SR's here; ``sr-mggp`` takes the same, as individuals and gene
depth, ours)."""

GRID = {
    "svr-rbf": {"gamma": [0.01, 0.16, 0.6], "C": [0.1, 1.0, 3.0]},
    "svr-poly": {"degree": [2, 4, 6], "C": [0.1, 1.0, 3.0]},
    "gmr": {"n_components": [1, 4, 8, 12]},
    "esn": {"n_reservoir": [20, 50, 80], "spectral_radius": [0.1, 0.45, 0.8]},
    "sr": {"population_size": [10, 80, 150], "max_depth": [2, 5]},
    "lwpr": {"init_D": [0.1, 1.0, 3.0]},
}
"""Grid of :func:`grid_search` inside the ranges of Table 6 (3-4 values per parameter)."""

EXTRA_GRID = {"sr-mggp": {"population_size": [10, 80, 150], "max_depth": [2, 5]}}
"""Grids of methods that are not in the ``free-flight-grid`` experiment (which runs every
method of :data:`GRID`); :func:`grid_points` knows them too."""

LABELS = {"svr-rbf": "SVR-RBF", "svr-poly": "SVR-Poly", "gmr": "GMR", "esn": "ESN",
          "sr": "SR (GP)", "lwpr": "LWPR", "sr-mggp": "SR (MGGP)"}
SR_METHODS = ("sr", "sr-mggp")
"""The symbolic methods: fitted on named columns, their equations recorded."""
ESN_FIXED = {"input_scaling": 0.02, "ridge": 1e-3, "leak_rate": 1.0}
"""ESN settings the paper does not give (ours, chosen on one hammer fold): inputs scaled
small keep the units near their linear range, which generalises across throws; larger
scalings and reservoirs fit the training throws' reservoir states and generalise worse
than a linear model."""
SR_BUDGET = {"n_features": 10, "n_epochs": 20, "epoch_length": 1000}
"""SNGP run per output (ours): 20,000 generations, 10 features."""
MGGP_BUDGET = {"max_genes": 10, "n_generations": 150}
"""MGGP run per output of ``sr-mggp`` (ours): 10 genes like SR's 10 features, 150
generations of the Table-6 population: about 2 s an output on 18 throws of the bottle
and the hammer, as :data:`SR_BUDGET` takes (1.7-2.6 s), the test RMSE of the same order."""


# ------------------------------------------------------------------ data
def object_data(obj: str, seed: int = 0, n_throws: int = 20, noise_std: float = 1e-4):
    """Recorded throws of ``obj``, the pipeline's inputs/targets and the true states.

    Returns
    -------
    dict
        ``X``, ``Y`` (DataFrames of :func:`second_order_data`, index ``(sequence, k)``),
        ``truth`` ``(n_throws, n_frames, 13)`` true grasp-point states in the
        ``RIGID_BODY_STATE`` layout, ``true_Y`` ``(n_throws, n_frames, 6)`` true
        accelerations, ``measured`` ``(n_throws, n_frames, 7)`` poses fitted to the
        markers, ``Ts``.
    """
    from symid.systems import FreeFlyingObject, second_order_data

    system = FreeFlyingObject(obj)
    states, recorded = system.record_throws(seed, n_throws=n_throws, noise_std=noise_std)
    X, Y = second_order_data(recorded, Ts=system.Ts)
    p, v, a = system.grasp_kinematics(states)
    q = states[..., 6:10] / np.linalg.norm(states[..., 6:10], axis=-1, keepdims=True)
    w = states[..., 10:13]
    dw = system.dynamics(states.reshape(-1, 13))[:, 10:13].reshape(w.shape)
    return {"X": X, "Y": Y, "truth": np.concatenate([p, q, v, w], axis=-1),
            "true_Y": np.concatenate([a, dw], axis=-1), "measured": recorded[..., :7],
            "Ts": system.Ts}


def folds(n_throws: int = 20, n_folds: int = N_FOLDS, seed: int = 0) -> list[np.ndarray]:
    """Throw ids of each test fold (a fixed random permutation split evenly)."""
    return np.array_split(np.random.default_rng(seed).permutation(n_throws), n_folds)


# ------------------------------------------------------------------ methods
class Standardized:
    """A regressor on standardised inputs and ``[-0.5, 0.5]`` outputs, in physical units.

    ``predict`` and ``jacobian`` undo both maps (the Jacobian by the chain rule), so the
    estimation layer sees physical accelerations and their exact derivatives.
    """

    def __init__(self, regressor):
        self.regressor = regressor

    def fit(self, X, Y, **fit_params):
        from symid.data import Normalizer

        X, Y = np.asarray(X, float), np.asarray(Y, float)
        self.mean_, std = X.mean(axis=0), X.std(axis=0)
        self.std_ = np.where(std > 0, std, 1.0)
        self.normalizer_ = Normalizer().fit(Y)
        scale, centre, middle = self.normalizer_._scale()
        self.y_scale_ = scale
        self.regressor.fit((X - self.mean_) / self.std_, self.normalizer_.transform(Y),
                           **fit_params)
        return self

    def _x(self, X):
        return (np.asarray(X, float) - self.mean_) / self.std_

    def predict(self, X, **kwargs):
        Z = np.asarray(self.regressor.predict(self._x(X), **kwargs), float)
        return self.normalizer_.inverse_transform(Z.reshape(len(Z), -1))

    def jacobian(self, X, **kwargs):
        J = np.asarray(self.regressor.jacobian(self._x(X), **kwargs), float)
        return J / self.y_scale_[None, :, None] / self.std_[None, None, :]


def method_params(method: str, obj: str, overrides: dict | None = None) -> dict:
    """Table-6 parameters of ``method`` for ``obj`` (the ball takes the bottle's)."""
    if method not in TABLE6:
        raise ValueError(f"unknown free-flight method {method!r}; known: {sorted(TABLE6)}")
    table = TABLE6[method]
    return {**table.get(obj, table["bottle"]), **(overrides or {})}


def make_method(method: str, obj: str, seed: int, overrides: dict | None = None):
    """The learner of ``method`` for ``obj`` (physical units in and out)."""
    params = method_params(method, obj, overrides)
    if method in SR_METHODS:
        from symid.prior import PriorFeature
        from symid.sr import MGGPRegressor, MultiOutputSR, SNGPRegressor

        speed = "sqrt(gvx*gvx + gvy*gvy + gvz*gvz)"
        prior = {f"ga{a}": [PriorFeature(f"{speed} * gv{a}")] for a in "xyz"}
        if method == "sr":
            base = SNGPRegressor(**{**SR_BUDGET, **params}, random_state=seed)
        else:   # the same function set as "sr": both engines' default
            base = MGGPRegressor(**{**MGGP_BUDGET, **params}, random_state=seed)
        return MultiOutputSR(base, prior_features=prior)
    from symid import baselines

    if method in ("svr-rbf", "svr-poly"):
        kernel = "rbf" if method == "svr-rbf" else "poly"
        # ours: libsvm needs minutes per output on the degree-6 kernel and the capped fit
        # is no worse on held-out throws (0.42 vs 0.48 normalised RMSE, racket, fold 0)
        cap = {"max_iter": 20_000} if kernel == "poly" else {}
        return Standardized(baselines.SVRModel(kernel=kernel, epsilon=0.01,
                                               **{**cap, **params}))
    if method == "gmr":
        return Standardized(baselines.GMRModel(random_state=seed, **params))
    if method == "esn":
        return Standardized(baselines.ESNModel(**{**ESN_FIXED, **params},
                                               random_state=seed, washout=ESN_HISTORY))
    if method == "lwpr":
        return Standardized(baselines.LWPRModel(random_state=seed, **params))
    raise AssertionError(method)  # every TABLE6 method is built above


# ------------------------------------------------------------------ measures
def _lengths(index) -> np.ndarray:
    return index.get_level_values("sequence").value_counts(sort=False).to_numpy()


def _orientation_error_deg(q, q_ref):
    dot = np.clip(np.abs(np.sum(q * q_ref, axis=-1)), 0.0, 1.0)
    return np.degrees(2.0 * np.arccos(dot))


def _rms(a, axis=None):
    return float(np.sqrt(np.nanmean(np.square(a), axis=axis)))


def acceleration_errors(learner, method, data, test) -> dict:
    """Tables 7-8: RMSE of predicted accelerations on the test throws."""
    X, Y = data["X"], data["Y"]
    rows = X.index.get_level_values("sequence").isin(test)
    Xt, Yt = X[rows], Y[rows]
    kwargs = {"sequence_lengths": _lengths(Xt.index)} if method == "esn" else {}
    P = np.asarray(learner.predict(Xt if method in SR_METHODS else Xt.to_numpy(), **kwargs))
    err = P - Yt.to_numpy()
    seq = Xt.index.get_level_values("sequence").to_numpy()
    k = Xt.index.get_level_values("k").to_numpy()
    true_err = P - data["true_Y"][seq, k]
    keep = np.ones(len(P), bool)
    if method == "esn":      # the ESN's first frames of every throw are its history
        keep = k >= ESN_HISTORY
    from symid.data import Normalizer

    scale = Normalizer().fit(Y[~X.index.get_level_values("sequence").isin(test)])._scale()[0]
    return {"acc_nrmse": _rms(err[keep] * scale),            # Fig. 4: outputs in [-0.5, 0.5]
            "acc_true_nrmse": _rms(true_err[keep] * scale),
            "acc_rmse_trans": _rms(err[keep, :3]),
            "acc_rmse_rot_deg": float(np.degrees(_rms(err[keep, 3:]))),
            "acc_true_rmse_trans": _rms(true_err[keep, :3]),
            "acc_true_rmse_rot_deg": float(np.degrees(_rms(true_err[keep, 3:])))}


def _throw_states(data, throw):
    X = data["X"]
    rows = X.index.get_level_values("sequence") == throw
    return X[rows].to_numpy(), X[rows].index.get_level_values("k").to_numpy()


def _predict_many(dynamics, learner, method, starts, history, n_steps, dt):
    """Final states after ``n_steps[i]`` steps from ``starts[i]`` (one shared integration)."""
    from symid.estimation import predict_trajectory

    longest = int(np.max(n_steps))
    if method == "esn":
        paths = _esn_paths(dynamics, learner, starts, history, longest, dt)
    else:
        paths = predict_trajectory(dynamics, starts, longest, dt)
    return paths[np.arange(len(starts)), n_steps]


def _esn_paths(dynamics, learner, starts, history, n_steps, dt):
    """The ESN integrated recursively: its reservoir steps once per frame on the predicted
    state (after ``ESN_HISTORY`` measured frames); semi-implicit Euler (ours)."""
    from symid.estimation._dynamics import _quat_times_pure

    esn = learner.regressor
    state = np.stack([esn.initial_state(learner._x(h)) for h in history])
    z = np.array(starts, float)
    out = np.empty((len(z), n_steps + 1, z.shape[1]))
    out[:, 0] = z
    for t in range(n_steps):
        state, y = esn.step(state, learner._x(z))
        acc = learner.normalizer_.inverse_transform(np.asarray(y).reshape(len(z), -1))
        z = z.copy()
        z[:, 7:10] += dt * acc[:, :3]
        z[:, 10:13] += dt * acc[:, 3:]
        z[:, :3] += dt * z[:, 7:10]
        z[:, 3:7] += dt * 0.5 * _quat_times_pure(z[:, 3:7], z[:, 10:13])
        z = dynamics.normalize(z)
        out[:, t + 1] = z
    return out


def prediction_errors(dynamics, learner, method, data, test) -> dict:
    """Fig. 5 and Table 9: errors of predictions made 0.01 .. 1.0 s before the throw's end."""
    dt = data["Ts"]
    pos, ori = {h: [] for h in HORIZONS}, {h: [] for h in HORIZONS}
    early_pos, early_ori = [], []
    for throw in test:
        Z, k = _throw_states(data, throw)
        end = len(Z) - 1
        steps = np.arange(1, min(int(round(1.0 / dt)), end - ESN_HISTORY) + 1)
        starts = Z[end - steps]
        history = [Z[end - s - ESN_HISTORY:end - s] for s in steps]
        final = _predict_many(dynamics, learner, method, starts, history, steps, dt)
        true_end = data["truth"][throw, k[end]]
        e_pos = 100.0 * np.linalg.norm(final[:, :3] - true_end[:3], axis=1)
        e_ori = _orientation_error_deg(final[:, 3:7], true_end[3:7])
        for h in HORIZONS:
            i = int(round(h / dt)) - 1
            if i < len(steps):
                pos[h].append(e_pos[i])
                ori[h].append(e_ori[i])
        early_pos.append(_reach(e_pos, PRECISION[0], dt))
        early_ori.append(_reach(e_ori, PRECISION[1], dt))
    out = {f"pred_pos_cm@{h}": float(np.mean(v)) for h, v in pos.items() if v}
    out.update({f"pred_ori_deg@{h}": float(np.mean(v)) for h, v in ori.items() if v})
    out["early_pos_s"], out["early_ori_s"] = float(np.mean(early_pos)), float(np.mean(early_ori))
    return out


def _reach(errors, limit, dt) -> float:
    """How far ahead (s, 0.01-s resolution) every shorter prediction is within ``limit``."""
    grid = np.arange(1, int(round(1.0 / 0.01)) + 1)
    idx = np.minimum(np.round(grid * 0.01 / dt).astype(int), len(errors)) - 1
    ok = errors[idx] <= limit
    return float(0.01 * (np.argmin(ok) if not ok.all() else len(ok)))


def tracking_errors(dynamics, data, test, pos_std: float) -> dict:
    """Tables 10-11: EKF RMS errors over the last 50 frames at 120, 60 and 30 Hz."""
    from symid.estimation import ExtendedKalmanFilter, FilterDiverged

    out, steps, diverged = {}, {}, 0
    for rate in RATES:
        stride = int(round(120 / rate))
        dt = data["Ts"] * stride
        ekf = ExtendedKalmanFilter(dynamics, process_noise=[0.0] * 7 + [1.0] * 3 + [10.0] * 3,
                                   measurement_noise=[pos_std ** 2] * 3 + [(2 * pos_std) ** 2] * 4,
                                   n_substeps=max(1, stride // 2))
        e_pos, e_ori, e_meas = [], [], []
        for throw in test:
            Zm = data["measured"][throw, ::stride]
            truth = data["truth"][throw, ::stride]
            try:
                res = ekf.filter(Zm, dt)
            except FilterDiverged:
                diverged += 1
                continue
            last = slice(-50, None)
            e_pos.append(100.0 * np.linalg.norm(res.states[last, :3] - truth[last, :3], axis=1))
            e_ori.append(_orientation_error_deg(res.states[last, 3:7], truth[last, 3:7]))
            e_meas.append(100.0 * np.linalg.norm(Zm[last, :3] - truth[last, :3], axis=1))
            steps[rate] = res.step_seconds
        if e_pos:   # a diverged throw has no error (counted in ekf_diverged)
            out[f"ekf_pos_cm@{rate}"] = _rms(np.concatenate(e_pos))
            out[f"ekf_ori_deg@{rate}"] = _rms(np.concatenate(e_ori))
            out[f"meas_pos_cm@{rate}"] = _rms(np.concatenate(e_meas))
    out["ekf_diverged"] = float(diverged)
    if steps:
        out["ekf_step_ms"] = 1e3 * float(np.median(list(steps.values())))
    return out


def trajectory_time_ms(dynamics, learner, method, data, test, repeats: int = 20) -> float:
    """Table 12: median time (ms) to predict a 1-s trajectory at 120 Hz from one state
    (``repeats`` runs, fewer when they take more than a second together, at least 3)."""
    from symid.estimation import predict_trajectory

    Z, _ = _throw_states(data, test[0])
    z0, n = Z[ESN_HISTORY], int(round(1.0 / data["Ts"]))
    history = [Z[:ESN_HISTORY]]
    run = ((lambda: _esn_paths(dynamics, learner, z0[None], history, n, data["Ts"]))
           if method == "esn" else (lambda: predict_trajectory(dynamics, z0, n, data["Ts"])))
    run()                                   # compile / warm caches
    times = []
    while len(times) < repeats and (len(times) < 3 or sum(times) < 1.0):
        t = time.perf_counter()
        run()
        times.append(time.perf_counter() - t)
    return 1e3 * float(np.median(times))


# ------------------------------------------------------------------ one run
def fit_method(learner, method: str, X: pd.DataFrame, Y: pd.DataFrame):
    """Fit a :func:`make_method` learner on training throws: SR on the named columns (its
    prior features use them), the ESN with one sequence per throw, the others on arrays."""
    if method == "esn":
        return learner.fit(X.to_numpy(), Y.to_numpy(), sequence_lengths=_lengths(X.index))
    if method in SR_METHODS:
        return learner.fit(X, Y)
    return learner.fit(X.to_numpy(), Y.to_numpy())


def free_flight_run(obj: str, method: str, fold: int, *, noise_std: float = 1e-4,
                    n_throws: int = 20, data_seed: int = 0, overrides: dict | None = None,
                    measures=("acc", "pred", "ekf", "time")) -> dict:
    """One (object, method, fold) of the study: fit on the other folds, measure on this one."""
    with warnings.catch_warnings(), np.errstate(over="ignore", invalid="ignore"):
        # SR is fitted on named columns, evaluated on arrays; diverging predictions are NaN
        warnings.filterwarnings("ignore", message="X does not have valid feature names")
        return _run(obj, method, fold, noise_std, n_throws, data_seed, overrides, measures)


def _run(obj, method, fold, noise_std, n_throws, data_seed, overrides, measures):
    from symid.estimation import RigidBodyDynamics

    data = object_data(obj, data_seed, n_throws, noise_std)
    test = folds(n_throws, min(N_FOLDS, n_throws // 2), data_seed)[fold]
    X, Y = data["X"], data["Y"]
    train = ~X.index.get_level_values("sequence").isin(test)
    learner = make_method(method, obj, fold, overrides)
    start = time.perf_counter()
    fit_method(learner, method, X[train], Y[train])
    metrics = {"fit_s": time.perf_counter() - start}
    dynamics = RigidBodyDynamics(learner)
    if "acc" in measures:
        metrics.update(acceleration_errors(learner, method, data, test))
    if "pred" in measures:
        metrics.update(prediction_errors(dynamics, learner, method, data, test))
    if "ekf" in measures and method != "esn":   # the paper leaves the ESN out (Sec. 4.3)
        metrics.update(tracking_errors(dynamics, data, test, max(noise_std, 1e-5)))
    if "time" in measures:
        metrics["traj_ms"] = trajectory_time_ms(dynamics, learner, method, data, test)
    if method in SR_METHODS:
        metrics["equations"] = " | ".join(learner.equations_)
        metrics["complexity"] = float(sum(m.complexity for m in learner.models_))
    return metrics


def free_flight_metrics(run) -> tuple[dict, None]:
    """``symid reproduce free-flight``: one run of the experiment runner (seed = fold)."""
    opts = {**run.problem.options, **{k: v for k, v in run.method.params.items()
                                      if k in ("noise_std", "n_throws", "measures")}}
    overrides = {k: v for k, v in run.method.params.items()
                 if k not in ("method", "noise_std", "n_throws", "measures")}
    n_throws = int(opts.get("n_throws", 20))
    fold = int(run.seed) % min(N_FOLDS, n_throws // 2)
    metrics = free_flight_run(run.problem.model["object"], run.method.params["method"], fold,
                              noise_std=float(opts.get("noise_std", 1e-4)), n_throws=n_throws,
                              overrides=overrides or None,
                              measures=tuple(opts.get("measures", ("acc", "pred", "ekf",
                                                                   "time"))))
    return metrics, None


# ------------------------------------------------------------------ report
def _cell(values, digits=3, stat: str = "mean", diverged: bool = False) -> str:
    """``mean ± std`` (the paper's form) or ``median [q1, q3]`` over the finite values.

    With ``diverged`` (predictions: every run measures them), a value that is not finite
    is an integration that blew up and is counted, ``(k/n finite)``; otherwise NaN means
    not measured (the ESN in the EKF) and is left out.
    """
    v = np.asarray(values, float)
    if not diverged:
        v = v[~np.isnan(v)]
    n = v.size
    v = v[np.isfinite(v)]
    if v.size == 0:
        return "–" if n == 0 else f"diverged ({n}/{n})"
    if stat == "median":
        q1, med, q3 = np.percentile(v, [25, 50, 75])
        text = f"{med:.{digits}g} [{q1:.{digits}g}, {q3:.{digits}g}]"
    else:
        text = f"{np.mean(v):.{digits}f} ± {np.std(v):.{digits}f}"
    return text if v.size == n else f"{text} ({v.size}/{n} finite)"


def _table(frame, column, objects, methods, digits=3, stat="mean") -> str:
    header = "| method | " + " | ".join(objects) + " |\n|---|" + "---|" * len(objects) + "\n"
    rows = []
    for m in methods:
        cells = []
        for o in objects:
            sel = frame[(frame["problem"] == o) & (frame["method"] == m)]
            cells.append(_cell(sel[column], digits, stat, diverged=column.startswith("pred_"))
                         if column in sel else "–")
        rows.append(f"| {m} | " + " | ".join(cells) + " |")
    return header + "\n".join(rows) + "\n"


def _measured_row(frame, column, objects) -> str:
    """The measurement's own error (the same for every method): one row."""
    cells = [_cell(frame.loc[frame["problem"] == o, column], 4) if column in frame else "–"
             for o in objects]
    return "| measurement | " + " | ".join(cells) + " |\n"


def free_flight_markdown(frame: pd.DataFrame) -> str:
    """Tables 7-12 (mean ± std over folds) from the runner's frame."""
    frame = frame[frame["status"] == "done"]
    objects = [o for o in OBJECTS if o in set(frame["problem"])]
    methods = [m for m in dict.fromkeys(frame["method"])]
    parts = ["# Free-flying objects (Kim & Billard 2012) on symid's simulated objects\n",
             f"Mean ± std over folds ({frame.groupby(['problem', 'method']).size().max()} "
             "at most per cell); errors against the simulator's true states.\n",
             "## Fig. 4 / Table 6 metric: RMSE of all outputs normalised to [-0.5, 0.5]\n",
             "\nAgainst the pipeline's targets:\n",
             _table(frame, "acc_nrmse", objects, methods, 4),
             "\nAgainst the true accelerations:\n",
             _table(frame, "acc_true_nrmse", objects, methods, 4),
             "\n## Table 7: translational acceleration RMSE (m/s^2), pipeline targets\n",
             _table(frame, "acc_rmse_trans", objects, methods),
             "\nAgainst the true accelerations:\n",
             _table(frame, "acc_true_rmse_trans", objects, methods),
             "\n## Table 8: rotational acceleration RMSE (deg/s^2), pipeline targets\n",
             _table(frame, "acc_rmse_rot_deg", objects[1:] if "ball" in objects else objects,
                    methods, 1),
             "\n## Fig. 5: prediction error at the end of the throw (1.0 s / 0.5 s ahead)\n"]
    parts.append("\nMedian [quartiles] over folds (integrations that blow up are counted as "
                 "not finite).\n")
    for h in (1.0, 0.5):
        parts += [f"\nPosition (cm), {h} s ahead:\n",
                  _table(frame, f"pred_pos_cm@{h}", objects, methods, 3, "median"),
                  f"\nOrientation (deg), {h} s ahead:\n",
                  _table(frame, f"pred_ori_deg@{h}", objects, methods, 3, "median")]
    parts += ["\n## Table 9: how far ahead (s) the prediction is within 1 cm / 1 deg\n",
              "\nPosition:\n", _table(frame, "early_pos_s", objects, methods, 2),
              "\nOrientation:\n", _table(frame, "early_ori_s", objects, methods, 2)]
    for rate in RATES:
        parts += [f"\n## Tables 10-11: EKF tracking error, last 50 frames, {rate} Hz\n",
                  "\nPosition (cm):\n", _table(frame, f"ekf_pos_cm@{rate}", objects, methods),
                  "\nOrientation (deg):\n",
                  _table(frame, f"ekf_ori_deg@{rate}", objects, methods),
                  "\nThe measured positions themselves (cm):\n",
                  "| | " + " | ".join(objects) + " |\n|---|" + "---|" * len(objects) + "\n",
                  _measured_row(frame, f"meas_pos_cm@{rate}", objects)]
    parts += ["\n## Table 12: time to predict a 1-s trajectory at 120 Hz (ms)\n",
              _table(frame, "traj_ms", objects, methods, 3),
              "\nEKF step (ms):\n", _table(frame, "ekf_step_ms", objects, methods, 3)]
    return "".join(parts)


def plot_prediction_errors(frame: pd.DataFrame, out_dir) -> list:
    """Fig. 5: median prediction error against the look-ahead, per object and method."""
    from symid.experiments._plots import _figure, _save

    frame = frame[frame["status"] == "done"]
    paths = []
    for obj in [o for o in OBJECTS if o in set(frame["problem"])]:
        fig = _figure(10.0, 3.6)
        axes = fig.subplots(1, 2)
        for m, sel in frame[frame["problem"] == obj].groupby("method", sort=False):
            for ax, kind in zip(axes, ("pos", "ori"), strict=True):
                cols = [f"pred_{kind}_{'cm' if kind == 'pos' else 'deg'}@{h}" for h in HORIZONS]
                have = [c for c in cols if c in sel]
                if have:
                    ax.plot(HORIZONS[:len(have)], sel[have].median().to_numpy(), marker="o",
                            label=m)
        # blown-up integrations are off the scale (the tables count them)
        axes[0].set(xlabel="look-ahead (s)", ylabel="position error (cm)", yscale="log",
                    title=f"{obj}: position", ylim=(None, 1e3))
        axes[1].set(xlabel="look-ahead (s)", ylabel="orientation error (deg)", yscale="log",
                    title=f"{obj}: orientation", ylim=(None, 180.0))
        axes[0].legend(fontsize=8)
        paths.append(_save(fig, Path(out_dir) / f"prediction-{obj}.png"))
    return paths


def free_flight_report(store, experiment, out_dir, frame=None) -> list:
    """Write ``free-flight.md`` (Tables 7-12) and the Fig.-5 plots."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    frame = store.frame(experiment.name) if frame is None else frame
    if frame.empty or "acc_rmse_trans" not in frame:
        return []
    path = out_dir / "free-flight.md"
    path.write_text(free_flight_markdown(frame))
    return [path, *plot_prediction_errors(frame, out_dir)]


# ------------------------------------------------------------------ Table 6: grid search
def grid_points(method: str) -> list[dict]:
    """Every parameter combination of :data:`GRID` (or :data:`EXTRA_GRID`) for ``method``."""
    import itertools

    grids = {**GRID, **EXTRA_GRID}
    if method not in grids:
        raise ValueError(f"no grid for free-flight method {method!r}; known: {sorted(grids)}")
    grid = grids[method]
    keys = sorted(grid)
    return [dict(zip(keys, values, strict=True))
            for values in itertools.product(*(grid[k] for k in keys))]


def point_name(method: str, params: dict) -> str:
    """``SVR-RBF/C=3,gamma=0.16``: the method label and its grid point."""
    return f"{LABELS[method]}/" + ",".join(f"{k}={v:g}" for k, v in sorted(params.items()))


def grid_markdown(frame: pd.DataFrame) -> str:
    """Table 6 from a grid-search frame: mean cross-validated normalised RMSE per point,
    the best point per object and method, and the paper's optimum beside it."""
    frame = frame[frame["status"] == "done"].copy()
    frame["family"] = frame["method"].str.split("/").str[0]
    frame["point"] = frame["method"].str.split("/").str[1]
    parts = ["# Table 6: grid search, 10-fold cross-validation over throws\n",
             "Mean normalised RMSE of the accelerations (outputs in [-0.5, 0.5], Fig. 4) "
             "over the folds run; best point per object and method.\n\n",
             "| method | object | folds | best point | CV error | paper's optimum |\n"
             "|---|---|---|---|---|---|\n"]
    by_label = {v: k for k, v in LABELS.items()}
    for (family, obj), sel in frame.groupby(["family", "problem"], sort=False):
        means = sel.groupby("point")["acc_nrmse"].mean()
        best = means.idxmin()
        paper = TABLE6[by_label[family]].get(obj)
        paper_text = ", ".join(f"{k}={v:g}" for k, v in sorted(paper.items())) if paper else "–"
        parts.append(f"| {family} | {obj} | {sel['seed'].nunique()} | {best} | "
                     f"{means[best]:.4f} | {paper_text} |\n")
    parts.append("\n## Every point\n\n| method | object | point | CV error |\n|---|---|---|---|\n")
    for (family, obj, point), sel in frame.groupby(["family", "problem", "point"], sort=False):
        parts.append(f"| {family} | {obj} | {point} | {_cell(sel['acc_nrmse'], 4)} |\n")
    return "".join(parts)


def grid_report(store, experiment, out_dir, frame=None) -> list:
    """Write ``grid-search.md`` (Table 6)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    frame = store.frame(experiment.name) if frame is None else frame
    if frame.empty or "acc_nrmse" not in frame:
        return []
    path = out_dir / "grid-search.md"
    path.write_text(grid_markdown(frame))
    return [path]
