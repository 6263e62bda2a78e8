"""gymnasium interoperability: ``SystemEnv`` (a symid system as an Env) and ``collect``."""

import subprocess
import sys
import warnings
from dataclasses import dataclass

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

gymnasium = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

from symid.integrate import SimulationDiverged  # noqa: E402
from symid.systems import MobileRobot, System, list_systems, make, wrap_angle  # noqa: E402
from symid.systems._base import param  # noqa: E402
from symid.systems._gym import SystemEnv, collect, sampling_period  # noqa: E402

# what check_env may say about a correct SystemEnv: the default observation bounds are
# infinite (documented), the robot's actions are not normalised, and there is no spec
EXPECTED = ("space minimum value is -infinity", "space maximum value is infinity",
            "recommend using a symmetric and normalized", "not having a spec")


def _check(env):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env)
    unexpected = [str(w.message) for w in caught
                  if not any(e in str(w.message) for e in EXPECTED)]
    assert not unexpected


@dataclass(frozen=True)
class _Params:
    Ts: float = param(0.1, "s", "test")


class _Leaky(System):
    """xdot = -x + u, with bounds that cannot be used as given."""

    name = ""
    Params = _Params
    state_names = ("a", "b", "c")
    input_names = ("u", "v")
    state_bounds = ((-1.0, 1.0), (np.nan, 2.0), (-np.inf, np.inf))
    input_bounds = ((2.0, -2.0), (-1.0, 1.0))                  # the first pair is reversed

    def dynamics(self, x, u):
        return -np.asarray(x) + np.concatenate([np.asarray(u), [0.0]])


class _NoBounds(_Leaky):
    state_bounds = ()
    input_bounds = ()


class _Diverges(_Leaky):
    state_bounds = ((0.0, 1.0),) * 3
    input_bounds = ((-1.0, 1.0),) * 2

    def dynamics(self, x, u):
        return np.full(3, np.nan)


NO_GYMNASIUM = """
import sys
class Block:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] == "gymnasium":
            raise ImportError("no gymnasium here")
sys.meta_path.insert(0, Block())
import symid.systems
symid.systems.make("mobile-robot").collect(seed=0)
try:
    import symid.systems._gym
except ImportError as e:
    print(e)
"""


def test_symid_systems_imports_without_gymnasium():
    out = subprocess.run([sys.executable, "-c", NO_GYMNASIUM], capture_output=True, text=True,
                         check=True).stdout
    assert 'need gymnasium: pip install "symid[gym]"' in out


# ------------------------------------------------------------------ SystemEnv
def test_mobile_robot_env_passes_check_env():
    _check(SystemEnv(MobileRobot()))
    _check(SystemEnv(MobileRobot(), dtype=np.float32, max_episode_steps=5))


