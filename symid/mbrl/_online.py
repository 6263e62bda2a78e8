"""The online scheme of the seed's "Model-Based RL Scheme" slide: learn while controlling.

The control loop and the data logging run at ``Ts`` in the calling process -- in real
time (``speed=1``) or a fixed factor faster than real time in simulation -- while
symbolic regression and value iteration run in a separate worker process.  The loop
starts with random exploration (inputs held for a few samples, as in the random
protocol); once ``min_samples`` are logged it hands the log to the worker; when the
worker's model and V-function come back the greedy policy is swapped in at the next
sample, and the worker starts again on the larger log, so the model keeps improving.
The worker returns the model as JSON and V as an array: nothing compiled crosses the
process boundary.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from concurrent.futures import Future
from dataclasses import dataclass, field

import numpy as np
from joblib.externals.loky import ProcessPoolExecutor

from symid.control import GreedyPolicy, Grid, Task, ValueIterationResult, value_iteration
from symid.dynamics import StateSpaceModel
from symid.learners import learner_class
from symid.systems import make

LEARNERS = ("sngp", "mggp")
"""Regressors the worker can fit: :class:`~symid.sr.SNGPRegressor` (the default) and
:class:`~symid.sr.MGGPRegressor` (``OnlineLearner(learner=...)``)."""

_WARM_UP = {"sngp": {"population_size": 20, "n_epochs": 1, "epoch_length": 20},
            "mggp": {"population_size": 20, "n_generations": 1}}
"""Settings of the tiny fit that loads a learner's compiled kernels in the worker."""


def _regressor_class(learner: str):
    return learner_class(learner, LEARNERS)


def _learn(data, seed: int, task: Task, regressor_params: dict, learner: str = "sngp"):
    """Worker: fit the state-space model and run value iteration; JSON model and V back."""
    t0 = time.perf_counter()
    regressor = _regressor_class(learner)(random_state=seed, **regressor_params)
    model = StateSpaceModel(regressor).fit(data)
    result = value_iteration(model.predict_step, task.reward, task.grid, task.actions,
                             task.gamma)
    return model.to_dict(), result.V, result.policy, result.n_sweeps, time.perf_counter() - t0


def _warm_up(task: Task, learner: str = "sngp") -> bool:
    """Load the worker's compiled kernels on a tiny problem while the loop explores."""
    data = make("pendulum").collect("random-5s", seed=0)
    regressor = _regressor_class(learner)(**_WARM_UP[learner], random_state=0)
    model = StateSpaceModel(regressor).fit(data)
    grid = Grid(task.grid.bounds, 3, task.grid.periodic)
    value_iteration(model.predict_step, task.reward, grid, task.actions[:2], task.gamma,
                    max_sweeps=2)
    return True


