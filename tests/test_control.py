"""symid.control: grids, interpolation, value iteration, greedy policy, rollouts, tasks."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from symid.control import (
    GreedyPolicy,
    Grid,
    pendulum_swing_up,
    rollout,
    upright_for,
    value_iteration,
)


# ------------------------------------------------------------------ grid
@settings(max_examples=50, deadline=None)
@given(st.floats(-5, 5), st.floats(-5, 5), st.floats(-5, 5))
def test_interpolation_is_exact_for_multilinear_functions(a, b, c):
    grid = Grid([(-1.0, 2.0), (0.0, 1.0)], (7, 5))

    def f(P):
        return a + b * P[:, 0] + c * P[:, 1] + a * b * P[:, 0] * P[:, 1]

    rng = np.random.default_rng(0)
    X = rng.uniform([-1, 0], [2, 1], size=(50, 2))
    np.testing.assert_allclose(grid.locate(X)(f(grid.points)), f(X), atol=1e-9)


def test_weights_are_a_partition_of_unity_and_grid_points_are_reproduced():
    grid = Grid([(-np.pi, np.pi), (-3.0, 3.0)], (12, 9), periodic=(True, False))
    where = grid.locate(grid.points)
    np.testing.assert_allclose(where.weight.sum(axis=1), 1.0)
    values = np.arange(grid.n_total, dtype=float)
    np.testing.assert_allclose(where(values), values)


def test_periodic_dimension_wraps():
    grid = Grid([(-np.pi, np.pi)], 8, periodic=(True,))
    values = np.cos(grid.points[:, 0])
    a = grid.locate([[np.pi - 0.1]])(values)
    b = grid.locate([[-np.pi - 0.1]])(values)
    c = grid.locate([[3 * np.pi - 0.1]])(values)
    assert a == pytest.approx(b) and a == pytest.approx(c)
    # between the last point and the first (across the seam) the weights mix both
    where = grid.locate([[np.pi - 1e-3]])
    assert set(where.index[0][where.weight[0] > 1e-6]) == {0, 7}


def test_points_outside_or_non_finite_are_clipped_and_counted():
    grid = Grid([(0.0, 1.0), (0.0, 1.0)], (3, 3))
    where = grid.locate([[2.0, 0.5], [0.5, 0.5], [np.nan, 0.5], [np.inf, -np.inf]])
    assert where.n_clipped == 1 and where.n_nonfinite == 2
    assert np.all(np.isfinite(where.weight))
    np.testing.assert_allclose(grid.clip([[2.0, -1.0]]), [[1.0, 0.0]])


@pytest.mark.parametrize("kwargs, match", [
    ({"bounds": [(0, 1)], "n_points": 1}, "at least 2"),
    ({"bounds": [(0, 1)], "n_points": 2, "periodic": (True,)}, "at least 3"),
    ({"bounds": [(1, 1)], "n_points": 4}, "hi > lo"),
    ({"bounds": [], "n_points": 4}, "at least one dimension"),
])
def test_bad_grids_are_named(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Grid(**kwargs)


# ------------------------------------------------------------------ value iteration
def chain():
    """A 1-D walk on 0..10 with reward 1 at the right end: V is known in closed form."""
    grid = Grid([(0.0, 10.0)], 11)

    def step(X, U):
        return np.clip(X + U, 0.0, 10.0)

    def reward(X, U, Xn):
        return (Xn[:, 0] >= 10.0).astype(float)

    return grid, step, reward


def test_value_iteration_matches_the_closed_form_on_a_chain():
    grid, step, reward = chain()
    res = value_iteration(step, reward, grid, [-1.0, 0.0, 1.0], gamma=0.9, tol=1e-10)
    assert res.converged
    x = grid.points[:, 0]
    # from x the goal is reached after 10 - x steps, then reward 1 forever
    expected = 0.9 ** np.maximum(10 - x - 1, 0) / (1 - 0.9)
    expected[-1] = 1 / (1 - 0.9)
    np.testing.assert_allclose(res.V, expected, rtol=1e-8)
    assert np.all(res.actions[res.policy[:-1], 0] == 1.0)


def test_nonfinite_model_never_makes_v_nan():
    grid, _, reward = chain()

    def broken(X, U):
        out = X + U
        out[::3] = np.nan
        out[1::5] = np.inf
        return out

    res = value_iteration(broken, reward, grid, [-1.0, 1.0], gamma=0.9)
    assert np.all(np.isfinite(res.V)) and res.n_nonfinite > 0


@pytest.mark.parametrize("actions", [[], np.zeros((0, 1))])
def test_empty_action_set_is_an_error(actions):
    grid, step, reward = chain()
    with pytest.raises(ValueError, match="action set is empty"):
        value_iteration(step, reward, grid, actions)


def test_bad_gamma_is_named():
    grid, step, reward = chain()
    with pytest.raises(ValueError, match="gamma"):
        value_iteration(step, reward, grid, [1.0], gamma=1.0)


def test_greedy_policy_walks_to_the_goal():
    grid, step, reward = chain()
    res = value_iteration(step, reward, grid, [-1.0, 0.0, 1.0], gamma=0.9)
    pol = GreedyPolicy(res, step, reward, actions=[-1.0, -0.5, 0.0, 0.5, 1.0])
    ro = rollout(step, pol, [2.0], 12, reward, gamma=0.9)
    assert ro.X[-1, 0] == 10.0 and ro.total >= 4.0
    assert ro.discounted == pytest.approx(float(np.sum(ro.rewards * 0.9 ** np.arange(12))))


# ------------------------------------------------------------------ tasks
def test_pendulum_reward_and_success():
    task = pendulum_swing_up()
    up = np.array([[np.pi, 0.0]])
    down = np.array([[0.0, 0.0]])
    u0 = np.zeros((1, 1))
    assert task.reward(down, u0, up)[0] == 0.0
    assert task.reward(down, u0, down)[0] == pytest.approx(-0.5 * np.pi)
    assert task.actions.shape == (41, 1) and task.gamma == 0.95 and task.horizon == 200
    X = np.zeros((30, 2))
    X[5:26, 0] = -np.pi + 0.05
    assert upright_for(X) and not upright_for(X[:20])
    with pytest.raises(ValueError, match="reward"):
        pendulum_swing_up(reward="cubic")


def test_true_pendulum_model_swings_up():
    from symid.systems import make

    pend = make("pendulum")
    task = pendulum_swing_up(n_points=(61, 61), n_actions=11)
    res = value_iteration(pend.step, task.reward, task.grid, task.actions, task.gamma)
    ro = rollout(pend.step, GreedyPolicy(res, pend.step, task.reward, task.actions), task.start,
                 task.horizon, task.reward, task.gamma)
    assert res.converged and task.success(ro.X)


# ------------------------------------------------------------------ pipelines, online loop
def test_swing_up_pipeline_reports_returns_against_the_true_model_policy():
    from symid.studies.control import swing_up_run

    def exact(seed):
        from symid.sr import SNGPRegressor

        return SNGPRegressor(population_size=60, n_epochs=3, epoch_length=300,
                             random_state=seed)

    record = swing_up_run(0, n_points=(41, 41), n_actions=9, refine=False, regressor=exact)
    assert set(record) >= {"success", "discounted", "ratio", "true_discounted", "equations"}
    assert record["discounted"] < 0 and record["true_discounted"] < 0
    assert record["ratio"] == pytest.approx(record["true_discounted"] / record["discounted"])


def test_online_learner_swaps_in_a_policy_after_min_samples():
    from symid.mbrl import OnlineLearner
    from symid.systems import make

    task = pendulum_swing_up(n_points=(41, 41), n_actions=9, duration=4.0)
    learner = OnlineLearner(make("pendulum"), task, min_samples=60, refit_every=60,
                            regressor_params={"population_size": 60, "n_epochs": 3,
                                              "epoch_length": 300},
                            synchronous=True)
    out = learner.run(duration=10.0, stop_on_success=False)
    assert out.swaps and out.swaps[0].n_samples == 60
    # submitted when the 60th sample is logged, installed at the next sample
    assert out.swaps[0].sim_time == pytest.approx(61 * 0.05)
    assert [s.n_samples for s in out.swaps] == sorted(s.n_samples for s in out.swaps)
    assert [e["end"] for e in out.episodes] == pytest.approx([4.0, 8.0, 10.0])
    assert all(e["controlled"] for e in out.episodes)   # the policy came at 3.05 s
    if out.first_success is not None:
        assert out.first_success > out.swaps[0].sim_time
    assert out.X.shape[1] == 2 and len(out.U) == 200
    assert out.sim_seconds == pytest.approx(10.0)


def test_online_learner_with_a_worker_process_installs_its_policy():
    from symid.mbrl import OnlineLearner
    from symid.systems import make

    task = pendulum_swing_up(n_points=(21, 21), n_actions=5, duration=5.0)
    learner = OnlineLearner(make("pendulum"), task, speed=10.0, min_samples=40,
                            regressor_params={"population_size": 30, "n_epochs": 1,
                                              "epoch_length": 100})
    out = learner.run(duration=600.0, stop_on_success=False, max_swaps=1)
    assert out.swaps, "the worker's policy never arrived"
    assert out.swaps[0].sim_time >= 40 * 0.05 and len(out.swaps) == 1
    assert out.sim_seconds < 600.0       # it stopped at the swap


def test_online_learner_bad_settings_are_named():
    from symid.mbrl import OnlineLearner
    from symid.systems import make

    with pytest.raises(ValueError, match="speed"):
        OnlineLearner(make("pendulum"), pendulum_swing_up(), speed=0)
    with pytest.raises(ValueError, match="refit_every"):
        OnlineLearner(make("pendulum"), pendulum_swing_up(), refit_every=0)


def test_online_learner_names_a_task_without_success_test():
    import dataclasses

    from symid.mbrl import OnlineLearner, OnlineResult
    from symid.systems import make

    task = dataclasses.replace(pendulum_swing_up(), success=None)
    learner = OnlineLearner(make("pendulum"), task)
    out = OnlineResult(first_success=None)
    # a controlled episode ends: it is tested for success
    with pytest.raises(ValueError, match="no success test"):
        learner._close_episode(out, [task.start], 0, 0.05, controlled=True)
    assert learner._close_episode(out, [task.start], 0, 0.05, controlled=False) is None


def test_pendulum_prior_holds_for_the_true_pendulum():
    from symid.data import wrap_angle
    from symid.prior import data_bounds, pendulum_prior
    from symid.systems import make

    pend = make("pendulum")
    names = ["alpha", "omega", "u"]
    bounds = data_bounds(np.array([[-3.0, -5.0, -2.0], [3.0, 5.0, 2.0]]), names)
    for j, state in enumerate(["alpha", "omega"]):
        samples = pendulum_prior()[state].samples(names, bounds, seed=0)

        def true_next(X, j=j):
            nxt = pend.step(X[:, :2], X[:, 2:])[:, j]
            # the models' angle target is continuous: alpha + the wrapped change
            return X[:, 0] + wrap_angle(nxt - X[:, 0]) if j == 0 else nxt

        assert samples.violation(true_next) < 1e-9


def test_swing_up_with_the_physics_aware_learner_runs_and_reports_it():
    from symid.studies.control import swing_up_run

    def small(seed):
        from symid.sr import BOSNGPRegressor

        return BOSNGPRegressor(n_models=6, population_size=40, n_iterations=8,
                               n_generations=3, n_mixing_generations=2, random_state=seed)

    record = swing_up_run(1, n_points=(31, 31), n_actions=5, refine=False,
                          learner="bosngp-equilibria", regressor=small)
    assert record["learner"] == "bosngp-equilibria" and record["discounted"] < 0
    with pytest.raises(ValueError, match="unknown learner"):
        swing_up_run(1, learner="gp")


def test_value_iteration_stops_at_terminal_states():
    """On a line with a goal at the right end (reward 10 on reaching it, -1 per step), V
    counts the steps to the goal; without the terminal test it would keep collecting."""
    grid = Grid([(0.0, 1.0)], 11)
    step = lambda X, U: np.clip(X + 0.1 * U, 0.0, 1.0)                   # noqa: E731
    goal = lambda Xn: Xn[:, 0] >= 1.0 - 1e-9                               # noqa: E731
    reward = lambda X, U, Xn: np.where(goal(Xn), 10.0, -1.0)               # noqa: E731
    result = value_iteration(step, reward, grid, [-1.0, 1.0], gamma=0.9, terminal=goal)
    k = np.round((1.0 - grid.points[:, 0]) / 0.1).astype(int)             # steps to the goal
    expected = np.where(k == 0, 10.0,
                        -(1 - 0.9 ** (k - 1)) / (1 - 0.9) + 0.9 ** (k - 1) * 10.0)
    np.testing.assert_allclose(result.V, expected, atol=1e-5)
    policy = GreedyPolicy(result, step, reward, terminal=goal)
    assert np.all(policy(grid.points[:-1]) == 1.0)