@pytest.mark.parametrize("name", list_systems())
def test_every_registered_system_passes_check_env(name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")          # a system may report unusable bounds
        env = SystemEnv(make(name))
    _check(env)
    system = env.system
    assert env.action_space.shape == (system.n_inputs,)
    assert env.observation_space.shape == (system.n_states,)
    assert env.dt == system.Ts


@pytest.mark.parametrize(("cls", "bad_states", "bad_inputs", "v_applied"), [
    (_Leaky, "['b', 'c']", "['u']", 1.0),
    (_NoBounds, "['a', 'b', 'c']", "['u', 'v']", 50.0),
], ids=["bad-bounds", "no-bounds"])
def test_unusable_bounds_still_give_a_working_env(cls, bad_states, bad_inputs, v_applied):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        env = SystemEnv(cls())
    messages = " | ".join(str(w.message) for w in caught)
    assert f"state_bounds unusable (missing, NaN, infinite or reversed) for {bad_states}" \
        in messages
    assert f"input_bounds unusable (missing, NaN or reversed) for {bad_inputs}" in messages
    _check(env)
    obs, _ = env.reset(seed=3)
    assert np.all(np.isfinite(obs)) and obs[1] == obs[2] == 0.0
    assert (-1 <= obs[0] <= 1) if cls is _Leaky else obs[0] == 0.0
    x, *_ = env.step([50.0, 50.0])                  # 'u' is never clipped, 'v' only to [-1, 1]
    np.testing.assert_array_equal(x, env.system.step(obs, [50.0, v_applied]))


class _Fixed(_Leaky):
    state_bounds = ((0.5, 0.5), (-1.0, 1.0), (0.0, 0.0))     # a, c always start the same
    input_bounds = ((-1.0, 1.0),) * 2


def test_equal_state_bounds_fix_the_initial_state():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = SystemEnv(_Fixed())
    obs, _ = env.reset(seed=0)
    assert obs[0] == 0.5 and obs[2] == 0.0 and -1.0 <= obs[1] <= 1.0


def test_spaces_of_the_mobile_robot():
    env = SystemEnv(MobileRobot())
    np.testing.assert_array_equal(env.action_space.low, [-1.0, -np.pi / 2])
    np.testing.assert_array_equal(env.action_space.high, [1.0, np.pi / 2])
    np.testing.assert_array_equal(env.observation_space.low, [-np.inf, -np.inf, -np.pi])
    np.testing.assert_array_equal(env.observation_space.high, [np.inf, np.inf, np.pi])
    given_bounds = SystemEnv(MobileRobot(), observation_bounds=[(-5, 5), None, None])
    np.testing.assert_array_equal(given_bounds.observation_space.low, [-5.0, -np.inf, -np.pi])


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_reset_draws_initial_states_in_the_bounds_reproducibly(seed):
    env = SystemEnv(MobileRobot())
    first, _ = env.reset(seed=seed)
    again, _ = env.reset(seed=seed)
    np.testing.assert_array_equal(first, again)
    robot = MobileRobot()
    np.testing.assert_array_equal(first, robot.wrap(robot.initial_state(
        np.random.default_rng(seed))))                     # gymnasium's np_random, same seed
    assert np.all(np.abs(first[:2]) <= 1.0) and -np.pi <= first[2] < np.pi
    other, _ = env.reset(seed=seed + 1)
    assert not np.array_equal(first, other)


def test_reset_with_a_given_state_wraps_angles():
    env = SystemEnv(MobileRobot())
    obs, info = env.reset(options={"state": [0.5, -0.2, 3 * np.pi / 2]})
    np.testing.assert_allclose(obs, [0.5, -0.2, -np.pi / 2])
    assert info == {}
    with pytest.raises(ValueError, match=r'options\["state"\] must be 3 finite numbers '
                                         r"\['x', 'y', 'phi'\], got \[1.0, 2.0\]"):
        env.reset(options={"state": [1.0, 2.0]})


def test_step_clips_the_action_and_follows_the_system():
    robot = MobileRobot()
    seen = []
    env = SystemEnv(robot, reward=lambda x, u, xn: seen.append((x, u, xn)) or 1.5)
    x0, _ = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step([3.0, -9.0])
    u = np.array([1.0, -np.pi / 2])
    np.testing.assert_array_equal(obs, robot.step(x0, u))
    assert (reward, terminated, truncated, info) == (1.5, False, False, {})
    x, u_seen, x_next = seen[0]
    np.testing.assert_array_equal(x, x0)
    np.testing.assert_array_equal(u_seen, u)
    np.testing.assert_array_equal(x_next, obs)
    np.testing.assert_array_equal(env.state, obs)


def test_termination_and_truncation():
    env = SystemEnv(MobileRobot(), terminate=lambda x: x[0] > 0.12, max_episode_steps=4)
    env.reset(options={"state": [0.0, 0.0, 0.0]})
    flags = [env.step([1.0, 0.0])[2:4] for _ in range(3)]        # x = 0.05, 0.10, 0.15
    assert flags == [(False, False), (False, False), (True, False)]
    env = SystemEnv(MobileRobot(), max_episode_steps=2)
    env.reset(seed=1)
    assert [env.step([0.0, 0.0])[3] for _ in range(2)] == [False, True]
    env.reset(seed=1)
    assert env.step([0.0, 0.0])[3] is False                     # reset restarts the count


def test_divergence_is_an_error_not_a_reward():
    env = SystemEnv(_Diverges())
    env.reset(seed=0)
    with pytest.raises(SimulationDiverged, match=r"step 1: 'a' is not finite"):
        env.step([0.0, 0.0])


@pytest.mark.parametrize(("call", "error", "match"), [
    (lambda: SystemEnv(MobileRobot(), render_mode="human"), ValueError,
     "renders nothing; render_mode must be None, got 'human'"),
    (lambda: SystemEnv(object()), TypeError, "needs a symid System"),
    (lambda: SystemEnv("no-such-system"), ValueError, "unknown system 'no-such-system'"),
    (lambda: SystemEnv(MobileRobot(), max_episode_steps=0), ValueError, "max_episode_steps"),
    (lambda: SystemEnv(MobileRobot(), observation_bounds=[(0, 1)]), ValueError,
     r"1 pair\(s\) but MobileRobot has 3 states"),
    (lambda: SystemEnv(MobileRobot()).step([0.0, 0.0]), RuntimeError, r"call reset\(\)"),
])
def test_misuse_of_system_env(call, error, match):
    with pytest.raises(error, match=match):
        call()


@pytest.mark.parametrize(("action", "match"), [
    ([1.0], r"action must have 2 value\(s\) \['vf', 'va'\], got shape \(1,\)"),
    ([np.nan, 0.0], "action must be finite"),
])
def test_bad_actions(action, match):
    env = SystemEnv("mobile-robot")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=match):
        env.step(action)


# ------------------------------------------------------------------ collect
def test_collect_pendulum_follows_its_equations():
    env = gymnasium.make("Pendulum-v1")
    data = collect(env, None, n_steps=60, seed=0, n_episodes=3)
    assert data.Ts == 0.05 and data.states == ("o0", "o1", "o2") and data.inputs == ("a0",)
    assert data.sequence_ids == [0, 1, 2] and data.n_samples == 3 * 61
    np.testing.assert_allclose(data.frame["o0"] ** 2 + data.frame["o1"] ** 2, 1.0, atol=1e-6)
    assert data.frame["a0"].abs().max() <= 2.0
    X, Y = data.transitions("next")
    th = np.arctan2(X["o1"], X["o0"])
    thdot = np.clip(X["o2"] + (15.0 * np.sin(th) + 3.0 * X["a0"]) * 0.05, -8, 8)
    np.testing.assert_allclose(Y["o2"], thdot, atol=1e-5)      # u_k moves k to k + 1
    np.testing.assert_allclose(Y["o0"], np.cos(th + 0.05 * thdot), atol=1e-5)


