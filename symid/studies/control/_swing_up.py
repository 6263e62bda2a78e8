"""Learn a model from a few seconds of data, compute a policy on it, run it on the true system.

The pendulum pipeline of Derner et al. ("Real Inverted Pendulum Swing-Up"): 5 s of
random input (100 samples) -> SR state-space model (SNGP by default; BOSNGP with the
pendulum's equilibria, or MGGP: :data:`LEARNERS`) -> value iteration on the model ->
swing-up executed on the *true* simulator; compared with the policy that value
iteration computes on the true simulator itself.  Refinement as in the seed:
the data of several executed swing-ups are added to the random data, the model is
refitted and the policy recomputed.
"""

from __future__ import annotations

import functools
import time

import numpy as np
from joblib import Parallel, delayed

from symid.control import GreedyPolicy, Rollout, Task, pendulum_swing_up, rollout, value_iteration
from symid.dynamics import StateSpaceModel
from symid.prior import pendulum_prior
from symid.sr import BOSNGPRegressor, MGGPRegressor, SNGPRegressor
from symid.systems import make

REFINE_EXECUTIONS = 3
"""Executed swing-ups whose data refine the model (one from rest, the others perturbed)."""


PENDULUM_FUNCTIONS = ("+", "-", "*", "sin", "cos")
"""The pendulum models' function set (SNGP's default).  Adding ``sign`` for the Coulomb
friction was measured and did not help: 14 of 20 first models swung up with it, 16 without
(``benchmarks/control.py``)."""


def default_regressor(seed: int):
    return SNGPRegressor(functions=PENDULUM_FUNCTIONS, random_state=seed)


def physics_regressor(seed: int):
    """BOSNGP-2p (20 + 20 generations) for :func:`symid.prior.pendulum_prior`."""
    return BOSNGPRegressor(functions=PENDULUM_FUNCTIONS, n_generations=20,
                           n_mixing_generations=20, random_state=seed)


def mggp_regressor(seed: int):
    """MGGP with up to 6 genes, otherwise :class:`~symid.sr.MGGPRegressor`'s defaults.

    500 individuals, 100 generations, genes of depth 4: about 0.4-0.5 s a state on the
    100 samples of ``random-5s``, the one-step test RMSE of the default SNGP's order
    (which takes 0.5-1 s); 6 genes fit omega better than the default 4 (ours, 3 seeds).
    """
    return MGGPRegressor(functions=PENDULUM_FUNCTIONS, max_genes=6, random_state=seed)


LEARNERS = {"sngp": (default_regressor, None), "bosngp-equilibria": (physics_regressor,
                                                                       "pendulum"),
            "mggp": (mggp_regressor, None)}
"""Model learners of the pipeline: plain SNGP, bi-objective SNGP that also knows the
pendulum's two equilibria (:func:`symid.prior.pendulum_prior`), and multi-gene GP."""


def _learner(learner: str):
    if learner not in LEARNERS:
        raise ValueError(f"unknown learner {learner!r}; known: {sorted(LEARNERS)}")
    regressor, prior = LEARNERS[learner]
    if prior is None:
        return regressor, None
    return regressor, pendulum_prior()


def plan(transition, task: Task):
    """Value iteration on ``transition`` for ``task``; ``(result, greedy policy)``."""
    result = value_iteration(transition, task.reward, task.grid, task.actions, task.gamma)
    return result, GreedyPolicy(result, transition, task.reward)


def execute(system, policy, task: Task, x0=None) -> Rollout:
    """The policy in closed loop on the true ``system`` for the task's horizon."""
    start = task.start if x0 is None else x0
    return rollout(system.step, policy, start, task.horizon, task.reward, task.gamma)


@functools.lru_cache(maxsize=4)
def _true_reference(task_key: tuple):
    system = make("pendulum")
    task = pendulum_swing_up(*task_key)
    result, policy = plan(system.step, task)
    ro = execute(system, policy, task)
    assert task.success is not None   # the swing-up has its success test
    return {"discounted": ro.discounted, "success": bool(task.success(ro.X)),
            "sweeps": result.n_sweeps, "seconds": result.timings["total"]}


