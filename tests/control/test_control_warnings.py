"""Silent failures of symid control made visible: ControlWarning on small fake envs."""

import subprocess
import sys
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.linear_model import LinearRegression
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import PolynomialFeatures

gymnasium = pytest.importorskip("gymnasium")

from symid.cli import main  # noqa: E402
from symid.control import (  # noqa: E402
    ControlWarning,
    EnvEvaluation,
    Grid,
    evaluate_env_policy,
    value_iteration,
)
from symid.control._diagnostics import reward_state_spread  # noqa: E402
from symid.dynamics import Predictor  # noqa: E402
from symid.mbrl import learn_env_policy  # noqa: E402

SMALL = dict(n_samples=60, grid_points=15, n_actions=5)


def quadratic():
    """Exact for the fake envs below (linear dynamics, quadratic rewards): no SR, no luck."""
    return make_pipeline(PolynomialFeatures(2), LinearRegression())


class Drift(gymnasium.Env):
    """``x' = clip(x + 0.1 a)`` on [-1, 1]; truncated after 50 steps.

    ``reward`` is ``"state"`` (``-x^2``), ``"action"`` (``-0.1 a^2``, as
    MountainCarContinuous before the goal) or ``"none"`` (always 0); with ``fall`` an
    episode terminates when ``|x| > fall``.
    """

    observation_space = gymnasium.spaces.Box(-1.0, 1.0, (1,), dtype=np.float64)
    action_space = gymnasium.spaces.Box(-1.0, 1.0, (1,), dtype=np.float64)
    dt = 0.1

    def __init__(self, reward="state", fall=None):
        self.reward, self.fall = reward, fall

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self._x, self._k = self.np_random.uniform(-0.2, 0.2, 1), 0
        return self._x.copy(), {}

    def step(self, action):
        a = float(np.asarray(action).reshape(-1)[0])
        self._x, self._k = np.clip(self._x + 0.1 * a, -1.0, 1.0), self._k + 1
        r = {"state": -float(self._x[0] ** 2), "action": -0.1 * a * a, "none": 0.0}[self.reward]
        terminated = self.fall is not None and abs(self._x[0]) > self.fall
        return self._x.copy(), r, bool(terminated), self._k >= 50, {}


