"""The robot studies: goal reaching and keep-hopping with learned models, over seeds.

Each study learns a model per seed from a small data set (SNGP by default), runs value
iteration on it for a task of :mod:`symid.studies.control._tasks`, executes the greedy
policy on the *true* simulator and compares it with the policy of a reference model run
on the same simulator: the return ratio ``R_ref / R_learned`` (returns are negative, so
1 is parity and less than 1 means the learned model's policy did worse).  Here too are
the hopper's reference model, the per-seed records and their summary.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from sklearn.base import clone

from symid.control import (
    GreedyPolicy,
    NARXLags,
    NARXTask,
    Task,
    ValueIterationResult,
    narx_transition,
    rollout,
    value_iteration,
)
from symid.dynamics import NARXModel, StateSpaceModel
from symid.sr import SNGPRegressor
from symid.studies.control._tasks import (
    MOBILE_ROBOT_STARTS,
    hopper_keep_hopping,
    hopper_rollout,
    mobile_robot_goal,
)
from symid.systems import Hopper, MobileRobot


def _sngp(seed: int, functions, n_features: int, population_size: int, n_epochs: int,
          epoch_length: int):
    return SNGPRegressor(functions=functions, n_features=n_features, max_depth=5,
                         population_size=population_size, n_epochs=n_epochs,
                         epoch_length=epoch_length, patience=None, random_state=seed,
                         n_jobs=1)


def _regressor(regressor, seed: int, default):
    """A fresh regressor for ``seed``: a clone of ``regressor`` (its ``random_state``
    set to ``seed`` where it has one) or ``default(seed)``."""
    if regressor is None:
        return default(seed)
    est = clone(regressor)
    if "random_state" in est.get_params():
        est.set_params(random_state=seed)
    return est


@dataclass(frozen=True)
class _Solved:
    result: ValueIterationResult
    policy: GreedyPolicy


def _solve(transition, task: Task) -> _Solved:
    res = value_iteration(transition, task.reward, task.grid, task.actions, task.gamma)
    return _Solved(res, GreedyPolicy(res, transition, task.reward))


def _success_test(task: Task) -> Callable:
    if task.success is None:
        raise ValueError(f"task {task.name!r} has no success test (success=None); the study "
                         "counts the starts that succeed")
    return task.success


def _lags(task: NARXTask) -> NARXLags:
    if task.lags is None:
        raise ValueError(f"task {task.name!r} has no lags (lags=None); the NARX model is "
                         "fitted with the task's lags")
    return task.lags


def _ratio(reference: float, learned: float) -> float:
    return float(reference / learned) if learned != 0 else float("nan")


def _record(seed: int, solved: _Solved, runs, reference: _Solved, reference_runs, task: Task,
            fit_seconds: float, model) -> dict:
    """One seed's JSON-safe record; returns are averaged over the starts."""
    success = _success_test(task)
    ok = [bool(success(r.X)) for r in runs]
    ref_ok = [bool(success(r.X)) for r in reference_runs]
    ret = float(np.mean([r.discounted for r in runs]))
    ret_ref = float(np.mean([r.discounted for r in reference_runs]))
    res = solved.result
    return {"seed": int(seed), "success": all(ok), "n_starts_reached": int(sum(ok)),
            "n_starts": len(ok), "return_learned": ret, "return_reference": ret_ref,
            "ratio": _ratio(ret_ref, ret), "success_reference": all(ref_ok),
            "vi_seconds": float(res.timings["total"]), "sweeps": res.n_sweeps,
            "converged": bool(res.converged), "n_clipped": int(res.n_clipped),
            "n_nonfinite": int(res.n_nonfinite), "fit_seconds": float(fit_seconds),
            "vi_seconds_reference": float(reference.result.timings["total"]),
            "equations": {k: str(v) for k, v in model.equations().items()}}


def _mobile_robot_regressor(seed: int):
    return _sngp(seed, ("+", "-", "*", "sin", "cos"), 4, 200, 10, 500)


def mobile_robot_study(seeds, n_samples: int = 24, task: Task | None = None,
                       starts=MOBILE_ROBOT_STARTS, regressor=None,
                       dataset=None) -> list[dict]:
    """Goal reaching with a model learned from ``n_samples`` transitions, per seed.

    Each seed draws ``n_samples`` transitions of the ``uniform`` protocol (the seed's
    24-sample experiment), fits a :class:`StateSpaceModel` (SNGP by default: 4
    features, depth 5, 200 nodes, 10 epochs of 500 generations), runs value iteration
    on it and executes the greedy policy -- which queries the learned model -- on the
    true robot from every start.  The reference is value iteration on the true model
    ``MobileRobot().step``, also executed on the true robot.

    Parameters
    ----------
    seeds : iterable of int
        Seeds of the data and of the regressor.
    n_samples : int, default=24
    task : Task, optional
        Default :func:`mobile_robot_goal`.
    starts : sequence of poses, default=MOBILE_ROBOT_STARTS
    regressor : scikit-learn regressor, optional
        Cloned per seed (``random_state`` set to the seed where it has one).
    dataset : callable, optional
        ``dataset(seed) -> Dataset`` in place of the uniform draw (e.g. samples
        chosen by a sample-selection method).

    Returns
    -------
    list of dict
        Per seed: ``success`` (from every start), ``n_starts_reached``,
        ``return_learned`` and ``return_reference`` (discounted, mean over the
        starts), ``ratio = return_reference / return_learned``, ``vi_seconds``,
        ``sweeps``, ``n_clipped``, ``fit_seconds``, the learned ``equations``, ...
    """
    task = mobile_robot_goal() if task is None else task
    robot = MobileRobot()

    def run_all(solved):
        return [rollout(robot.step, solved.policy, s, task.horizon, task.reward, task.gamma)
                for s in starts]

    reference = _solve(robot.step, task)
    reference_runs = run_all(reference)
    records = []
    for seed in seeds:
        data = (robot.collect("uniform", seed=int(seed), n_samples=n_samples)
                if dataset is None else dataset(int(seed)))
        t0 = time.perf_counter()
        model = StateSpaceModel(_regressor(regressor, int(seed), _mobile_robot_regressor))
        model.fit(data)
        fit_seconds = time.perf_counter() - t0
        solved = _solve(model.predict_step, task)
        records.append(_record(seed, solved, run_all(solved), reference, reference_runs, task,
                               fit_seconds, model))
    return records


