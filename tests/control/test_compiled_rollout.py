"""Compiled rollouts of symbolic state-space models agree with predict_step, step by step."""

import numpy as np
import pytest
from sklearn.linear_model import LinearRegression

from symid.control import MPPI
from symid.control._compiled_rollout import compile_model, compiled_rollout
from symid.dynamics import StateSpaceModel
from symid.sr import SNGPRegressor
from symid.systems import MobileRobot, Pendulum


def tiny():
    return SNGPRegressor(population_size=60, n_epochs=2, epoch_length=100, random_state=0)


def _python_rollout(model, x0, U):
    X = np.empty((U.shape[0] + 1, U.shape[1], len(model.states_)))
    X[0] = x0
    for k in range(U.shape[0]):
        X[k + 1] = model.predict_step(X[k], U[k])
    return X


@pytest.fixture(scope="module")
def robot_data():
    return MobileRobot().collect("random", seed=3, n_sequences=2, n_steps=30)


@pytest.mark.parametrize("target, integrator, substeps", [
    ("next", "euler", 1), ("delta", "euler", 1), ("derivative", "euler", 2),
    ("derivative", "rk4", 1), ("derivative", "rk4", 3)])
def test_compiled_rollout_is_predict_step(robot_data, target, integrator, substeps):
    model = StateSpaceModel(tiny(), target=target, integrator=integrator,
                            substeps=substeps).fit(robot_data)
    compiled = compile_model(model)
    assert compiled is not None
    rng = np.random.default_rng(0)
    U = rng.uniform(-1, 1, (6, 40, len(model.inputs_)))
    x0 = np.concatenate(robot_data.arrays(model.states_))[7]
    np.testing.assert_allclose(compiled_rollout(compiled, x0, U),
                               _python_rollout(model, x0, U), rtol=1e-10, atol=1e-10)


def test_angles_are_wrapped_as_predict_step_does():
    data = Pendulum().collect("random-5s", seed=0)
    model = StateSpaceModel(tiny()).fit(data)
    assert model.angles_
    compiled = compile_model(model)
    U = np.full((30, 8, 1), 2.0)
    x0 = np.array([3.0, 5.0])
    X = compiled_rollout(compiled, x0, U)
    np.testing.assert_allclose(X, _python_rollout(model, x0, U), rtol=1e-9, atol=1e-9)
    assert np.all((X[..., 0] >= -np.pi) & (X[..., 0] < np.pi))


def test_models_that_are_not_symbolic_are_rolled_out_through_predict_step(robot_data):
    model = StateSpaceModel(LinearRegression()).fit(robot_data)
    assert compile_model(model) is None
    assert compile_model(object()) is None
    reward = lambda X, U, Xn: -np.sum(Xn ** 2, axis=1)          # noqa: E731
    mpc = MPPI(model.predict_step, reward, [(-1.0, 1.0)] * len(model.inputs_), horizon=5,
               n_samples=16, random_state=0)
    assert mpc.compiled is None and mpc(np.zeros(len(model.states_))).shape == (1, 2)


def test_mppi_plans_the_same_compiled_or_not(robot_data):
    model = StateSpaceModel(tiny()).fit(robot_data)
    reward = lambda X, U, Xn: -np.sum(Xn[:, :2] ** 2, axis=1)   # noqa: E731
    plans = []
    for compiled in (True, False):
        mpc = MPPI(model.predict_step, reward, [(-1.0, 1.0)] * 2, horizon=8, n_samples=32,
                   random_state=4, compiled=compiled)
        assert (mpc.compiled is not None) == compiled
        plans.append(np.vstack([mpc(np.array([0.5, -0.3, 0.2])) for _ in range(5)]))
    np.testing.assert_allclose(plans[0], plans[1], rtol=1e-8, atol=1e-10)


def test_ilqr_plans_the_same_compiled_or_not(robot_data):
    from symid.control import ILQR

    model = StateSpaceModel(tiny(), target="derivative", integrator="rk4").fit(robot_data)
    reward = lambda X, U, Xn: -np.sum(Xn[:, :2] ** 2, axis=1) - 0.1 * np.sum(U ** 2, axis=1)  # noqa: E731
    plans = []
    for compiled in (True, False):
        mpc = ILQR(model.predict_step, reward, [(-1.0, 1.0)] * 2, horizon=8, random_state=4,
                   compiled=compiled)
        assert (mpc.compiled is not None) == compiled
        plans.append(np.vstack([mpc(np.array([0.5, -0.3, 0.2])) for _ in range(3)]))
    np.testing.assert_allclose(plans[0], plans[1], rtol=1e-6, atol=1e-8)
