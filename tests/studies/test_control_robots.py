"""symid.control: the mobile robot's goal reaching and the hopper's NARX keep-hopping task."""

import dataclasses
import json

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.dummy import DummyRegressor
from sklearn.linear_model import LinearRegression
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import FunctionTransformer

from symid.control import GreedyPolicy, NARXLags, narx_transition, rollout, value_iteration
from symid.data import Dataset
from symid.dynamics import NARXModel
from symid.studies.control import (
    MOBILE_ROBOT_STARTS,
    hopper_keep_hopping,
    hopper_rollout,
    hopper_study,
    mobile_robot_goal,
    mobile_robot_study,
    reached_and_stayed,
    summarize_study,
)
from symid.systems import Hopper, MobileRobot

SMALL = (13, 13, 16)


# ------------------------------------------------------------------ mobile robot
def test_goal_reward_and_success():
    task = mobile_robot_goal()
    at_goal = np.zeros((1, 3))
    assert task.reward(at_goal, np.zeros((1, 2)), at_goal)[0] == 0.0
    away = np.array([[0.3, 0.4, np.pi]])
    assert task.reward(at_goal, np.zeros((1, 2)), away)[0] == pytest.approx(-0.5 - 0.1 * np.pi)
    assert task.reward(at_goal, np.array([[1.0, np.pi / 2]]), at_goal)[0] == pytest.approx(-0.02)
    assert task.actions.shape == (9, 2) and [0.0, 0.0] in task.actions.tolist()
    X = np.zeros((40, 3))
    X[:15] = [0.5, 0.5, 0.0]
    assert task.success(X) and not task.success(X[:30])
    X[-1, 2] = 0.5  # heading off at the end
    assert not reached_and_stayed(X, (0, 0, 0)) and reached_and_stayed(X, (0, 0, 0),
                                                                       heading_tolerance=0.6)


@pytest.mark.parametrize("kwargs, match", [({"goal": (0, 0)}, "goal"), ({"n_vf": 0}, "n_vf"),
                                           ({"start": (0, np.nan, 0)}, "start")])
def test_bad_goal_task_is_named(kwargs, match):
    with pytest.raises(ValueError, match=match):
        mobile_robot_goal(**kwargs)


def test_true_model_policy_reaches_the_goal_from_every_start():
    robot = MobileRobot()
    task = mobile_robot_goal(n_points=SMALL)
    res = value_iteration(robot.step, task.reward, task.grid, task.actions, task.gamma)
    policy = GreedyPolicy(res, robot.step, task.reward)
    assert res.converged
    for start in MOBILE_ROBOT_STARTS:
        ro = rollout(robot.step, policy, start, task.horizon, task.reward, task.gamma)
        assert task.success(ro.X), start


def _unicycle_features(F):
    F = np.asarray(F, dtype=float)
    x, y, phi, vf, va = F.T
    return np.column_stack([x, y, phi, vf * np.cos(phi), vf * np.sin(phi), va])


def test_an_exact_learned_model_matches_the_true_model_policy():
    exact = make_pipeline(FunctionTransformer(_unicycle_features), LinearRegression())
    records = mobile_robot_study([3], task=mobile_robot_goal(n_points=SMALL),
                                 starts=MOBILE_ROBOT_STARTS[:2], regressor=exact)
    rec = records[0]
    assert rec["success"] and rec["success_reference"]
    assert rec["return_learned"] < 0 and rec["ratio"] == pytest.approx(1.0, abs=1e-3)
    json.dumps(records)
    summary = summarize_study(records)
    assert summary["n_success"] == 1 and summary["median_ratio"] == pytest.approx(1.0, abs=1e-3)


def test_a_useless_model_fails_and_scores_a_low_ratio():
    # the mean next state whatever the input: no action looks better than another
    records = mobile_robot_study([0], task=mobile_robot_goal(n_points=SMALL),
                                 starts=MOBILE_ROBOT_STARTS[:1], regressor=DummyRegressor())
    assert not records[0]["success"] and records[0]["ratio"] < 0.8


def test_summarize_needs_records():
    with pytest.raises(ValueError, match="at least one record"):
        summarize_study([])


# ------------------------------------------------------------------ NARX state
@settings(max_examples=30, deadline=None)
@given(st.integers(1, 3), st.integers(1, 3), st.integers(0, 2**16))
def test_narx_state_gives_the_datasets_lagged_rows_and_shifts_them(ny, nu, seed):
    rng = np.random.default_rng(seed)
    y, u = rng.normal(size=12), rng.normal(size=12)
    data = Dataset(pd.DataFrame({"y": y, "u": u}), outputs=["y"], inputs=["u"], Ts=0.1)
    X, _ = data.lagged(ny, nu)
    lags = NARXLags(ny, nu, "y", "u")
    assert list(X.columns) == list(lags.regressor_names)
    first = max(ny, nu) - 1
    for row, k in enumerate(range(first, 11)):
        z = lags.from_history(y[:k + 1], u[:k])
        np.testing.assert_allclose(lags.regressor(z, u[k])[0], X.iloc[row], atol=1e-12)
        nxt = lags.shift(z, u[k], y[k + 1])[0]
        np.testing.assert_allclose(nxt, lags.from_history(y[:k + 2], u[:k + 1]), atol=1e-12)


