"""The main job on its embedded default: learn the mobile robot from 24 transitions."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import pandas as pd

from symid.dynamics import StateSpaceModel
from symid.sr import SNGPRegressor
from symid.systems import MobileRobot, make


@dataclass(frozen=True)
class DemoRow:
    """One learned next-state model next to the truth."""

    target: str
    learned: str
    true: str
    train_rmse: float
    test_rmse: float
    seconds: float


@dataclass(frozen=True)
class DemoResult:
    """What :func:`run_demo` found."""

    n_train: int
    n_test: int
    seed: int
    rows: tuple[DemoRow, ...]

    @property
    def recovered(self) -> bool:
        """True when every model predicts fresh transitions to within 1e-8."""
        return all(r.test_rmse < 1e-8 for r in self.rows)


def run_demo(n_train: int = 24, n_test: int = 1000, seed: int = 0, n_jobs: int | None = None,
             verbose: int = 0, estimator: SNGPRegressor | None = None,
             on_target=None) -> DemoResult:
    """Learn the three next-state models of the unicycle robot and test them.

    Parameters
    ----------
    n_train : int, default=24
        Random training transitions (Derner et al. learn the robot from this few).
    n_test : int, default=1000
        Fresh transitions for the test RMSE.
    seed : int, default=0
    n_jobs : int or None
        Passed to the estimator.
    verbose : int, default=0
    estimator : SNGPRegressor, optional
        Settings to use (cloned per target); defaults otherwise.
    on_target : callable, optional
        ``on_target(target, j, n_targets)`` is called as the fit of each target starts
        (for progress displays).
    """
    from sklearn.base import clone

    robot = MobileRobot()
    rng = np.random.default_rng(seed)
    X, X_next = robot.sample_transitions(n_train, rng)
    X_test, X_next_test = robot.sample_transitions(n_test, rng)
    names = list(robot.state_names + robot.input_names)
    truth = robot.true_equations()
    base = estimator if estimator is not None else SNGPRegressor()
    rows = []
    for j, target in enumerate(robot.state_names):
        if on_target is not None:
            on_target(f"{target}_next", j, len(robot.state_names))
        est = clone(base).set_params(random_state=seed + j, n_jobs=n_jobs, verbose=verbose)
        start = time.perf_counter()
        est.fit(_frame(X, names), _series(X_next[:, j], f"{target}_next"))
        seconds = time.perf_counter() - start
        test = float(np.sqrt(np.mean((est.predict(_frame(X_test, names))
                                      - X_next_test[:, j]) ** 2)))
        rows.append(DemoRow(f"{target}_next", est.model_.to_string(6, lhs=False),
                            truth[target], est.rmse_, test, seconds))
    return DemoResult(n_train, n_test, seed, tuple(rows))


def _frame(X, names):
    return pd.DataFrame(X, columns=names)


def _series(y, name):
    return pd.Series(y, name=name)


@dataclass(frozen=True)
class PendulumRow:
    """One learned pendulum state model and its errors on a fresh log."""

    variable: str
    equation: str
    test_rmse: float
    rmse_sim: float
    seconds: float


@dataclass(frozen=True)
class PendulumDemoResult:
    """What :func:`run_pendulum_demo` found."""

    n_train: int
    n_test: int
    rows: tuple[PendulumRow, ...]
    full_sim: dict


def run_pendulum_demo(seed: int = 0, n_jobs: int | None = None, verbose: int = 0,
                      estimator: SNGPRegressor | None = None) -> PendulumDemoResult:
    """Learn the lab pendulum from 5 s of random input and test it on a fresh 5-s log.

    The training log is the paper's protocol (100 samples at ``Ts = 0.05`` s from
    rest); the test log is another 5 s of random input.  Reported per state: the
    one-step RMSE and the 5-s RMSE_sim of Eq. (4) on the test log, and the 5-s
    free-run error of the whole state.
    """
    pendulum = make("pendulum")
    train = pendulum.collect("random-5s", seed=seed)
    test = pendulum.collect("random", seed=seed + 1, duration=5.0)
    base = estimator if estimator is not None else SNGPRegressor(random_state=seed)
    base = base.set_params(n_jobs=n_jobs, verbose=verbose)
    start = time.perf_counter()
    model = StateSpaceModel(base).fit(train)
    seconds = (time.perf_counter() - start) / len(pendulum.state_names)
    step, sim = model.rmse_step(test), model.rmse_sim(test)
    rows = tuple(PendulumRow(v, model.equations(4)[v], step[v], sim[v], seconds)
                 for v in pendulum.state_names)
    return PendulumDemoResult(train.n_samples - 1, test.n_samples - 1, rows,
                              model.rmse_sim_full(test))