def true_reference(reward="abs", n_points=(101, 101), n_actions=41) -> dict:
    """Return and success of the policy computed on the true pendulum (cached per task)."""
    return dict(_true_reference((reward, tuple(np.broadcast_to(n_points, (2,)).tolist()),
                                 n_actions)))


def _runs_of(data):
    states, inputs = list(data.states), list(data.inputs)
    return [(X, U[:-1]) for X, U in zip(data.arrays(states), data.arrays(inputs), strict=True)]


def _fit_and_plan(system, data, task, seed, regressor, prior=None):
    t0 = time.perf_counter()
    model = StateSpaceModel(regressor(seed), prior=prior).fit(data)
    fit_s = time.perf_counter() - t0
    result, policy = plan(model.predict_step, task)
    ro = execute(system, policy, task)
    return model, policy, ro, fit_s, result


def _stage(model, ro, task, fit_s, result, reference) -> dict:
    return {"success": bool(task.success(ro.X)), "discounted": ro.discounted,
            "ratio": reference["discounted"] / ro.discounted if ro.discounted < 0 else 1.0,
            "fit_seconds": fit_s, "vi_seconds": result.timings["total"],
            "sweeps": result.n_sweeps, "n_clipped": result.n_clipped,
            "n_nonfinite": result.n_nonfinite, "equations": model.equations()}


def swing_up_run(seed: int, reward: str = "abs", n_points=(101, 101), n_actions: int = 41,
                 refine: bool = True, regressor=None, learner: str = "sngp") -> dict:
    """One seed of the pendulum pipeline: 5 s of random data, model, policy, true swing-up.

    ``learner`` is a key of :data:`LEARNERS` (``"sngp"``, ``"bosngp-equilibria"`` or
    ``"mggp"``);
    ``regressor(seed)``, if given, replaces its regressor.

    Returns a JSON-safe record with the first model's results (``success``,
    ``discounted`` return, ``ratio`` = true-model return / this return -- both are
    negative, so 1 is parity and less is worse) and, with ``refine``, those of the
    refined model (key ``refined``).
    """
    base, prior = _learner(learner)     # an unknown name fails before any work
    system = make("pendulum")
    task = pendulum_swing_up(reward, n_points, n_actions)
    reference = true_reference(reward, n_points, n_actions)
    data = system.collect("random-5s", seed=seed)
    regressor = regressor or base
    model, policy, ro, fit_s, result = _fit_and_plan(system, data, task, seed, regressor, prior)
    record = {"seed": seed, "learner": learner, "n_samples": len(data),
              **_stage(model, ro, task, fit_s, result, reference),
              "true_discounted": reference["discounted"]}
    if refine:
        rng = np.random.default_rng(seed)
        runs = _runs_of(data)
        for i in range(REFINE_EXECUTIONS):
            x0 = task.start + (0 if i == 0 else rng.normal(0.0, [0.3, 1.0]))
            done = execute(system, policy, task, x0)
            runs.append((done.X, done.U))
        more = system.to_dataset(runs)
        model, policy, ro, fit_s, result = _fit_and_plan(system, more, task, seed, regressor,
                                                         prior)
        record["refined"] = {"n_samples": len(more), **_stage(model, ro, task, fit_s, result,
                                                              reference)}
    return record


def swing_up_study(seeds, n_jobs: int = 1, **options) -> list[dict]:
    """:func:`swing_up_run` over ``seeds``, in ``n_jobs`` processes (same result for any)."""
    seeds = list(seeds)
    if n_jobs == 1 or len(seeds) == 1:
        return [swing_up_run(s, **options) for s in seeds]
    return list(Parallel(n_jobs=n_jobs)(delayed(swing_up_run)(s, **options) for s in seeds))


def summarize(records) -> dict:
    """Success count and median return ratio, first and refined models."""
    out = {"n": len(records),
           "success": int(sum(r["success"] for r in records)),
           "median_ratio": float(np.median([r["ratio"] for r in records])),
           "median_vi_seconds": float(np.median([r["vi_seconds"] for r in records]))}
    refined = [r["refined"] for r in records if "refined" in r]
    if refined:
        out["refined_success"] = int(sum(r["success"] for r in refined))
        out["refined_median_ratio"] = float(np.median([r["ratio"] for r in refined]))
    return out
