"""symid.mbrl: the episodic loop, rewards as expressions, learned and given termination."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.linear_model import LinearRegression
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import PolynomialFeatures

gymnasium = pytest.importorskip("gymnasium")

from symid.control import evaluate_env_policy  # noqa: E402
from symid.mbrl import (  # noqa: E402
    PlannerSettings,
    StateBounds,
    TerminationModel,
    learn_env_policy,
    learn_episodic,
    plot_learning_curve,
    reward_expression,
)

SMALL_MPPI = PlannerSettings("mppi", horizon=10, n_samples=64)
"""A short, light MPPI: the test models are scikit-learn pipelines (no compiled rollouts)."""


EXACT = "discrete"
"""The envs below are discrete maps: the discrete form is exact, and one form is one fit
(``dynamics="auto"`` fits both; the scikit-learn models' RK4 rollouts are slow)."""


def quadratic():
    """Exact for the env below (linear dynamics): no SR, no luck."""
    return make_pipeline(PolynomialFeatures(2), LinearRegression())


class Cart(gymnasium.Env):
    """``p' = p + 0.1 v``, ``v' = v + 0.1 a``; reward ``-p^2``; ends when ``|p| > 1``."""

    observation_space = gymnasium.spaces.Box(-5.0, 5.0, (2,), dtype=np.float64)
    action_space = gymnasium.spaces.Box(-1.0, 1.0, (1,), dtype=np.float64)
    dt = 0.1
    push = 0.1

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self._x, self._k = np.array([self.np_random.uniform(-0.6, 0.6), 0.0]), 0
        return self._x.copy(), {}

    def step(self, action):
        a = float(np.asarray(action).reshape(-1)[0])
        p, v = self._x
        self._x, self._k = np.array([p + 0.1 * v, v + self.push * a]), self._k + 1
        fell = abs(self._x[0]) > 1.0
        return self._x.copy(), -float(self._x[0] ** 2), bool(fell), self._k >= 40, {}


class Shuttle(Cart):
    """The cart with two discrete actions: push left (0) or right (1)."""

    action_space = gymnasium.spaces.Discrete(2)

    def step(self, action):
        return super().step(2.0 * int(action) - 1.0)


# ------------------------------------------------------------------ the loop
def test_episodic_learning_keeps_its_budget_and_curve():
    result = learn_episodic(Cart(), max_steps=150, n_random=50, seed=0, regressor=quadratic(),
                            dynamics=EXACT, planner=SMALL_MPPI, eval_episodes=2,
                            episode_steps=40)
    steps = [p.steps for p in result.curve]
    assert steps[0] == 50 and steps == sorted(steps) and steps[-1] == result.log.n_steps <= 150
    # episodes of at most 40 steps, refits after at least 50 new ones (or the budget's end)
    gaps = np.diff(steps)
    assert np.all(gaps[:-1] >= 50) and np.all(gaps > 0)
    assert all(len(p.returns) == 2 and p.plan_ms > 0 and p.first_ms > 0 for p in result.curve)
    assert result.solved is None and result.steps_to_solve is None  # no registered score
    assert result.final_return > -5.0          # the cart is kept near 0 (random: about -12)
    ax = plot_learning_curve(result)
    assert ax.get_xlabel() == "training steps"


def test_episodic_learning_stops_when_solved_and_same_seed_same_curve():
    runs = [learn_episodic(Cart(), max_steps=400, n_random=50, seed=1, regressor=quadratic(),
                           dynamics=EXACT,
                           planner=SMALL_MPPI, solved=-3.0, episode_steps=40) for _ in range(2)]
    first = runs[0]
    assert first.steps_to_solve is not None and first.curve[-1].mean >= -3.0
    assert [p.steps for p in first.curve] == [p.steps for p in runs[1].curve]
    np.testing.assert_array_equal([p.mean for p in first.curve],
                                  [p.mean for p in runs[1].curve])


def test_discrete_actions_through_the_loop():
    result = learn_episodic(Shuttle(), max_steps=120, n_random=60, seed=0,
                            regressor=quadratic(), dynamics=EXACT, episode_steps=40)
    assert result.final.planner == "value-iteration" and result.final.policy.actions.discrete
    action = result.policy(np.array([0.5, 0.0]))
    assert isinstance(action, int) and action in (0, 1)


@pytest.mark.parametrize("kwargs, match", [
    ({"n_random": 5}, "n_random must be >= 10"),
    ({"n_random": 500}, r"n_random must be >= 10 and <= max_steps \(300\)"),
    ({"eval_episodes": 0}, "eval_episodes must be >= 1"),
    ({"exploration": 1.5}, "exploration must be in"),
    ({"min_new_steps": 0}, "min_new_steps must be >= 1"),
])
def test_bad_loop_settings_are_named(kwargs, match):
    with pytest.raises(ValueError, match=match):
        learn_episodic(Cart(), **{"max_steps": 300, **kwargs})


# ------------------------------------------------------------------ termination
class Wobbly(Cart):
    """The cart pushed five times harder: random actions often leave ``|p| <= 1``."""

    push = 0.5


def test_learned_termination_finds_the_envs_bound():
    result = learn_env_policy(Wobbly(), n_samples=400, seed=0, regressor=quadratic(),
                              dynamics=EXACT,
                              grid_points=15, n_actions=5)
    ends = result.termination
    assert isinstance(ends, TerminationModel) and ends.n_terminated >= 5
    p = np.linspace(-1.5, 1.5, 61)
    X = np.column_stack([p, np.zeros_like(p)])
    far = np.abs(p) > 1.2
    near = np.abs(p) < 0.8
    assert np.all(ends(X)[far]) and not np.any(ends(X)[near])
    assert "terminal" in ends.rules() and "p" not in ends.states   # named o0, o1
    assert ends(np.array([[np.nan, 0.0]])).tolist() == [True]


def test_given_bounds_are_used_and_checked():
    result = learn_env_policy(Cart(), n_samples=60, seed=0, regressor=quadratic(), dynamics=EXACT,
                              grid_points=15, n_actions=5, terminal={"o0": (-1.0, 1.0)})
    assert isinstance(result.termination, StateBounds)
    assert result.termination_source == "given bounds"
    with pytest.raises(ValueError, match=r"unknown state\(s\) \['x'\]"):
        StateBounds(["o0"], {"x": (0, 1)})
    with pytest.raises(ValueError, match="low 1.0 must be below high 0.0"):
        StateBounds(["o0"], {"o0": (1, 0)})
    assert StateBounds(["o0"], {"o0": (None, 1)})(np.array([[-9.0], [2.0]])).tolist() == [
        False, True]


# ------------------------------------------------------------------ rewards
@settings(max_examples=30, deadline=None)
@given(st.floats(-3, 3), st.floats(-3, 3), st.floats(-3, 3))
def test_reward_expression_computes_what_it_says(x, u, x_next):
    r = reward_expression("-(x_next**2) - 0.1*u**2 + cos(x)", ["x"], ["u"])
    got = r(np.array([[x]]), np.array([[u]]), np.array([[x_next]]))[0]
    assert got == pytest.approx(-(x_next ** 2) - 0.1 * u ** 2 + np.cos(x), rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("text, match", [
    ("__import__('os')", "reward expression"),
    ("y + 1", "y"),
    ("x +", "reward expression"),
])
def test_reward_expressions_are_parsed_never_evaluated(text, match):
    with pytest.raises(ValueError, match=match):
        reward_expression(text, ["x"], ["u"])


def test_a_given_reward_replaces_the_learned_one():
    result = learn_env_policy(Cart(), n_samples=60, seed=0, regressor=quadratic(), dynamics=EXACT,
                              grid_points=15, n_actions=5, reward="-(o0_next**2)")
    assert result.reward.source == "expression" and result.reward_model is None
    assert result.reward_rmse() < 1e-12                 # the env's reward exactly
    with pytest.raises(TypeError, match="reward must be"):
        learn_env_policy(Cart(), n_samples=60, regressor=quadratic(), dynamics=EXACT, reward=3.0)


# ------------------------------------------------------------------ planners
def test_ilqr_planner_on_the_learned_model_keeps_the_cart_near_zero():
    result = learn_env_policy(Cart(), n_samples=200, seed=0, regressor=quadratic(), dynamics=EXACT,
                              planner="ilqr", reward="-(o0_next**2)", horizon=10)
    assert result.planner == "ilqr"
    evaluation = evaluate_env_policy(Cart(), result.policy, episodes=2, seed=0, max_steps=20)
    assert evaluation.mean > evaluation.random_mean and evaluation.mean > -1.5


def test_ilqr_refuses_discrete_actions():
    with pytest.raises(ValueError, match="'ilqr' needs a Box action space"):
        learn_env_policy(Shuttle(), n_samples=60, regressor=quadratic(),
                         dynamics=EXACT, planner="ilqr")


class Deaf(Cart):
    """The cart with no push at all: nothing the actions do shows in the data."""

    push = 0.0


def test_models_that_ignore_the_actions_are_reported_and_explored_at_random():
    from symid.control import ControlWarning

    with pytest.warns(ControlWarning, match="do not depend on the actions"):
        result = learn_episodic(Deaf(), max_steps=150, n_random=50, seed=0,
                                regressor=quadratic(), dynamics=EXACT, planner=SMALL_MPPI,
                                episode_steps=40)
    assert result.final.inputs_ignored
    trained = np.concatenate([e.actions for e in result.log.episodes[2:]]).ravel()
    assert trained.std() > 0.4                 # uniform on [-1, 1]: 0.58; planner + noise: less