def hopper_data(seconds=2.0, seed=0):
    return Hopper().collect("random", seed=seed, duration=seconds)


def test_hopper_transition_is_the_narx_models_one_step_prediction():
    task = hopper_keep_hopping()
    data = hopper_data()
    model = NARXModel(ny=2, nu=2, regressor=LinearRegression()).fit(data)
    X, _ = data.lagged(2, 2)
    rows = X[list(model.regressor_names_)].to_numpy()
    Z = np.column_stack([rows[:, 0], rows[:, 0] - rows[:, 1], rows[:, 3]])
    nxt = narx_transition(model, task.lags)(Z, rows[:, 2:3])
    h_next = model.predict_step(rows)[:, 0]
    np.testing.assert_allclose(nxt[:, 0], h_next, atol=1e-12)
    np.testing.assert_allclose(nxt[:, 1], h_next - rows[:, 0], atol=1e-12)
    np.testing.assert_allclose(nxt[:, 2], rows[:, 2])


@pytest.mark.parametrize("ny, nu", [(1, 2), (2, 1), (3, 2)])
def test_narx_model_without_the_tasks_lags_is_refused(ny, nu):
    model = NARXModel(ny=ny, nu=nu, regressor=LinearRegression()).fit(hopper_data())
    with pytest.raises(ValueError, match=f"ny=2, nu=2; the model has ny={ny}, nu={nu}"):
        narx_transition(model, hopper_keep_hopping().lags)


def test_bad_narx_states_are_named():
    with pytest.raises(ValueError, match="nu must be an integer >= 1"):
        NARXLags(ny=2, nu=0)
    with pytest.raises(ValueError, match="ny >= 2"):
        hopper_keep_hopping(ny=1)


def test_a_task_without_lags_or_success_test_is_named():
    with pytest.raises(ValueError, match="no lags"):
        hopper_study([0], task=dataclasses.replace(hopper_keep_hopping(), lags=None))
    task = dataclasses.replace(mobile_robot_goal(n_points=SMALL), success=None)
    with pytest.raises(ValueError, match="no success test"):
        mobile_robot_study([0], task=task, starts=MOBILE_ROBOT_STARTS[:1],
                           regressor=DummyRegressor())
    with pytest.raises(ValueError, match="3 columns"):
        NARXLags().regressor(np.zeros((4, 2)), np.zeros((4, 1)))
    with pytest.raises(AttributeError, match="not fitted"):
        narx_transition(NARXModel(), NARXLags())
    with pytest.raises(TypeError, match="NARXTask"):
        hopper_rollout(lambda z: np.zeros((1, 1)), mobile_robot_goal())
    with pytest.raises(ValueError, match="rng"):
        hopper_rollout(lambda z: np.zeros((1, 1)), hopper_keep_hopping(), noise_std=0.01)


# ------------------------------------------------------------------ hopper
def test_hopper_rollout_feeds_the_policy_the_measured_lags_and_a_passive_robot_fails():
    task = hopper_keep_hopping()
    seen = []

    def passive(z):
        seen.append(z[0].copy())
        return np.zeros((1, 1))

    ro = hopper_rollout(passive, task)
    X = Hopper().simulate(task.system_start, np.zeros((task.horizon, 1)))
    np.testing.assert_allclose(ro.X[:, 0], X[:, 0])
    np.testing.assert_allclose(ro.X[1:, 1], np.diff(X[:, 0]))
    np.testing.assert_allclose(np.asarray(seen), ro.X[:-1])
    assert np.all(ro.rewards <= 0) and not task.success(ro.X)


def test_hopper_study_records_are_json_safe():
    task = hopper_keep_hopping(n_points=(21, 11), n_actions=3, duration=1.0)
    reference = NARXModel(ny=2, nu=2, regressor=LinearRegression()).fit(hopper_data(4.0, 1))
    records = hopper_study([0], duration=2.0, task=task, regressor=LinearRegression(),
                           reference=reference)
    rec = json.loads(json.dumps(records))[0]
    assert {"success", "ratio", "vi_seconds", "sweeps", "n_clipped", "return_passive",
            "apexes"} <= set(rec)
    assert rec["return_learned"] < 0 and rec["ratio"] > 0