class _Inline:
    """A stand-in for the worker pool that runs each job at once (``synchronous=True``)."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def submit(self, fn, *args):
        future: Future = Future()
        future.set_result(fn(*args))
        return future


@dataclass
class Swap:
    """A policy installed by the loop: when, from how many samples, after how long."""

    sim_time: float
    n_samples: int
    learn_seconds: float
    equations: dict


@dataclass
class OnlineResult:
    """What an :class:`OnlineLearner` run did.

    Attributes
    ----------
    first_success : float or None
        Simulated seconds from the start until the first successful episode ended its
        success window (``None``: never).
    swaps : list of Swap
    episodes : list of dict
        Per episode: start time, whether it succeeded, the controller used.
    X, U : ndarray
        The logged states and inputs.
    wall_seconds, sim_seconds : float
    """

    first_success: float | None
    swaps: list = field(default_factory=list)
    episodes: list = field(default_factory=list)
    X: np.ndarray | None = None
    U: np.ndarray | None = None
    wall_seconds: float = 0.0
    sim_seconds: float = 0.0


class OnlineLearner:
    """Learn a model and a policy while the system is being controlled.

    Parameters
    ----------
    system : symid.systems.System
        The (simulated) plant; its ``step`` advances the true state.
    task : Task
        Reward, grid, actions and episode length; every episode restarts at
        ``task.start`` (a new attempt, as an operator would reset the lab set-up).
    speed : float, default=1.0
        Simulated seconds per wall-clock second (1: real time).
    min_samples : int, default=100
        Samples logged before the first learning job (5 s at ``Ts = 0.05``).
    hold : int, default=4
        Samples each random exploration input is held.
    refit_every : int, default=100
        New samples needed before the next learning job starts (the worker restarts
        as soon as the previous job is done and this many samples were added).
    regressor_params : dict, optional
        Settings of the worker's regressor (of its ``learner``).
    seed : int, default=0
    synchronous : bool, default=False
        Learn in the calling process, blocking the loop (tests and debugging: the
        schedule of swaps then does not depend on the machine's speed).
    learner : {"sngp", "mggp"}, default="sngp"
        The worker's regressor (:data:`LEARNERS`): ``SNGPRegressor`` or
        ``MGGPRegressor``, with ``regressor_params`` and ``random_state=seed``.
    """

    def __init__(self, system, task: Task, speed: float = 1.0, min_samples: int = 100,
                 hold: int = 4, refit_every: int = 100, regressor_params=None,
                 seed: int = 0, synchronous: bool = False, learner: str = "sngp"):
        _regressor_class(learner)       # an unknown name fails here, not in the worker
        if not speed > 0:
            raise ValueError(f"speed must be > 0 (simulated seconds per second), got {speed}")
        if min_samples < 2:
            raise ValueError(f"min_samples must be >= 2, got {min_samples}")
        self.system = system
        self.task = task
        self.speed = float(speed)
        self.min_samples = int(min_samples)
        self.hold = int(hold)
        if refit_every < 1:
            raise ValueError(f"refit_every must be >= 1, got {refit_every}")
        self.refit_every = int(refit_every)
        self.regressor_params = dict(regressor_params or {})
        self.seed = int(seed)
        self.synchronous = bool(synchronous)
        self.learner = learner

    def _policy_from(self, payload):
        model_json, V, best, n_sweeps, seconds = payload
        model = StateSpaceModel.from_dict(model_json)
        task = self.task
        result = ValueIterationResult(V, best, task.grid, task.actions, task.gamma, True,
                                      np.zeros(n_sweeps), 0, 0, {"total": seconds})
        return GreedyPolicy(result, model.predict_step, task.reward), model, seconds

    def _dataset(self, X, U):
        runs = [(np.asarray(x), np.asarray(u)) for x, u in zip(X, U, strict=True) if len(u)]
        return self.system.to_dataset(runs)

    def run(self, duration: float = 60.0, stop_on_success: bool = True,
            max_swaps: int | None = None) -> OnlineResult:
        """Control and learn for ``duration`` simulated seconds.

        The run ends early at the first successful episode (``stop_on_success``) or once
        ``max_swaps`` policies have been installed.

        Returns
        -------
        OnlineResult
        """
        Ts, task = self.system.Ts, self.task
        rng = np.random.default_rng(self.seed)
        out = OnlineResult(first_success=None)
        episodes_X = [[task.start.copy()]]
        episodes_U: list[list[np.ndarray]] = [[]]
        x, policy, job = task.start.copy(), None, None
        job_started_at = -self.refit_every
        u_random = np.zeros(self.system.n_inputs)
        n_steps = int(round(duration / Ts))
        start = time.perf_counter()
        # loky's processes start clean (no fork of this process) and need no
        # ``if __name__ == "__main__"`` guard in the user's script
        with (_Inline() if self.synchronous else ProcessPoolExecutor(max_workers=1)) as pool:
            if not self.synchronous:
                pool.submit(_warm_up, task, self.learner)
            for k in range(n_steps):
                if not self.synchronous:
                    self._pace(start, k * Ts)
                if job is not None and job.done():
                    policy, model, seconds = self._policy_from(job.result())
                    out.swaps.append(Swap(k * Ts, job_started_at, seconds, model.equations()))
                    job = None
                    if max_swaps is not None and len(out.swaps) >= max_swaps:
                        break
                n_logged = sum(len(u) for u in episodes_U)
                if job is None and self._due(n_logged, job_started_at):
                    job = self._submit(pool, episodes_X, episodes_U)
                    job_started_at = n_logged
                u, u_random = self._action(k, x, policy, rng, u_random)
                x = np.asarray(self.system.step(x, u), dtype=float)
                episodes_U[-1].append(u)
                episodes_X[-1].append(x)
                if len(episodes_U[-1]) >= task.horizon or k == n_steps - 1:
                    done = self._close_episode(out, episodes_X[-1], k, Ts, policy is not None)
                    if done and out.first_success is None:
                        out.first_success = done
                        if stop_on_success:
                            break
                    episodes_X.append([task.start.copy()])
                    episodes_U.append([])
                    x = task.start.copy()
            if job is not None:
                job.cancel()
        out.X = np.vstack([np.asarray(e) for e in episodes_X])
        out.U = np.vstack([np.asarray(u) for u in episodes_U if len(u)])
        out.wall_seconds = time.perf_counter() - start
        out.sim_seconds = sum(len(u) for u in episodes_U) * Ts
        return out

    def _due(self, n_logged: int, last_start: int) -> bool:
        """Whether a learning job should start now."""
        return n_logged >= self.min_samples and n_logged - last_start >= self.refit_every

    def _action(self, k: int, x, policy, rng, u_random):
        """The policy's input, or the held random one while there is no policy."""
        if policy is not None:
            return np.asarray(policy(x[None, :])[0], dtype=float), u_random
        if k % self.hold == 0:
            lo, hi = np.array(self.system.input_bounds).T
            u_random = rng.uniform(lo, hi)
        return u_random, u_random

    def _pace(self, start: float, sim_time: float) -> None:
        wait = start + sim_time / self.speed - time.perf_counter()
        if wait > 0:
            time.sleep(wait)

    def _submit(self, pool, episodes_X, episodes_U) -> Future:
        X = [np.asarray(e) for e in episodes_X]
        U = [np.asarray(u).reshape(-1, self.system.n_inputs) for u in episodes_U]
        data = self._dataset(X, U)
        return pool.submit(_learn, data, self.seed, self.task, self.regressor_params,
                           self.learner)

    def _close_episode(self, out, X, k, Ts, controlled) -> float | None:
        """Record an episode; the simulated time of its success, if it succeeded."""
        X = np.asarray(X)
        ok = bool(_success_test(self.task)(X)) if controlled else False
        out.episodes.append({"end": (k + 1) * Ts, "success": ok, "controlled": controlled})
        if not ok:
            return None
        return (k + 1) * Ts - (len(X) - 1 - _success_index(self.task, X)) * Ts


def _success_test(task: Task) -> Callable:
    if task.success is None:
        raise ValueError(f"task {task.name!r} has no success test (success=None); online "
                         "learning tests every controlled episode for success")
    return task.success


def _success_index(task: Task, X) -> int:
    """First sample index at which the task's success window is complete."""
    success = _success_test(task)
    for end in range(2, len(X) + 1):
        if success(X[:end]):
            return end - 1
    return len(X) - 1