def control_warnings(fn, *args, **kwargs):
    """``fn``'s result and the messages of the ControlWarnings it raised."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = fn(*args, **kwargs)
    return result, [str(w.message) for w in caught if issubclass(w.category, ControlWarning)]


# ------------------------------------------------------------------ through the library
@pytest.mark.parametrize("reward", ["action", "none"])
def test_reward_without_a_state_signal_is_reported(reward):
    result, messages = control_warnings(learn_env_policy, Drift(reward), seed=0,
                                        regressor=quadratic(), **SMALL)
    constant = [m for m in messages if "reward model is constant" in m]
    assert len(constant) == 1 and "--samples" in constant[0] and "visited states" in constant[0]
    flat = [m for m in messages if "flat value function" in m]
    assert len(flat) == 1 and "1 sweep " in flat[0]
    assert result.value_iteration.n_sweeps == 1


def test_a_state_dependent_reward_on_a_truncating_env_gives_no_warning():
    result, messages = control_warnings(learn_env_policy, Drift("state"), seed=0,
                                        regressor=quadratic(), **SMALL)
    assert messages == []
    assert not result.terminated.any()
    _, messages = control_warnings(evaluate_env_policy, Drift("state"), result.policy,
                                   episodes=3, seed=0)
    assert messages == []


@pytest.mark.parametrize("n_samples", [40, 400])
def test_termination_learned_from_few_examples_is_reported(n_samples):
    result, messages = control_warnings(learn_env_policy, Drift("state", fall=0.25), seed=0,
                                        regressor=quadratic(), grid_points=15, n_actions=5,
                                        n_samples=n_samples)
    ended = int(result.terminated.sum())
    assert ended >= 1 and result.termination_source == f"learned from {ended} terminations"
    few = [m for m in messages if "learned from only" in m]
    assert bool(few) == (ended < 5)
    if few:
        assert f"only {ended} terminal transition(s) among {n_samples}" in few[0]


def test_a_policy_worse_than_random_actions_is_reported():
    def away(obs):                                  # drives x to the edge: reward -x^2
        return np.sign(np.asarray(obs, dtype=float).reshape(-1)[:1] + 1e-9)

    evaluation, messages = control_warnings(evaluate_env_policy, Drift("state"), away,
                                            episodes=4, seed=1)
    assert evaluation.worse_than_random and evaluation.mean < evaluation.random_mean
    (message,) = messages
    assert "worse than" in message and "random actions over 4 episode(s)" in message

    def toward(obs):
        return -np.sign(np.asarray(obs, dtype=float).reshape(-1)[:1])

    evaluation, messages = control_warnings(evaluate_env_policy, Drift("state"), toward,
                                            episodes=4, seed=1)
    assert not evaluation.worse_than_random and messages == []


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-100, 100), min_size=1, max_size=8), st.floats(0, 50),
       st.integers(0, 2**31))
def test_a_policy_never_worse_episode_by_episode_is_never_flagged(random, gain, seed):
    random = np.array(random)
    extra = np.random.default_rng(seed).uniform(0, gain, len(random))
    assert not EnvEvaluation(random + extra, random).worse_than_random
    assert EnvEvaluation(random - 1.0 - extra, random).worse_than_random


class _Affine:
    """``predict(Z) = Z @ w`` (a reward model over ``(x, u)`` rows)."""

    def __init__(self, w):
        self.w = np.asarray(w, dtype=float)

    def predict(self, Z):
        return np.asarray(Z)[:, :len(self.w)] @ self.w


@settings(max_examples=40, deadline=None)
@given(st.floats(-10, 10).filter(lambda c: abs(c) > 1e-3), st.floats(-10, 10))
def test_state_spread_is_zero_exactly_when_the_reward_ignores_the_state(state_gain, action_gain):
    states = np.linspace(-1, 1, 7)[:, None]
    actions = np.array([[-1.0], [0.0], [1.0]])
    model = Predictor(_Affine([state_gain, action_gain]), ["x", "u"])
    spread, scale = reward_state_spread(model, states, actions, np.zeros(7))
    assert spread == pytest.approx(2 * abs(state_gain)) and scale >= spread
    action_only = Predictor(_Affine([0.0, action_gain]), ["x", "u"])
    assert reward_state_spread(action_only, states, actions, np.zeros(7))[0] == 0.0


def test_value_iteration_on_a_state_free_reward_warns_flat():
    grid = Grid([(-1.0, 1.0)], 9)
    with pytest.warns(ControlWarning, match="flat value function"):
        value_iteration(lambda X, U: X + 0.1 * U, lambda X, U, Xn: -U[:, 0] ** 2, grid,
                        [-1.0, 0.0, 1.0], 0.9)
    with warnings.catch_warnings():
        warnings.simplefilter("error", ControlWarning)
        value_iteration(lambda X, U: X + 0.1 * U, lambda X, U, Xn: -X[:, 0] ** 2, grid,
                        [-1.0, 0.0, 1.0], 0.9)


# ------------------------------------------------------------------ through the command
@pytest.fixture
def falling_env_id():
    env_id = "SymidTestFalling-v0"
    gymnasium.register(env_id, entry_point=Drift, kwargs={"fall": 0.25, "reward": "none"},
                       max_episode_steps=50)
    yield env_id
    gymnasium.registry.pop(env_id, None)


def test_cli_prints_each_warning_on_one_line(falling_env_id, capsys):
    code = main(["control", f"gym:{falling_env_id}", "--samples", "40", "--quick",
                 "--episodes", "2", "--grid", "9", "--actions", "3"])
    captured = capsys.readouterr()
    assert code == 0 and "mean return" in captured.out
    assert "termination: learned from" in captured.out
    lines = [line for line in captured.err.splitlines() if line.startswith("warning:")]
    assert any("reward model is constant" in line or "learned from only" in line
               for line in lines)
    assert "warning:" not in captured.out and "ControlWarning" not in captured.err


def test_real_cli_warns_that_mountain_car_data_shows_no_reward():
    proc = subprocess.run([sys.executable, "-m", "symid", "control",
                           "gym:MountainCarContinuous-v0", "--quick", "--samples", "60",
                           "--reward", "learn",
                           "--episodes", "1", "--grid", "9", "--actions", "3", "--quiet"],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    warned = [line for line in proc.stderr.splitlines() if line.startswith("warning:")]
    assert any("reward model is constant" in line for line in warned), proc.stderr
    assert "Traceback" not in proc.stderr and "mean return" in proc.stdout


@pytest.mark.parametrize("quiet", [False, True])
def test_cli_compile_notice_goes_to_stderr_unless_quiet(falling_env_id, quiet, monkeypatch,
                                                        capsys):
    import symid.cli._progress as cli_progress

    monkeypatch.setattr(cli_progress, "needs_compiling", lambda engine="SNGP": True)
    args = ["control", f"gym:{falling_env_id}", "--samples", "40", "--quick", "--episodes",
            "1", "--grid", "9", "--actions", "3"]
    assert main(args + (["--quiet"] if quiet else [])) == 0
    captured = capsys.readouterr()
    assert ("SNGP: compiling the engine, once" in captured.err) is not quiet
    assert "compiling" not in captured.out
    assert "warning:" in captured.err                  # --quiet never hides the warnings
