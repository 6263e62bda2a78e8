"""One run of the free-flight study: fit on the other folds, measure on the fold."""

from __future__ import annotations

import time
import warnings

import numpy as np

from symid.estimation import RigidBodyDynamics
from symid.studies.free_flight._measures import (
    acceleration_errors,
    prediction_errors,
    tracking_errors,
    trajectory_time_ms,
)
from symid.studies.free_flight._methods import fit_method, make_method
from symid.studies.free_flight._protocol import N_FOLDS, SR_METHODS, folds, object_data


def free_flight_run(obj: str, method: str, fold: int, *, noise_std: float = 1e-4,
                    n_throws: int = 20, data_seed: int = 0, overrides: dict | None = None,
                    measures=("acc", "pred", "ekf", "time")) -> dict:
    """One (object, method, fold) of the study: fit on the other folds, measure on this one."""
    with warnings.catch_warnings(), np.errstate(over="ignore", invalid="ignore"):
        # SR is fitted on named columns, evaluated on arrays; diverging predictions are NaN
        warnings.filterwarnings("ignore", message="X does not have valid feature names")
        return _run(obj, method, fold, noise_std, n_throws, data_seed, overrides, measures)


def _run(obj, method, fold, noise_std, n_throws, data_seed, overrides, measures):
    data = object_data(obj, data_seed, n_throws, noise_std)
    test = folds(n_throws, min(N_FOLDS, n_throws // 2), data_seed)[fold]
    X, Y = data["X"], data["Y"]
    train = ~X.index.get_level_values("sequence").isin(test)
    learner = make_method(method, obj, fold, overrides)
    start = time.perf_counter()
    fit_method(learner, method, X[train], Y[train])
    metrics: dict[str, float | str] = {"fit_s": time.perf_counter() - start}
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