def test_collect_is_deterministic_for_a_seed():
    env = gymnasium.make("Pendulum-v1")
    first = collect(env, None, 30, seed=7, n_episodes=2).frame
    pd.testing.assert_frame_equal(first, collect(env, None, 30, seed=7, n_episodes=2).frame)
    assert not first.equals(collect(env, None, 30, seed=8, n_episodes=2).frame)
    noisy = lambda obs, rng: rng.normal(size=1)  # noqa: E731
    a = collect(env, noisy, 30, seed=np.random.default_rng(1)).frame
    pd.testing.assert_frame_equal(a, collect(env, noisy, 30, seed=np.random.default_rng(1)).frame)


def test_a_new_sequence_starts_when_an_episode_ends():
    pendulum = gymnasium.make("Pendulum-v1")                   # TimeLimit: 200 steps
    data = collect(pendulum, lambda obs, rng: [10.0], n_steps=250, seed=0, n_episodes=2)
    assert [len(f) for _, f in data.sequences()] == [201, 201]
    assert set(data.frame["a0"]) == {2.0}                        # clipped to the Box
    env = SystemEnv(MobileRobot(), terminate=lambda x: True)
    assert [len(f) for _, f in collect(env, None, 10, seed=0, n_episodes=4).sequences()] \
        == [2, 2, 2, 2]
    env = SystemEnv(MobileRobot(), max_episode_steps=6)
    assert [len(f) for _, f in collect(env, None, 10, seed=0, n_episodes=2).sequences()] \
        == [7, 7]


def test_collect_from_a_system_env_matches_the_system():
    robot = MobileRobot()
    data = collect(SystemEnv(robot), None, n_steps=40, seed=3, n_episodes=2)
    assert (data.states, data.inputs, data.angles, data.Ts) == (("x", "y", "phi"),
                                                                ("vf", "va"), ("phi",), 0.05)
    X, Y = data.transitions("next")
    expected = robot.step(X[["x", "y", "phi"]].to_numpy(), X[["vf", "va"]].to_numpy())
    np.testing.assert_allclose(Y[["x", "y"]], expected[:, :2], atol=1e-12)
    np.testing.assert_allclose(wrap_angle(Y["phi"]), expected[:, 2], atol=1e-12)
    bounds = np.asarray(robot.input_bounds)
    U = data.frame[["vf", "va"]].to_numpy()
    assert np.all((U >= bounds[:, 0]) & (U <= bounds[:, 1]))
    named = collect(SystemEnv(robot), None, 5, seed=3, state_names=["p", "q", "r"],
                    input_names=["s", "w"], angles=["r"])
    assert named.states == ("p", "q", "r") and named.angles == ("r",)


class _NoDt(gymnasium.Env):
    """One state that counts the steps, a Discrete action, no sampling period."""

    observation_space = gymnasium.spaces.Box(-np.inf, np.inf, (1,), np.float64)
    action_space = gymnasium.spaces.Discrete(3)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.n = 0
        return np.zeros(1), {}

    def step(self, action):
        self.n += 1
        return np.array([float(self.n)]), 0.0, False, False, {}


def test_sampling_period_sources():
    with pytest.raises(ValueError, match=r"no 'dt' attribute or metadata\['dt'\]; pass Ts="):
        collect(_NoDt(), None, 5, seed=0)
    data = collect(_NoDt(), None, 5, seed=0, Ts=0.5)
    assert data.Ts == 0.5 and data.frame["o0"].tolist() == [0.0, 1, 2, 3, 4, 5]
    assert set(data.frame["a0"]) <= {0.0, 1.0, 2.0}
    env = _NoDt()
    env.metadata = {"dt": 0.25}
    assert sampling_period(env) == 0.25
    assert sampling_period(gymnasium.make("Pendulum-v1")) == 0.05   # dt, not render_fps
    with pytest.raises(ValueError, match="Ts must be a positive number"):
        sampling_period(env, Ts=-1.0)


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"n_steps": 0}, r"n_steps and n_episodes must be >= 1, got n_steps=0"),
    ({"n_episodes": 0}, r"n_episodes=0"),
    ({"state_names": ["a", "b"]}, r"state_names has 2 name\(s\) \['a', 'b'\] but the "
                                  r"environment gives 3 value\(s\)"),
    ({"input_names": ["torque", "extra"]}, r"input_names has 2 name\(s\)"),
])
def test_bad_collect_arguments(kwargs, match):
    args = {"n_steps": 5, "seed": 0, **kwargs}
    with pytest.raises(ValueError, match=match):
        collect(gymnasium.make("Pendulum-v1"), None, **args)