def _hopper_regressor(seed: int):
    return _sngp(seed, ("+", "-", "*", "sin", "cos", "sign"), 6, 200, 10, 500)


def _hopper_reference_regressor(seed: int):
    return _sngp(seed, ("+", "-", "*", "sin", "cos", "sign"), 10, 400, 20, 1000)


#: Seed of the reference hopper model's data and regressor (no study seed uses it).
HOPPER_REFERENCE_SEED = 10_000


def hopper_reference_model(task: NARXTask | None = None, n_sequences: int = 6,
                           duration: float = 10.0, regressor=None,
                           seed: int = HOPPER_REFERENCE_SEED):
    """The hopper study's reference: a NARX model fitted to abundant data.

    The NARX state is not the hopper's state, so there is no true model on it; the
    reference is the same kind of model fitted to ``n_sequences`` random-input logs
    of ``duration`` s (default 60 s, six times the study's data) by a larger SNGP run
    (10 features, 400 nodes, 20 epochs of 1000 generations).
    """
    task = hopper_keep_hopping() if task is None else task
    data = Hopper().collect("random", seed=seed, duration=duration, n_sequences=n_sequences)
    est = _regressor(regressor, seed, _hopper_reference_regressor)
    lags = _lags(task)
    return NARXModel(ny=lags.ny, nu=lags.nu, regressor=est).fit(data)


def hopper_study(seeds, duration: float = 10.0, task: NARXTask | None = None,
                 regressor=None, reference=None, noise_std: float = 0.0) -> list[dict]:
    """Keep-hopping with a NARX model learned from ``duration`` s of data, per seed.

    Each seed collects one random-input log (the hopper's ``random`` protocol), fits
    a :class:`NARXModel` with the task's lags (SNGP by default: 6 features, depth 5,
    200 nodes, 10 epochs of 500 generations, functions ``+ - * sin cos sign``), runs
    value iteration on the NARX state and executes the greedy policy on the true
    hopper, fed the measured heights (:func:`hopper_rollout`).  The reference policy
    comes from :func:`hopper_reference_model` and runs on the same simulator.

    Parameters
    ----------
    seeds : iterable of int
    duration : float, default=10
        Seconds of training data (500 samples).
    task : NARXTask, optional
        Default :func:`hopper_keep_hopping`.
    regressor : scikit-learn regressor, optional
        Cloned per seed.
    reference : NARXModel, optional
        A fitted reference model (default :func:`hopper_reference_model` of ``task``).
    noise_std : float, default=0
        Noise (m) on the height, in the training data and the measurements.

    Returns
    -------
    list of dict
        As :func:`mobile_robot_study`, plus ``return_passive`` (the robot left alone,
        ``u = 0``) and the apex heights of the learned policy's episode.
    """
    task = hopper_keep_hopping() if task is None else task
    lags = _lags(task)
    hopper = Hopper()
    reference = hopper_reference_model(task) if reference is None else reference

    def run(policy, seed):
        return hopper_rollout(policy, task, hopper, noise_std=noise_std,
                              rng=np.random.default_rng(seed))

    ref = _solve(narx_transition(reference, lags), task)
    ref_runs = [run(ref.policy, HOPPER_REFERENCE_SEED)]
    passive = run(lambda z: np.zeros((1, 1)), HOPPER_REFERENCE_SEED)
    records = []
    for seed in seeds:
        data = hopper.collect("random", seed=int(seed), duration=duration, noise_std=noise_std)
        t0 = time.perf_counter()
        est = _regressor(regressor, int(seed), _hopper_regressor)
        model = NARXModel(ny=lags.ny, nu=lags.nu, regressor=est).fit(data)
        fit_seconds = time.perf_counter() - t0
        solved = _solve(narx_transition(model, lags), task)
        runs = [run(solved.policy, int(seed))]
        rec = _record(seed, solved, runs, ref, ref_runs, task, fit_seconds, model)
        h = runs[0].X[:, 0]
        rec["apexes"] = [round(float(v), 4) for v in h[hopper.apexes(h)]]
        rec["return_passive"] = passive.discounted
        records.append(rec)
    return records


def summarize_study(records) -> dict:
    """Medians and success counts of a study's per-seed records (JSON-safe)."""
    records = list(records)
    if not records:
        raise ValueError("summarize_study needs at least one record")

    def median(key):
        values = np.array([r[key] for r in records], dtype=float)
        values = values[np.isfinite(values)]
        return float(np.median(values)) if values.size else float("nan")

    return {"n_seeds": len(records), "n_success": int(sum(r["success"] for r in records)),
            "success_reference": bool(records[0]["success_reference"]),
            "median_ratio": median("ratio"),
            "median_return_learned": median("return_learned"),
            "return_reference": float(records[0]["return_reference"]),
            "median_vi_seconds": median("vi_seconds"), "median_sweeps": median("sweeps"),
            "median_n_clipped": median("n_clipped"), "median_fit_seconds": median("fit_seconds")}
