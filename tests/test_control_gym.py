"""symid.control on gymnasium envs: adapters, space checks, learned policies, ``symid control``."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

gymnasium = pytest.importorskip("gymnasium")

from symid.cli import main  # noqa: E402
from symid.control import ADAPTERS, evaluate_env_policy, observation_adapter  # noqa: E402
from symid.mbrl import collect_transitions, learn_env_policy  # noqa: E402
from symid.sr import SNGPRegressor  # noqa: E402

TINY = dict(grid_points=15, n_actions=5)


def tiny_regressor(seed):
    # Pendulum-v1 has no friction: at these tiny settings (200 generations) the default
    # set's ``sign`` is a distractor that cost seed 0 its model, so the trig set is given
    return SNGPRegressor(functions=("+", "-", "*", "sin", "cos"), population_size=50,
                         n_epochs=2, epoch_length=100, random_state=seed)


@pytest.fixture(scope="module")
def learned():
    """A policy learned on Pendulum-v1 with tiny settings (shared by the tests below)."""
    return learn_env_policy("Pendulum-v1", n_samples=60, seed=0, regressor=tiny_regressor(0),
                            **TINY)


class FiveDimensionalEnv(gymnasium.Env):
    """A Box env with too many state dimensions for a grid."""

    observation_space = gymnasium.spaces.Box(-1.0, 1.0, (5,), dtype=np.float64)
    action_space = gymnasium.spaces.Box(-1.0, 1.0, (1,), dtype=np.float64)
    dt = 0.1

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self._x = self.np_random.uniform(-1, 1, 5)
        return self._x.copy(), {}

    def step(self, action):
        self._x = np.clip(0.9 * self._x + 0.1 * float(action[0]), -1, 1)
        return self._x.copy(), -float(self._x @ self._x), False, False, {}


class MultiDiscreteEnv(FiveDimensionalEnv):
    action_space = gymnasium.spaces.MultiDiscrete([2, 3])


# ------------------------------------------------------------------ spaces and adapters
def test_multi_discrete_action_space_is_refused_naming_the_space():
    with pytest.raises(ValueError, match=r"action space is MultiDiscrete.*Box or Discrete"):
        learn_env_policy(MultiDiscreteEnv(), n_samples=20)


def test_discrete_observation_space_is_refused():
    with pytest.raises(ValueError, match="observation space is Discrete"):
        learn_env_policy("FrozenLake-v1", n_samples=20)


def test_unknown_env_is_a_value_error():
    with pytest.raises(ValueError, match="Nope-v9"):
        learn_env_policy("Nope-v9")


def test_too_many_state_dimensions_for_a_grid():
    with pytest.raises(ValueError, match="5 state dimensions.*fewer grid points.*'mppi'"):
        learn_env_policy(FiveDimensionalEnv(), n_samples=20, regressor=tiny_regressor(0),
                         planner="value-iteration")


def test_auto_planner_takes_mppi_beyond_two_states():
    result = learn_env_policy(FiveDimensionalEnv(), n_samples=20, regressor=tiny_regressor(0))
    assert result.planner == "mppi" and result.value_iteration is None
    action = result.policy(np.zeros(5))
    assert action.shape == (1,) and -1.0 <= action[0] <= 1.0


@settings(max_examples=50, deadline=None)
@given(st.floats(-np.pi, np.pi, exclude_max=True), st.floats(-8.0, 8.0))
def test_pendulum_adapter_round_trips_observations(theta, theta_dot):
    adapter = ADAPTERS["Pendulum-v1"]
    state = adapter([np.cos(theta), np.sin(theta), theta_dot])
    assert np.cos(state[0]) == pytest.approx(np.cos(theta), abs=1e-12)
    assert np.sin(state[0]) == pytest.approx(np.sin(theta), abs=1e-12)
    assert -np.pi <= state[0] <= np.pi and state[1] == theta_dot


def test_pendulum_adapter_gives_the_env_state():
    env = gymnasium.make("Pendulum-v1")
    adapter = observation_adapter(env)
    obs, _ = env.reset(seed=3)
    for _ in range(30):
        obs, *_ = env.step(env.action_space.sample())
        theta, theta_dot = env.unwrapped.state
        state = adapter(obs)
        assert np.angle(np.exp(1j * (state[0] - theta))) == pytest.approx(0.0, abs=1e-5)
        assert state[1] == pytest.approx(theta_dot, abs=1e-5)
    assert adapter.periodic == (True, False) and adapter.angles == ["theta"]


def test_raw_adapter_spans_the_observation_space():
    env = gymnasium.make("MountainCarContinuous-v0")
    env.spec.id, registered = "SymidUnregistered-v0", env.spec.id
    try:
        adapter = observation_adapter(env)
    finally:
        env.spec.id = registered
    assert adapter.state_names == ("o0", "o1") and adapter.periodic == (False, False)
    np.testing.assert_allclose(adapter.bounds, [(-1.2, 0.6), (-0.07, 0.07)], rtol=1e-6)
    cartpole_like = observation_adapter(FiveDimensionalEnv())
    assert cartpole_like.bounds == ((-1.0, 1.0),) * 5


def test_collected_rewards_belong_to_their_transitions():
    env = gymnasium.make("Pendulum-v1")
    data, rewards = collect_transitions(env, ADAPTERS["Pendulum-v1"], 250, seed=1)
    rows = np.concatenate([Z[:-1] for Z in data.arrays(["theta", "theta_dot", "torque"])])
    cost = rows[:, 0] ** 2 + 0.1 * rows[:, 1] ** 2 + 0.001 * rows[:, 2] ** 2
    assert len(rewards) == 250 and len(data.sequence_ids) == 2   # episodes end at 200 steps
    np.testing.assert_allclose(rewards, -cost, atol=1e-4)


# ------------------------------------------------------------------ learned policies
def test_policy_returns_finite_and_actions_in_the_box(learned):
    rng = np.random.default_rng(0)
    theta = rng.uniform(-np.pi, np.pi, 200)
    obs = np.column_stack([np.cos(theta), np.sin(theta), rng.uniform(-8, 8, 200)])
    U = learned.policy(obs)
    assert U.shape == (200, 1) and np.all((U >= -2.0) & (U <= 2.0))
    assert learned.policy(obs[0]).shape == (1,)
    ev = evaluate_env_policy("Pendulum-v1", learned.policy, episodes=2, seed=0, max_steps=50)
    assert np.all(np.isfinite(ev.returns)) and np.all(np.isfinite(ev.random_returns))
    assert set(learned.equations()) == {"theta", "theta_dot"}     # the reward is known
    assert learned.reward.source == "registered" and learned.reward_rmse() < 1e-5


def test_same_seed_same_policy(learned):
    again = learn_env_policy("Pendulum-v1", n_samples=60, seed=0, regressor=tiny_regressor(0),
                             **TINY)
    rng = np.random.default_rng(1)
    theta = rng.uniform(-np.pi, np.pi, 100)
    obs = np.column_stack([np.cos(theta), np.sin(theta), rng.uniform(-8, 8, 100)])
    np.testing.assert_array_equal(learned.policy(obs), again.policy(obs))
    assert learned.equations() == again.equations()


@pytest.mark.parametrize("seed", [0, 1])
def test_learned_policy_beats_random_actions(seed):
    # at these settings the learned policy swings up from almost every start (about -150
    # against -1200 for random actions over ten seeds); the assertion is only "better"
    result = learn_env_policy("Pendulum-v1", n_samples=100, seed=seed,
                              regressor=tiny_regressor(seed), **TINY)
    ev = evaluate_env_policy("Pendulum-v1", result.policy, episodes=3, seed=seed)
    assert ev.mean > ev.random_mean


@pytest.mark.parametrize("seed", [0, 1])
def test_continuous_models_of_the_pendulum_beat_random_actions(seed):
    # the vector field from midpoint differences, integrated by RK4, theta as sin/cos
    result = learn_env_policy("Pendulum-v1", n_samples=100, seed=seed,
                              regressor=tiny_regressor(seed), dynamics="continuous", **TINY)
    assert result.model.target == "derivative" and result.model.angle_encoding == "sincos"
    assert all("sin_theta" not in eq for eq in result.equations().values())
    ev = evaluate_env_policy("Pendulum-v1", result.policy, episodes=3, seed=seed)
    assert ev.mean > ev.random_mean


def test_an_observer_filters_noisy_pendulum_observations(monkeypatch):
    # Pendulum-v1 observed with noise of 0.05 on cos, sin and theta_dot: the policy acts
    # through an EKF on the learned models whose noise levels come from the log
    from symid.control import ModelObserver, make_env

    class Noisy(gymnasium.ObservationWrapper):
        def __init__(self, env):
            super().__init__(env)
            self.rng = np.random.default_rng(0)

        def observation(self, obs):
            return obs + 0.05 * self.rng.standard_normal(np.shape(obs))

    env = Noisy(make_env("Pendulum-v1"))
    result = learn_env_policy(env, n_samples=200, seed=0, regressor=tiny_regressor(0),
                              observer="ekf", **TINY)
    observer = result.policy.observer
    assert isinstance(observer, ModelObserver)
    assert np.all(np.isfinite(observer.measurement_std)) and np.all(observer.process_std > 0)
    assert 0.0 < observer.measurement_std[1] < 1.0         # theta_dot's noise seen, bounded
    result.policy.reset()
    obs, _ = env.reset(seed=1)
    for _ in range(5):
        action = result.policy(obs)
        assert env.action_space.contains(np.asarray(action, dtype=np.float32))
        obs, *_ = env.step(action)
    assert observer.x is not None and observer.n_resets == 0
    result.policy.reset()
    assert observer.x is None


def test_cli_reports_the_observer_and_its_noise_levels(capsys):
    code = main(["control", "gym:Pendulum-v1", "--samples", "60", "--quick", "--episodes", "1",
                 "--grid", "11", "--observer", "ekf"])
    text = capsys.readouterr().out
    assert code == 0
    assert "observer: extended Kalman filter on the models" in text
    assert "theta " in text.split("observer:")[1] and "(measurement/process)" in text


def test_unknown_observer_is_named_before_any_work(capsys):
    with pytest.raises(ValueError, match=r"observer must be one of \['none', 'ekf'\]"):
        learn_env_policy("Pendulum-v1", observer="kalman")
    assert main(["control", "gym:Pendulum-v1", "--observer", "kalman"]) == 2
    assert "--observer must be one of ['none', 'ekf']" in capsys.readouterr().err


def test_unknown_dynamics_is_named_before_any_work():
    with pytest.raises(ValueError, match=r"unknown dynamics 'hybrid'; known: \['auto', "):
        learn_env_policy("Pendulum-v1", dynamics="hybrid")


# ------------------------------------------------------------------ the command
def test_cli_needs_the_gym_prefix(capsys):
    assert main(["control", "Pendulum-v1"]) == 2
    err = capsys.readouterr().err
    assert "gym:" in err and "Pendulum-v1" in err and "Traceback" not in err


def test_cli_unknown_env_and_non_box_space(capsys):
    assert main(["control", "gym:Nope-v9"]) == 2
    assert "Nope-v9" in capsys.readouterr().err
    assert main(["control", "gym:FrozenLake-v1", "--quick"]) == 2
    err = capsys.readouterr().err
    assert "Discrete(16)" in err and "Box" in err and "Traceback" not in err


def test_cli_bad_sample_count(capsys):
    assert main(["control", "gym:Pendulum-v1", "--samples", "3"]) == 2
    assert "--samples" in capsys.readouterr().err
    assert main(["control", "gym:Pendulum-v1", "--method", "gplearn"]) == 2
    assert "['sngp', 'mggp']" in capsys.readouterr().err
    assert main(["control", "gym:Pendulum-v1", "--planner", "lqg"]) == 2
    assert "--planner must be one of" in capsys.readouterr().err
    assert main(["control", "gym:Pendulum-v1", "--dynamics", "hybrid"]) == 2
    assert "--dynamics must be one of ['auto', 'discrete', 'continuous']" in capsys.readouterr().err
    assert main(["control", "gym:Pendulum-v1", "--steps", "50"]) == 2
    assert "--steps (50) must be at least --samples (200)" in capsys.readouterr().err
    assert main(["control", "gym:Pendulum-v1", "--bound", "theta"]) == 2
    assert "--bound must be STATE=LOW:HIGH" in capsys.readouterr().err


@pytest.mark.parametrize("method", ["sngp", "mggp"])
def test_cli_quick_run_reports_models_and_returns(method, capsys):
    code = main(["control", "gym:Pendulum-v1", "--samples", "60", "--quick", "--episodes", "1",
                 "--grid", "11", "--method", method])
    text = capsys.readouterr().out
    assert code == 0
    assert f"Learned models ({method.upper()})" in text
    assert "model form: " in text and "chosen by one-step error" in text
    assert ("theta_next =" in text) != ("dtheta/dt =" in text)
    assert "reward: registered" in text
    assert "sweeps" in text and "random actions" in text and "mean return" in text
    assert "solved score (reference)" in text


def test_cli_episodic_run_prints_the_learning_curve_and_saves_its_plot(tmp_path, capsys):
    plot = tmp_path / "curve.png"
    code = main(["control", "gym:symid/CartPoleSwingUp-v0", "--quick", "--samples", "20",
                 "--steps", "40", "--episodes", "1", "--plot", str(plot),
                 "--dynamics", "continuous"])
    text = capsys.readouterr().out
    assert code == 0
    assert "Learning curve" in text and "training steps" in text and "model form" in text
    assert "dx_dot/dt =" in text and "continuous: dx/dt = f(x, u), RK4" in text
    assert ("solved (return >= 20)" in text) or ("not solved within the budget" in text)
    assert "MPPI: horizon 20 steps" in text and "termination: none" in text
    assert plot.exists() and plot.stat().st_size > 1000


class DictObservationEnv(gymnasium.Env):
    """A pendulum observed as dm_control does: a Dict of (cos, sin) position and velocity."""

    observation_space = gymnasium.spaces.Dict({
        "position": gymnasium.spaces.Box(-1.0, 1.0, (2,), dtype=np.float64),
        "velocity": gymnasium.spaces.Box(-np.inf, np.inf, (1,), dtype=np.float64)})
    action_space = gymnasium.spaces.Box(-1.0, 1.0, (1,), dtype=np.float64)
    dt = 0.05

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self._s = self.np_random.uniform(-1, 1, 2)
        return self._obs(), {}

    def _obs(self):
        th, w = self._s
        return {"position": np.array([np.cos(th), np.sin(th)]), "velocity": np.array([w])}

    def step(self, action):
        th, w = self._s
        w = w + 0.05 * (-np.sin(th) + float(np.asarray(action).reshape(-1)[0]))
        self._s = np.array([th + 0.05 * w, w])
        return self._obs(), -float(np.cos(self._s[0])), False, False, {}


def test_dict_observations_are_flattened_and_their_angle_recognised():
    result = learn_env_policy(DictObservationEnv(), n_samples=60, seed=0,
                              regressor=tiny_regressor(0), **TINY)
    assert result.policy.adapter.state_names == ("theta_0_1", "o2")
    assert result.policy.adapter.periodic == (True, False)
    obs = {"position": np.array([0.0, 1.0]), "velocity": np.array([0.3])}
    ev = evaluate_env_policy(DictObservationEnv(), result.policy, episodes=1, max_steps=20)
    assert np.isfinite(ev.mean)
    flat = np.concatenate([obs["position"], obs["velocity"]])
    assert result.policy(flat).shape == (1,)


def test_dm_control_without_shimmy_names_the_extra(monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "shimmy", None)          # as if not installed
    with pytest.raises(ValueError, match="needs shimmy.*symid\\[dm-control\\]"):
        learn_env_policy("dm_control/cartpole-swingup-v0", n_samples=20)


def test_dm_control_observations_become_one_box():
    pytest.importorskip("shimmy")
    from symid.control import make_env

    env = make_env("dm_control/cartpole-swingup-v0")
    assert isinstance(env.observation_space, gymnasium.spaces.Box)
    assert env.observation_space.shape == (5,)
