"""Registered gymnasium tasks, action spaces and recognised angles against the real envs."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

gymnasium = pytest.importorskip("gymnasium")

import symid.mbrl  # noqa: E402,F401 -- registers symid/CartPoleSwingUp-v0
from symid.control import (  # noqa: E402
    ADAPTERS,
    ENV_TASKS,
    ObservationAdapter,
    angle_adapter,
    env_actions,
    make_env,
    recognised_angles,
)

MUJOCO = {"InvertedPendulum-v5", "InvertedDoublePendulum-v5"}


def _make(env_id):
    if env_id in MUJOCO:
        pytest.importorskip("mujoco")
    return make_env(env_id)


def _random_transitions(env, n_episodes, seed):
    """Rows ``(obs, action, next_obs, reward, terminated)`` of random-action episodes."""
    env.action_space.seed(seed)
    rows = []
    for episode in range(n_episodes):
        obs, _ = env.reset(seed=seed + episode)
        done = False
        while not done:
            action = env.action_space.sample()
            nxt, r, terminated, truncated, _ = env.step(action)
            rows.append((obs, np.asarray(action, dtype=float).reshape(-1), nxt, r, terminated))
            obs, done = nxt, terminated or truncated
    return rows


@pytest.mark.parametrize("env_id", sorted(ENV_TASKS))
def test_registered_reward_and_termination_are_the_envs(env_id):
    env = _make(env_id)
    task, adapter = ENV_TASKS[env_id], ADAPTERS[env_id]
    rows = _random_transitions(env, 8 if env_id != "MountainCarContinuous-v0" else 1, seed=3)
    X = adapter(np.array([r[0] for r in rows]))
    U = np.array([r[1] for r in rows])
    Xn = adapter(np.array([r[2] for r in rows]))
    rewards = np.array([r[3] for r in rows])
    ended = np.array([r[4] for r in rows])
    # the double pendulum's tip is the simulator's site, one forward pass behind: 1e-3
    np.testing.assert_allclose(task.reward(X, U, Xn), rewards, atol=1e-3)
    if task.terminal is None:
        assert not ended.any()
    else:
        np.testing.assert_array_equal(task.terminal(Xn), ended)
    assert task.horizon >= 10 and np.isfinite(task.solved)


def test_mountain_car_goal_is_terminal_and_rewarded():
    task = ENV_TASKS["MountainCarContinuous-v0"]
    Xn = np.array([[0.5, 0.01], [0.5, -0.01], [0.3, 0.05]])
    assert task.terminal(Xn).tolist() == [True, False, False]
    r = task.reward(Xn, np.array([[1.0]] * 3), Xn)
    np.testing.assert_allclose(r, [99.9, -0.1, -0.1])


@pytest.mark.parametrize("env_id", sorted(ADAPTERS))
def test_adapter_states_have_names_bounds_and_periodicity(env_id):
    env = _make(env_id)
    adapter = ADAPTERS[env_id]
    obs, _ = env.reset(seed=0)
    state = adapter(obs)
    n = len(adapter.state_names)
    assert state.shape == (n,) and len(adapter.periodic) == len(adapter.bounds) == n
    assert adapter(np.stack([obs, obs])).shape == (2, n)
    for name, wrap in zip(adapter.state_names, adapter.periodic, strict=True):
        if wrap:
            assert -np.pi <= state[adapter.state_names.index(name)] <= np.pi


# ------------------------------------------------------------------ action spaces
def test_discrete_actions_are_integers_for_the_env():
    env = make_env("CartPole-v1")
    actions = env_actions(env.action_space)
    assert actions.discrete and actions.values.ravel().tolist() == [0.0, 1.0]
    for u in (-3.0, 0.2, 0.7, 5.0):
        a = actions.to_env(np.array([u]))
        assert isinstance(a, int) and env.action_space.contains(a)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(-10, 10), min_size=1, max_size=1))
def test_box_actions_are_clipped_into_the_box(u):
    env = make_env("Pendulum-v1")
    actions = env_actions(env.action_space)
    a = actions.to_env(np.array(u))
    assert a.shape == env.action_space.shape and -2.0 <= a[0] <= 2.0


def test_unbounded_box_takes_the_logged_range_and_other_spaces_are_refused():
    box = gymnasium.spaces.Box(-np.inf, np.inf, (1,))
    with pytest.raises(ValueError, match="unbounded"):
        env_actions(box)
    assert env_actions(box, np.array([[-0.5], [2.0]])).bounds.tolist() == [[-0.5, 2.0]]
    with pytest.raises(ValueError, match="MultiBinary"):
        env_actions(gymnasium.spaces.MultiBinary(2))
    with pytest.raises(ValueError, match="n_actions must be >= 1"):
        env_actions(gymnasium.spaces.Box(-1, 1, (1,))).grid(0)


# ------------------------------------------------------------------ recognised angles
@settings(max_examples=40, deadline=None)
@given(st.integers(0, 3), st.integers(1, 4), st.integers(0, 2**31 - 1))
def test_recognised_angles_find_the_cos_sin_pairs(position, n_other, seed):
    rng = np.random.default_rng(seed)
    theta = rng.uniform(-np.pi, np.pi, 80)
    other = rng.normal(size=(80, n_other)) * 3
    columns = list(other.T)
    position = min(position, len(columns))
    columns[position:position] = [np.cos(theta), np.sin(theta)]
    obs = np.stack(columns, axis=1)
    assert recognised_angles(obs) == [(position, position + 1)]
    raw = ObservationAdapter(tuple(f"o{j}" for j in range(obs.shape[1])),
                             (False,) * obs.shape[1], (None,) * obs.shape[1])
    adapter = angle_adapter(raw, recognised_angles(obs))
    states = adapter(obs)
    assert states.shape == (80, n_other + 1) and adapter.angles == [
        f"theta_{position}_{position + 1}"]
    np.testing.assert_allclose(states[:, position], theta, atol=1e-12)


def test_constant_and_unit_norm_but_unrelated_columns_are_not_angles():
    obs = np.column_stack([np.ones(30), np.zeros(30), np.linspace(0, 1, 30)])
    assert recognised_angles(obs) == []
    x = np.linspace(0.1, 0.9, 30)
    assert recognised_angles(np.column_stack([x, x])) == []
    assert recognised_angles(np.empty((0, 3))) == []


def test_a_registered_planner_is_what_auto_takes_and_is_a_known_one():
    from symid.mbrl import PLANNERS, PlannerSettings

    for task in ENV_TASKS.values():
        assert task.planner is None or task.planner in set(PLANNERS) - {"auto"}
    auto = PlannerSettings("auto")
    assert auto.resolved(6, "ilqr") == "ilqr"
    assert auto.resolved(6) == "mppi" and auto.resolved(2) == "value-iteration"
    assert PlannerSettings("mppi").resolved(6, "ilqr") == "mppi"      # the user's choice wins
